"""`python -m ftcbook.book.build`, the command `make book` runs: its options reach the build,
and a failing chapter cell gives exit status 1 with the cell's error on stderr. The build itself
is replaced by a recorder (executing chapters is the chapter tests' job)."""

import pytest
from nbclient.exceptions import CellExecutionError

from ftcbook.book import build


@pytest.fixture()
def calls(monkeypatch):
    seen = []
    monkeypatch.setattr(build, "build", lambda out, only=None: seen.append((out, only)))
    return seen


def test_options_reach_the_build(calls, tmp_path):
    assert build.main(["--out", str(tmp_path / "html"), "01_fdi", "06_setpoint_replanning"]) == 0
    assert build.main([]) == 0
    assert calls == [(tmp_path / "html", ["01_fdi", "06_setpoint_replanning"]),
                     (build.ROOT / "build" / "html", None)]


def test_a_failing_cell_exits_1_with_its_error(monkeypatch, capsys):
    def fail(out, only=None):
        raise CellExecutionError("Traceback ...\nAssertionError: claim 3 does not hold",
                                 "AssertionError", "claim 3 does not hold")

    monkeypatch.setattr(build, "build", fail)
    assert build.main(["--out", "x"]) == 1
    assert capsys.readouterr().err == "Traceback ...\nAssertionError: claim 3 does not hold\n"


def test_other_errors_are_not_swallowed(monkeypatch):
    def fail(out, only=None):
        raise FileNotFoundError("no chapter 99_missing")

    monkeypatch.setattr(build, "build", fail)
    with pytest.raises(FileNotFoundError, match="99_missing"):
        build.main(["99_missing"])
