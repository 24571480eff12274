"""One test per chapter: execute it headless and render it; then every page in a real browser.

Any cell error fails its chapter's test with the cell and traceback. The rendered pages (and the
claims page and index made from them) go to ``build/test-html/``; the browser test opens each in
headless Chromium and saves a screenshot next to it, in ``screenshots/``.
"""

from pathlib import Path

import pytest

from ftcbook.book import build as book

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "build" / "test-html"
CHAPTERS = book.chapters()


def numbered(page: Path) -> tuple[int, int]:
    """The numbered figures and tables of a rendered page (read from its anchors)."""
    text = page.read_text()
    return text.count('class="fig-number"'), text.count('<table id="table-')


@pytest.fixture(scope="module")
def site():
    """The folder the chapters are rendered into (MathJax copied once)."""
    OUT.mkdir(parents=True, exist_ok=True)
    book.copy_mathjax(OUT)
    return OUT


@pytest.mark.chapter
@pytest.mark.timeout(900)
@pytest.mark.parametrize("chapter", CHAPTERS, ids=lambda c: c.stem)
def test_chapter_executes(chapter, site):
    page = site / f"{chapter.stem}.html"
    page.unlink(missing_ok=True)
    book.render(book.execute(chapter.path, timeout=600, claims_dir=site / "claims"), page,
                chapter.number, book.neighbours(CHAPTERS, chapter.stem))
    assert page.stat().st_size > 0


@pytest.mark.chapter
@pytest.mark.timeout(600)
def test_pages_in_browser(site):
    """Math typeset, figures loaded, no console errors, internal links resolve (every page)."""
    from ftcbook.book.browser import check_page, chromium_driver

    missing = [c.stem for c in CHAPTERS if not (site / f"{c.stem}.html").exists()]
    if missing:
        pytest.fail(f"chapters not rendered (their execution tests failed or were deselected): "
                    f"{missing}")
    book.write_claims_page(CHAPTERS, site / "claims", site)
    counts = {c.stem: numbered(site / f"{c.stem}.html") for c in CHAPTERS}
    book.write_index(CHAPTERS, site, claims_page=True, numbered=counts)
    pages = ["index.html", "claims.html", *(f"{c.stem}.html" for c in CHAPTERS)]
    driver = chromium_driver()
    try:
        reports = [check_page(driver, site / p, site / "screenshots" / f"{p[:-5]}.png")
                   for p in pages]
    finally:
        driver.quit()
    problems = {r.page: r.problems for r in reports if r.problems}
    assert not problems, problems
    by_page = {r.page: r for r in reports}
    assert by_page["index.html"].links >= len(CHAPTERS) + 1
    assert by_page["index.html"].links >= len(CHAPTERS) + 1 + sum(
        f + t for f, t in counts.values())
    for c in CHAPTERS:
        r = by_page[f"{c.stem}.html"]
        prev, next_ = book.neighbours(CHAPTERS, c.stem)
        expected = {"home": "index.html", **({"prev": prev.href} if prev else {}),
                    **({"next": next_.href} if next_ else {})}
        assert r.nav == expected, (c.stem, r.nav)      # the links resolve: check_page
        assert r.toc > 0 and r.code_cells > 0, (c.stem, r)   # folding checked: check_page
        if c.has_claims:
            assert r.math_rendered > 0 and r.images > 0, (c.stem, r)
        # every output figure is numbered (an animation's player frame is an image, not one)
        n_fig = counts[c.stem][0]
        assert 0 < n_fig <= r.images if c.has_claims else n_fig <= r.images, (c.stem, n_fig)
