"""The claims-checked table."""

import pytest

from ftcbook.book.claims import ClaimsTable


def test_rows_render_in_order_and_pipes_are_escaped():
    t = ClaimsTable("thesis")
    t.add("gain", "eq. 1", "K = 2", "K = 2", "holds")
    t.add("norm", "eq. 2", "|x| = 1", "|x| = 2", "does not hold")
    md = t.markdown().splitlines()
    assert md[0] == "| claim | where | thesis | ours | verdict |"
    assert md[2].startswith("| gain |") and "\\|x\\|" in md[3]
    assert len(t) == 2


def test_a_claim_needs_a_verdict():
    with pytest.raises(ValueError, match="verdict"):
        ClaimsTable().add("x", "y", "z", "w", " ")


def test_export_only_when_the_builder_asks(tmp_path, monkeypatch):
    import json

    t = ClaimsTable("paper")
    t.add("P > 0", "eq. 3", "yes", "no", "does not hold")
    monkeypatch.delenv("FTCBOOK_CLAIMS_DIR", raising=False)
    assert t.export() is None
    monkeypatch.setenv("FTCBOOK_CLAIMS_DIR", str(tmp_path))
    monkeypatch.setenv("FTCBOOK_CHAPTER", "05_x")
    t.markdown()
    data = json.loads((tmp_path / "05_x.json").read_text())
    assert data["source_label"] == "paper"
    assert data["rows"] == [{"claim": "P > 0", "where": "eq. 3", "source": "yes", "ours": "no",
                             "verdict": "does not hold", "rigorous": ""}]


def test_targets_are_kept_apart_and_counts_are_exact(tmp_path, monkeypatch):
    import json

    from ftcbook.book.claims import ClaimNotShown

    t = ClaimsTable("paper")
    t.add("P > 0", "eq. 3", "yes", "yes", "holds")
    t.target("10x faster than vertices", "issue 17", "12x", "met", evidence=12 >= 10)
    with pytest.raises(ClaimNotShown, match="target '100x'"):
        t.target("100x", "issue 17", "12x", "met", evidence=12 >= 100)
    with pytest.raises(ValueError, match="verdict"):
        t.target("x", "y", "z", "")
    t.expect(1, 1)
    with pytest.raises(ClaimNotShown, match="expected 2 claims and 1 targets; recorded 1 and 1"):
        t.expect(2, 1)
    with pytest.raises(ClaimNotShown, match="recorded 1 and 1"):
        t.expect(1)
    md = t.markdown().splitlines()
    assert md[2].startswith("| P > 0 |") and "| target | set by | ours | verdict |" in md
    assert md[-1] == "| 10x faster than vertices | issue 17 | 12x | met |"
    assert len(t) == 1
    monkeypatch.setenv("FTCBOOK_CLAIMS_DIR", str(tmp_path))
    monkeypatch.setenv("FTCBOOK_CHAPTER", "01_x")
    t.export()
    data = json.loads((tmp_path / "01_x.json").read_text())
    assert data["targets"] == [{"target": "10x faster than vertices", "set by": "issue 17",
                                "ours": "12x", "verdict": "met", "rigorous": ""}]
    assert len(data["rows"]) == 1


def test_rigorous_column_appears_only_with_a_verdict():
    """No rigorous cell: no column. With one: the column, blank where a row states no guarantee,
    a verdict's proved lower bound, a refutation's status, a text as given."""
    from ftcbook.rigor.verdict import Verdict

    t = ClaimsTable("paper")
    t.add("a", "eq. 1", "x", "y", "holds")
    assert t.markdown().splitlines()[0] == "| claim | where | paper | ours | verdict |"
    t.add("P > 0", "eq. 2", "yes", "min eig 0.5", "holds",
          proved=Verdict("proved", "P > 0", bounds=(0.4999, 0.5001)))
    t.add("M < 0", "eq. 3", "yes", "max eig 1", "does not hold",
          proved=Verdict("refuted", "M < 0"))
    t.target("all proved", "issue 19", "2 of 3", "not met", proved="2 proved | 1 refuted")
    md = t.markdown().splitlines()
    assert md[0] == "| claim | where | paper | ours | verdict | rigorous |"
    assert md[1] == "|---|---|---|---|---|---|"
    assert md[2] == "| a | eq. 1 | x | y | holds |  |"
    assert md[3].endswith("| holds | proved, ≥ 0.5 |")
    assert md[4].endswith("| does not hold | refuted |")
    assert md[-1] == "| all proved | issue 19 | 2 of 3 | not met | 2 proved \\| 1 refuted |"
    for bad in (" ", 3.0, object()):
        with pytest.raises(ValueError, match="proved"):
            t.add("b", "c", "d", "e", "holds", proved=bad)
    assert len(t) == 3 and len(t.rigorous["claim"]) == 3


def test_exported_file_is_indented_json_that_keeps_unicode(tmp_path, monkeypatch):
    """The claims file is readable as text: one-space indentation, ``≤`` written as itself."""
    import json

    t = ClaimsTable("paper")
    t.add("x ≤ 1", "eq. 4", "yes", "yes", "holds")
    monkeypatch.setenv("FTCBOOK_CLAIMS_DIR", str(tmp_path))
    monkeypatch.setenv("FTCBOOK_CHAPTER", "02_y")
    path = t.export()
    rows = [{"claim": "x ≤ 1", "where": "eq. 4", "source": "yes", "ours": "yes",
             "verdict": "holds", "rigorous": ""}]
    text = path.read_text(encoding="utf-8")
    assert text == json.dumps({"chapter": "02_y", "source_label": "paper", "rows": rows,
                               "targets": []}, ensure_ascii=False, indent=1)
    assert '\n "rows": [\n  {\n   "claim": "x ≤ 1",' in text
