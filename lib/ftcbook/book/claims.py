"""The "claims checked" table that ends every chapter.

Each numeric claim of a source gets a row: what is claimed, where, the source's value, ours, and
the verdict. A chapter records rows as it proves them and displays the table at the end.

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


@dataclass
class ClaimsTable:
    """Rows ``(claim, where, source's value, ours, verdict)`` in the order they were checked."""

    source_label: str = "source"
    rows: list[tuple[str, str, str, str, str]] = field(default_factory=list)

    def add(self, what: str, where: str, theirs: str, ours: str, verdict: str,
            evidence: object = True) -> None:
        """Record one checked claim. ``|`` is escaped so a cell cannot break the table.

        ``evidence`` is the computed test of what the row says (for example
        ``eig_P.min() < 0`` beside the verdict "does not hold"): a row whose evidence is false
        is not recorded and raises :class:`ClaimNotShown`, so a verdict cannot outlive the number
        behind it.
        """
        cells = tuple(str(c).replace("|", "\\|") for c in (what, where, theirs, ours, verdict))
        if not all(c.strip() for c in (cells[0], cells[4])):
            raise ValueError("a claim needs a description and a verdict")
        if not bool(evidence):
            raise ClaimNotShown(f"the evidence for {what!r} ({verdict}) does not hold: ours = "
                                f"{ours}")
        self.rows.append(cells)  # type: ignore[arg-type]

    def __len__(self) -> int:
        return len(self.rows)

    def export(self) -> Path | None:
        """Write the rows to ``$FTCBOOK_CLAIMS_DIR/$FTCBOOK_CHAPTER.json`` when both are set."""
        folder, chapter = os.environ.get(EXPORT_DIR_ENV), os.environ.get(CHAPTER_ENV)
        if not (folder and chapter):
            return None
        path = Path(folder) / f"{chapter}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        rows = [dict(zip(("claim", "where", "source", "ours", "verdict"), r, strict=True))
                for r in self.rows]
        path.write_text(json.dumps({"chapter": chapter, "source_label": self.source_label,
                                    "rows": rows}, ensure_ascii=False, indent=1))
        return path

    def markdown(self) -> str:
        """The table as Markdown (exported for the book's claims page, see the module doc)."""
        self.export()
        head = f"| claim | where | {self.source_label} | ours | verdict |\n|---|---|---|---|---|"
        return "\n".join([head, *("| " + " | ".join(r) + " |" for r in self.rows)])

    def show(self) -> None:
        """Display the table in the running notebook (and export it, as :meth:`markdown`)."""
        from IPython.display import Markdown, display

        display(Markdown(self.markdown()))
