"""How the chapter's verdicts depend on the digits the scan lost, and on how a step is modelled.

The OCR of the thesis drops every 0, 3 and 6, so each number of fig. 4.6's caption and of the
figures' pass counts is what survives with some of those digits put back (Sec. 2 of the
chapter). A :class:`Quantity` records the printed text and our reading; its *neighbours* are the
readings one lost digit away (a 0, 3 or 6 put back anywhere, or one we put back dropped or
swapped for another), kept if the setting allows them. Each neighbour is one :class:`Reading`:
the chapter's :class:`~ftcbook.learning.study.Setup` and :class:`~ftcbook.learning.verdicts.
Passes` with that one value changed. The step model is one more reading: the desired velocity
carries the step's impulse (:meth:`~ftcbook.learning.feedback_error_learning.Reference.with_step`).

:func:`screen` sets aside the readings under which the matched loop of fig. 4.6 grows; the
loops of the others are trained together by :func:`train` (one batch per step size,
:func:`~ftcbook.learning.batch.learn_many`), sharing the loops that a reading does not change;
:func:`assess` applies every verdict to every reading (:mod:`~ftcbook.learning.sensitivity_report`
tabulates the result).
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ftcbook.book.checks import instance, integer, positive
from ftcbook.learning import batch, study, verdicts, yardsticks
from ftcbook.learning import feedback_error_learning as fel

LOST = "036"
"""The digits the OCR drops."""
_NUMBER = re.compile(r"^(0|[1-9]\d*)(\.\d+)?$")


def neighbours(printed: str, ours: str) -> tuple[str, ...]:
    """Readings one lost digit away from ``ours``, which is ``printed`` with lost digits put back.

    A 0, 3 or 6 is put back anywhere, or one of the digits ``ours`` put back is dropped or
    swapped for another lost digit; the results that are numbers written without a leading zero,
    positive and different from ``ours`` are returned by increasing value (the shortest
    spelling of each value).
    """
    restored, j = [], 0
    for i, ch in enumerate(ours):
        if j < len(printed) and ch == printed[j]:
            j += 1
        else:
            restored.append(i)
    if j != len(printed) or any(ours[i] not in LOST for i in restored):
        raise ValueError(f"ours ({ours!r}) must be printed ({printed!r}) with digits from "
                         f"{LOST!r} put back")
    cand = {ours[:p] + d + ours[p:] for p in range(len(ours) + 1) for d in LOST}
    cand |= {ours[:p] + ours[p + 1:] for p in restored}
    cand |= {ours[:p] + d + ours[p + 1:] for p in restored for d in LOST}
    best: dict[float, str] = {}
    for c in cand:
        if _NUMBER.match(c) and 0 < float(c) != float(ours):
            v = float(c)
            if v not in best or len(c) < len(best[v]):
                best[v] = c
    return tuple(best[v] for v in sorted(best))


@dataclass(frozen=True)
class Quantity:
    """A number the scan damaged: the ``Setup`` or ``Passes`` field it sets, its symbol, the
    text as printed ("" if lost entirely), our reading, and which neighbours the setting
    allows (``allowed(value, setup, passes)``, with the reason in ``rule``)."""

    field: str
    symbol: str
    printed: str
    ours: str
    rule: str = ""
    allowed: Callable[[float, study.Setup, verdicts.Passes], bool] = lambda v, s, n: True

    @property
    def in_passes(self) -> bool:
        """Whether the quantity is a pass count (read off a figure) rather than a parameter."""
        return self.field in {f.name for f in dataclasses.fields(verdicts.Passes)}


def _whole_steps(v: float, s: study.Setup, n: verdicts.Passes) -> bool:
    return v >= s.h and abs(s.duration / v - round(s.duration / v)) < 1e-9


QUANTITIES: tuple[Quantity, ...] = (
    Quantity("h", "h", ".1", "0.01", "a whole number of steps per pass, none finer than ours "
             "(cost)", _whole_steps),
    Quantity("levels", "levels", "", "300", "a tile spans at least two Euler steps",
             lambda v, s, n: s.n_a * s.duration / v >= 2 * s.h - 1e-12),
    Quantity("n_a", "n_a", "", "6"),
    Quantity("alpha", "α", ".5", "0.5"),
    Quantity("k", "k_p = k_v", ".5", "0.5"),
    Quantity("beta", "β", ".2", "0.2"),
    Quantity("t_step", "step time", "", "6", "at least 2 s of the pass after the step",
             lambda v, s, n: 1.0 <= v <= s.duration - 2.0),
    Quantity("fig46", "passes, fig. 4.6", "8", "8"),
    Quantity("fig48", "passes, fig. 4.8", "", "30"),
    Quantity("fig49", "passes, fig. 4.9", "", "30"),
    Quantity("fig410", "passes, fig. 4.10", "7", "70"),
    Quantity("fig411", "passes, fig. 4.11", "5", "50"),
)
"""The damaged numbers the verdicts read. Fig. 4.7's count enters no test."""
STEP_MODEL = "step model"
"""The quantity of the reading in which the desired velocity carries the step's impulse."""


