"""The closed loop (5.29) unrolled in CasADi: the true optimum by IPOPT, and a compiled oracle.

:func:`nlp_optimum` minimises J (5.47) over the held offsets as a nonlinear program (single
shooting, IPOPT); :func:`compiled_oracle` turns a window's J and its reverse-mode gradient into a
CasADi Function for the online loop (:mod:`ftcbook.replanning.receding_horizon`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import instance, integer, positive
from ftcbook.replanning.discrete_tsm import DiscreteTSM
from ftcbook.replanning.problem import ReplanningProblem
from ftcbook.replanning.sweeps import SweepResult


class NLPFailed(RuntimeError):
    """IPOPT did not report a solution."""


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

    instance(problem, ReplanningProblem, "problem")
    integer(max_iter, "max_iter", 1)
    positive(tol, "tol")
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

