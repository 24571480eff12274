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

    Warm start: the facet-fixed segment QP from ``U_warm`` (default ``r_u``); if it fails, the
    point-wise plan. Multipliers: LP (25) duals at the warm start. ``vertices`` are those of
    ``step.obstacles`` (the polar form). The NLP result is used only when the solver reports
    success; otherwise the segment-QP plan (status ``'segment_qp'``) or ``'infeasible'``.
    """
    t0 = time.perf_counter()
    Uw, segs, qp = segment_qp(step, config, U_warm)
    start = qp.U
    if start is None:
        pw, _ = facet_qp(step, config, Uw, point_pairs(step))
        start = pw.U if pw.U is not None else Uw
    prog, U, XI, xi_w, init_pairs = lifted_program(step, start)
    for a, b in segs:
        for i, P in enumerate(step.obstacles):
            add_dual_rows(prog, step, config.dual_form, P, vertices[i], (a, b, i), XI, xi_w,
                          init_pairs)
    name = config.nlp_solver
    solver = IpoptSolver() if name == "ipopt" else SnoptSolver()
    opts = ipopt_options() if name == "ipopt" else SolverOptions()
    with no_system_exit(name):
        res = solver.Solve(prog, initial_vector(prog, init_pairs), opts)
    dt = time.perf_counter() - t0
    if res.is_success():
        return solved_plan(step, res.GetSolution(U), dt, name, str(res.get_solution_result()))
    return segment_qp_fallback(qp, dt, name, str(res.get_solution_result()))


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
