"""Baseline: one governor step (22) with the exact segment exclusion, solved globally by SCIP
(governor paper, Sec. 3; spatial branch and bound through ``pyscipopt``).

**Exact exclusion, polar form.** For a segment ``[a, b]`` and an obstacle ``P = {H zeta <= h}``
the LP (25) (``min lambda : H (alpha a + (1 - alpha) b) <= lambda h, 0 <= alpha <= 1``) has the
dual ``max mu' H b - nu : h' mu = 1, mu' H (a - b) + nu >= 0, mu, nu >= 0``
(:mod:`ftcbook.governor.segment_lp`). The best ``nu`` is ``max(0, mu' H (b - a))``, so the dual
value is ``min(w' a, w' b)`` with ``w = H' mu``, and ``w`` ranges over ``conv{H_j / h_j}`` --
the polar of ``P``. Hence, by LP duality (26),

    lambda* >= 1 + margin  <=>  exists w in conv{H_j / h_j} :  w' a, w' b >= 1 + margin,

a separating line ``w' zeta = 1`` with both end points beyond it (level ``1 + margin``). This is
exact, and bilinear only in ``(w, xi)``: two products per coordinate, instead of one per facet.

The program: ``w = H' mu``, ``mu >= 0``, ``h' mu = 1`` (linear), the bilinear rows
``w' xi_a >= 1 + margin``, ``w' xi_b >= 1 + margin`` (``xi`` auxiliary variables, bounded from
(22b); linear for the fixed ``xi_{-1}``), the exact quadratic cost (22a) as an epigraph, bounds
and dynamics. SCIP's spatial branch and bound solves it to global optimality (up to ``gap``) or
reports its primal and dual bounds at the time limit.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import integer, positive
from ftcbook.governor.baseline_solution import BaselineSolution, SolverFailure, finish
from ftcbook.governor.step import StepProblem


def solve_scip(problem: StepProblem, time_limit: float = 60.0, gap: float = 1e-6,
               U_start: ArrayLike | None = None) -> BaselineSolution:
    """One governor step (22) with the exact segment exclusion, solved globally by SCIP.

    Polar form of the dual of (25) (module docstring): per segment ``[a, b]`` and obstacle,
    ``mu >= 0``, ``h' mu = 1``, ``w = H' mu``, ``w' xi_a >= 1 + margin``, ``w' xi_b >= 1 + margin``
    (bilinear in ``(w, xi)``); the exact quadratic cost (22a) as an epigraph; bounds (22b) and
    dynamics (18) as linear rows.

    Parameters
    ----------
    problem : StepProblem
    time_limit : float
        SCIP time limit (s).
    gap : float
        SCIP relative gap limit (``limits/gap``).
    U_start : array_like, optional
        A plan (Np, m) offered to SCIP as a starting solution (e.g. the MILP's); SCIP checks it
        (it is ignored if infeasible for the exact model).

    Returns
    -------
    BaselineSolution
        ``primal_bound``/``dual_bound``/``gap`` are SCIP's on the exact quadratic cost.

    Raises
    ------
    SolverFailure
        On a SCIP status other than optimal, gap limit, time limit and infeasible.
    ValueError
        On bad options.
    """
    from pyscipopt import Model

    positive(time_limit, "time_limit")
    if time_limit <= 0 or not (0 <= gap < 1):
        raise ValueError(f"need time_limit > 0 and 0 <= gap < 1; got {time_limit}, {gap}")
    t0 = time.perf_counter()
    p = problem
    mdl = Model("governor_step")
    mdl.hideOutput()
    mdl.setParam("limits/time", float(time_limit))
    mdl.setParam("limits/gap", float(gap))
    mdl.setParam("randomization/randomseedshift", 0)
    U, X = add_dynamics(mdl, p)
    segs = p.segments()
    XI = add_points(mdl, p, U, X, segs)
    n_bilinear = add_polar_exclusion(mdl, p, XI, segs)
    n_bilinear += add_inter_sample_exclusion(mdl, p, U, X, segs)
    tc = add_cost(mdl, p, U, X)
    size = {"variables": mdl.getNVars(), "bilinear_products": n_bilinear,
            "rows": mdl.getNConss()}
    if U_start is not None:
        _offer_start(mdl, p, np.asarray(U_start, dtype=float).reshape(p.Np, p.m), U, X, XI,
                     segs, tc)
    mdl.optimize()
    return scip_solution(mdl, p, U, tc, t0, size)


def add_dynamics(mdl, p: StepProblem) -> tuple[list, list]:
    """Inputs ``U`` and states ``X = x_1..x_Np`` in their bounds (22b), the dynamics (18) and the
    optional rate bound, as SCIP variables and rows."""
    from pyscipopt import quicksum

    Np, n, m = p.Np, p.n, p.m
    A, B = p.model.A_slow, p.model.B_slow
    U = [[mdl.addVar(f"u_{ell}_{k}", lb=-p.u_bound, ub=p.u_bound) for k in range(m)]
         for ell in range(Np)]
    X = [[mdl.addVar(f"x_{ell + 1}_{k}", lb=-p.x_bound, ub=p.x_bound) for k in range(n)]
         for ell in range(Np)]
    for ell in range(Np):
        for k in range(n):
            prev = (float(A[k] @ p.x0) if ell == 0
                    else quicksum(A[k, j] * X[ell - 1][j] for j in range(n)))
            mdl.addCons(X[ell][k] == prev + quicksum(B[k, j] * U[ell][j] for j in range(m)))
    if p.du_bound is not None:
        for ell in range(Np):
            for k in range(m):
                if ell == 0 and p.u_prev is None:
                    continue
                prev = p.u_prev[k] if ell == 0 else U[ell - 1][k]
                mdl.addCons(U[ell][k] - prev <= p.du_bound)
                mdl.addCons(prev - U[ell][k] <= p.du_bound)
    return U, X


def point_bounds(problem: StepProblem, ell: int, i: int) -> tuple[NDArray, NDArray]:
    """Interval bounds of ``xi_ell^i`` from (22b) (``x_0`` is data)."""
    integer(ell, "ell", low=0, high=problem.Np - 1)
    integer(i, "i", low=0, high=problem.S - 1)
    T, P = problem.theta[i], problem.phi[i]
    ur = problem.u_bound * np.abs(P).sum(axis=1)
    if ell == 0:
        c = T @ problem.x0
        return c - ur, c + ur
    r = problem.x_bound * np.abs(T).sum(axis=1) + ur
    return -r, r


def add_points(mdl, p: StepProblem, U: list, X: list,
               segs: list[tuple[int, int]]) -> dict[tuple[int, int], list]:
    """The mapped points (20) of the segments as bounded auxiliary variables ``XI[l, i]``."""
    from pyscipopt import quicksum

    n, m = p.n, p.m
    used = sorted({e for s in segs for e in s if e >= 0})
    XI: dict[tuple[int, int], list] = {}
    for ell in used:
        for i in range(p.S):
            lo_pt, hi_pt = point_bounds(p, ell, i)
            T, P = p.theta[i], p.phi[i]
            v = [mdl.addVar(f"xi_{ell}_{i}_{k}", lb=float(lo_pt[k]), ub=float(hi_pt[k]))
                 for k in range(T.shape[0])]
            for k in range(T.shape[0]):
                xs = (float(T[k] @ p.x0) if ell == 0
                      else quicksum(T[k, j] * X[ell - 1][j] for j in range(n)))
                mdl.addCons(v[k] == xs + quicksum(P[k, j] * U[ell][j] for j in range(m)))
            XI[ell, i] = v
    return XI


def add_polar_exclusion(mdl, p: StepProblem, XI: dict, segs: list[tuple[int, int]]) -> int:
    """Per segment and obstacle ``mu >= 0``, ``h' mu = 1``, ``w = H' mu`` and
    ``w' xi_e >= 1 + margin`` at both end points (module docstring); returns the number of
    bilinear products."""
    from pyscipopt import quicksum

    lvl = p.level
    n_bilinear = 0
    for s, (a, b) in enumerate(segs):
        for i, ob in enumerate(p.obstacles):
            w = polar_normal(mdl, ob, ("mu", "w"), f"{s}_{i}")
            for e in sorted({a, b}):
                if e < 0:
                    mdl.addCons(quicksum(float(p.xi_prev[i][k]) * w[k] for k in range(len(w)))
                                >= lvl)
                else:
                    mdl.addCons(quicksum(w[k] * XI[e, i][k] for k in range(len(w))) >= lvl)
                    n_bilinear += len(w)
    return n_bilinear


def polar_normal(mdl, ob, prefixes: tuple[str, str], tag: str) -> list:
    """A separating normal ``w = H' mu`` in the polar of ``ob`` (``mu >= 0``, ``h' mu = 1``) as
    SCIP variables named ``<prefix>_<tag>_<index>``, bounded by the polar's box."""
    from pyscipopt import quicksum

    G = ob.H / ob.h[:, None]
    mu = [mdl.addVar(f"{prefixes[0]}_{tag}_{j}", lb=0.0, ub=float(1.0 / ob.h[j]))
          for j in range(ob.H.shape[0])]
    mdl.addCons(quicksum(ob.h[j] * mu[j] for j in range(len(mu))) == 1.0)
    w = [mdl.addVar(f"{prefixes[1]}_{tag}_{k}", lb=float(G[:, k].min()), ub=float(G[:, k].max()))
         for k in range(ob.H.shape[1])]
    for k in range(len(w)):
        mdl.addCons(w[k] == quicksum(ob.H[j, k] * mu[j] for j in range(len(mu))))
    return w


