"""The "claims checked" table that ends every chapter, and the book's own targets beside it.

Each numeric claim of a source gets a row: what is claimed, where, the source's value, ours, and
the verdict. A chapter records rows as it proves them and displays the table at the end. What
the book sets itself (a speed, a coverage, a margin it aims for) is not a source's claim: it goes
to a second table, the *targets* (:meth:`ClaimsTable.target`), shown apart. Each chapter states
how many rows of each it produces (:meth:`ClaimsTable.expect`), so that a row silently lost (a
branch not taken, a loop over nothing) fails the chapter. A row that states a guarantee may carry
its rigorous verdict (``proved=``, a :class:`ftcbook.rigor.Verdict` or a short text): the tables
then get a "rigorous" column, blank for the rows that state no guarantee.

When the book builder executes a chapter it sets ``FTCBOOK_CLAIMS_DIR`` and ``FTCBOOK_CHAPTER``;
:meth:`ClaimsTable.markdown` then also writes the rows to ``<dir>/<chapter>.json``, from which
the builder makes the book's page of all claims (:func:`ftcbook.book.build.write_claims_page`).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

EXPORT_DIR_ENV = "FTCBOOK_CLAIMS_DIR"
CHAPTER_ENV = "FTCBOOK_CHAPTER"


class ClaimNotShown(AssertionError):
    """A claims row whose computed evidence does not support its verdict."""


def _row(kind: str, cells: tuple, evidence: object) -> tuple:
    """One row's cells, ``|`` escaped so a cell cannot break the table; the first cell is the
    description, the second-to-last "ours" and the last the verdict. Refuses a row without a
    description or verdict (``ValueError``) or whose ``evidence`` is false
    (:class:`ClaimNotShown`)."""
    out = tuple(str(c).replace("|", "\\|") for c in cells)
    if not (out[0].strip() and out[-1].strip()):
        raise ValueError(f"a {kind} needs a description and a verdict")
    if not bool(evidence):
        label = "" if kind == "claim" else f"{kind} "
        raise ClaimNotShown(f"the evidence for {label}{cells[0]!r} ({cells[-1]}) does not hold: "
                            f"ours = {cells[-2]}")
    return out


def rigorous_cell(proved: object) -> str:
    """The "rigorous" cell of a row: ``''`` for ``None``; a verdict (any object with a
    ``status`` and ``bounds``, as :class:`ftcbook.rigor.Verdict`) as its status with the proved
    lower bound of its measure; a string as it is (``|`` escaped)."""
    if proved is None:
        return ""
    if isinstance(proved, str):
        if not proved.strip():
            raise ValueError("proved must be None, a verdict or a non-empty text")
        return proved.replace("|", "\\|")
    status = getattr(proved, "status", None)
    if status not in ("proved", "refuted", "undecided"):
        raise ValueError(f"proved must be None, a verdict or a text; got {proved!r}")
    bounds = getattr(proved, "bounds", None)
    if status == "proved" and bounds is not None:
        return f"proved, ≥ {bounds[0]:.3g}"
    return status


@dataclass
class ClaimsTable:
    """Rows ``(claim, where, source's value, ours, verdict)`` in the order they were checked."""

    source_label: str = "source"
    rows: list[tuple[str, str, str, str, str]] = field(default_factory=list)
    targets: list[tuple[str, str, str, str]] = field(default_factory=list)
    """The book's own targets: ``(target, set by, ours, verdict)``."""
    rigorous: dict[str, list[str]] = field(
        default_factory=lambda: {"claim": [], "target": []})
    """The "rigorous" cell of each row and target (:func:`rigorous_cell`), in order."""

    def add(self, what: str, where: str, theirs: str, ours: str, verdict: str,
            evidence: object = True, proved: object = None) -> None:
        """Record one checked claim. ``|`` is escaped so a cell cannot break the table.

        ``evidence`` is the computed test of what the row says (for example
        ``eig_P.min() < 0`` beside the verdict "does not hold"): a row whose evidence is false
        is not recorded and raises :class:`ClaimNotShown`, so a verdict cannot outlive the number
        behind it. ``proved`` is the row's rigorous verdict, if it states a guarantee
        (:func:`rigorous_cell`).
        """
        cell = rigorous_cell(proved)
        self.rows.append(_row("claim", (what, where, theirs, ours, verdict), evidence))
        self.rigorous["claim"].append(cell)

    def target(self, what: str, set_by: str, ours: str, verdict: str,
               evidence: object = True, proved: object = None) -> None:
        """Record one of the book's own targets (``set_by``: the issue, design rule or chapter
        that sets it), checked like a claim: false ``evidence`` raises :class:`ClaimNotShown`."""
        cell = rigorous_cell(proved)
        self.targets.append(_row("target", (what, set_by, ours, verdict), evidence))
        self.rigorous["target"].append(cell)

    def expect(self, claims: int, targets: int = 0) -> None:
        """Assert that exactly ``claims`` claim rows and ``targets`` target rows were recorded."""
        got = (len(self.rows), len(self.targets))
        if got != (claims, targets):
            raise ClaimNotShown(f"expected {claims} claims and {targets} targets; recorded "
                                f"{got[0]} and {got[1]}")

    def __len__(self) -> int:
        return len(self.rows)

    def export(self) -> Path | None:
        """Write the rows to ``$FTCBOOK_CLAIMS_DIR/$FTCBOOK_CHAPTER.json`` when both are set."""
        folder, chapter = os.environ.get(EXPORT_DIR_ENV), os.environ.get(CHAPTER_ENV)
        if not (folder and chapter):
            return None
        path = Path(folder) / f"{chapter}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        rows = [dict(zip(("claim", "where", "source", "ours", "verdict"), r, strict=True),
                     rigorous=c) for r, c in zip(self.rows, self.rigorous["claim"], strict=True)]
        targets = [dict(zip(("target", "set by", "ours", "verdict"), r, strict=True),
                        rigorous=c)
                   for r, c in zip(self.targets, self.rigorous["target"], strict=True)]
        path.write_text(json.dumps({"chapter": chapter, "source_label": self.source_label,
                                    "rows": rows, "targets": targets}, ensure_ascii=False,
                                   indent=1))
        return path

    def markdown(self) -> str:
        """The claims table as Markdown, then the targets table if there are targets (both
        exported for the book's claims page, see the module doc)."""
        self.export()
        out = table_lines(("claim", "where", self.source_label, "ours", "verdict"), self.rows,
                          self.rigorous["claim"])
        if self.targets:
            out += ["", "The book's own targets, apart from the sources' claims:", "",
                    *table_lines(("target", "set by", "ours", "verdict"), self.targets,
                                 self.rigorous["target"])]
        return "\n".join(out)

    def show(self) -> None:
        """Display the table in the running notebook (and export it, as :meth:`markdown`)."""
        from IPython.display import Markdown, display

        display(Markdown(self.markdown()))


def table_lines(head: tuple[str, ...], rows: list[tuple[str, ...]],
                rigorous: list[str]) -> list[str]:
    """Markdown lines of a claims or targets table; a "rigorous" column when any row has a
    rigorous cell."""
    extra = any(rigorous)
    cols = (*head, "rigorous") if extra else head
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r, c in zip(rows, rigorous, strict=True):
        lines.append("| " + " | ".join((*r, c) if extra else r) + " |")
    return lines
