"""The runs and measures of the fault-matrix chapter: the example of Sec. 4.5 and its ablations.

Which runs of :func:`~ftcbook.smc.fault_matrix.simulate_example` the chapter compares (the
printed and the SDP observer gain, without the disturbance observer, without compensation; a
constant fault; a nominal loop; the sampled-data loop; a different initial fault estimate), the
numbers it reads from them, and where ``dV/dt`` of (4.12) vanishes, as rows for
:func:`ftcbook.book.tables.show_table`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ftcbook.book.checks import finite, instance, positive
from ftcbook.smc.fault_matrix import ExampleRun, ThesisExample, Variant, simulate_example
from ftcbook.smc.fixed_time_smc import FixedTimeTSM

CONTINUOUS = {"sample_time": None, "rtol": 1e-6, "atol": 1e-7}
"""Options of :func:`simulate_example` for the chapter's continuous-time runs."""


def printed_gains_errors(tsm: FixedTimeTSM) -> dict[str, ValueError | None]:
    """Why each slot of (4.34) as printed is refused by :class:`FixedTimeTSM`.

    ``"xi1"``: ``tsm`` with ``beta1 = 0.7, xi1 = 13/7`` (its other slot kept); ``"xi2"``: with
    ``beta2 = 11, xi2 = 11/15``. Each value is the ``ValueError`` raised, ``None`` if accepted.
    """
    trials = {"xi1": {"beta1": 0.7, "xi1": (13, 7)}, "xi2": {"beta2": 11.0, "xi2": (11, 15)}}
    out: dict[str, ValueError | None] = {}
    for slot, change in trials.items():
        try:
            dataclasses.replace(tsm, **change)
        except ValueError as err:
            out[slot] = err
        else:
            out[slot] = None
    return out


def example_runs(ex: ThesisExample, sdp_L: ArrayLike) -> dict[str, ExampleRun]:
    """The example in continuous time: the fault-tolerant loop with the printed ``L`` and with
    ``sdp_L``, and the ablations without disturbance observer and without compensation."""
    runs = simulate_example(ex, [Variant("FTC (printed L)")], **CONTINUOUS)
    runs |= simulate_example(ex, [Variant("FTC (SDP L)", L=tuple(np.ravel(sdp_L)))],
                             **CONTINUOUS)
    runs |= simulate_example(ex, [Variant("no disturbance observer", use_do=False),
                                  Variant("no fault compensation", compensate=False)],
                             **CONTINUOUS)
    return runs


def run_summary(run: ExampleRun) -> dict[str, float]:
    """Tracking error, fault and disturbance estimation errors, input size and total variation
    of one run of the example, late in each half (healthy ``Θ = 1`` before 40 s, 1.2 after)."""
    late = run.t > 70
    return {"track 30–40 s": run.tracking_error(30, 39.99),
            "track 70–80 s": run.tracking_error(70, 80),
            "|θ̂−Θ| at 40 s": abs(np.interp(39.99, run.t, run.theta_hat) - 1.0),
            "|θ̂−Θ| at 80 s": abs(run.theta_hat[-1] - 1.2),
            "max |Δd−Δd̂| 70–80 s": float(np.abs(run.d - run.d_hat)[late].max()),
            "max |u|": float(np.abs(run.u).max()),
            "TV(u) 20–40 s": run.total_variation(20, 39.99),
            "TV(u) 60–80 s": run.total_variation(60, 80)}


def start_run(ex: ThesisExample, theta_hat0: float = 1.0) -> ExampleRun:
    """The fault-tolerant loop (printed ``L``) started from ``θ̂(0) = theta_hat0`` instead of the
    book's choice: how much the narratives of Figs 4.2–4.5 depend on the unprinted ``θ̂(0)``."""
    started = dataclasses.replace(ex, theta_hat0=theta_hat0)
    return simulate_example(started, [Variant("start")], **CONTINUOUS)["start"]


def constant_fault(ex: ThesisExample, theta: float = 1.2,
                   t: float = 40.0) -> dict[str, dict[str, float]]:
    """A constant fault ``theta`` with no disturbance, with and without the disturbance observer:
    the fault-estimate error and the (phantom) disturbance estimate at time ``t``."""
    quiet = dataclasses.replace(ex, zeta0=(0.0, 0.0), theta=(theta, theta), reference=(1.0, 1.0),
                                theta_hat0=1.0)
    runs = simulate_example(quiet, [Variant("with DO"), Variant("without DO", use_do=False)],
                            **CONTINUOUS)
    return {name: {f"|θ̂ − {theta:g}| at {t:g} s": abs(np.interp(t, r.t, r.theta_hat) - theta),
                   f"phantom |Δd̂| at {t:g} s": abs(np.interp(t, r.t, r.d_hat))}
            for name, r in runs.items()}