def add_inter_sample_exclusion(mdl, p: StepProblem, U: list, X: list,
                               segs: list[tuple[int, int]]) -> int:
    """With ``p.fast``: every fast inter-sample ``f`` of the segments as bounded auxiliary
    variables (interval bounds from (22b)) with its own ``w`` in the polar and ``w' f >= 1 +
    margin`` (as :func:`add_polar_exclusion` for a point); returns the bilinear products."""
    from pyscipopt import quicksum

    states = [np.asarray(p.x0)] + [np.array(X[ell], dtype=object) for ell in range(p.Np - 1)]
    Uo = [np.array(row, dtype=object) for row in U]
    n_bilinear = 0
    for s, (a, b) in enumerate(segs):
        if not p.fast or b != a + 1:
            continue
        for q, (i, fmap) in enumerate((i, f) for row in p.fast for i, f in enumerate(row)):
            ob = p.obstacles[i]
            if a < 0:
                c = fmap.Ex @ p.x_prev + fmap.Ea @ p.u_prev
                lo, hi = c - p.u_bound * np.abs(fmap.Eb).sum(1), c + p.u_bound * np.abs(
                    fmap.Eb).sum(1)
                expr = [float(c[k]) + quicksum(fmap.Eb[k, j] * Uo[b][j] for j in range(p.m))
                        for k in range(c.size)]
            else:
                r = (p.x_bound * np.abs(fmap.Ex).sum(1)
                     + p.u_bound * (np.abs(fmap.Ea).sum(1) + np.abs(fmap.Eb).sum(1)))
                lo, hi = -r, r
                expr = list(fmap(states[a], Uo[a], Uo[b]))
            f = [mdl.addVar(f"f_{s}_{q}_{k}", lb=float(lo[k]), ub=float(hi[k]))
                 for k in range(len(expr))]
            for k in range(len(f)):
                mdl.addCons(f[k] == expr[k])
            w = polar_normal(mdl, ob, ("muf", "wf"), f"{s}_{q}")
            mdl.addCons(quicksum(w[k] * f[k] for k in range(len(w))) >= p.level)
            n_bilinear += len(w)
    return n_bilinear


