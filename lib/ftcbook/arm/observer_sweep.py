"""Which observer converges first, as a function of their poles (thesis Sec. 3.6).

The thesis says its full-order observer (3.45) converges before a reduced-order one whose design
it does not give. Under the separation it assumes, an observer's estimation error obeys
``e_z' = F e_z`` alone, with ``x - x_hat = P e_z``: its settling time is a property of ``F`` and
the initial error (:func:`error_settling_time`), and the reduced-order pole at which the order of
convergence flips can be solved for (:func:`flip_pole`). In the arm's loop the uncancelled
gravity couples the error back (see :func:`~ftcbook.arm.computed_torque.observer_stability_margin`),
so the same race run in the loop (:func:`loop_flip_pole`) flips elsewhere.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm
from scipy.optimize import brentq

from ftcbook.arm.computed_torque import DOUBLE_INTEGRATOR
from ftcbook.arm.loop_studies import observer_race
from ftcbook.arm.observers import LinearObserver, full_order_observer, reduced_order_observer
from ftcbook.arm.parameters import ArmParameters
from ftcbook.book.checks import finite_vector, instance, positive


def initial_error_state(observer: LinearObserver, error: ArrayLike) -> NDArray[np.float64]:
    """The observer-state error ``e_z`` with ``P e_z = error`` (``error = x - x_hat``, angle and
    rate). ``ValueError`` if this observer cannot have that error (a reduced-order observer has
    none on the angle it measures)."""
    instance(observer, LinearObserver, "observer")
    error = finite_vector(error, "error", observer.P.shape[0])
    e_z, *_ = np.linalg.lstsq(observer.P, error, rcond=None)
    if not np.allclose(observer.P @ e_z, error, atol=1e-12):
        raise ValueError(f"a {observer.kind} observer cannot have the estimation error {error}")
    return e_z


def _sampled(F: NDArray, e0: NDArray, dt: float, n: int, block: int = 64) -> NDArray:
    """``expm(F k dt) e0`` for ``k = 0..n``, stepped ``block`` samples at a time."""
    powers = [np.eye(len(e0))]
    step = expm(F * dt)
    for _ in range(block - 1):
        powers.append(step @ powers[-1])
    Pw, jump = np.stack(powers), step @ powers[-1]          # step^0..step^(block-1), step^block
    out, x = [], e0
    for _ in range(n // block + 1):
        out.append(Pw @ x)
        x = jump @ x
    return np.concatenate(out)[: n + 1]


def error_settling_time(observer: LinearObserver, error: ArrayLike, tol: float = 1e-3,
                        t_max: float = 60.0, dt: float = 1e-2) -> float:
    """Time after which every component of ``P expm(F t) e_z`` stays within ``tol`` (rad, rad/s)
    for an initial estimation error ``error``: the last crossing on a grid of step ``dt`` (which
    must resolve the error's oscillations), refined by Brent's method. ``0`` if never above
    ``tol``; ``ValueError`` if ``F`` is not stable or the error is still above ``tol`` at
    ``t_max``."""
    e_z = initial_error_state(observer, error)
    tol, t_max, dt = positive(tol, "tol"), positive(t_max, "t_max"), positive(dt, "dt")
    if observer.error_poles().real.max() >= 0:
        raise ValueError(f"the observer's error poles {observer.error_poles()} are not stable")

    def size(t: float) -> float:
        return float(np.abs(observer.P @ expm(observer.F * t) @ e_z).max())

    n = int(np.ceil(t_max / dt))
    E = _sampled(observer.F, e_z, dt, n)
    above = np.nonzero(np.abs(E @ observer.P.T).max(axis=1) > tol)[0]
    if not len(above):
        return 0.0
    if above[-1] == n:
        raise ValueError(f"the error is still above {tol:g} at t_max = {t_max:g} s")
    k = above[-1]
    return float(brentq(lambda t: size(t) - tol, k * dt, (k + 1) * dt, xtol=1e-12))


def _bracket_root(f: Callable[[float], float], low: float, high: float, what: str,
                  xtol: float = 1e-6) -> float:
    fl, fh = f(low), f(high)
    if not (np.isfinite(fl) and np.isfinite(fh)) or fl * fh > 0:
        raise ValueError(f"{what}: no change of order in [{low:g}, {high:g}] "
                         f"(differences {fl:+.3g}, {fh:+.3g} s)")
    return float(brentq(f, low, high, xtol=xtol))


def flip_pole(full_poles: ArrayLike, rate_error: float = 1.0, angle_error: float = 0.0,
              tol: float = 1e-3, bracket: tuple[float, float] = (0.5, 50.0)) -> dict[str, float]:
    """The reduced-order pole ``-ell*`` at which a reduced-order observer settles exactly when
    the full-order one with ``full_poles`` does (separated error dynamics). Faster poles
    (``ell > ell*``) make the reduced-order observer the first.

    The full-order observer starts with estimation error ``(angle_error, rate_error)``; the
    reduced-order one with the same rate error — or, if ``angle_error`` is not zero, both start
    at zero (the thesis's case), when the reduced-order rate error is ``-ell * angle_error``
    (``z = 0`` gives the estimate ``ell y``). Returns ``ell*`` and the full-order time.
    """
    A, B, C = DOUBLE_INTEGRATOR
    full = full_order_observer(A, B, C, full_poles)
    t_full = error_settling_time(full, [angle_error, rate_error], tol)

    def rate0(ell: float) -> float:
        return rate_error if angle_error == 0 else ell * angle_error

    def gap(ell: float) -> float:
        red = reduced_order_observer(A, B, C, [-ell])
        return error_settling_time(red, [0.0, rate0(ell)], tol) - t_full

    ell = _bracket_root(gap, *bracket, "flip_pole")
    return {"ell_star": ell, "t_full": t_full}


def loop_flip_pole(arm: ArmParameters, K: ArrayLike, full: LinearObserver, q0: ArrayLike,
                   bracket: tuple[float, float], rate_error: float = 1.0, tol: float = 1e-3,
                   t_final: float = 20.0) -> dict[str, float]:
    """:func:`flip_pole` in the arm's loop: the reduced-order pole at which
    :func:`~ftcbook.arm.loop_studies.observer_race` (same initial rate error) gives both
    observers the same settling time (sampled every 0.01 s). ``bracket`` must hold a change of
    order; returns ``ell*`` and the full-order time in the loop."""
    instance(full, LinearObserver, "full")
    A, B, C = DOUBLE_INTEGRATOR
    n = int(round(100 * t_final)) + 1

    def settle(obs: LinearObserver) -> float:
        run = observer_race(arm, K, (obs,), q0, rate_error, t_final, n)[obs.kind]
        return run.settling_time(tol)

    t_full = settle(full)
    if not np.isfinite(t_full):
        raise ValueError(f"the full-order observer does not settle within {t_final:g} s")

    def gap(ell: float) -> float:   # not settled: t_final, still later than the full-order
        return min(settle(reduced_order_observer(A, B, C, [-ell])), t_final) - t_full

    ell = _bracket_root(gap, *bracket, "loop_flip_pole", xtol=1e-3)
    return {"ell_star": ell, "t_full": t_full}


def reduced_sweep(arm: ArmParameters, K: ArrayLike, q0: ArrayLike, ells: ArrayLike,
                  rate_error: float = 1.0, tol: float = 1e-3,
                  t_final: float = 20.0) -> list[dict[str, float]]:
    """Settling time of the reduced-order observer with pole ``-ell`` for each of ``ells``, from
    the same initial rate error: under separation (:func:`error_settling_time`) and in the arm's
    loop (:func:`~ftcbook.arm.loop_studies.observer_race`, ``inf`` if not settled)."""
    ells = finite_vector(ells, "ells")
    if np.any(ells <= 0):
        raise ValueError(f"ells must be positive (the pole is -ell); got {ells}")
    A, B, C = DOUBLE_INTEGRATOR
    n = int(round(100 * t_final)) + 1
    rows = []
    for ell in ells:
        red = reduced_order_observer(A, B, C, [-ell])
        loop = observer_race(arm, K, (red,), q0, rate_error, t_final, n)[red.kind]
        rows.append({"reduced-order pole": float(-ell),
                     "separated (s)": error_settling_time(red, [0.0, rate_error], tol),
                     "in the loop (s)": loop.settling_time(tol)})
    return rows


def sweep_bracket(rows: list[dict[str, float]], t_full: float, column: str) -> tuple[float, float]:
    """The two neighbouring poles of :func:`reduced_sweep`'s ``rows`` between which ``column``
    crosses ``t_full`` (slower than the full-order observer below, faster above); ``ValueError``
    if it never does."""
    ells = np.array([-r["reduced-order pole"] for r in rows])
    order = np.argsort(ells)
    later = np.array([rows[i][column] > t_full for i in order])
    flips = np.nonzero(later[:-1] & ~later[1:])[0]
    if not len(flips):
        raise ValueError(f"{column!r} does not cross {t_full:g} s over the poles swept")
    k = flips[0]
    return float(ells[order][k]), float(ells[order][k + 1])


def full_order_rows(arm: ArmParameters, K: ArrayLike, q0: ArrayLike, doubles: ArrayLike,
                    sweep: list[dict[str, float]], rate_error: float = 1.0, tol: float = 1e-3,
                    t_final: float = 20.0) -> list[dict[str, float | None]]:
    """For each full-order double pole ``-a`` (``a`` in ``doubles``): its settling time and the
    flip pole ``ell*`` separated (same error; both from zero, with the largest ``|q0|``) and in
    the loop (bracketed by ``sweep``; ``None`` where the full-order loop does not settle)."""
    q0 = finite_vector(q0, "q0", 3)
    A, B, C = DOUBLE_INTEGRATOR
    rows = []
    for a in finite_vector(doubles, "doubles"):
        same = flip_pole([-a, -a], rate_error, 0.0, tol)
        zero = flip_pole([-a, -a], 0.0, float(np.abs(q0).max()), tol)
        full = full_order_observer(A, B, C, [-a, -a])
        n = int(round(100 * t_final)) + 1
        t_loop = observer_race(arm, K, (full,), q0, rate_error, t_final, n)[full.kind] \
            .settling_time(tol)
        loop = None
        if np.isfinite(t_loop):
            loop = loop_flip_pole(arm, K, full, q0, sweep_bracket(sweep, t_loop,
                                                                  "in the loop (s)"),
                                  rate_error, tol, t_final)["ell_star"]
        rows.append({"full-order double pole": float(-a), "separated (s)": same["t_full"],
                     "ℓ*, same error": same["ell_star"], "ℓ* / a": same["ell_star"] / a,
                     "ℓ*, both from zero": zero["ell_star"],
                     "in the loop (s)": float(t_loop), "ℓ* in the loop": loop})
    return rows
