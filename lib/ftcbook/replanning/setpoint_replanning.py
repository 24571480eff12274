"""Set-point re-planning by a Hamiltonian outer loop, and the true optimum (thesis eqs 5.24–5.37).

The inner loop (:mod:`ftcbook.replanning.discrete_tsm`) is left untouched; the outer loop only moves its
set-point, ``r_k = r*_k + Δr_ζ`` (eq. 5.25), ``Δr_ζ`` held over each slow period of ``period``
inner samples (Remark 4). The controller tracks ``ε1 = x1 - r``, ``ε2 = x2 - (r_{k+1} - r_k)/h``
(eq. 5.26). In the original errors ``e = x - r*`` the disturbed closed loop (5.29) reads

    e1_{k+1} = e1_k + h e2_k + d1,      e2_{k+1} = e2_k + φ(ε1_k, ε2_k) + d2,
    ε1_k = e1_k - Δr(k),                ε2_k = e2_k - (Δr(k+1) - Δr(k))/h,

with φ the increment of eq. (5.18): r* drops out, so a problem is fixed by the controller, the
initial error and the disturbance. The performance index is ``J = Σ_{k=0}^{N} e1_kᵀ e1_k`` over
the robot's samples (eq. 5.47, the case-study form of eq. 5.30).

Costates (eq. 5.35) run backwards, ``λ1_k = 2e1_k + λ1_{k+1} + P_k λ2_{k+1}``, ``λ2_k = h λ1_{k+1}
+ (1 - Q_k) λ2_{k+1}``, from ``λ_N = (2 e1_N, 0)``, with P, Q of
:meth:`ftcbook.replanning.discrete_tsm.DiscreteTSM.jacobian` (guard μ of eq. 5.34 optional). Without the
guard they are the exact adjoint, and :meth:`ReplanningProblem.gradient` is exactly ∂J/∂Δr.

Solvers: :func:`sweep` (forward–backward sweep with the printed update (5.37) or a fixed step on
the complete gradient), :func:`sweep_quasi_newton` (the same sweeps driven by L-BFGS),
:func:`receding_horizon` (online, estimated disturbance) and :func:`nlp_optimum` (IPOPT on the
unrolled loop). Each raises a named exception rather than return an unconverged answer.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.replanning.discrete_tsm import DiscreteTSM


class SweepDidNotConverge(RuntimeError):
    """The forward–backward sweep hit its iteration limit (or diverged) before converging."""

    def __init__(self, message: str, iterations: int, residual: float, history: list[float]):
        super().__init__(message)
        self.iterations = iterations
        self.residual = residual
        self.history = history


class NLPFailed(RuntimeError):
    """IPOPT did not report a solution."""


@dataclass(frozen=True)
class Rollout:
    """Original errors ``e1, e2`` ``(N+1, axes)`` and the controller's ``ε1, ε2`` ``(N, axes)``."""

    e1: NDArray[np.float64]
    e2: NDArray[np.float64]
    eps1: NDArray[np.float64]
    eps2: NDArray[np.float64]
    dr: NDArray[np.float64]
    """Set-point offset at every inner sample, ``(N+1, axes)``."""


