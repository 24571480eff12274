"""Ways through a rendered page: links to the neighbouring chapters and the index, a table of
contents of the page's sections, and code cells folded until a reader asks for them.

All of it is static HTML with a few lines of inline script (no network). Without script the
code stays visible and the fold buttons are hidden, so nothing is lost. The browser test
(:func:`ftcbook.book.browser.check_folding`) clicks the buttons in headless Chromium.
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass

STYLE = """<style>
.book-nav{display:flex;justify-content:space-between;gap:1em;font:14px sans-serif;
  padding:.6em 1em;margin:0 0 1em;border-bottom:1px solid #ddd;background:#fafafa}
.book-nav.bottom{border-top:1px solid #ddd;border-bottom:none;margin:2em 0 0}
.book-nav a{text-decoration:none} .book-nav .prev,.book-nav .next{flex:1}
.book-nav .next{text-align:right} .book-nav .home{text-align:center}
.page-toc{font:14px sans-serif;border-left:3px solid #ccd;padding:.2em 1em;margin:1em 0}
.page-toc ol{margin:.2em 0;padding-left:1.2em;list-style:none} .page-toc ol ol{font-size:95%}
.code-toggle,#code-switch{display:none;font:12px monospace;cursor:pointer;border:1px solid #ccc;
  background:#f5f5f5;border-radius:3px;padding:1px 8px;margin:2px 0}
body.code-js .code-toggle,body.code-js #code-switch{display:inline-block}
body.code-js.code-folded .jp-CodeCell:not(.code-open) .jp-InputArea{display:none}
</style>
"""
SCRIPT = """<script>
(function () {
  var body = document.body, cells = document.querySelectorAll('.jp-CodeCell');
  body.classList.add('code-js', 'code-folded');
  var label = function (cell) {
    var b = cell.querySelector('.code-toggle'), open = cell.classList.contains('code-open');
    var shown = open || !body.classList.contains('code-folded');
    var n = b.dataset.lines;
    b.textContent = (shown ? 'hide code' : 'show code') + ' (' + n
                    + (n === '1' ? ' line)' : ' lines)');
    b.setAttribute('aria-expanded', shown ? 'true' : 'false');
  };
  cells.forEach(function (cell) {
    var b = cell.querySelector('.code-toggle');
    if (!b) { return; }
    b.addEventListener('click', function () {
      if (!body.classList.contains('code-folded')) {
        body.classList.add('code-folded');
        cells.forEach(function (c) { c.classList.add('code-open'); });
      }
      cell.classList.toggle('code-open');
      cells.forEach(function (c) { if (c.querySelector('.code-toggle')) { label(c); } });
      switchLabel();
    });
    label(cell);
  });
  var sw = document.getElementById('code-switch');
  var switchLabel = function () {
    if (sw) { sw.textContent = body.classList.contains('code-folded') ? 'show all code'
                                                                      : 'fold all code'; }
  };
  if (sw) {
    sw.addEventListener('click', function () {
      body.classList.toggle('code-folded');
      cells.forEach(function (c) {
        c.classList.remove('code-open');
        if (c.querySelector('.code-toggle')) { label(c); }
      });
      switchLabel();
    });
  }
  switchLabel();
})();
</script>
"""


@dataclass(frozen=True)
class Link:
    """A page of the book: its file name and the title to show."""

    href: str
    title: str


def nav_bar(prev: Link | None, next_: Link | None, *, bottom: bool = False,
            home: Link = Link("index.html", "Contents")) -> str:
    """The bar of links to the previous page, the index and the next page."""
    def side(link: Link | None, cls: str, arrow: str) -> str:
        if link is None:
            return f'<span class="{cls}"></span>'
        text = f"{arrow} {html.escape(link.title)}" if cls == "prev" else \
            f"{html.escape(link.title)} {arrow}"
        return f'<a class="{cls}" rel="{cls}" href="{html.escape(link.href)}">{text}</a>'

    cls = "book-nav bottom" if bottom else "book-nav"
    return (f'<nav class="{cls}">{side(prev, "prev", "←")}<a class="home" href="'
            f'{html.escape(home.href)}">{html.escape(home.title)}</a>{side(next_, "next", "→")}'
            "</nav>\n")


_HEADING = re.compile(r'<h([23]) id="([^"]+)">(.*?)</h\1>', re.S)


def _text(fragment: str) -> str:
    fragment = re.sub(r'<a class="anchor-link".*?</a>', "", fragment, flags=re.S)
    return html.unescape(re.sub(r"<[^>]+>", "", fragment)).strip()


def page_toc(body: str) -> str:
    """A table of contents of the page's ``h2``/``h3`` headings (empty without headings)."""
    items: list[tuple[int, str, str]] = [(int(level), ident, _text(inner))
                                         for level, ident, inner in _HEADING.findall(body)]
    if not items:
        return ""
    out, open_sub = ['<nav class="page-toc"><strong>On this page</strong><ol>'], False
    for level, ident, text in items:
        if level == 3 and not open_sub:
            out.append("<ol>")
            open_sub = True
        elif level == 2 and open_sub:
            out.append("</ol>")
            open_sub = False
        out.append(f'<li><a href="#{ident}">{html.escape(text)}</a></li>')   # ident: HTML already
    out.append("</ol>" * open_sub + "</ol></nav>\n")
    return "".join(out)


def fold_code(body: str) -> str:
    """Give every code cell with source a fold button (folded by :data:`SCRIPT` on load)."""
    def button(m: re.Match) -> str:
        code = m.group(2).rsplit("<pre>", 1)[1].removesuffix("</pre>")
        lines = code.rstrip("\n").count("\n") + 1
        return (f'{m.group(1)}<button class="code-toggle" type="button" data-lines="{lines}" '
                f'aria-expanded="true">hide code</button>\n{m.group(2)}')

    cell = re.compile(r'(<div class="jp-Cell jp-CodeCell[^"]*"[^>]*>\s*'
                      r'<div class="jp-Cell-inputWrapper"[^>]*>)(.*?<pre>.*?</pre>)', re.S)
    return cell.sub(button, body)


def decorate(body: str, prev: Link | None = None, next_: Link | None = None) -> str:
    """Add the navigation bars, the page's table of contents and code folding to a page."""
    toc = page_toc(body)
    body = fold_code(body)
    has_code = 'class="code-toggle"' in body
    switch = ('<p><button id="code-switch" type="button">show all code</button></p>\n'
              if has_code else "")
    body = body.replace("</head>", STYLE + "</head>", 1)
    body = re.sub(r"<main>\n?", lambda _: "<main>\n" + nav_bar(prev, next_), body, count=1)
    # the contents go after the title and its one-line summary (the first blockquote)
    m = re.search(r"</h1>(\s*<blockquote>.*?</blockquote>)?", body, re.S)
    if m:
        body = body[:m.end()] + "\n" + toc + switch + body[m.end():]
    body = body.replace("</main>", nav_bar(prev, next_, bottom=True) + "</main>", 1)
    return body.replace("</body>", (SCRIPT if has_code else "") + "</body>", 1)
