"""Navigation of the rendered pages: neighbour links, the page's contents, folded code."""

import nbformat
import pytest

from ftcbook.book import build as book
from ftcbook.book.navigation import Link, decorate, fold_code, nav_bar, page_toc


def _page(tmp_path, nav=(None, None)):
    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell("# Title\n\n> summary\n\n## 1. First $x$\n\n### a sub"),
        nbformat.v4.new_code_cell("x = 1\ny = 2\nprint(x)", outputs=[
            nbformat.v4.new_output("stream", name="stdout", text="1\n")]),
        nbformat.v4.new_markdown_cell("## 2. Second — & more"),
        nbformat.v4.new_code_cell("z = 3")])
    out = tmp_path / "page.html"
    book.render(nb, out, nav=nav)
    return out.read_text()


def test_toc_lists_sections_in_order_with_their_anchors(tmp_path):
    html = _page(tmp_path)
    toc = html[html.index('<nav class="page-toc">'):]
    toc = toc[:toc.index("</nav>")]
    assert toc.index("1. First $x$") < toc.index("a sub") < toc.index("2. Second — &amp; more")
    assert toc.count("<ol>") == 2                     # the h3 nests under its h2
    for ident in ('href="#1.-First-$x$"', 'href="#a-sub"'):
        assert ident in toc
    # after the title and its summary, before the first section
    assert html.index("</blockquote>") < html.index('class="page-toc"') < html.index('id="1.-')


def test_every_code_cell_gets_a_fold_button_with_its_length(tmp_path):
    html = _page(tmp_path)
    assert html.count('class="code-toggle"') == 2
    assert 'data-lines="3"' in html and 'data-lines="1"' in html
    assert 'id="code-switch"' in html and "code-folded" in html


def test_nav_bars_link_neighbours_and_index(tmp_path):
    html = _page(tmp_path, (Link("00_a.html", "0. A"), Link("02_c.html", "2. C")))
    assert html.count('class="book-nav') == 2
    assert html.count('href="00_a.html"') == 2 and html.count('href="02_c.html"') == 2
    assert html.count('href="index.html"') == 2
    first = nav_bar(None, Link("b.html", "B <x>"))
    assert 'rel="prev"' not in first and "B &lt;x&gt; →" in first


def test_pages_without_code_or_sections_get_neither():
    body = "<head></head><body><main>\n<h1>T</h1></main></body>"
    assert page_toc(body) == "" and fold_code(body) == body
    out = decorate(body)
    assert 'id="code-switch"' not in out and "<script>" not in out and "book-nav" in out


def test_neighbours_follow_the_book_order():
    found = book.chapters()
    prev, nxt = book.neighbours(found, found[0].stem)
    assert prev is None and nxt.href == f"{found[1].stem}.html"
    prev, nxt = book.neighbours(found, found[-1].stem)
    assert nxt is None and prev.href == f"{found[-2].stem}.html"
    with pytest.raises(ValueError, match="not a chapter"):
        book.neighbours(found, "99_missing")


def test_decorate_puts_the_style_in_the_head_and_the_bars_in_main():
    """The whole decorated page of a minimal body, assembled by hand from its parts."""
    from ftcbook.book.navigation import STYLE

    body = "<head></head><body><main>\n<h1>T</h1></main></body>"
    prev = Link("00_a.html", "0. A")
    expected = ("<head>" + STYLE + "</head><body><main>\n" + nav_bar(prev, None) + "<h1>T</h1>\n"
                + nav_bar(prev, None, bottom=True) + "</main></body>")
    assert decorate(body, prev) == expected
