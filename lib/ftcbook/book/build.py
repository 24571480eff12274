"""Execute the chapters and render the book as offline HTML (``python -m ftcbook.book.build``).

Chapters are jupytext percent scripts in ``chapters/``. Each is turned into a notebook, executed
headless by nbclient (the working folder is the repository root, so ``data/...`` paths resolve)
and exported by nbconvert to ``build/html/<chapter>.html``. MathJax is copied from the
``jupyter-server-mathjax`` wheel into ``build/html/mathjax/`` so math renders with no network.
``index.html`` lists the chapters with their titles and one-line summaries, and ``claims.html``
gathers every chapter's "claims checked" table as the chapters exported it while executing
(:mod:`ftcbook.book.claims`).
"""

from __future__ import annotations

import argparse
import html
import json
import os
import re
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import jupytext
import nbformat
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

from ftcbook.book.claims import table_lines
from ftcbook.book.navigation import Link, decorate

ROOT = Path(__file__).resolve().parents[3]
CHAPTERS = ROOT / "chapters"
MATHJAX_URL = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"
# Only STIX web fonts ship in the wheel; tell MathJax not to look for others. Its font probe
# (a font at about:blank) and the TeX web fonts of the hidden assistive MathML would be fetched
# and refused under file:// (console errors): point them at local() fonts, which load nothing.
MATHJAX_FONTS = """<script type="text/x-mathjax-config">
(function () {
  var local = function (name) { return {"font-family": name, src: "local('" + name + "')"}; };
  var web = ["Caligraphic", "Caligraphic", "AMS", "Script", "Fraktur", "Fraktur"], mml = {};
  for (var i = 0; i < web.length; i++) {
    mml["@font-face /*" + (i + 1) + "*/"] = local("MathJax_" + web[i] + "-WEB");
  }
  MathJax.Hub.Config({"HTML-CSS": {availableFonts: ["STIX-Web"], preferredFont: "STIX-Web",
    webFont: "STIX-Web", imageFont: null, styles: {"@font-face": local("MathJax_Blank")}},
    NativeMML: {styles: mml}});
})();
</script>
"""
FA_GLYPHS = "<style>" + "".join(
    f".fa-{name}:before{{content:'{glyph}';font-style:normal;font-family:monospace}}"
    for name, glyph in (("minus", "-"), ("plus", "+"), ("fast-backward", "|<<"),
                        ("step-backward", "|<"), ("pause", "||"), ("play", ">"),
                        ("step-forward", ">|"), ("fast-forward", ">>|"))) \
    + ".fa-flip-horizontal{display:inline-block;transform:scaleX(-1)}</style>"

# Run first in every chapter's kernel: deprecations are errors, so a chapter cannot rot silently;
# figures are inline even when MPLBACKEND (the Makefile sets Agg for pipelines) says otherwise.
PROLOGUE = """\
import warnings
warnings.filterwarnings("error", category=DeprecationWarning)
get_ipython().run_line_magic("matplotlib", "inline")
"""


@dataclass(frozen=True)
class Chapter:
    """A chapter script with the title and one-line summary of its first markdown cell."""

    path: Path
    title: str
    summary: str

    @property
    def stem(self) -> str:
        """File name without suffix, also the name of its HTML page."""
        return self.path.stem

    @property
    def number(self) -> int:
        """The chapter's number, from its file name."""
        return int(self.stem[:2])

    @property
    def has_claims(self) -> bool:
        """Whether the chapter must end with a claims table: all but the front matter (00) and
        the appendices (90 and above)."""
        return 0 < self.number < 90


def chapters(folder: Path = CHAPTERS) -> list[Chapter]:
    """The book's chapters in order (file names start with their number).

    Raises ``ValueError`` if a chapter's first markdown cell lacks a ``# title`` line and a
    ``> summary`` line.
    """
    out = []
    for path in sorted(folder.glob("[0-9][0-9]_*.py")):
        nb = jupytext.read(path)
        first = next((c.source for c in nb.cells if c.cell_type == "markdown"), "")
        title = re.search(r"^#\s+(.+)$", first, re.M)
        summary = re.search(r"^>\s*(.+)$", first, re.M)
        if not (title and summary):
            raise ValueError(f"{path.name}: the first markdown cell needs a '# title' line and a "
                             "'> one-line summary' line")
        out.append(Chapter(path, title.group(1).strip(), summary.group(1).strip()))
    return out


