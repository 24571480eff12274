"""Tables and row texts for the sensitivity of the chapter's verdicts
(:mod:`ftcbook.learning.sensitivity`): which digits were put back, which readings were swept or
set aside, and, per verdict, the readings under which it fails.

A reading *touches* a verdict when it changes a loop or a pass count the verdict reads; only
those readings count for it. The impulse step model is reported apart from the digits.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ftcbook.learning import sensitivity as sn
from ftcbook.learning import verdicts

PASSES = "passes"
"""The column gathering the figures' pass counts."""


def restored(q: sn.Quantity) -> str:
    """Our reading with the digits the scan lost in brackets, e.g. ``[0].5`` or ``7[0]``."""
    out, j = [], 0
    for ch in q.ours:
        if j < len(q.printed) and ch == q.printed[j]:
            out.append(ch)
            j += 1
        else:
            out.append(f"[{ch}]")
    return "".join(out)


def _column(rd: sn.Reading) -> tuple[str, str]:
    """The table column of a reading and the value shown in it."""
    if rd.quantity.startswith("passes"):
        figs = rd.quantity.split("fig. " if "fig. " in rd.quantity else "figs ")[1]
        return PASSES, f"{figs}: {rd.value}"
    return rd.quantity, rd.value


def quantity_rows(reads: Sequence[sn.Reading],
                  set_aside: Mapping[str, float]) -> dict[str, dict[str, str]]:
    """Rows ``quantity -> printed, ours (lost digits in brackets), readings swept, set aside``."""
    rows = {}
    for q in sn.QUANTITIES:
        swept = [rd.value for rd in reads if rd.quantity == q.symbol]
        aside = [lab.rsplit(" = ", 1)[1] for lab in set_aside
                 if lab.startswith(f"{q.symbol} = ")]
        rows[q.symbol] = {"printed": f'"{q.printed}"' if q.printed else "(lost)",
                          "ours": restored(q), "readings swept": ", ".join(swept) or "none",
                          "set aside (fig. 4.6 grows)": ", ".join(aside) or "—",
                          "also required": q.rule or "—"}
    return rows


@dataclass(frozen=True)
class Summary:
    """One verdict across the readings: its outcome under ours, the digit readings that touch
    it, split by outcome, and its outcome under the impulse step (None: not touched)."""

    key: str
    base: bool | None
    held: tuple[str, ...]
    failed: tuple[str, ...]
    diverged: tuple[str, ...]
    step_model: bool | None

    @property
    def touched(self) -> int:
        """Digit readings that change what the verdict reads."""
        return len(self.held) + len(self.failed) + len(self.diverged)

    @property
    def survives_digits(self) -> bool:
        """Whether it holds under every digit reading that touches it."""
        return not (self.failed or self.diverged)

    def ours_text(self) -> str:
        """The row's "ours" cell."""
        out = f"holds under {len(self.held)} of {self.touched} readings that touch it"
        if self.failed:
            out += f"; fails under {compact(self.failed)}"
        if self.diverged:
            out += f"; a loop diverges under {compact(self.diverged)}"
        if self.step_model is not None:
            out += f"; impulse step: {'holds' if self.step_model else 'fails'}"
        return out

    def verdict_text(self) -> str:
        """The row's verdict: whether it survives the digits (all of them; all but a quarter or
        less; or not) and the step model."""
        bad = self.touched - len(self.held)
        out = ("survives every reading of the digits" if self.survives_digits else
               f"mostly survives: fails under {bad} of {self.touched} readings of the digits"
               if bad <= self.touched / 4 else
               f"rests on our reading: fails under {bad} of {self.touched} readings of the digits")
        if self.step_model is not None:
            out += ("; survives the impulse step" if self.step_model
                    else "; does not survive the impulse step")
        return out


def scan_text(s: Summary, reads: Sequence[sn.Reading]) -> str:
    """The scan's text of the quantities whose readings touch the verdict, e.g.
    ``α ".5", passes, fig. 4.6 "8", n_a (lost)``."""
    touched = {lab.rsplit(" = ", 1)[0] for lab in (*s.held, *s.failed, *s.diverged)}
    out = []
    for q in sn.QUANTITIES:
        hit = q.symbol in touched or (q.field in ("fig49", "fig410")
                                      and "passes, figs 4.9/4.10" in touched)
        if hit:
            out.append(f'{q.symbol} "{q.printed}"' if q.printed else f"{q.symbol} (lost)")
    if s.step_model is not None:
        out.append("the step (not modelled in the text)")
    return "; ".join(out) or "no damaged digit"


def settles(a: sn.Assessment, trained: Sequence[sn.Trained]) -> dict[str, float]:
    """Per digit reading that touches fig. 4.11's verdict (its loops bounded), the relative
    change of the limited loop's peak ``|x_a|`` from fig. 4.11's pass to the last."""
    out = {}
    for rd in a.readings[1:]:
        if (a.touched[rd.label]["fig. 4.11"] and rd.quantity != sn.STEP_MODEL
                and a.outcome[rd.label]["fig. 4.11"] is not None):
            cases = sn.cases_of(rd, trained)
            out[rd.label] = verdicts.limiting_of(cases, "limited", rd.passes).settle
    return out


def compact(labels: Sequence[str]) -> str:
    """Reading labels grouped by quantity: ``α = 0.05, 3.5; levels = 30``."""
    groups: dict[str, list[str]] = {}
    for lab in labels:
        q, v = lab.rsplit(" = ", 1)
        groups.setdefault(q, []).append(v)
    return "; ".join(f"{q} = {', '.join(vs)}" for q, vs in groups.items())


def summarise(a: sn.Assessment) -> dict[str, Summary]:
    """A :class:`Summary` per verdict key."""
    base = a.readings[0].label
    out = {}
    for v in verdicts.VERDICTS:
        held, failed, diverged, step = [], [], [], None
        for rd in a.readings[1:]:
            if not a.touched[rd.label][v.key]:
                continue
            res = a.outcome[rd.label][v.key]
            if rd.quantity == sn.STEP_MODEL:
                step = bool(res)
            else:
                (held if res else failed if res is False else diverged).append(rd.label)
        out[v.key] = Summary(v.key, a.outcome[base][v.key], tuple(held), tuple(failed),
                             tuple(diverged), step)
    return out


def verdict_table(a: sn.Assessment) -> dict[str, dict[str, str]]:
    """Rows ``verdict -> column -> cell``: "·" if no reading of the column touches it, "✓ n"
    if it holds under all n, else "✗" and the values that break it (of n); "div." marks a
    diverged loop."""
    cols: dict[str, list[sn.Reading]] = {}
    for rd in a.readings[1:]:
        cols.setdefault(_column(rd)[0], []).append(rd)
    rows = {}
    for v in verdicts.VERDICTS:
        row = {}
        for col, reads in cols.items():
            hit = [rd for rd in reads if a.touched[rd.label][v.key]]
            bad = [f"{_column(rd)[1]}{'' if a.outcome[rd.label][v.key] is False else ' div.'}"
                   for rd in hit if not a.outcome[rd.label][v.key]]
            row[col] = ("·" if not hit else f"✓ {len(hit)}" if not bad
                        else f"✗ {', '.join(bad)} (of {len(hit)})")
        rows[v.key] = row
    return rows
