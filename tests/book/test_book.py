"""The book builder: chapter discovery and offline rendering."""

import pytest

from ftcbook.book import build as book


def test_every_chapter_has_title_and_summary():
    found = book.chapters()
    assert found, "no chapters found"
    for c in found:
        assert c.title and c.summary


def test_chapter_without_summary_is_refused(tmp_path):
    (tmp_path / "01_x.py").write_text("# %% [markdown]\n# # A title only\n")
    with pytest.raises(ValueError, match="summary"):
        book.chapters(tmp_path)


def test_render_uses_local_mathjax_and_no_cdn(tmp_path):
    import nbformat

    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("$x^2$")])
    book.render(nb, tmp_path / "page.html")
    html = (tmp_path / "page.html").read_text()
    assert 'src="mathjax/MathJax.js' in html
    assert "https://cdn" not in html
    book.copy_mathjax(tmp_path)
    assert (tmp_path / "mathjax" / "MathJax.js").exists()


def test_animation_player_needs_no_cdn(tmp_path):
    import nbformat

    link = '<link href="https://maxcdn.bootstrapcdn.com/font-awesome/4.4.0/css/font-awesome.min.css"'
    out = nbformat.v4.new_output("display_data", data={"text/html": link + ' rel="stylesheet"/>'
                                                       '<i class="fa fa-play"></i>'})
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x", outputs=[out])])
    book.render(nb, tmp_path / "page.html")
    html = (tmp_path / "page.html").read_text()
    assert "font-awesome" not in html and ".fa-play:before" in html


def test_claims_page_gathers_exported_tables(tmp_path):
    from ftcbook.book.claims import ClaimsTable

    src = tmp_path / "chapters"
    src.mkdir()
    for stem, label in (("01_a", "paper"), ("02_b", "thesis")):
        (src / f"{stem}.py").write_text(
            f"# %% [markdown]\n# # Chapter {stem}\n#\n# > summary {stem}\n\n# %%\n"
            "from IPython.display import Markdown, display\n"
            "from ftcbook.book.claims import ClaimsTable\n"
            f"t = ClaimsTable({label!r})\nt.add('x > 0', 'eq. 1', 'yes', 'yes', 'holds')\n"
            + ("t.target('fast', 'issue 17', '2x', 'met')\n" if stem == "01_a" else
               "t.add('P > 0', 'eq. 2', 'yes', 'yes', 'holds', proved='proved exactly')\n")
            + "display(Markdown(t.markdown()))\n")
    found = book.chapters(src)
    claims_dir = tmp_path / "claims"
    for c in found:
        book.execute(c.path, timeout=120, claims_dir=claims_dir)
    page = book.write_claims_page(found, claims_dir, tmp_path)
    html = page.read_text()
    assert 'href="01_a.html"' in html and 'href="02_b.html"' in html
    assert html.count("x &gt; 0") == 2 and "thesis" in html
    assert "1 claims, 1 targets" in html and "2 claims, 0 targets" in html
    assert html.count("<th>rigorous</th>") == 1 and "proved exactly" in html
    assert "own 1 targets" in html and html.count("issue 17") == 1
    (claims_dir / "02_b.json").unlink()
    with pytest.raises(ValueError, match="02_b.py exported no claims table"):
        book.write_claims_page(found, claims_dir, tmp_path)
    assert ClaimsTable().export() is None      # the environment was restored


def test_figures_are_inline_whatever_mplbackend_says(tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    path = tmp_path / "01_fig.py"
    path.write_text("# %% [markdown]\n# # Figure\n#\n# > one plot\n\n# %%\n"
                    "import matplotlib.pyplot as plt\nplt.plot([0, 1])\nplt.show()\n")
    nb = book.execute(path, timeout=120)
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert any("image/png" in o.get("data", {}) for o in outputs)


def test_figures_and_tables_are_numbered_with_anchors():
    img = '<div class="jp-RenderedImage jp-OutputArea-output" tabindex="0">\n<img src="a"/>\n</div>'
    body, n_fig, n_tab = book.number_figures_and_tables(f"{img}<table><tr></tr></table>{img}", 3)
    assert (n_fig, n_tab) == (2, 1)
    assert 'id="fig-3-2"' in body and "Figure 3.2</a>" in body
    assert '<table id="table-3-1"><caption><a href="#table-3-1">Table 3.1</a>' in body


def test_front_matter_and_appendices_need_no_claims(tmp_path):
    for stem in ("00_intro", "01_a", "90_perf"):
        (tmp_path / f"{stem}.py").write_text(f"# %% [markdown]\n# # {stem}\n#\n# > s\n")
    found = {c.stem: c.has_claims for c in book.chapters(tmp_path)}
    assert found == {"00_intro": False, "01_a": True, "90_perf": False}


def test_mathjax_fonts_are_set_once_before_the_loader(tmp_path):
    """The fonts configuration goes before the page's MathJax loader, once, even when the
    page's own HTML mentions a script under mathjax/ again."""
    import nbformat

    raw = '<script src="mathjax/extensions/extra.js"></script>'
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("$x$\n\n" + raw)])
    book.render(nb, tmp_path / "page.html")
    html = (tmp_path / "page.html").read_text()
    assert html.count(book.MATHJAX_FONTS) == 1
    assert html.index(book.MATHJAX_FONTS) < html.index('<script src="mathjax/MathJax.js')
    assert raw in html


def test_build_creates_a_nested_output_folder(tmp_path, monkeypatch):
    """``build`` into a folder whose parents do not exist yet writes the index there."""
    monkeypatch.setattr(book, "chapters", lambda: [])
    monkeypatch.setattr(book, "copy_mathjax", lambda out: None)
    monkeypatch.setattr(book, "write_claims_page", lambda *a: None)
    out = tmp_path / "a" / "b" / "html"
    book.build(out)
    assert '<a href="claims.html">' in (out / "index.html").read_text()