def execute(path: Path, timeout: int = 1200,
            claims_dir: Path | None = None) -> nbformat.NotebookNode:
    """Execute one chapter script headless and return the executed notebook.

    With ``claims_dir`` the chapter's claims table is exported there as ``<stem>.json``.
    Raises nbclient's ``CellExecutionError`` (which shows the failing cell and its traceback).
    """
    from ftcbook.book.claims import CHAPTER_ENV, EXPORT_DIR_ENV

    path = Path(path)
    nb = jupytext.read(path)
    nb.cells.insert(0, nbformat.v4.new_code_cell(PROLOGUE, metadata={"tags": ["remove_cell"]}))
    client = NotebookClient(nb, timeout=timeout, kernel_name="python3",
                            resources={"metadata": {"path": str(ROOT)}})
    saved = {k: os.environ.get(k) for k in (EXPORT_DIR_ENV, CHAPTER_ENV)}
    if claims_dir is not None:           # the kernel inherits this process's environment
        os.environ[EXPORT_DIR_ENV], os.environ[CHAPTER_ENV] = str(claims_dir), path.stem
    try:
        client.execute()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    nb.cells.pop(0)
    return nb


def number_figures_and_tables(body: str, chapter: int) -> tuple[str, int, int]:
    """Number every output image as "Figure <chapter>.<k>" and every table as "Table
    <chapter>.<k>", each with an anchor (``fig-<chapter>-<k>``, ``table-<chapter>-<k>``) that
    links to itself. Returns the page and the counts of figures and tables."""
    counts = {"fig": 0, "table": 0}

    def figure(m: re.Match) -> str:
        counts["fig"] += 1
        ref = f"fig-{chapter}-{counts['fig']}"
        return (f'{m.group(1)}\n<p class="fig-number" id="{ref}"><a href="#{ref}">Figure '
                f"{chapter}.{counts['fig']}</a></p>")

    def table(m: re.Match) -> str:
        counts["table"] += 1
        ref = f"table-{chapter}-{counts['table']}"
        return (f'<table id="{ref}"><caption><a href="#{ref}">Table {chapter}.'
                f"{counts['table']}</a></caption>")

    body = re.sub(r'(<div class="jp-RenderedImage[^>]*>\s*<img [^>]*>\s*</div>)', figure, body)
    body = re.sub(r"<table>", table, body)
    return body, counts["fig"], counts["table"]


def neighbours(book: list[Chapter], stem: str) -> tuple[Link | None, Link | None]:
    """Links to the chapters before and after ``stem`` in ``book`` (None at either end)."""
    stems = [c.stem for c in book]
    if stem not in stems:
        raise ValueError(f"{stem!r} is not a chapter of the book ({', '.join(stems)})")
    i = stems.index(stem)
    links = [Link(f"{c.stem}.html", f"{c.number}. {c.title}") for c in book]
    return (links[i - 1] if i > 0 else None, links[i + 1] if i + 1 < len(book) else None)


def render(nb: nbformat.NotebookNode, out: Path, chapter: int | None = None,
           nav: tuple[Link | None, Link | None] = (None, None)) -> tuple[int, int]:
    """Export an executed notebook to standalone HTML that loads MathJax from ``mathjax/``.

    With ``chapter`` its figures and tables are numbered (:func:`number_figures_and_tables`);
    returns their counts. Every page gets the bars of ``nav`` (previous, next; the index is
    always linked), a table of its sections and folded code (:mod:`ftcbook.book.navigation`).
    """
    from nbconvert import HTMLExporter

    exporter = HTMLExporter(mathjax_url=MATHJAX_URL)
    body, _ = exporter.from_notebook_node(nb)
    body = body.replace('<script src="mathjax/', MATHJAX_FONTS + '<script src="mathjax/', 1)
    # Drop the CDN scripts nbconvert adds for widgets; no chapter uses widgets.
    body = re.sub(r'<script[^>]+src="https://[^"]+"[^>]*></script>\n?', "", body)
    # ...and the module that would import Mermaid from a CDN; no chapter draws Mermaid diagrams.
    body = re.sub(r'<script type="module">(?:(?!</script>).)*?mermaid.*?</script>', "", body,
                  count=1, flags=re.S)
    # matplotlib's animation player links Font Awesome from a CDN for its button icons: drop the
    # link and draw the icons as plain characters instead.
    body = re.sub(r'<link href="https://[^"]*font-awesome[^"]*"[^>]*/?>', lambda _: FA_GLYPHS, body)
    n_fig = n_tab = 0
    if chapter is not None:
        body, n_fig, n_tab = number_figures_and_tables(body, chapter)
    out.write_text(decorate(body, *nav))
    return n_fig, n_tab


def copy_mathjax(out_dir: Path) -> None:
    """Copy the MathJax 2.7 files shipped in ``jupyter-server-mathjax`` next to the pages."""
    import jupyter_server_mathjax

    src = Path(jupyter_server_mathjax.__file__).parent / "static"
    dst = out_dir / "mathjax"
    if not dst.exists():
        shutil.copytree(src, dst)