def chattering(ex: ThesisExample,
               sample_times: Sequence[float] = (0.01, 0.02)) -> dict[tuple[float, str], dict]:
    """The sampled-data loop (zero-order hold, RK4) at each sample time, with and without the
    disturbance observer: total variation of ``u`` in the steady windows, the late tracking
    error and the fault-estimate error at 40 s. Keyed ``(h, "with DO" | "without DO")``."""
    out = {}
    for h in sample_times:
        runs = simulate_example(ex, [Variant("with DO"), Variant("without DO", use_do=False)],
                                sample_time=h)
        for name, v in runs.items():
            out[(h, name)] = {"sampling": f"{1 / h:.0f} Hz", "observer": name,
                              "TV(u) 20–40 s": v.total_variation(20, 39.99),
                              "TV(u) 60–80 s": v.total_variation(60, 80),
                              "max |x1 − r| 70–80 s":
                                  float(np.abs(v.x[:, 0] - v.reference)[v.t > 70].max()),
                              "|θ̂ − 1| at 40 s":
                                  abs(float(np.interp(39.99, v.t, v.theta_hat)) - 1.0)}
    return out


def nominal_run(ex: ThesisExample) -> ExampleRun:
    """The example without disturbance or fault and with exact initial estimates, in which
    ``ds/dt = -μ(β1 s^ξ1 + β2 s^ξ2)`` holds exactly (eq. 4.12)."""
    nominal = dataclasses.replace(ex, zeta0=(0.0, 0.0), theta_hat0=1.0, x_hat0=(0.0, 0.0),
                                  theta=(1.0, 1.0))
    return simulate_example(nominal, [Variant("nominal")], **CONTINUOUS)["nominal"]


def settling_times(run: ExampleRun, steps: Sequence[float] = (0.0, 40.0, 80.0),
                   s_tol: float = 1e-6, e_tol: float = 1e-3) -> dict[float, tuple[float, float]]:
    """After each reference step (times ``steps[:-1]``, the next step ending the window): the
    time until ``|s| < s_tol`` first, and until ``|x1 - r| < e_tol`` first."""
    out = {}
    for a, b in zip(steps[:-1], steps[1:], strict=True):
        m = (run.t >= a) & (run.t < b)
        t_s = run.t[m][np.argmax(np.abs(run.s[m]) < s_tol)] - a
        t_e = run.t[m][np.argmax(np.abs(run.x[m, 0] - run.reference[m]) < e_tol)] - a
        out[a] = (float(t_s), float(t_e))
    return out


def lyapunov_at(ex: ThesisExample,
                points: Mapping[str, tuple[float, float]]) -> dict[str, dict[str, float]]:
    """``s``, ``dV/dt`` (:meth:`FixedTimeTSM.lyapunov_rate`) and ``de2/dt`` of the nominal loop
    (``Δd = Δ̂d = 0``, ``Θ = 1``, reference ``ex.reference[0]``) at named error points
    ``(e1, e2)``: where (4.12)'s ``dV/dt`` vanishes."""
    instance(ex, ThesisExample, "ex")
    out = {}
    for name, (e1, e2) in points.items():
        e1, e2 = finite(e1, f"e1 of {name!r}"), finite(e2, f"e2 of {name!r}")
        x = np.array([ex.reference[0] + e1, e2])
        f, g = float(ex.A[1] @ x), ex.g(x[0])
        out[name] = {"e1": e1, "e2": e2, "s": float(ex.tsm.manifold(e1, e2)),
                     "dV/dt": float(ex.tsm.lyapunov_rate(e1, e2, f, g)),
                     "de2/dt": float(f + g * ex.tsm.control(e1, e2, f, g))}
    return out


def sliding_rate(ex: ThesisExample, run: ExampleRun, t1: float, s_tol: float = 1e-6,
                 e_tol: float = 1e-2) -> dict[str, float]:
    """``dV/dt`` along a nominal run (:func:`nominal_run`) on its samples before ``t1`` that
    slide (``|s| < s_tol``) while ``|e1| > e_tol``: the largest ``|dV/dt|`` there, the time
    those samples span (count times the sample step) and the largest ``|e1|`` among them."""
    instance(ex, ThesisExample, "ex")
    instance(run, ExampleRun, "run")
    t1, s_tol, e_tol = finite(t1, "t1"), positive(s_tol, "s_tol"), positive(e_tol, "e_tol")
    e1, e2 = run.x[:, 0] - run.reference, run.x[:, 1]
    rate = ex.tsm.lyapunov_rate(e1, e2, run.x @ ex.A[1], ex.g(run.x[:, 0]))
    m = (np.abs(run.s) < s_tol) & (np.abs(e1) > e_tol) & (run.t < t1)
    if not m.any():
        raise ValueError(f"no sample before t1 = {t1} has |s| < {s_tol} and |e1| > {e_tol}")
    return {"max |dV/dt|": float(np.abs(rate[m]).max()),
            "sliding time (s)": float(m.sum() * np.diff(run.t).min()),
            "max |e1|": float(np.abs(e1[m]).max())}
