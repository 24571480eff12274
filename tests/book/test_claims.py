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
                             "verdict": "does not hold"}]
