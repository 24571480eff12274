"""Segment exclusion (23)-(27) by the paper's own route: every LP (25) replaced by its KKT
conditions (27), an MPCC (governor paper, Sec. 3.2).

Per segment and obstacle: ``alpha, lambda``, multipliers ``mu >= 0`` of the facet rows
``g = lambda h - H (alpha a + (1 - alpha) b) >= 0`` and ``nu_0, nu_1 >= 0`` of
``0 <= alpha <= 1``, stationarity ``h' mu = 1``, ``mu' H (a - b) = nu_0 - nu_1``, the pairs
``mu _|_ g``, ``nu_0 _|_ alpha``, ``nu_1 _|_ 1 - alpha`` and the outer ``lambda >= 1 + margin``
(the same 32-gons and margin as :mod:`ftcbook.governor.dual`, so the two programs have the same
feasible set in ``u``). Solved through :mod:`ftcbook.mpcc` by Scholtes' relaxation with
sigma-continuation under IPOPT or by SNOPT with Drake's exact complementarity; same warm start
as the dual (the segment QP and the LP (25) solutions and multipliers at it), a second attempt
from the shifted previous plan. An answer is used only after :mod:`ftcbook.mpcc` accepts it
*and* the LP (25) of every segment on the polygons confirms ``lambda* >= 1 + margin - mpcc_tol``;
otherwise the fallback of the dual (``'segment_qp'``, else ``'infeasible'``).
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.solvers import MathematicalProgram

from ftcbook.book.checks import choice, finite
from ftcbook.governor.config import GovernorConfig, Plan, segment_qp_fallback, solved_plan
from ftcbook.governor.obstacles import Polytope
from ftcbook.governor.pointwise import segment_qp
from ftcbook.governor.program import (
    initial_vector,
    ipopt_options,
    lifted_program,
    quiet_symbolic,
)
from ftcbook.governor.segment_lp import LPFailure, segment_lp
from ftcbook.governor.step import StepProblem
from ftcbook.mpcc.program import MPCC
from ftcbook.mpcc.result import MPCCResult, MPCCSolveError
from ftcbook.mpcc.scholtes import solve_scholtes
from ftcbook.mpcc.snopt_lcc import solve_snopt_lcc

MPCC_SOLVERS = ("scholtes", "snopt")
"""Solvers of :func:`mpcc_plan`: Scholtes' relaxation under IPOPT, SNOPT with exact
complementarity."""


@quiet_symbolic
def kkt_program(step: StepProblem, start: NDArray,
                segs: list[tuple[int, int]]) -> tuple[MPCC, NDArray, NDArray]:
    """The governor (22) with every LP (25) replaced by its KKT conditions (27).

    For a segment ``[a, b]`` and a polygon ``{H zeta <= h}`` (``N_f`` facets) the variables
    are ``alpha``, ``lambda``, ``mu in R^{N_f}`` (facet rows), ``nu_0``, ``nu_1``
    (``alpha >= 0``, ``alpha <= 1``), the point ``p = b + alpha (a - b)`` and the normal
    ``w = H' mu`` (auxiliary, so that the bilinear terms are two-dimensional):

        stationarity  h' mu = 1,   w' (a - b) - nu_0 + nu_1 = 0,
        primal        g = lambda h - H p >= 0,   0 <= alpha <= 1,
        complementarity  0 <= mu _|_ g >= 0,  0 <= nu_0 _|_ alpha >= 0,
                         0 <= nu_1 _|_ 1 - alpha >= 0,

    and the outer constraint ``lambda >= 1 + margin``. These KKT conditions characterise the
    optimum of the LP, so ``lambda = lambda*(a, b)``. Returns the MPCC, the input variables
    ``U`` and the start vector (``start`` plan, LP (25) solutions and multipliers at it;
    ``nu_0`` from stationarity).

    Raises
    ------
    LPFailure
        If an LP (25) of the start fails.
    """
    prog, U, XI, xi_w, init_pairs, _ = lifted_program(step, start)
    mp = MPCC(prog)
    for a, b in segs:
        for i, P in enumerate(step.obstacles):
            add_kkt_block(prog, mp, step, P, (a, b, i), XI, xi_w, init_pairs)
    return mp, U, initial_vector(prog, init_pairs)


def add_kkt_block(prog: MathematicalProgram, mp: MPCC, step: StepProblem, P: Polytope,
                  where: tuple[int, int, int], XI: dict, xi_w: NDArray,
                  init_pairs: list) -> None:
    """The KKT conditions (27) of the LP (25) of segment ``(a, b)`` and obstacle ``i``
    (``where``), see :func:`kkt_program`; their warm starts (the LP (25) at ``xi_w``) go to
    ``init_pairs``."""
    a, b, i = where
    lvl = step.level
    nf, pdim = P.H.shape
    tag = f"{a}_{b}_{i}"
    al = prog.NewContinuousVariables(1, f"alpha_{tag}")
    la = prog.NewContinuousVariables(1, f"lambda_{tag}")
    mu = prog.NewContinuousVariables(nf, f"mu_{tag}")
    nu = prog.NewContinuousVariables(2, f"nu_{tag}")
    p = prog.NewContinuousVariables(pdim, f"p_{tag}")
    w = prog.NewContinuousVariables(pdim, f"w_{tag}")
    prog.AddBoundingBoxConstraint(0.0, 1.0, al)
    prog.AddBoundingBoxConstraint(lvl, np.inf, la)        # outer: lambda >= 1 + m
    prog.AddBoundingBoxConstraint(np.zeros(nf), 1.0 / P.h, mu)
    prog.AddBoundingBoxConstraint(0.0, np.inf, nu)
    prog.AddLinearEqualityConstraint(P.h[None, :], [1.0], mu)
    prog.AddLinearEqualityConstraint(w - P.H.T @ mu, np.zeros(pdim))
    ea = step.point(a, i, XI)
    eb = XI[b, i]
    for k in range(pdim):          # p = b + alpha (a - b): bilinear in (alpha, xi)
        prog.AddConstraint(p[k] - eb[k] - al[0] * (ea[k] - eb[k]) == 0)
    prog.AddConstraint(w.dot(ea - eb) - nu[0] + nu[1] == 0)
    g = la[0] * P.h - P.H @ p
    prog.AddLinearConstraint(np.column_stack([P.h, -P.H]), np.zeros(nf),
                             np.full(nf, np.inf), np.concatenate([la, p]))
    mp.add_complementarity(mu, g, f"mu_g_{tag}")
    mp.add_complementarity(nu, np.array([al[0], 1.0 - al[0]]), f"nu_alpha_{tag}")
    wa = step.point(a, i, xi_w)
    wb = xi_w[b, i]
    lp = segment_lp(P, wa, wb)
    nu0 = max(float(lp.mu @ P.H @ (wa - wb)) + lp.nu, 0.0)
    init_pairs += [(al, [lp.alpha]), (la, [max(lp.lambda_, lvl)]), (mu, lp.mu),
                   (nu, [nu0, lp.nu]), (p, wb + lp.alpha * (wa - wb)), (w, P.H.T @ lp.mu)]


def segments_clear(step: StepProblem, Us: NDArray, segs: list[tuple[int, int]]) -> float:
    """Smallest LP (25) ``lambda*`` of a plan's segments on the step's polygons."""
    xi_s = step.mapped(Us)
    lam = np.inf
    for a, b in segs:
        for i, P in enumerate(step.obstacles):
            lam = min(lam, segment_lp(P, step.point(a, i, xi_s), xi_s[b, i]).lambda_)
    return float(lam)


def run_mpcc(mp: MPCC, init: NDArray, solver: str, config: GovernorConfig) -> MPCCResult:
    """One MPCC solve (:func:`ftcbook.mpcc.scholtes.solve_scholtes` with the configured
    sigma schedule, or :func:`ftcbook.mpcc.snopt_lcc.solve_snopt_lcc`)."""
    choice(solver, MPCC_SOLVERS, "solver")
    c = config
    if solver == "scholtes":
        return solve_scholtes(mp, init, sigma0=c.mpcc_sigma0, shrink=c.mpcc_shrink,
                              sigma_min=c.mpcc_sigma_min, solver="ipopt",
                              complementarity_tol=c.mpcc_tol, feasibility_tol=c.mpcc_tol,
                              solver_options=ipopt_options())
    return solve_snopt_lcc(mp, init, complementarity_tol=c.mpcc_tol, feasibility_tol=c.mpcc_tol)


def mpcc_attempt(step: StepProblem, config: GovernorConfig, start: NDArray,
                 segs: list[tuple[int, int]], solver: str, t0: float) -> Plan | str:
    """One MPCC solve from the plan ``start``: the accepted and LP-checked plan, or why not."""
    choice(solver, MPCC_SOLVERS, "solver")
    finite(t0, "t0")
    name = "ipopt-scholtes" if solver == "scholtes" else "snopt-lcc"
    try:
        mp, U, init = kkt_program(step, start, segs)
        res = run_mpcc(mp, init, solver, config)
    except (MPCCSolveError, LPFailure) as err:
        return str(err)
    Us = np.asarray(res.value(U), dtype=float).reshape(step.Np, step.m)
    try:
        lam = segments_clear(step, Us, segs)
    except LPFailure as err:
        return f"check: {err}"
    if not (lam >= step.level - config.mpcc_tol and lam > 1.0):
        return (f"{name}: accepted point fails the LP (25) check, lambda* = "
                f"{lam:.6g} < 1 + margin - tol")
    detail = (f"{res.statuses[-1]}; {res.iterations} NLP solve(s), sigma {res.sigma:.3g}, "
              f"residual {res.complementarity_residual:.2g}, lambda* {lam:.6g}")
    return solved_plan(step, Us, time.perf_counter() - t0, name, detail, res.iterations)


def mpcc_plan(step: StepProblem, config: GovernorConfig, solver: str = "scholtes",
              U_warm: ArrayLike | None = None) -> Plan:
    """Governor (22) with the segment exclusion (23) via the KKT conditions (27) of (25).

    One MPCC (:func:`kkt_program`) over the same segments and polygons as the dual, solved by

    * ``solver='scholtes'``: Scholtes' relaxation ``mu_j g_j <= sigma`` with
      sigma-continuation (``config.mpcc_sigma0 .. mpcc_sigma_min``) under IPOPT;
    * ``solver='snopt'``: one SNOPT solve with Drake's exact
      ``LinearComplementarityConstraint``.

    Warm start: the facet-fixed segment QP started from ``U_warm`` (the shifted previous plan;
    default ``r_u``), with ``(alpha, lambda, mu, nu)`` the LP (25) solutions and multipliers at
    it; if that MPCC solve fails, a second attempt starts from ``U_warm`` itself. An MPCC answer
    is used only if :mod:`ftcbook.mpcc` accepts it (solver success, smooth constraints and
    complementarity within ``config.mpcc_tol``) *and* the exact LP (25) of every segment on the
    governor's polygons gives ``lambda* >= 1 + margin - mpcc_tol`` and ``lambda* > 1``.
    Otherwise the fallback of the dual: the segment-QP plan (status ``'segment_qp'``) or
    ``'infeasible'`` (then :func:`ftcbook.governor.runs.run_governor` applies the shifted plan).

    Raises
    ------
    ValueError
        On an unknown ``solver``.
    """
    if solver not in MPCC_SOLVERS:
        raise ValueError(f"solver must be 'scholtes' or 'snopt'; got {solver!r}")
    t0 = time.perf_counter()
    Uw, segs, qp = segment_qp(step, config, U_warm)
    starts = [qp.U] if qp.U is not None else []
    if not starts or not np.allclose(qp.U, Uw, atol=1e-9):
        starts.append(Uw)
    failures = []
    for start in starts:
        outcome = mpcc_attempt(step, config, start, segs, solver, t0)
        if isinstance(outcome, Plan):
            return outcome
        failures.append(outcome)
    name = "ipopt-scholtes" if solver == "scholtes" else "snopt-lcc"
    return segment_qp_fallback(qp, time.perf_counter() - t0, name, " | ".join(failures))