@dataclass(frozen=True)
class Reading:
    """One reading of the scan: the quantity changed, its value, and the setup and passes."""

    quantity: str
    value: str
    setup: study.Setup
    passes: verdicts.Passes

    @property
    def label(self) -> str:
        """``symbol = value``, or "ours" for the chapter's reading."""
        return "ours" if self.quantity == "" else f"{self.quantity} = {self.value}"


def _variant(q: Quantity, value: str, base: study.Setup,
             passes: verdicts.Passes) -> list[Reading]:
    """The readings with ``q`` set to ``value`` (none if not allowed; fig. 4.10's count below
    ours is paired with each fig. 4.9 neighbour that keeps 4.9 before 4.10)."""
    v = float(value)
    cast = int(v) if q.field in ("levels", "n_a") or q.in_passes else v
    if not q.allowed(v, base, passes):
        return []
    if not q.in_passes:
        return [Reading(q.symbol, value, dataclasses.replace(base, **{q.field: cast}), passes)]
    try:
        return [Reading(q.symbol, value, base, dataclasses.replace(passes, **{q.field: cast}))]
    except ValueError:
        if q.field != "fig410" or cast > passes.fig49:
            return []
    fig49 = next(x for x in QUANTITIES if x.field == "fig49")
    return [Reading("passes, figs 4.9/4.10", f"{p}/{value}", base,
                    dataclasses.replace(passes, fig49=int(p), fig410=int(cast)))
            for p in neighbours(fig49.printed, fig49.ours) if int(p) < cast]


def readings(base: study.Setup | None = None,
             passes: verdicts.Passes | None = None) -> list[Reading]:
    """Ours first, then every allowed neighbour of every :data:`QUANTITIES` entry, then the
    impulse step model."""
    base = study.Setup() if base is None else instance(base, study.Setup, "base")
    passes = verdicts.Passes() if passes is None else instance(passes, verdicts.Passes, "passes")
    out = [Reading("", "", base, passes)]
    for q in QUANTITIES:
        for value in neighbours(q.printed, q.ours):
            out += _variant(q, value, base, passes)
    out.append(Reading(STEP_MODEL, "impulse in v_d", dataclasses.replace(base, impulse=True),
                       passes))
    return out


_ROLE_FIELDS = {
    "matched": ("levels", "k"), "mismatch": ("levels", "k", "mismatch"),
    "step": ("levels", "k", "t_step", "jump", "impulse"),
    "limited": ("levels", "k", "t_step", "jump", "impulse", "mismatch", "beta"),
    "state": ("state_levels", "k"), "arm_time": ("levels",), "arm_state": ("state_levels",)}
_ROLE_FIELDS["limited_low"] = _ROLE_FIELDS["limited"]
ROLES = tuple(_ROLE_FIELDS)
"""The loops a reading trains: the five cases, fig. 4.5a's input, the arm joint's two inputs."""


