"""Check rendered pages in a real browser: headless Chromium driven by Selenium.

A page passes when MathJax has typeset all of it (no error boxes, no raw TeX left in the prose),
every image has loaded, the browser's console shows no error, and every internal link points to
a page of the book (and, with a fragment, to an element that exists). Chromium and ChromeDriver
come from Debian's ``chromium`` and ``chromium-driver`` packages (``make browser``).
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote, urlparse

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
# The closed network refuses Chromium's background connections; these flags stop it trying.
FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--window-size=1200,900")
RAW_TEX = re.compile(r"\$\$|\\\(|\\\[|\\begin\{|(?<![\w$])\$[^$\s][^$\n]*\$")

# Waits for MathJax 2's queue, then reports what the page holds.
INSPECT_JS = """
const done = arguments[arguments.length - 1];
const report = () => {
  const prose = [...document.querySelectorAll('.jp-RenderedMarkdown, .jp-MarkdownOutput')];
  const text = prose.map(e => {
      const c = e.cloneNode(true);
      c.querySelectorAll('script, .MathJax, .MathJax_Display, .MathJax_Preview, code, pre')
       .forEach(x => x.remove());
      return c.innerText; }).join('\\n');
  done({
    mathjax: typeof MathJax !== 'undefined',
    math_scripts: document.querySelectorAll('script[type^="math/tex"]').length,
    math_rendered: document.querySelectorAll('.MathJax, .MathJax_Display, .MathJax_SVG').length,
    math_errors: document.querySelectorAll('.MathJax_Error, merror').length,
    prose_text: text,
    images: [...document.images].map(i => [i.getAttribute('src').slice(0, 60),
                                           i.complete && i.naturalWidth > 0]),
    links: [...document.querySelectorAll('a[href]')].map(a => a.getAttribute('href')),
    nav: Object.fromEntries([...document.querySelectorAll('nav.book-nav:not(.bottom) a')]
                            .map(a => [a.className, a.getAttribute('href')])),
    toc: document.querySelectorAll('nav.page-toc a').length,
    ids: [...document.querySelectorAll('[id]')].map(e => e.id),
  });
};
if (typeof MathJax !== 'undefined' && MathJax.Hub) { MathJax.Hub.Queue(report); }
else { report(); }
"""


# Folding, as a reader meets it: code hidden on load, one click on a cell's button shows that cell
# only, the page's switch shows every cell.
FOLDING_JS = """
const cells = [...document.querySelectorAll('.jp-CodeCell')].filter(
    c => c.querySelector('.code-toggle'));
const shown = c => c.querySelector('.jp-InputArea').offsetParent !== null;
const out = {cells: cells.length, shown_on_load: cells.filter(shown).length,
             outputs: document.querySelectorAll('.jp-OutputArea-output').length,
             outputs_on_load: [...document.querySelectorAll('.jp-OutputArea-output')]
                 .filter(o => o.offsetParent !== null).length};
