"""Segment exclusion (23)-(26) through the dual of the LP (25), without the complementarity of
(27) (governor paper, Sec. 3.2).

By strong duality (:mod:`ftcbook.governor.segment_lp`) a segment ``[a, b]`` reaches the gauge
``lambda* >= 1 + margin`` iff some dual-feasible ``(mu, nu)`` of (25) has value
``>= 1 + margin``. These constraints are added to the governor for every segment and obstacle:
bilinear in ``(mu, xi)``, no complementarity. Two equivalent forms (``GovernorConfig.dual_form``):
``'mu'``, one multiplier per facet tied to the separating normal ``w = H' mu``; ``'polar'``, the
same set of normals written as ``{w : V w <= 1}`` with ``V`` the obstacle's vertices (the polar
polytope), fewer variables and no degenerate ``mu``.

Solved with IPOPT (or SNOPT), warm-started from the facet-fixed *segment* QP of
:mod:`ftcbook.governor.pointwise` (the same constraints with ``mu`` fixed to one facet,
``mu = e_j / h_j``: a convex QP whose solution is feasible for the NLP) and the LP (25)
multipliers of that warm start. If the NLP solver fails but the segment QP solved, its plan is
used (status ``'segment_qp'``; still segment-exclusive).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.solvers import IpoptSolver, MathematicalProgram, SnoptSolver, SolverOptions

from ftcbook.book.checks import no_system_exit
from ftcbook.governor.config import GovernorConfig, Plan, segment_qp_fallback, solved_plan
from ftcbook.governor.obstacles import Polytope
from ftcbook.governor.pointwise import facet_qp, point_pairs, segment_qp
from ftcbook.governor.program import (
    initial_vector,
    ipopt_options,
    lifted_program,
    quiet_symbolic,
)
from ftcbook.governor.segment_lp import segment_dual_lp
from ftcbook.governor.step import StepProblem


@quiet_symbolic
def dual_plan(step: StepProblem, config: GovernorConfig, vertices: Sequence[NDArray],
              U_warm: ArrayLike | None = None) -> Plan:
    """Governor (22) with the segment exclusion (23) via the dual of (25) (NLP, bilinear).

    Without ``step.fast``: one NLP (:func:`dual_nlp`) from ``U_warm``. With ``step.fast`` (the
    fast inter-samples kept out too) first the NLP of the slow segments alone; if its plan keeps
    every inter-sample beyond the level ``1 + margin``, that plan is the answer (the added
    constraints are inactive there, so it is also a local solution of the exact program);
    otherwise the exact NLP from that plan and from ``U_warm``, the cheapest success kept (else
    the segment QP of the exact program, else ``'infeasible'``). ``solve_time`` covers all.
    """
    t0 = time.perf_counter()
    if not step.fast:
        return dual_nlp(step, config, vertices, U_warm, t0)
    first = dual_nlp(dataclasses.replace(step, fast=()), config, vertices, U_warm, t0)
    tc = time.perf_counter()
    clear = first.status == "optimal" and inter_samples_clear(step, first.U)
    check = ("inter-sample check", time.perf_counter() - tc)
    if clear:
        return dataclasses.replace(first, detail=f"{first.detail}; inter-samples clear",
                                   solve_time=time.perf_counter() - t0,
                                   phases=first.phases + (check,))
    starts = ([first.U] if first.success else []) + [U_warm]
    plans = []
    for s in starts:
        if plans and _budget_left(config, t0) <= 0:
            break
        plans.append(dual_nlp(step, config, vertices, s, t0))
    best = min(plans, key=lambda p: (p.status != "optimal", not p.success,
                                     p.cost if p.success else np.inf))
    phases = [first.phases, (check,)] + [p.phases for p in plans]
    return dataclasses.replace(best, solve_time=time.perf_counter() - t0,
                               detail=f"{best.detail}; exact inter-samples, {len(plans)} start(s)",
                               phases=sum_phases(phases))


def _budget_left(config: GovernorConfig, t0: float) -> float:
    """Seconds left of ``config.time_budget`` since ``t0`` (infinite without a budget)."""
    if config.time_budget is None:
        return np.inf
    return config.time_budget - (time.perf_counter() - t0)


def sum_phases(parts: Sequence[tuple[tuple[str, float], ...]]) -> tuple[tuple[str, float], ...]:
    """The ``(name, seconds)`` phases of several solves, summed by name (first-seen order)."""
    total: dict[str, float] = {}
    for part in parts:
        for name, sec in part:
            total[name] = total.get(name, 0.0) + sec
    return tuple(total.items())


def inter_samples_clear(step: StepProblem, U: ArrayLike) -> bool:
    """Whether every fast inter-sample of the plan ``U`` in the constrained segments lies beyond
    the level ``1 + margin`` of its obstacle (some facet with ``H_j f >= (1 + margin) h_j``)."""
    for seg in step.segments():
        for i, f in step.inter_sample_values(seg, U):
            P = step.obstacles[i]
            if float(np.max(P.H @ f / P.h)) < step.level:
                return False
    return True


@quiet_symbolic
def dual_nlp(step: StepProblem, config: GovernorConfig, vertices: Sequence[NDArray],
             U_warm: ArrayLike | None, t0: float) -> Plan:
    """One NLP of :func:`dual_plan` (times counted from ``t0``).

    Warm start: the facet-fixed segment QP from ``U_warm`` (default ``r_u``); if it fails, the
    point-wise plan. Multipliers: LP (25) duals at the warm start. ``vertices`` are those of
    ``step.obstacles`` (the polar form). The NLP result is used only when the solver reports
    success; otherwise the segment-QP plan (status ``'segment_qp'``) or ``'infeasible'``.
    """
    tq = time.perf_counter()
    Uw, segs, qp = segment_qp(step, config, U_warm)
    start = qp.U
    if start is None:
        pw, _ = facet_qp(step, config, Uw, point_pairs(step))
        start = pw.U if pw.U is not None else Uw
    tb = time.perf_counter()
    prog, U, XI, xi_w, init_pairs, states = lifted_program(step, start)
    for a, b in segs:
        for i, P in enumerate(step.obstacles):
            add_dual_rows(prog, step, config.dual_form, P, vertices[i], (a, b, i), XI, xi_w,
                          init_pairs)
    add_inter_sample_rows(prog, step, vertices, segs, (states, U), start, init_pairs)
    name = config.nlp_solver
    solver = IpoptSolver() if name == "ipopt" else SnoptSolver()
    opts = ipopt_options() if name == "ipopt" else SolverOptions()
    init = initial_vector(prog, init_pairs)
    left = _budget_left(config, t0)
    if left <= 0:
        te = time.perf_counter()
        return dataclasses.replace(
            Plan("infeasible", None, None, np.nan, te - t0, name, "time budget spent before the "
                 "NLP"), phases=(("segment QP", tb - tq), ("NLP build", te - tb)))
    if np.isfinite(left):
        opts.SetOption(solver.solver_id(), "max_wall_time" if name == "ipopt" else "Time limit",
                       float(left))
    ts = time.perf_counter()
    with no_system_exit(name):
        res = solver.Solve(prog, init, opts)
    te = time.perf_counter()
    phases = (("segment QP", tb - tq), ("NLP build", ts - tb), (f"{name} solve", te - ts))
    if res.is_success():
        plan = solved_plan(step, res.GetSolution(U), te - t0, name,
                           str(res.get_solution_result()))
    else:
        plan = segment_qp_fallback(qp, te - t0, name, str(res.get_solution_result()))
    return dataclasses.replace(plan, phases=phases)


def add_inter_sample_rows(prog: MathematicalProgram, step: StepProblem, vertices: Sequence[NDArray],
                          segs: list[tuple[int, int]], plan_vars: tuple[list, NDArray],
                          start: NDArray, init_pairs: list) -> None:
    """Every fast inter-sample ``f`` of the segments (:meth:`StepProblem.inter_samples`; none
    without ``step.fast``; ``plan_vars`` the program's states ``x_0..x_{Np-1}`` and inputs)
    outside its obstacle: a lifted point ``F = f``, a separating normal
    ``w`` in the polar (``V w <= 1``) and ``w' F >= 1 + margin``, warm-started at the plan
    ``start`` with ``F`` its value and ``w`` the facet of largest gauge ``H_j f / h_j``."""
    for s, seg in enumerate(segs):
        values = step.inter_sample_values(seg, start)
        for q, ((i, f), (_, fw)) in enumerate(zip(step.inter_samples(seg, *plan_vars), values,
                                                  strict=True)):
            P, V = step.obstacles[i], vertices[i]
            F = prog.NewContinuousVariables(f.size, f"f_{s}_{q}")
            prog.AddLinearEqualityConstraint(F - f, np.zeros(f.size))
            w = prog.NewContinuousVariables(f.size, f"wf_{s}_{q}")
            prog.AddLinearConstraint(V, -np.inf * np.ones(V.shape[0]), np.ones(V.shape[0]), w)
            prog.AddConstraint(w.dot(F) >= step.level)
            j = int(np.argmax(P.H @ fw / P.h))
            init_pairs.append((F, fw))
            init_pairs.append((w, P.H[j] / P.h[j]))


def add_dual_rows(prog: MathematicalProgram, step: StepProblem, form: str, P: Polytope,
                  V: NDArray, where: tuple[int, int, int], XI: dict, xi_w: NDArray,
                  init_pairs: list) -> None:
    """The dual of (25) for segment ``(a, b)`` and obstacle ``i`` (``where``): a separating
    normal ``w`` (``form`` ``'mu'``: ``w = H' mu``, ``mu >= 0``, ``h' mu = 1``; ``'polar'``:
    ``V w <= 1``), ``nu >= 0``, ``w' (xi_a - xi_b) + nu >= 0`` and ``w' xi_b - nu >= 1 + margin``;
    their warm starts (the LP (25) dual at ``xi_w``) go to ``init_pairs``."""
    a, b, i = where
    pdim = P.H.shape[1]
    # w = H' mu is the separating normal; nu the multiplier of alpha <= 1
    w = prog.NewContinuousVariables(pdim, f"w_{a}_{b}_{i}")
    nu = prog.NewContinuousVariables(1, f"nu_{a}_{b}_{i}")
    prog.AddBoundingBoxConstraint(0.0, np.inf, nu)
    lp = segment_dual_lp(P, step.point(a, i, xi_w), xi_w[b, i])
    if form == "mu":
        mu = prog.NewContinuousVariables(P.H.shape[0], f"mu_{a}_{b}_{i}")
        prog.AddBoundingBoxConstraint(np.zeros(P.h.shape[0]), 1.0 / P.h, mu)
        prog.AddLinearEqualityConstraint(P.h[None, :], [1.0], mu)
        prog.AddLinearEqualityConstraint(w - P.H.T @ mu, np.zeros(pdim))
        init_pairs.append((mu, lp.mu))
    else:  # polar: {H' mu : mu >= 0, h' mu = 1} = {w : V w <= 1}, V the vertices
        prog.AddLinearConstraint(V, -np.inf * np.ones(V.shape[0]), np.ones(V.shape[0]), w)
    init_pairs.append((w, P.H.T @ lp.mu))
    init_pairs.append((nu, np.array([lp.nu])))
    ea = step.point(a, i, XI)
    eb = XI[b, i]
    prog.AddConstraint(w.dot(ea - eb) + nu[0] >= 0)
    prog.AddConstraint(w.dot(eb) - nu[0] >= step.level)
