"""The page checks of ftcbook.book.browser, without a browser: its link rule on real files, and
check_page on a stand-in driver that reports a known page."""

from pathlib import Path

from ftcbook.book.browser import _link_problem, check_page


def test_links_must_reach_a_page_and_an_existing_anchor(tmp_path):
    (tmp_path / "sub").mkdir()
    page, other = tmp_path / "sub" / "a.html", tmp_path / "b c.html"
    page.write_text("")
    other.write_text("")
    ids = {"intro", "x%20y"}
    for ok in ("https://example.org/x", "mailto:a@b", "#intro", "#x%20y", "a.html#intro",
               "../b%20c.html", "../b%20c.html#anything"):
        assert _link_problem(ok, page, ids) is None, ok
    assert _link_problem("#nowhere", page, ids) == \
        "broken anchor '#nowhere': no element with that id"
    assert _link_problem("../gone.html", page, ids) == \
        "broken link '../gone.html': gone.html does not exist"
    assert _link_problem("ftp://x/y", page, ids) == "link with scheme 'ftp': ftp://x/y"


class Driver:
    """What a WebDriver returns for a page with two formulas typeset, one image, two links and
    the console messages given; no code cells."""

    def __init__(self, console):
        self.console, self.loaded = console, []

    def get_log(self, kind):
        return self.console if self.loaded else []

    def get(self, uri):
        self.loaded.append(uri)

    def execute_async_script(self, js):
        return {"mathjax": True, "math_scripts": 2, "math_rendered": 2, "math_errors": 0,
                "prose_text": "plain prose", "images": [["a.png", True]],
                "links": ["#top", "#missing"], "nav": {"next": "b.html"}, "toc": 3,
                "ids": ["top"]}

    def execute_script(self, js):
        return {"cells": 0}


def test_check_page_reports_what_the_page_holds(tmp_path):
    page = tmp_path / "p.html"
    page.write_text("")
    quiet = check_page(Driver([{"level": "WARNING", "message": "w"}]), page)
    assert (quiet.page, quiet.math_scripts, quiet.math_rendered, quiet.images, quiet.links,
            quiet.toc, quiet.nav) == ("p.html", 2, 2, 1, 2, 3, {"next": "b.html"})
    assert quiet.problems == ["broken anchor '#missing': no element with that id"]
    driver = Driver([{"level": "SEVERE", "message": "boom"}])
    loud = check_page(driver, page)
    assert loud.problems[-1] == "console errors: ['boom']"
    assert driver.loaded == [Path(page).resolve().as_uri()]