def add_cost(mdl, p: StepProblem, U: list, X: list):
    """The exact quadratic cost (22a) as an epigraph variable ``tc``, the objective."""
    from pyscipopt import quicksum

    Np, n, m = p.Np, p.n, p.m
    tc = mdl.addVar("cost", lb=0.0, ub=None)
    quad = quicksum(p.Q * (X[ell][k] - float(p.r_x[ell, k])) * (X[ell][k] - float(p.r_x[ell, k]))
                    for ell in range(Np) for k in range(n))
    if p.R > 0:
        quad = quad + quicksum(p.R * (U[ell][k] - float(p.r_u[ell, k]))
                               * (U[ell][k] - float(p.r_u[ell, k]))
                               for ell in range(Np) for k in range(m))
    mdl.addCons(tc >= quad)
    mdl.setObjective(tc, "minimize")
    return tc


def scip_solution(mdl, p: StepProblem, U: list, tc, t0: float, size: dict) -> BaselineSolution:
    """The :class:`BaselineSolution` of a solved SCIP model."""
    status = mdl.getStatus()
    nsol = mdl.getNSols()
    primal, dual = float(mdl.getPrimalbound()), float(mdl.getDualbound())
    g = float(mdl.getGap())
    detail = f"SCIP {status}, {mdl.getNNodes()} nodes, {mdl.getSolvingTime():.2f} s"
    if status in ("optimal", "gaplimit", "timelimit") and nsol > 0:
        sol = mdl.getBestSol()
        Us = np.array([[mdl.getSolVal(sol, v) for v in row] for row in U])
        st = "optimal" if status in ("optimal", "gaplimit") else "time_limit"
        return finish(p, st, Us, float(mdl.getSolVal(sol, tc)), primal, dual, g, t0, "scip",
                      detail, size)
    if status == "timelimit":
        return finish(p, "no_solution", None, np.nan, primal, dual, g, t0, "scip", detail, size)
    if status == "infeasible":
        return finish(p, "infeasible", None, np.nan, np.inf, np.inf, np.nan, t0, "scip", detail,
                      size)
    raise SolverFailure(f"SCIP ended with status {status!r} ({nsol} solutions)")