def role_key(setup: study.Setup, role: str) -> tuple:
    """What the loop of ``role`` depends on: two readings share it when their keys agree."""
    if role not in _ROLE_FIELDS:
        raise ValueError(f"role must be one of {ROLES}; got {role!r}")
    return (role, *(getattr(setup, f) for f in ("h", "duration", "period", "n_a", "alpha",
                                                *_ROLE_FIELDS[role])))


@dataclass(frozen=True)
class ArmCase:
    """The arm joint of Sec. 8 of the chapter: its plant, PD gains and swing."""

    plant: fel.Plant
    kp: float
    kv: float
    amplitude: float = math.pi / 3
    period: float = 5.0

    def __post_init__(self) -> None:
        instance(self.plant, fel.Plant, "plant")
        for label in ("kp", "kv", "amplitude", "period"):
            positive(getattr(self, label), label)

    def reference(self, setup: study.Setup) -> fel.Reference:
        """The joint's reference on the setup's Euler grid."""
        return setup.reference(amplitude=self.amplitude, period=self.period)


def build(setup: study.Setup, role: str,
          arm: ArmCase | None = None) -> tuple[fel.FBEController, np.ndarray | None]:
    """A fresh loop of ``role`` under ``setup`` and its starting state (None: ``y_d(0)``)."""
    if role in study.Setup.ROLES:
        return setup.case(role)
    if role == "state":
        return setup.controller(setup.reference(), inputs="state"), None
    if arm is None:
        raise ValueError(f"role {role!r} needs the arm joint (arm=ArmCase(...))")
    inputs = "time" if role == "arm_time" else "state"
    return setup.controller(arm.reference(setup), inputs=inputs, plant=arm.plant, kp=arm.kp,
                            kv=arm.kv), None


@dataclass
class Trained:
    """Trained loops by role key: controller, starting state and learning curve."""

    loops: dict[tuple, tuple[fel.FBEController, np.ndarray | None, fel.LearningCurve]]

    def curves(self, reading: Reading, roles: Iterable[str]) -> dict[str, fel.LearningCurve]:
        """The learning curves of ``reading``'s loops of ``roles`` (those trained)."""
        keys = {r: role_key(reading.setup, r) for r in roles}
        return {r: self.loops[k][2] for r, k in keys.items() if k in self.loops}

    def controller(self, reading: Reading, role: str) -> fel.FBEController:
        """The trained controller of ``reading``'s loop of ``role``."""
        return self.loops[role_key(reading.setup, role)][0]


def train(reads: Sequence[Reading], roles: Sequence[str], n_iterations: int,
          arm: ArmCase | None = None,
          extra: Mapping[str, Iterable[int]] | None = None) -> Trained:
    """Train every distinct loop that ``reads`` need for ``roles`` for ``n_iterations`` passes,
    one batch per step size; each keeps the snapshots its verdicts read, and the first
    reading's loops also those in ``extra`` (role -> passes, for the chapter's figures)."""
    if not reads:
        raise ValueError("reads must hold at least one Reading")
    for i, rd in enumerate(reads):
        instance(rd, Reading, f"reads[{i}]")
    n_iter = integer(n_iterations, "n_iterations", low=1)
    wanted: dict[tuple, tuple[study.Setup, str, set[int]]] = {}
    for i, rd in enumerate(reads):
        for role in roles:
            keep = set(rd.passes.snapshots(role))
            if i == 0 and extra:
                keep |= set(extra.get(role, ()))
            loop = wanted.setdefault(role_key(rd.setup, role), (rd.setup, role, set()))
            loop[2].update(p for p in keep if p <= n_iter)
    loops = {}
    for h in sorted({s.h for s, _, _ in wanted.values()}):
        keys = [k for k, (s, _, _) in wanted.items() if s.h == h]
        built = [build(wanted[k][0], wanted[k][1], arm) for k in keys]
        curves = batch.learn_many([c for c, _ in built], n_iter, [y for _, y in built],
                                  [sorted(wanted[k][2]) for k in keys])
        loops |= {k: (c, y, cv) for k, (c, y), cv in zip(keys, built, curves, strict=True)}
    return Trained(loops)


