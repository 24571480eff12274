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
    warm_start,
)
from ftcbook.governor.segment_lp import segment_dual_lp
from ftcbook.governor.step import StepProblem


@quiet_symbolic
def dual_plan(step: StepProblem, config: GovernorConfig, vertices: Sequence[NDArray],
              U_warm: ArrayLike | None = None) -> Plan:
    """Governor (22) with the segment exclusion (23) via the dual of (25) (NLP, bilinear), and
    with ``step.fast`` every fast inter-sample kept out too (:func:`add_inter_sample_rows`).

    One NLP from ``U_warm`` (:func:`dual_nlp`; its start is ``config.warm_start``), within
    ``config.time_budget`` if one is set.
    """
    return dual_nlp(step, config, vertices, U_warm, time.perf_counter())


def _budget_left(config: GovernorConfig, t0: float) -> float:
    """Seconds left of ``config.time_budget`` since ``t0`` (infinite without a budget)."""
    if config.time_budget is None:
        return np.inf
    return config.time_budget - (time.perf_counter() - t0)


@quiet_symbolic
def dual_nlp(step: StepProblem, config: GovernorConfig, vertices: Sequence[NDArray],
             U_warm: ArrayLike | None, t0: float) -> Plan:
    """One NLP of :func:`dual_plan` (times counted from ``t0``).

    Start (``config.warm_start``): ``'segment_qp'``, the facet-fixed segment QP from ``U_warm``
    (default ``r_u``), or if it fails the point-wise plan; ``'direct'``, ``U_warm`` itself.
    Multipliers: LP (25) duals at the start. ``vertices`` are those of ``step.obstacles`` (the
    polar form). The NLP result is used only when the solver reports success; otherwise the
    segment-QP plan (status ``'segment_qp'``) or ``'infeasible'``.
    """
    tq = time.perf_counter()
    if config.warm_start == "direct":
        start, segs, qp = warm_start(step, U_warm), step.segments(), None
    else:
        start, segs, qp = _qp_start(step, config, U_warm)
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
    for key, value in config.nlp_options:
        opts.SetOption(solver.solver_id(), key, value)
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
        if qp is None and _budget_left(config, t0) <= 0:   # no time for the fallback QP
            return dataclasses.replace(
                Plan("infeasible", None, None, np.nan, te - t0, name,
                     f"{name}: {res.get_solution_result()} within the time budget"),
                phases=phases)
        if qp is None:
            qp = segment_qp(step, config, U_warm)[2]
            phases += (("fallback QP", time.perf_counter() - te),)
        plan = segment_qp_fallback(qp, time.perf_counter() - t0, name,
                                   str(res.get_solution_result()))
    return dataclasses.replace(plan, phases=phases)


def _qp_start(step: StepProblem, config: GovernorConfig,
              U_warm: ArrayLike | None) -> tuple[NDArray, list[tuple[int, int]], Plan]:
    """The ``'segment_qp'`` start of :func:`dual_nlp`: the segment QP's plan from ``U_warm``
    (else the point-wise plan, else ``U_warm``), the segments, and the QP's own plan."""
    Uw, segs, qp = segment_qp(step, config, U_warm)
    start = qp.U
    if start is None:
        pw, _ = facet_qp(step, config, Uw, point_pairs(step))
        start = pw.U if pw.U is not None else Uw
    return start, segs, qp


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