def _offer_start(mdl, p: StepProblem, U0: NDArray, U: list, X: list, XI: dict,
                 segs: list[tuple[int, int]], tc) -> bool:
    """Offer the plan ``U0`` to SCIP with consistent auxiliary values (``w`` = the best facet
    vertex ``H_j / h_j`` of each segment, a valid point of the polar); returns SCIP's verdict."""
    sol = mdl.createSol()
    X0 = p.states(U0)
    xi = p.mapped(U0)
    for ell in range(p.Np):
        for k in range(p.m):
            mdl.setSolVal(sol, U[ell][k], float(U0[ell, k]))
        for k in range(p.n):
            mdl.setSolVal(sol, X[ell][k], float(X0[ell + 1, k]))
    for (ell, i), v in XI.items():
        for k, var in enumerate(v):
            mdl.setSolVal(sol, var, float(xi[ell, i, k]))
    names = {v.name: v for v in mdl.getVars()}
    for s, (a, b) in enumerate(segs):
        for i, ob in enumerate(p.obstacles):
            G = ob.H / ob.h[:, None]
            pa = p.xi_prev[i] if a < 0 else xi[a, i]
            j = int(np.argmax(np.minimum(G @ pa, G @ xi[b, i])))
            for jj in range(ob.H.shape[0]):
                mdl.setSolVal(sol, names[f"mu_{s}_{i}_{jj}"], 1.0 / ob.h[j] if jj == j else 0.0)
            for k in range(ob.H.shape[1]):
                mdl.setSolVal(sol, names[f"w_{s}_{i}_{k}"], float(G[j, k]))
    mdl.setSolVal(sol, tc, p.cost(U0))
    return bool(mdl.addSol(sol))
