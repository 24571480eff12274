"""Point-wise exclusion (22c) with (20), and the facet-fixed QPs that also warm-start the segment
programs (governor paper, Sec. 3.2).

"Outside a polygon" means "some facet violated". We use sequential convexification: for every
point and obstacle pick the facet of the 32-facet circumscribed polygon with the largest gauge
``H_j xi / h_j`` at the warm start, impose ``H_j xi >= (1 + margin) h_j`` (linear), solve the
convex QP (Clarabel), re-pick the facets at the solution and repeat until the facet choice
repeats (at most ``facet_iterations``); keep the cheapest solved QP. Every solved QP is feasible
for the non-convex constraint, so the result is sound but local. Only the slow samples are
constrained: corners may be cut.

The same QP with a *segment* ``[xi_a, xi_b]`` kept beyond one facet per obstacle (both end points
beyond it) is the *segment QP*: a convex inner approximation of the segment exclusion (23), the
warm start and the fallback of :mod:`ftcbook.governor.dual` and :mod:`ftcbook.governor.mpcc_route`.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.solvers import ClarabelSolver, MathematicalProgram

from ftcbook.book.checks import finite_array, no_system_exit
from ftcbook.governor.config import GovernorConfig, Plan
from ftcbook.governor.program import base_program, quiet_symbolic, warm_start
from ftcbook.governor.step import StepProblem

PREV_EPS = 1e-12
"""Slack of the test that the fixed previous point is beyond a facet at level ``1 + margin``."""


def facet_choice(step: StepProblem, xi_w: NDArray, pairs: list[tuple[int, int]],
                 U_w: NDArray | None = None) -> list[int]:
    """Per pair ``(a, b)`` of point indices (``a = b`` for a point, ``-1`` = ``xi_prev``) and
    obstacle, the facet with the largest gauge of the worst of its points at the mapped points
    ``xi_w``: the end points and, with ``step.fast`` and the plan ``U_w``, the segment's fast
    inter-samples (only facets that the fixed previous point is beyond)."""
    finite_array(xi_w, "xi_w")
    lvl = step.level
    choice = []
    for a, b in pairs:
        inner = [] if U_w is None else step.inter_sample_values((a, b), U_w)
        for i, P in enumerate(step.obstacles):
            pts = [step.point(a, i, xi_w), step.point(b, i, xi_w)]
            pts += [f for k, f in inner if k == i]
            g = np.min([P.H @ q / P.h for q in pts], axis=0)
            if a < 0:  # only facets that the fixed previous point is beyond
                g = np.where(P.H @ step.xi_prev[i] >= lvl * P.h - PREV_EPS, g, -np.inf)
            choice.append(int(np.argmax(g)))
    return choice


@quiet_symbolic
def facet_program(step: StepProblem, pairs: list[tuple[int, int]],
                  choice: list[int]) -> tuple[MathematicalProgram, NDArray] | None:
    """The QP of one facet choice: :func:`ftcbook.governor.program.base_program` with every
    point of a pair (and, with ``step.fast``, every fast inter-sample of a segment) beyond its
    chosen facet, ``H_j xi >= (1 + margin) h_j``; returns the program and its inputs, or None if
    the fixed previous point is not beyond a chosen facet."""
    lvl = step.level
    prog, U, X, xi = base_program(step)
    states = [step.x0] + [X[ell] for ell in range(step.Np - 1)]
    infeasible_const = False
    q = 0
    for a, b in pairs:
        inner = step.inter_samples((a, b), states, U)
        for i, P in enumerate(step.obstacles):
            j = choice[q]
            q += 1
            for k, f in inner:
                if k == i:
                    g = P.H[j] @ f - lvl * P.h[j]
                    if isinstance(g, float) or not g.GetVariables().size():
                        infeasible_const |= float(g.Evaluate()) < -PREV_EPS
                    else:
                        prog.AddLinearConstraint(g >= 0)
            for k in {a, b}:
                if k < 0:
                    if P.H[j] @ step.xi_prev[i] < lvl * P.h[j] - PREV_EPS:
                        infeasible_const = True
                    continue
                prog.AddLinearConstraint(P.H[j] @ xi[k][i] >= lvl * P.h[j])
    return None if infeasible_const else (prog, U)


def facet_qp(step: StepProblem, config: GovernorConfig, U_warm: NDArray,
             pairs: list[tuple[int, int]]) -> tuple[Plan, list]:
    """Sequential facet-fixed QP from ``U_warm`` (module docstring): each pair ``(a, b)`` of
    indices of mapped points (``a = b`` for a point, ``-1`` = ``xi_prev``) is kept on the outer
    side of one facet per obstacle. Returns the cheapest solved plan and its facet choice."""
    t0 = time.perf_counter()
    best: Plan | None = None
    seen: set = set()
    U_cur = U_warm
    detail = "no QP solved"
    iters = 0
    facets_best: list = []
    for _ in range(config.facet_iterations):
        choice = facet_choice(step, step.mapped(U_cur), pairs, U_cur)
        key = tuple(choice)
        if key in seen:
            break
        seen.add(key)
        iters += 1
        built = facet_program(step, pairs, choice)
        if built is None:
            # the fixed previous point is not beyond that facet: no QP with this choice
            detail = "previous point not beyond the selected facet"
            continue
        prog, U = built
        with no_system_exit("Clarabel"):
            res = ClarabelSolver().Solve(prog)
        if not res.is_success():
            detail = f"Clarabel: {res.get_solution_result()}"
            U_cur = U_warm if best is None else best.U
            if best is not None:
                break
            continue
        Us = res.GetSolution(U)
        cost = step.cost(Us)
        if best is None or cost < best.cost:
            best = Plan("optimal", Us, step.states(Us), cost, 0.0, "clarabel", "solved", iters)
            facets_best = choice
        U_cur = Us
    dt = time.perf_counter() - t0
    if best is None:
        return Plan("infeasible", None, None, float("nan"), dt, "clarabel", detail, iters), []
    return Plan(best.status, best.U, best.X, best.cost, dt, "clarabel",
                f"solved; {iters} facet selection(s)", iters), facets_best


def point_pairs(step: StepProblem) -> list[tuple[int, int]]:
    """The slow samples ``xi_0..xi_{Np-1}`` as pairs ``(l, l)`` of :func:`facet_qp`."""
    return [(ell, ell) for ell in range(step.Np)]


def pointwise_plan(step: StepProblem, config: GovernorConfig,
                   U_warm: ArrayLike | None = None) -> Plan:
    """Governor (22) with (20) at the slow samples ``xi_0..xi_{Np-1}`` (sequential QP from
    ``U_warm``, default ``r_u``); the previous point plays no part."""
    plan, _ = facet_qp(step, config, warm_start(step, U_warm), point_pairs(step))
    return plan


def segment_qp(step: StepProblem, config: GovernorConfig,
               U_warm: ArrayLike | None) -> tuple[NDArray, list[tuple[int, int]], Plan]:
    """The start of the segment programs: the warm start (default ``r_u``), the constrained
    segments and the facet-fixed segment QP solved from it."""
    Uw = warm_start(step, U_warm)
    segs = step.segments()
    qp, _ = facet_qp(step, config, Uw, segs)
    return Uw, segs, qp