@dataclass(frozen=True)
class ReplanningProblem:
    """Minimise J (eq. 5.47) over the held offsets Δr_ζ for a known plant, controller, disturbance.

    Parameters
    ----------
    tsm : the inner-loop controller.
    e0 : initial errors ``(e1_0, e2_0)``, shape ``(2, axes)``.
    d1, d2 : disturbance sequences of eq. (5.24), shape ``(N, axes)``.
    period : inner samples per outer (slow) sample, 10 in Sec. 5.3.
    """

    tsm: DiscreteTSM
    e0: NDArray[np.float64]
    d1: NDArray[np.float64]
    d2: NDArray[np.float64]
    period: int = 10

    def __post_init__(self) -> None:
        e0 = np.asarray(self.e0, dtype=float)
        d1 = np.asarray(self.d1, dtype=float)
        d2 = np.asarray(self.d2, dtype=float)
        if e0.ndim != 2 or e0.shape[0] != 2:
            raise ValueError(f"e0 must have shape (2, axes); got {e0.shape}")
        if d1.shape != d2.shape or d1.ndim != 2 or d1.shape[1] != e0.shape[1]:
            raise ValueError(f"d1, d2 must both have shape (N, {e0.shape[1]}); got "
                             f"{d1.shape}, {d2.shape}")
        if d1.shape[0] < 1:
            raise ValueError("the horizon must have at least one sample")
        for name, v in (("e0", e0), ("d1", d1), ("d2", d2)):
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{name} must be finite")
        if isinstance(self.period, bool) or int(self.period) != self.period or self.period < 1:
            raise ValueError(f"period must be a positive integer; got {self.period!r}")
        object.__setattr__(self, "e0", e0)
        object.__setattr__(self, "d1", d1)
        object.__setattr__(self, "d2", d2)

    @property
    def n(self) -> int:
        """Number of inner samples N."""
        return self.d1.shape[0]

    @property
    def axes(self) -> int:
        return self.e0.shape[1]

    @property
    def n_slow(self) -> int:
        """Number of outer samples (held offsets) covering the horizon."""
        return -(-self.n // self.period)

    def slow_index(self) -> NDArray[np.int64]:
        """Outer sample ζ(k) of each inner sample k = 0..N (the last period is held to N)."""
        return np.minimum(np.arange(self.n + 1) // self.period, self.n_slow - 1)

    def _check_dr(self, dr: ArrayLike) -> NDArray[np.float64]:
        dr = np.asarray(dr, dtype=float)
        if dr.shape != (self.n_slow, self.axes):
            raise ValueError(f"Δr must have shape {(self.n_slow, self.axes)}; got {dr.shape}")
        if not np.all(np.isfinite(dr)):
            raise ValueError("Δr must be finite")
        return dr

    def rollout(self, dr: ArrayLike) -> Rollout:
        """Closed loop (5.29) under the held offsets ``dr`` ``(n_slow, axes)``."""
        dr = self._check_dr(dr)
        tsm, h, n = self.tsm, self.tsm.h, self.n
        drk = dr[self.slow_index()]
        e1 = np.empty((n + 1, self.axes))
        e2 = np.empty_like(e1)
        eps1 = np.empty((n, self.axes))
        eps2 = np.empty_like(eps1)
        e1[0], e2[0] = self.e0
        for k in range(n):
            eps1[k] = e1[k] - drk[k]
            eps2[k] = e2[k] - (drk[k + 1] - drk[k]) / h
            e1[k + 1] = e1[k] + h * e2[k] + self.d1[k]
            e2[k + 1] = e2[k] + tsm.increment(eps1[k], eps2[k]) + self.d2[k]
        return Rollout(e1, e2, eps1, eps2, drk)

    def cost(self, dr: ArrayLike, per_axis: bool = False) -> float | NDArray[np.float64]:
        """J of eq. (5.47): the sum of e1² over samples 0..N (and over axes unless per_axis)."""
        j = (self.rollout(dr).e1 ** 2).sum(axis=0)
        return j if per_axis else float(j.sum())

    def costates(self, ro: Rollout,
                 tau: float | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                    NDArray[np.float64], NDArray[np.float64]]:
        """Backward recursion (5.35) along a rollout: ``λ1, λ2`` ``(N+1, axes)``, and P, Q."""
        h, n = self.tsm.h, self.n
        P, Q = self.tsm.jacobian(ro.eps1, ro.eps2, tau)
        # A linear two-state recursion, run on Python floats: numpy's per-call overhead on
        # arrays of two elements would dominate (no library routine runs such a recursion).
        lam1 = np.empty((n + 1, self.axes))
        lam2 = np.empty_like(lam1)
        e1 = ro.e1
        for i in range(self.axes):
            pk, qk, ek = P[:, i].tolist(), Q[:, i].tolist(), e1[:, i].tolist()
            l1, l2 = [0.0] * (n + 1), [0.0] * (n + 1)
            l1[n] = 2 * ek[n]
            for k in range(n - 1, -1, -1):
                l1[k] = 2 * ek[k] + l1[k + 1] + pk[k] * l2[k + 1]
                l2[k] = h * l1[k + 1] + (1 - qk[k]) * l2[k + 1]
            lam1[:, i], lam2[:, i] = l1, l2
        return lam1, lam2, P, Q

    def cost_and_gradient(self, dr: ArrayLike,
                          tau: float | None = None) -> tuple[float, NDArray[np.float64]]:
        """J and ∂J/∂Δr_ζ from one forward rollout and one backward costate pass.

        The gradient is exact when ``tau is None`` (shape ``(n_slow, axes)``): transition k
        depends on Δr(k) through ε1 and ε2 and on Δr(k+1) through ε2, so
        ``∂J/∂Δr(k) += λ2_{k+1}(-P_k - Q_k/h)`` and ``∂J/∂Δr(k+1) += λ2_{k+1} Q_k/h``, summed
        over the inner samples each held offset covers.
        """
        ro = self.rollout(dr)
        _, lam2, P, Q = self.costates(ro, tau)
        h = self.tsm.h
        idx = self.slow_index()
        g = np.zeros((self.n_slow, self.axes))
        np.add.at(g, idx[:-1], lam2[1:] * (-P - Q / h))
        np.add.at(g, idx[1:], lam2[1:] * (Q / h))
        return float((ro.e1 ** 2).sum()), g

    def gradient(self, dr: ArrayLike, tau: float | None = None) -> NDArray[np.float64]:
        """∂J/∂Δr_ζ by the costates (see :meth:`cost_and_gradient`)."""
        return self.cost_and_gradient(dr, tau)[1]

    def thesis_stationarity(self, ro: Rollout, lam2: NDArray[np.float64]) -> NDArray[np.float64]:
        """∂H_ζ/∂Δr_ζ = 2ε1 + 2Δr - λ2_{ζ+1}/h = 2e1 - λ2/h at each outer sample (eq. 5.36).

        The thesis's transition is one inner step, so λ2_{ζ+1} is read one inner sample after
        the outer sample k_ζ = ζ·period.
        """
        k = np.arange(self.n_slow) * self.period
        return 2 * ro.e1[k] - lam2[k + 1] / self.tsm.h


@dataclass
class SweepResult:
    """Converged offsets, J per iteration, iterations used and the final step size."""

    dr: NDArray[np.float64]
    cost: float
    iterations: int
    residual: float
    history: list[float] = field(default_factory=list)
    seconds: float = 0.0


def sweep(problem: ReplanningProblem, *, update: str = "thesis", relaxation: float = 0.5,
          tau: float | None = 0.05, tol: float = 1e-6, max_iter: int = 500,
          dr0: ArrayLike | None = None) -> SweepResult:
    """Forward–backward sweep over the whole horizon until the offsets stop changing.

    Each iteration simulates forward under the current offsets, runs the costates backward and
    updates every offset. ``update="thesis"`` moves each Δr_ζ a fraction ``relaxation`` of the
    way to the stationarity solution (5.37), ``-ε1 + λ2/(2h)`` — at ``relaxation = 1`` exactly
    (5.37); it is the step ``Δr ← Δr - (relaxation/2) ∂H_ζ/∂Δr_ζ``. ``update="gradient"`` takes
    the same step with the exact ∂J/∂Δr_ζ in place of the partial (5.36), divided by ``period``
    (its e1-terms are summed over the period's samples).

    Raises
    ------
    SweepDidNotConverge
        If the largest change of an offset is still above ``tol`` after ``max_iter``
        iterations, or the iterates become non-finite: no half-converged Δr is returned.
    """
    if update not in ("thesis", "gradient"):
        raise ValueError(f"update must be 'thesis' or 'gradient'; got {update!r}")
    if not 0 < relaxation <= 1:
        raise ValueError(f"relaxation must be in (0, 1]; got {relaxation!r}")
    if not tol > 0 or int(max_iter) != max_iter or max_iter < 1:
        raise ValueError("need tol > 0 and a positive integer max_iter")
    t0 = time.perf_counter()
    dr = (np.zeros((problem.n_slow, problem.axes)) if dr0 is None
          else problem._check_dr(dr0).copy())
    history: list[float] = []
    residual = np.inf
    for it in range(1, max_iter + 1):
        ro = problem.rollout(dr)
        history.append(float((ro.e1 ** 2).sum()))
        if update == "thesis":
            _, lam2, _, _ = problem.costates(ro, tau)
            step = -0.5 * relaxation * problem.thesis_stationarity(ro, lam2)
        else:
            step = -0.5 * relaxation * problem.gradient(dr, tau) / problem.period
        residual = float(np.max(np.abs(step)))
        if not (np.isfinite(residual) and np.isfinite(history[-1])) or residual > 1e3:
            raise SweepDidNotConverge(
                f"sweep ({update}) diverged at iteration {it}: offset step {residual:.3g}",
                it, residual, history)
        dr = dr + step
        if residual < tol:
            ro = problem.rollout(dr)
            return SweepResult(dr, float((ro.e1 ** 2).sum()), it, residual, history,
                               time.perf_counter() - t0)
    raise SweepDidNotConverge(
        f"sweep ({update}, relaxation {relaxation}) did not converge in {max_iter} iterations: "
        f"last offset step {residual:.3g} > tol {tol:g}", max_iter, residual, history)


def sweep_quasi_newton(problem: ReplanningProblem, *, dr0: ArrayLike | None = None,
                       gtol: float = 1e-6, max_iter: int = 500,
                       fix_first: ArrayLike | None = None,
                       oracle: Callable | None = None) -> SweepResult:
    """Forward–backward sweeps driven by a quasi-Newton step (scipy's L-BFGS-B).

    Every function evaluation is one forward rollout and one backward costate pass, whose
    gradient (exact costates, no guard) gives the complete stationarity condition
    ∂J/∂Δr_ζ = 0; L-BFGS chooses the step that the fixed-point update (5.37) leaves unspecified.
    ``fix_first`` pins Δr_0 (an offset already committed to the controller). ``oracle``, if
    given, replaces :meth:`ReplanningProblem.cost_and_gradient` (see :func:`compiled_oracle`).

    Raises
    ------
    SweepDidNotConverge
        If L-BFGS-B stops without meeting ``gtol`` (iteration limit, failed line search).
    """
    from scipy.optimize import minimize

    t0 = time.perf_counter()
    x0 = (np.zeros((problem.n_slow, problem.axes)) if dr0 is None
          else problem._check_dr(dr0)).ravel().copy()
    history: list[float] = []
    shape = (problem.n_slow, problem.axes)
    bounds = None
    if fix_first is not None:
        first = np.asarray(fix_first, dtype=float).reshape(problem.axes)
        x0[: problem.axes] = first
        bounds = [(v, v) for v in first] + [(None, None)] * (x0.size - problem.axes)

    evaluate = problem.cost_and_gradient if oracle is None else oracle

    def fun(x: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        j, g = evaluate(x.reshape(shape))
        history.append(j)
        return j, g.ravel()

    if bounds is not None and x0.size == problem.axes:  # nothing left to choose
        j = evaluate(x0.reshape(shape))[0]
        return SweepResult(x0.reshape(shape), j, 0, 0.0, [j], time.perf_counter() - t0)
    with np.errstate(over="ignore", invalid="ignore"):
        res = minimize(fun, x0, jac=True, method="L-BFGS-B", bounds=bounds,
                       options={"maxiter": max_iter, "gtol": gtol, "ftol": 1e-15})
    free = np.ones(x0.size, dtype=bool) if bounds is None else np.array(
        [lo is None for lo, _ in bounds])
    jac = getattr(res, "jac", None) if free.any() else np.zeros(x0.size)
    grad = float(np.max(np.abs(jac[free]), initial=0.0)) if jac is not None else np.inf
    if not res.success or not np.isfinite(res.fun):
        raise SweepDidNotConverge(
            f"quasi-Newton sweep stopped without converging ({res.message}); "
            f"largest |∂J/∂Δr| {grad:.3g}", int(res.nit), grad, history)
    return SweepResult(res.x.reshape(shape), float(res.fun), int(res.nit), grad, history,
                       time.perf_counter() - t0)


def nlp_optimum(problem: ReplanningProblem, *, dr0: ArrayLike | None = None,
                max_iter: int = 3000, tol: float = 1e-10,
                speed_limit: float | None = None) -> SweepResult:
    """The offsets minimising J (5.47) exactly, as a nonlinear program solved by IPOPT (CasADi).

    Single shooting: the decision variables are the held offsets; the closed loop (5.29) is
    unrolled symbolically with ``sign(x)|x|^c`` powers, and IPOPT (limited-memory Hessian)
    minimises J. The returned cost is re-evaluated by :meth:`ReplanningProblem.cost`.
    ``speed_limit`` adds the path constraints ``|e2_k| ≤ speed_limit`` (the velocity, for a
    constant set-point), which neither J nor the thesis's loop contains.

    Raises
    ------
    NLPFailed
        If IPOPT does not report ``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``.
    """
    import casadi as ca

    t0 = time.perf_counter()
    ns, m = problem.n_slow, problem.axes
    dr = ca.SX.sym("dr", ns, m)
    cost, path = _unroll(problem.tsm, problem.period, problem.e0, problem.d1, problem.d2, dr)
    nlp = {"x": ca.vec(dr), "f": cost}
    bounds = {}
    hessian = "limited-memory" if speed_limit is None else "exact"
    if speed_limit is not None:
        v = float(speed_limit)
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"speed_limit must be positive and finite; got {speed_limit!r}")
        nlp["g"] = ca.vertcat(*path)
        bounds = {"lbg": -v, "ubg": v}
    solver = ca.nlpsol("replan", "ipopt", nlp,
                       {"print_time": False, "show_eval_warnings": False,
                        "ipopt": {"print_level": 0, "sb": "yes", "max_iter": max_iter,
                                  "tol": tol, "hessian_approximation": hessian}})
    x0 = np.zeros((ns, m)) if dr0 is None else problem._check_dr(dr0)
    sol = solver(x0=x0.ravel(order="F"), **bounds)
    status = solver.stats()["return_status"]
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        raise NLPFailed(f"IPOPT did not solve the re-planning NLP: {status}")
    best = np.array(sol["x"]).reshape((ns, m), order="F")
    j = problem.cost(best)
    if speed_limit is not None and np.abs(problem.rollout(best).e2).max() > speed_limit * 1.001:
        raise NLPFailed("IPOPT's solution violates the speed limit")
    if not np.isclose(j, float(sol["f"]), rtol=1e-8):
        raise NLPFailed(f"IPOPT's J {float(sol['f'])} differs from the re-simulated J {j}")
    return SweepResult(best, j, int(solver.stats()["iter_count"]), 0.0, [],
                       time.perf_counter() - t0)


def _unroll(tsm: DiscreteTSM, period: int, e0, d1, d2, dr):
    """J and the velocity errors of the closed loop (5.29) as CasADi expressions in ``dr``.

    ``e0`` is ``(2, axes)``, ``d1, d2`` ``(N, axes)`` (numbers or CasADi expressions).
    """
    import casadi as ca

    def sig(x, c: float):  # signed_power's twin for CasADi expressions (it is numpy-only)
        return ca.sign(x) * ca.fabs(x) ** c

    h, n, m = tsm.h, d1.shape[0], dr.shape[1]
    idx = np.minimum(np.arange(n + 1) // period, dr.shape[0] - 1)
    cost, path = 0, []
    for i in range(m):
        e1, e2 = e0[0, i], e0[1, i]
        cost = cost + e1 ** 2
        for k in range(n):
            eps1 = e1 - dr[int(idx[k]), i]
            eps2 = e2 - (dr[int(idx[k + 1]), i] - dr[int(idx[k]), i]) / h
            p1 = sig(eps1, tsm.gamma)
            s = eps2 + tsm.beta * p1
            phi = (tsm.beta * (p1 - sig(eps1 + h * eps2, tsm.gamma))
                   - tsm.alpha1 * sig(s, tsm.a) - tsm.alpha2 * sig(s, tsm.b))
            e1, e2 = e1 + h * e2 + d1[k, i], e2 + phi + d2[k, i]
            cost = cost + e1 ** 2
            path.append(e2)
    return cost, path


@lru_cache(maxsize=32)
def compiled_oracle(tsm: DiscreteTSM, n: int, period: int, axes: int) -> Callable:
    """J and ∂J/∂Δr of a window with a constant disturbance, evaluated by a CasADi Function.

    Returns ``f(dr, e0, d_hat) -> (J, grad)`` for ``n`` samples, ``d_hat = (d1, d2)`` of shape
    ``(2, axes)`` held over the window. The gradient is CasADi's reverse mode, i.e. the same
    adjoint recursion as (5.35) without the guard, generated rather than interpreted; the tests
    check it against :meth:`ReplanningProblem.cost_and_gradient`.
    """
    import casadi as ca

    ns = -(-n // period)
    dr = ca.SX.sym("dr", ns, axes)
    e0 = ca.SX.sym("e0", 2, axes)
    dh = ca.SX.sym("dh", 2, axes)
    rows = ca.repmat(dh[0, :], n, 1), ca.repmat(dh[1, :], n, 1)
    cost, _ = _unroll(tsm, period, e0, *rows, dr)
    fn = ca.Function("window", [dr, e0, dh], [cost, ca.gradient(cost, dr)])

    def oracle(d: NDArray[np.float64], e: NDArray[np.float64],
               d_hat: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        j, g = fn(d, e, d_hat)
        return float(j), np.array(g)

    return oracle


@dataclass
class RecedingResult:
    """The online outer loop's run: applied offsets, the closed loop it produced, its cost."""

    dr: NDArray[np.float64]
    rollout: Rollout
    cost: float
    step_seconds: NDArray[np.float64]
    """Wall-clock time of each outer step's optimisation (s)."""
    fallbacks: int
    """Outer steps whose window sweep did not converge (the shifted previous plan was kept)."""


def receding_horizon(problem: ReplanningProblem, *, window: int = 5, gtol: float = 1e-6,
                     max_iter: int = 200, compiled: bool = False) -> RecedingResult:
    """Online re-planning: at each outer sample, sweep a short window and apply its first offset.

    At outer sample ζ the loop knows the current error and, not the future disturbance, only an
    estimate: the mean of ``d1, d2`` measured over the previous period (``x_{k+1}`` minus the
    model's prediction; zero at the start), held constant over the window. It minimises the
    window's J (``window`` outer periods, cut at the end of the horizon) by
    :func:`sweep_quasi_newton`, warm-started from the previous plan shifted by one, applies the
    first offset for one period. The controller's ε2 at a period's last sample needs r_{k+1}, so
    the plan's second offset is committed there and pinned in the next window: the applied
    sequence is then one the full-horizon problem could have chosen. A window whose sweep does
    not converge keeps the shifted
    previous plan; such fallbacks are counted, not hidden. ``compiled=True`` evaluates each
    window's J and gradient with :func:`compiled_oracle` instead of the numpy loop.
    """
    if isinstance(window, bool) or int(window) != window or window < 1:
        raise ValueError(f"window must be a positive integer; got {window!r}")
    tsm, h, n, per, m = problem.tsm, problem.tsm.h, problem.n, problem.period, problem.axes
    e1 = np.empty((n + 1, m))
    e2 = np.empty_like(e1)
    eps1 = np.empty((n, m))
    eps2 = np.empty_like(eps1)
    drk = np.empty((n + 1, m))
    e1[0], e2[0] = problem.e0
    applied = np.zeros((problem.n_slow, m))
    seconds = np.zeros(problem.n_slow)
    plan = np.zeros((window, m))
    d_hat = np.zeros((2, m))
    fallbacks = 0
    lengths = {min(window * per, n - z * per) for z in range(problem.n_slow)}
    kernels = {ln: compiled_oracle(tsm, ln, per, m) for ln in lengths} if compiled else {}
    for z in range(problem.n_slow):
        k0 = z * per
        local = ReplanningProblem(tsm, np.stack([e1[k0], e2[k0]]),
                                  np.tile(d_hat[0], (min(window * per, n - k0), 1)),
                                  np.tile(d_hat[1], (min(window * per, n - k0), 1)), per)
        warm = np.concatenate([plan[1:], plan[-1:].repeat(window, axis=0)])[: local.n_slow]
        t0 = time.perf_counter()
        try:
            oracle = None
            if compiled:  # built before the loop: code generation is set-up, not an outer step
                fn = kernels[local.n]
                e_now, d_now = local.e0, d_hat.copy()

                def oracle(d, fn=fn, e_now=e_now, d_now=d_now):
                    return fn(d, e_now, d_now)
            plan = sweep_quasi_newton(local, dr0=warm, gtol=gtol, max_iter=max_iter,
                                      fix_first=None if z == 0 else warm[0], oracle=oracle).dr
        except SweepDidNotConverge:
            plan, fallbacks = warm, fallbacks + 1
        seconds[z] = time.perf_counter() - t0
        if len(plan) < window:  # keep the plan's length for the next warm start
            plan = np.concatenate([plan, plan[-1:].repeat(window - len(plan), axis=0)])
        applied[z] = plan[0]
        measured = []
        for k in range(k0, min(k0 + per, n)):
            ahead = plan[0] if k + 1 < k0 + per else plan[1 if window > 1 else 0]
            drk[k] = plan[0]
            eps1[k] = e1[k] - plan[0]
            eps2[k] = e2[k] - (ahead - plan[0]) / h
            phi = tsm.increment(eps1[k], eps2[k])
            e1[k + 1] = e1[k] + h * e2[k] + problem.d1[k]
            e2[k + 1] = e2[k] + phi + problem.d2[k]
            measured.append((e1[k + 1] - e1[k] - h * e2[k], e2[k + 1] - e2[k] - phi))
        d_hat = np.mean(np.array(measured), axis=0)
    drk[n] = applied[-1]
    ro = Rollout(e1, e2, eps1, eps2, drk)
    return RecedingResult(applied, ro, float((e1 ** 2).sum()), seconds, fallbacks)


R_STAR = (1.0, 0.6)
"""Target of the case study (m): from rest at the origin, errors start at (-1, -0.6) as in figs
5.4–5.5 of the thesis."""


def case_study(size: float = 1.0, period: int = 10, seed: int = 0,
               tsm: DiscreteTSM | None = None) -> ReplanningProblem:
    """The robot case of Sec. 5.3: two axes, h = 0.03 s, 300 samples, set-point ``R_STAR``.

    The disturbance is :func:`ftcbook.replanning.holonomic_robot.input_uncertainty` scaled by ``size``.
    """
    from ftcbook.replanning.holonomic_robot import HolonomicRobot, input_uncertainty

    robot = HolonomicRobot()
    tsm = DiscreteTSM(h=robot.h) if tsm is None else tsm
    d1, d2 = input_uncertainty(robot.n_samples, size, seed)
    e0 = np.array([[-R_STAR[0], -R_STAR[1]], [0.0, 0.0]])
    return ReplanningProblem(tsm, e0, d1, d2, period)