def screen(reads: Sequence[Reading], n_passes: int = 20) -> tuple[list[Reading],
                                                                 dict[str, float]]:
    """Set aside the readings under which fig. 4.6's matched loop grows: RMS error at pass
    ``n_passes`` above pass 1's (or divergence), which fig. 4.6 (convergence in about 8 passes)
    rules out. Returns the readings kept and, for those set aside, the growth factor."""
    trained = train(reads, ["matched"], n_passes)
    kept, dropped = [], {}
    for rd in reads:
        e = trained.curves(rd, ["matched"])["matched"]
        grow = math.inf if e.status != "completed" else float(e.rms_error[-1] / e.rms_error[0])
        if grow > 1.0:
            dropped[rd.label] = grow
        else:
            kept.append(rd)
    return kept, dropped


def affine_error(setup: study.Setup, arm: ArmCase) -> float:
    """RMS tracking error of the arm joint under the best affine feed-forward, held fixed
    (:func:`~ftcbook.learning.yardsticks.affine_feedforward`), on the setup's grid."""
    ctl, _ = build(setup, "arm_time", arm)
    fit = yardsticks.affine_feedforward(ctl)
    return ctl.run_pass(feedforward=fit.fitted).rms_error(ctl.reference)


def affine_errors(reads: Sequence[Reading], arm: ArmCase) -> dict[float, float]:
    """:func:`affine_error` for every step size among ``reads`` (the first reading's setup
    otherwise), keyed by the step size, as :func:`assess` takes it."""
    if not reads:
        raise ValueError("reads must hold at least one Reading")
    return {h: affine_error(dataclasses.replace(reads[0].setup, h=h), arm)
            for h in sorted({rd.setup.h for rd in reads})}


@dataclass(frozen=True)
class Assessment:
    """Every verdict under every reading: ``outcome[label][key]`` is True, False or None
    (a loop it reads diverged), ``touched[label][key]`` whether the reading changes anything
    the verdict reads (its loops or its pass counts)."""

    readings: tuple[Reading, ...]
    outcome: dict[str, dict[str, bool | None]]
    touched: dict[str, dict[str, bool]]


def find(reads: Sequence[Reading], label: str) -> Reading:
    """The reading with this label."""
    for rd in reads:
        if rd.label == label:
            return rd
    raise ValueError(f"no reading {label!r} among {len(reads)}")


def cases_of(reading: Reading, trained: Sequence[Trained],
             affine: Mapping[float, float] | None = None) -> verdicts.Cases:
    """The learning curves of every role trained for ``reading``, as verdicts read them;
    ``affine`` maps a step size to the arm's :func:`affine_error`."""
    curves: dict[str, fel.LearningCurve] = {}
    for t in trained:
        curves |= t.curves(reading, ROLES)
    return verdicts.Cases(reading.setup, curves, (affine or {}).get(reading.setup.h, math.nan))


def assess(reads: Sequence[Reading], trained: Sequence[Trained],
           affine: Mapping[float, float] | None = None) -> Assessment:
    """Apply :data:`~ftcbook.learning.verdicts.VERDICTS` to every reading (the first is ours);
    ``affine`` maps a step size to the arm's :func:`affine_error`."""
    if not reads:
        raise ValueError("reads must hold at least one Reading")
    base = reads[0]
    outcome, touched = {}, {}
    for rd in reads:
        outcome[rd.label] = verdicts.evaluate(cases_of(rd, trained, affine), rd.passes)
        touched[rd.label] = {
            v.key: any(role_key(rd.setup, r) != role_key(base.setup, r) for r in v.roles)
            or any(getattr(rd.passes, f) != getattr(base.passes, f) for f in v.passes)
            for v in verdicts.VERDICTS}
    return Assessment(tuple(reads), outcome, touched)
