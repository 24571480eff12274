"""The chapter's verdicts on Secs 4.7–4.11 of the thesis as tests on learning curves.

Each :class:`Verdict` is the computed test behind one row of the chapter's claims table, written
once so that the row and the sensitivity sweep (:mod:`ftcbook.learning.sensitivity`) apply the
same test. A test reads the learning curves of some *roles* (the cases of figs 4.6–4.11, the
``(y_d, ẏ_d)``-input loop of fig. 4.5a, the arm joint) and some pass counts of the figures,
which the scan partly lost (:class:`Passes`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields

import numpy as np

from ftcbook.book.checks import integer
from ftcbook.learning import feedback_error_learning as fel
from ftcbook.learning import study

FRONT_PASSES = 8
"""The error front is followed over the first 8 passes (fig. 4.6's count as printed)."""
ARM_PASSES = 200
"""The arm joint learns for 200 passes (the chapter's choice, Sec. 8)."""


@dataclass(frozen=True)
class Passes:
    """Passes of figs 4.6 and 4.8–4.11 as read from the captions, and the run's length.

    The scan prints fig. 4.6's "8", fig. 4.10's "7" and fig. 4.11's "5" and loses figs 4.8 and
    4.9's counts (only 0, 3 and 6 vanish), so the chapter reads 8, 30, 30, 70 and 50.
    """

    fig46: int = 8
    fig48: int = 30
    fig49: int = 30
    fig410: int = 70
    fig411: int = 50
    last: int = 400

    def __post_init__(self) -> None:
        for f in fields(self):
            integer(getattr(self, f.name), f.name, low=1, high=self.last)
        if not self.fig49 < self.fig410:
            raise ValueError(f"fig. 4.10 shows more passes than fig. 4.9; got fig49={self.fig49}"
                             f", fig410={self.fig410}")
        if not (self.fig411 < self.last and self.fig48 < self.last and self.fig410 < self.last
                and FRONT_PASSES < self.last):
            raise ValueError(f"last ({self.last}) must exceed the passes of figs 4.8-4.11 and "
                             f"the {FRONT_PASSES} passes of the error front")

    def snapshots(self, role: str) -> frozenset[int]:
        """The passes whose trajectories the tests of ``role`` read."""
        need = {"matched": {*range(1, FRONT_PASSES + 1), self.fig46, self.last},
                "mismatch": {self.fig48, self.fig410, self.last},
                "step": {self.fig49, self.fig410, self.last},
                "limited": {self.last}, "limited_low": {self.last}}
        return frozenset(need.get(role, set()))


@dataclass(frozen=True)
class Cases:
    """Learning curves by role for one reading: the :attr:`~ftcbook.learning.study.Setup.ROLES`,
    optionally ``state`` (fig. 4.5a's input), ``arm_time`` and ``arm_state`` (the arm joint),
    and ``affine_error``, the RMS error of the arm under the best affine feed-forward."""

    setup: study.Setup
    curves: Mapping[str, fel.LearningCurve]
    affine_error: float = math.nan


@dataclass(frozen=True)
class Verdict:
    """One row's test: a key, the rule in words, the roles and pass counts it reads."""

    key: str
    rule: str
    roles: tuple[str, ...]
    passes: tuple[str, ...]
    test: Callable[[Cases, Passes], bool]


def _converges(c: Cases, n: Passes) -> bool:
    e = c.curves["matched"].rms_error
    return bool(e[n.fig46 - 1] / e[0] < 0.15)


def _early_first(c: Cases, n: Passes) -> bool:
    ref, snaps = c.setup.reference(), c.curves["matched"].snapshots
    first = [snaps[i] for i in range(1, FRONT_PASSES + 1)]
    win = study.window_errors(first, ref, width=2.0)
    front = [study.error_front(r, ref, tol=0.05) for r in first]
    return bool(np.all(win[:, 0] < win[:, 1:].min(axis=1)) and np.all(np.diff(front[:-1]) > 0)
                and front[-1] > 2 * front[0])


def _mismatch_grows(c: Cases, n: Passes) -> bool:
    m = c.curves["mismatch"]
    e = m.rms_error[:n.last]
    return bool(e[-1] > 1.5 * e.min() and m.peak_xa[n.last - 1] > 3 * m.peak_xa[n.fig48 - 1])


def _step_measures(c: Cases, i: int) -> tuple[float, float, float, float]:
    """Step case after ``i`` passes: velocity RMS error in the second after the step, before
    it, once its transient is over, and peak ``|x_a|`` once the transient is over."""
    s, ref, t = c.curves["step"].snapshots[i], c.setup.step_reference(), c.setup.t_step
    return (study.velocity_rms(s, ref, t, t + 1.0), study.velocity_rms(s, ref, 0.0, t - 0.5),
            study.velocity_rms(s, ref, t + 0.5), study.peak_feedforward(s, ref, t + 0.5))


def _velocity_near_step(c: Cases, n: Passes) -> bool:
    near, before, _, _ = _step_measures(c, n.fig49)
    back = study.recovery_time(c.curves["step"].snapshots[n.fig49], c.setup.step_reference(),
                               c.setup.t_step, tol=0.1)
    return bool(near > 5 * before and 1.0 < back < math.inf)


def _oscillations_grow(c: Cases, n: Passes) -> bool:
    return bool(_step_measures(c, n.fig410)[2] > 1.2 * _step_measures(c, n.fig49)[2])


def _step_diverges_partly(c: Cases, n: Passes) -> bool:
    m = [_step_measures(c, i) for i in (n.fig49, n.fig410, n.last)]
    after, osc = [x[3] for x in m], [x[2] for x in m]
    return bool(after[2] > 2 * after[1] and after[1] > after[0] and osc[2] < 1.2 * osc[1])


def _feedforward_grows(c: Cases, n: Passes) -> bool:
    ref, step_ref, t = c.setup.reference(), c.setup.step_reference(), c.setup.t_step
    m, s = c.curves["mismatch"].snapshots, c.curves["step"].snapshots
    start = [study.peak_feedforward(m[i], ref, 0.0, 0.5)
             for i in sorted({n.fig48, n.fig410, n.last})]
    at = [study.peak_feedforward(s[i], step_ref, t - 0.5, t + 0.5)
          for i in sorted({n.fig49, n.fig410, n.last})]
    return bool(np.all(np.diff(start) > 0) and np.all(np.diff(at) > 0))


def _spreads(c: Cases, n: Passes) -> bool:
    ref, m = c.setup.reference(), c.curves["mismatch"].snapshots
    late = 0.8 * ref.duration
    return bool(study.peak_feedforward(m[n.last], ref, late)
                > 10 * study.peak_feedforward(m[n.fig48], ref, late))


def limiting_of(c: Cases, role: str, n: Passes) -> study.Limiting:
    """:func:`~ftcbook.learning.study.limiting` of a limited case, from fig. 4.11's pass on."""
    return study.limiting(c.curves[role], c.setup.step_reference(), c.setup.t_step,
                          early=n.fig411, away=c.setup.away())


def _limiting_settles(c: Cases, n: Passes) -> bool:
    lim = limiting_of(c, "limited", n)
    return bool(lim.settle < 0.01 and lim.drift < 0.01)


def _slower_reacquisition(c: Cases, n: Passes) -> bool:
    return bool(limiting_of(c, "limited", n).recovery > limiting_of(c, "limited_low", n).recovery)


def _bias_trade(c: Cases, n: Passes) -> bool:
    hi, lo = limiting_of(c, "limited", n), limiting_of(c, "limited_low", n)
    return bool(lo.bias < hi.bias and lo.peak[1] > hi.peak[1])


def _control_moves(c: Cases, n: Passes) -> bool:
    s = c.curves["matched"].snapshots
    share = {i: study.feedback_share(s[i]) for i in (1, n.fig46, n.last)}
    return bool(share[n.last] < 0.1 * share[1] and share[n.last] < share[n.fig46])


def _state_form_partly(c: Cases, n: Passes) -> bool:
    e = c.curves["state"].rms_error[:n.last]
    return bool(e[n.fig46 - 1] < 0.15 * e[0] and e[-1] > 3 * e.min())


def _arm_learns(c: Cases, n: Passes) -> bool:
    final = [c.curves[r].rms_error[ARM_PASSES - 1] for r in ("arm_time", "arm_state")]
    return bool(all(f < 0.02 * c.curves[r].rms_error[0]
                    for f, r in zip(final, ("arm_time", "arm_state"), strict=True))
                and c.affine_error > 10 * max(final))


VERDICTS: tuple[Verdict, ...] = (
    Verdict("fig. 4.6", "RMS error after fig. 4.6's passes < 15 % of pass 1's",
            ("matched",), ("fig46",), _converges),
    Verdict("fig. 4.7", "over the first 8 passes the first 2 s are best and the 0.05 front "
            "moves later (more than doubles)", ("matched",), (), _early_first),
    Verdict("fig. 4.8", "mismatch: last RMS error > 1.5 × the least, peak |x_a| × 3 from "
            "fig. 4.8's pass", ("mismatch",), ("fig48", "last"), _mismatch_grows),
    Verdict("fig. 4.9", "step, at fig. 4.9's pass: velocity error in the second after the step "
            "> 5 × before; p back within 0.1 after more than 1 s", ("step",), ("fig49",),
            _velocity_near_step),
    Verdict("fig. 4.10", "velocity RMS error after the step's transient grows by > 20 % from "
            "fig. 4.9's to fig. 4.10's pass", ("step",), ("fig49", "fig410"),
            _oscillations_grow),
    Verdict("diverges (Sec. 4.10)", "peak |x_a| after the step rises from fig. 4.9's to fig. "
            "4.10's pass and more than doubles by the last, while the velocity error grows by "
            "less than 20 %", ("step",),
            ("fig49", "fig410", "last"), _step_diverges_partly),
    Verdict("x_a grows", "peak |x_a| at t < 0.5 s (mismatch) and within 0.5 s of the step "
            "rises from each of the figures' passes to the next and to the last",
            ("mismatch", "step"),
            ("fig48", "fig49", "fig410", "last"), _feedforward_grows),
    Verdict("spreads", "mismatch: peak |x_a| on the last fifth of the pass × 10 from fig. 4.8's "
            "pass to the last", ("mismatch",), ("fig48", "last"), _spreads),
    Verdict("fig. 4.11", "limiting at β: peak |x_a| and RMS error move < 1 % and < 0.01 from "
            "fig. 4.11's pass to the last", ("limited",), ("fig411", "last"), _limiting_settles),
    Verdict("re-acquisition", "at the last pass, p re-acquires the stepped reference (within "
            "0.1) later with β than with β/10", ("limited", "limited_low"), ("last",),
            _slower_reacquisition),
    Verdict("tracks except near", "β/10 has the smaller error away from the mismatch points "
            "and the higher peak |x_a|", ("limited", "limited_low"), ("last",), _bias_trade),
    Verdict("Q to A", "x_q's share of the input at the last pass < 10 % of pass 1's and below "
            "fig. 4.6's pass's", ("matched",), ("fig46", "last"), _control_moves),
    Verdict("fig. 4.5a", "(y_d, ẏ_d) input: below 15 % of pass 1 at fig. 4.6's pass, last "
            "error > 3 × its least", ("state",), ("fig46", "last"), _state_form_partly),
    Verdict("nonlinear plant", "arm joint, both inputs: error ÷ 50 in 200 passes, 10 × below "
            "the best affine feed-forward's", ("arm_time", "arm_state"), (), _arm_learns),
)
"""The verdicts in the order of the chapter's rows."""


def evaluate(cases: Cases, passes: Passes | None = None) -> dict[str, bool | None]:
    """Every :data:`VERDICTS` test on ``cases``: True/False, or None where a curve the test reads
    is missing or diverged (the behaviour it describes cannot be measured).

    Raises
    ------
    ValueError
        If a completed curve lacks a pass the tests read (:meth:`Passes.snapshots`) or is
        shorter than the passes they read.
    """
    n = Passes() if passes is None else passes
    out: dict[str, bool | None] = {}
    for v in VERDICTS:
        curves = {r: cases.curves.get(r) for r in v.roles}
        if any(c is None or c.status != "completed" for c in curves.values()):
            out[v.key] = None
            continue
        for r, c in curves.items():
            need = n.snapshots(r) - set(c.snapshots)
            if need or len(c.rms_error) < (ARM_PASSES if r.startswith("arm") else n.last):
                raise ValueError(f"the {r!r} curve lacks passes {sorted(need)} or has only "
                                 f"{len(c.rms_error)} passes; verdict {v.key!r} reads them")
        out[v.key] = v.test(cases, n)
    return out


def by_key(key: str) -> Verdict:
    """The verdict with this key."""
    for v in VERDICTS:
        if v.key == key:
            return v
    raise ValueError(f"no verdict {key!r}; the keys are {[v.key for v in VERDICTS]}")