def write_index(book: list[Chapter], out_dir: Path, claims_page: bool = False,
                numbered: dict[str, tuple[int, int]] | None = None) -> None:
    """Write ``index.html``: the table of contents with titles, summaries and links, and with
    ``numbered`` (stem -> figure and table counts) links to every figure and table."""
    numbered = numbered or {}

    def refs(c: Chapter) -> str:
        n_fig, n_tab = numbered.get(c.stem, (0, 0))
        links = [f'<a href="{c.stem}.html#fig-{c.number}-{k}">{c.number}.{k}</a>'
                 for k in range(1, n_fig + 1)]
        tabs = [f'<a href="{c.stem}.html#table-{c.number}-{k}">{c.number}.{k}</a>'
                for k in range(1, n_tab + 1)]
        out = (f"<br><span class=refs>figures {', '.join(links)}</span>" if links else "")
        return out + (f"<br><span class=refs>tables {', '.join(tabs)}</span>" if tabs else "")

    items = "\n".join(
        f'<li value="{c.number}"><a href="{c.stem}.html">{html.escape(c.title)}</a><br>'
        f"<span class=summary>{html.escape(c.summary)}</span>{refs(c)}</li>" for c in book)
    claims = ('<p><a href="claims.html">All claims checked</a>, gathered from the chapters.</p>'
              if claims_page else "")
    (out_dir / "index.html").write_text(f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>Guaranteed fault diagnosis and fault-tolerant control</title>
<style>body{{font-family:sans-serif;max-width:46em;margin:2em auto;line-height:1.5}}
li{{margin-bottom:1em}} .summary{{color:#444}} .refs{{font-size:85%;color:#666}}</style></head>
<body><h1>Guaranteed fault diagnosis and fault-tolerant control</h1>
<p>An executable book: every method is posed and solved as a mathematical program, every
numeric claim of its sources is checked in code. Chapters:</p>
<ol>
{items}
</ol>
{claims}
</body></html>
""")


def write_claims_page(book: list[Chapter], claims_dir: Path, out_dir: Path) -> Path:
    """Render ``claims.html``: every chapter's exported claims table, in book order.

    Raises ``ValueError`` if a chapter exported no table (every chapter but the front matter
    and the appendices must end with one, :attr:`Chapter.has_claims`).
    """
    cells = [nbformat.v4.new_markdown_cell(
        "# Claims checked, chapter by chapter\n\nEvery numeric claim of the sources, as the "
        "chapters checked it when this book was built: the source's value, ours, and the "
        "verdict. Each row is backed by an assertion in its chapter.")]
    total = n_targets = 0
    book = [c for c in book if c.has_claims]
    for c in book:
        f = claims_dir / f"{c.stem}.json"
        if not f.exists():
            raise ValueError(f"{c.path.name} exported no claims table; end it with "
                             "display(Markdown(claims.markdown()))")
        data = json.loads(f.read_text())
        rows = data["rows"]
        total += len(rows)
        keys = ("claim", "where", "source", "ours", "verdict")
        table = table_lines((*keys[:2], data["source_label"], *keys[3:]),
                            [tuple(r[k] for k in keys) for r in rows],
                            [r.get("rigorous", "") for r in rows])
        targets = data.get("targets", [])
        n_targets += len(targets)
        apart = ""
        if targets:
            tkeys = ("target", "set by", "ours", "verdict")
            apart = ("\n\nThe book's own targets in this chapter (not claims of a source):\n\n"
                     + "\n".join(table_lines(tkeys, [tuple(r[k] for k in tkeys)
                                                      for r in targets],
                                              [r.get("rigorous", "") for r in targets])))
        cells.append(nbformat.v4.new_markdown_cell(
            f"## [{c.title}]({c.stem}.html)\n\n{len(rows)} claims, {len(targets)} targets."
            f"\n\n" + "\n".join(table) + apart))
    cells[0].source += (f" {total} claims in {len(book)} chapters; apart from them, the book's "
                        f"own {n_targets} targets.")
    page = out_dir / "claims.html"
    render(nbformat.v4.new_notebook(cells=cells), page)
    return page


def build(out_dir: Path, only: list[str] | None = None) -> None:
    """Execute and render every chapter (or those named in ``only``) into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    copy_mathjax(out_dir)
    claims_dir = out_dir / "claims"
    book = chapters()
    numbered = {}
    for c in book:
        if only and c.stem not in only:
            continue
        start = time.perf_counter()
        print(f"executing {c.path.name} ...", flush=True)
        numbered[c.stem] = render(execute(c.path, claims_dir=claims_dir),
                                  out_dir / f"{c.stem}.html", c.number, neighbours(book, c.stem))
        print(f"  rendered {c.stem}.html in {time.perf_counter() - start:.0f} s", flush=True)
    complete = all((claims_dir / f"{c.stem}.json").exists() for c in book if c.has_claims)
    if complete:
        write_claims_page(book, claims_dir, out_dir)
    write_index(book, out_dir, claims_page=complete, numbered=numbered)
    print(f"book written to {out_dir / 'index.html'}")


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m ftcbook.book.build [--out build/html] [chapter stems...]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "html")
    parser.add_argument("only", nargs="*", help="chapter file stems to build (default: all)")
    args = parser.parse_args(argv)
    try:
        build(args.out, args.only or None)
    except CellExecutionError as err:
        print(err, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