if (cells.length) {
  cells[0].querySelector('.code-toggle').click();
  out.first_after_click = shown(cells[0]);
  out.others_after_click = cells.slice(1).filter(shown).length;
  cells[0].querySelector('.code-toggle').click();
  out.first_after_second_click = shown(cells[0]);
  document.getElementById('code-switch').click();
  out.shown_after_switch = cells.filter(shown).length;
  document.getElementById('code-switch').click();
  out.shown_after_second_switch = cells.filter(shown).length;
}
return out;
"""


class BrowserUnavailable(RuntimeError):
    """Chromium or ChromeDriver is not installed."""


@dataclass
class PageReport:
    """What :func:`check_page` found on one page; ``problems`` is empty when it passes."""

    page: str
    math_scripts: int = 0
    math_rendered: int = 0
    images: int = 0
    links: int = 0
    code_cells: int = 0
    nav: dict[str, str] = field(default_factory=dict)
    toc: int = 0
    seconds: float = 0.0
    problems: list[str] = field(default_factory=list)


def chromium_driver():
    """A headless Chromium WebDriver that records the browser console.

    Raises
    ------
    BrowserUnavailable
        If ``/usr/bin/chromium`` or ``/usr/bin/chromedriver`` is missing.
    """
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    if missing:
        raise BrowserUnavailable(f"missing {', '.join(missing)}: run `make browser` (Debian "
                                 "packages chromium and chromium-driver)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for f in FLAGS:
        opts.add_argument(f)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
    driver.set_script_timeout(120)
    return driver


def _link_problem(href: str, page: Path, ids: set[str]) -> str | None:
    url = urlparse(href)
    if url.scheme in ("http", "https", "mailto", "data"):
        return None
    if url.scheme:
        return f"link with scheme {url.scheme!r}: {href}"
    target = page if not url.path else (page.parent / unquote(url.path)).resolve()
    if not target.exists():
        return f"broken link {href!r}: {target.name} does not exist"
    # browsers try the fragment as written, then percent-decoded (nbconvert's ids keep %XX)
    if url.fragment and target == page and not {url.fragment, unquote(url.fragment)} & ids:
        return f"broken anchor {href!r}: no element with that id"
    return None


def check_folding(driver) -> tuple[int, list[str]]:
    """Click the fold buttons of the loaded page; return its code cells and what went wrong."""
    f = driver.execute_script(FOLDING_JS)
    n, problems = f["cells"], []
    if not n:
        return 0, problems
    if f["outputs_on_load"] < f["outputs"]:
        problems.append(f"only {f['outputs_on_load']} of {f['outputs']} outputs are visible")
    if f["shown_on_load"]:
        problems.append(f"{f['shown_on_load']} of {n} code cells are not folded on load")
    if not f["first_after_click"] or f["others_after_click"]:
        problems.append("a click on a cell's button did not show that cell alone")
    if f["first_after_second_click"]:
        problems.append("a second click did not fold the cell again")
    if f["shown_after_switch"] != n or f["shown_after_second_switch"]:
        problems.append(f"the page switch showed {f['shown_after_switch']} of {n} cells and "
                        f"left {f['shown_after_second_switch']} shown when switched back")
    return n, problems


def check_page(driver, page: Path, screenshot: Path | None = None) -> PageReport:
    """Load ``page`` (a local HTML file), wait for MathJax, and check it (module docstring)."""
    page = Path(page).resolve()
    t0 = time.perf_counter()
    driver.get_log("browser")                       # drop what earlier pages left
    driver.get(page.as_uri())
    info = driver.execute_async_script(INSPECT_JS)
    rep = PageReport(page.name, info["math_scripts"], info["math_rendered"],
                     len(info["images"]), len(info["links"]), nav=info["nav"], toc=info["toc"])
    if info["math_scripts"] and not info["mathjax"]:
        rep.problems.append("page has math but MathJax did not load")
    if info["math_scripts"] and info["math_rendered"] < info["math_scripts"]:
        rep.problems.append(f"only {info['math_rendered']} of {info['math_scripts']} formulas "
                            "typeset")
    if info["math_errors"]:
        rep.problems.append(f"{info['math_errors']} MathJax errors")
    raw = RAW_TEX.findall(info["prose_text"])
    if raw:
        rep.problems.append(f"raw TeX left in the prose: {raw[:3]}")
    bad = [src for src, ok in info["images"] if not ok]
    if bad:
        rep.problems.append(f"{len(bad)} images did not load: {bad[:2]}")
    ids = set(info["ids"])
    rep.problems += [p for p in (_link_problem(h, page, ids) for h in info["links"]) if p]
    rep.code_cells, folding = check_folding(driver)
    rep.problems += folding
    errors = [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    if errors:
        rep.problems.append(f"console errors: {errors[:3]}")
    if screenshot is not None:
        screenshot.parent.mkdir(parents=True, exist_ok=True)
        height = driver.execute_script("return document.documentElement.scrollHeight")
        driver.set_window_size(1200, min(int(height), 16000))
        driver.save_screenshot(str(screenshot))
        driver.set_window_size(1200, 900)
    rep.seconds = time.perf_counter() - t0
    return rep
