"""Tests of the governor baselines (MILP shared-face big-M and SCIP global, eqs. (22)-(26))."""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest
from scipy.optimize import linprog
from scipy.spatial import HalfspaceIntersection

from ftcbook.fdi.design import paper_design
from ftcbook.governor import milp_dual
from ftcbook.governor.baseline_runs import run_baseline, solve_step
from ftcbook.governor.baseline_solution import BaselineSolution, finish
from ftcbook.governor.config import GovernorConfig
from ftcbook.governor.milp import PWLCost, facet_choice_ok, solve_milp
from ftcbook.governor.milp_dual import solve_milp_dual
from ftcbook.governor.obstacles import ObstacleOriginError, Polytope
from ftcbook.governor.reference_governor import Governor
from ftcbook.governor.scip import solve_scip
from ftcbook.governor.segment_lp import min_gauge_on_segment, segment_lp
from ftcbook.governor.step import StepProblem, step_problem

pytest.importorskip("pyscipopt")


@pytest.fixture(scope="module")
def design():
    return paper_design()


def toy(design, Np: int, sensors: tuple[int, ...] = (0,), gauge: float = 1.6) -> StepProblem:
    """A step whose unconstrained optimum (cost 0, ``u = u*``) sends the segment
    ``[xi_prev, xi_0]`` of sensor ``sensors[0]`` straight through its obstacle's centre."""
    gov = Governor(design, GovernorConfig(Np=Np))
    i0 = sensors[0]
    P = gov.obstacles[i0]
    d = np.array([1.0, 0.3]) / np.hypot(1.0, 0.3)
    xi_star = gauge * d / P.gauge(d)
    u_star = np.array([0.5, -0.5])
    T, Ph = gov.theta[i0], gov.phi[i0]
    x0 = np.linalg.solve(T, xi_star - Ph @ u_star)
    r_u = np.tile(u_star, (Np, 1))
    X = [x0]
    for u in r_u:
        X.append(gov.model.A_slow @ X[-1] + gov.model.B_slow @ u)
    xi_prev = np.stack([T_i @ x0 + P_i @ u_star for T_i, P_i in zip(gov.theta, gov.phi,
                                                                      strict=True)])
    xi_prev[i0] = -xi_star
    full = step_problem(gov, x0, np.array(X[1:]), r_u, xi_prev)
    return StepProblem(full.model, tuple(full.theta[i] for i in sensors),
                       tuple(full.phi[i] for i in sensors),
                       tuple(full.obstacles[i] for i in sensors), full.x0, full.r_x, full.r_u,
                       full.xi_prev[list(sensors)], None, full.u_bound, full.x_bound, full.Q,
                       full.R, full.margin)


def lp25(P: Polytope, a: np.ndarray, b: np.ndarray) -> float:
    """``lambda*`` of LP (25) by scipy linprog (variables alpha, lambda)."""
    res = linprog([0.0, 1.0], A_ub=np.column_stack([P.H @ (a - b), -P.h]), b_ub=-(P.H @ b),
                  bounds=[(0, 1), (None, None)], method="highs")
    assert res.status == 0, res.message
    return float(res.x[1])


def test_pwl_envelope_bounds():
    pwl = PWLCost(e_min=1e-3, ratio=1.25)
    e = np.linspace(-60, 60, 20001)
    f = pwl.envelope(e, 60.0)
    gap = e ** 2 - f
    assert gap.min() >= -1e-9
    assert np.all(gap <= pwl.relative_error * e ** 2 + pwl.e_min ** 2 / 4 + 1e-9)


def test_min_gauge_matches_lp(design):
    P = Governor(design).obstacles[1]
    rng = np.random.default_rng(0)
    for _ in range(20):
        a, b = rng.normal(scale=3.0, size=(2, 2))
        assert min_gauge_on_segment(P, a, b) == pytest.approx(segment_lp(P, a, b).lambda_,
                                                               abs=1e-9)


def test_milp_solution_excludes_segments_exactly(design):
    p = toy(design, Np=3, sensors=(0, 1, 2))
    sol = solve_milp(p)
    assert sol.status == "optimal"
    assert sol.cost > 1e-3  # the constraint is active
    assert sol.objective <= sol.cost + 1e-9  # PWL outer approximation is a lower bound
    assert sol.cost <= sol.objective / (1 - PWLCost().relative_error) + 1e-5
    assert sol.bounds_violation <= 1e-7
    assert facet_choice_ok(p, sol.U)
    xi = p.mapped(sol.U)
    for a, b in p.segments():
        for i, P in enumerate(p.obstacles):
            pa = p.xi_prev[i] if a < 0 else xi[a, i]
            assert lp25(P, pa, xi[b, i]) >= p.level - 1e-7


def test_scip_not_worse_than_milp(design):
    p = toy(design, Np=2, sensors=(0, 1, 2))
    m = solve_milp(p)
    s = solve_scip(p, time_limit=30.0)
    assert m.status == "optimal" and s.status == "optimal"
    assert s.cost <= m.cost + 1e-5
    assert s.dual_bound <= s.cost + 1e-5
    assert s.min_lambda >= p.level - 1e-5
    assert s.bounds_violation <= 1e-5


def test_milp_seeded_dual_between_scip_and_milp(design):
    """The dual NLP started from the MILP plan keeps exact exclusion and lands between the
    global optimum (SCIP) and the conservative MILP."""
    p = toy(design, Np=2, sensors=(0, 1, 2))
    gov = Governor(design, GovernorConfig(Np=2))
    m = solve_milp(p)
    md = solve_milp_dual(p, gov)
    s = solve_scip(p, time_limit=30.0)
    assert md.success and md.solver in ("highs+ipopt", "highs")
    assert s.cost - 1e-5 <= md.cost <= m.cost + 1e-9
    assert md.min_lambda >= p.level - 1e-6
    assert md.solve_time >= m.solve_time * 0.5
    for a, b in p.segments():
        for i, P in enumerate(p.obstacles):
            xi = p.mapped(md.U)
            pa = p.xi_prev[i] if a < 0 else xi[a, i]
            assert lp25(P, pa, xi[b, i]) >= p.level - 1e-6
    with pytest.raises(ValueError, match="needs the governor"):
        solve_step("milp_dual", p)


def _vertices(P: Polytope) -> np.ndarray:
    return HalfspaceIntersection(np.column_stack([P.H, -P.h]), np.zeros(2)).intersections


def _brute(p: StepProblem, u1: np.ndarray, u2: np.ndarray) -> tuple[float, np.ndarray]:
    """Best grid plan of a 1-step, 1-obstacle problem; exclusion by the separating-axis test
    (facet normals and the segment normal) against the polygon scaled by ``1 + margin``."""
    U = np.stack(np.meshgrid(u1, u2, indexing="ij"), axis=-1).reshape(-1, 2)
    x1 = p.x0 @ p.model.A_slow.T + U @ p.model.B_slow.T
    cost = p.Q * np.sum((x1 - p.r_x[0]) ** 2, axis=1) + p.R * np.sum((U - p.r_u[0]) ** 2, axis=1)
    P = p.obstacles[0]
    a = p.xi_prev[0]
    b = p.theta[0] @ p.x0 + U @ p.phi[0].T
    G = P.H / P.h[:, None]
    facet = np.any((G @ a >= p.level)[None, :] & (b @ G.T >= p.level), axis=1)
    V = p.level * _vertices(P)
    d = b - a
    nrm = np.column_stack([-d[:, 1], d[:, 0]])
    side = nrm @ V.T - np.sum(nrm * a, axis=1)[:, None]
    axis = np.all(side > 0, axis=1) | np.all(side < 0, axis=1)
    ok = (facet | axis) & np.all(np.abs(x1) <= p.x_bound, axis=1)
    assert ok.any()
    k = int(np.argmin(np.where(ok, cost, np.inf)))
    return float(cost[k]), U[k]


def test_scip_agrees_with_grid_search(design):
    p = toy(design, Np=1)
    coarse = np.linspace(-p.u_bound, p.u_bound, 401)
    c0, u0 = _brute(p, coarse, coarse)
    fine = np.linspace(-0.06, 0.06, 241)
    c1, _ = _brute(p, u0[0] + fine, u0[1] + fine)
    s = solve_scip(p, time_limit=30.0)
    assert s.status == "optimal"
    assert c1 > 1e-2  # the exclusion is active
    assert s.cost <= c1 + 1e-6
    assert c1 - s.cost <= 2e-3 * max(1.0, c1)
    m = solve_milp(p)
    assert m.cost >= s.cost - 1e-5


def test_run_baseline_short(design):
    run = run_baseline("milp", 3, design)
    assert len(run.steps) == 3 and not run.stopped
    assert all(s.status == "optimal" and s.certified for s in run.steps)
    assert all(np.isfinite(s.cost) for s in run.steps)


def test_bad_input(design):
    p = toy(design, Np=1)
    with pytest.raises(ObstacleOriginError):
        StepProblem(p.model, p.theta, p.phi,
                    (Polytope(p.obstacles[0].H, -p.obstacles[0].h),), p.x0, p.r_x, p.r_u)
    with pytest.raises(ValueError):
        StepProblem(p.model, p.theta, p.phi, p.obstacles, p.x0[:1], p.r_x, p.r_u)
    with pytest.raises(ValueError):
        StepProblem(p.model, p.theta, p.phi, p.obstacles, p.x0, p.r_x,
                    p.r_u, xi_prev=np.zeros((2, 2)))
    with pytest.raises(ValueError):
        solve_step("gurobi", p)
    for name in ("simplex", "zzz", "scip "):          # sort after 'scip': still unknown
        with pytest.raises(ValueError, match="method must be one of"):
            solve_step(name, p)
    with pytest.raises(ValueError):
        PWLCost(ratio=1.0)
    with pytest.raises(ValueError):
        solve_milp(p, time_limit=0.0)
    with pytest.raises(ValueError):
        solve_scip(p, gap=2.0)
    with pytest.raises(ValueError):
        run_baseline("milp", 0, design)


def test_previous_point_inside_is_infeasible(design):
    p = toy(design, Np=1)
    q = StepProblem(p.model, p.theta, p.phi, p.obstacles, p.x0, p.r_x, p.r_u,
                    xi_prev=np.zeros((1, 2)))
    assert solve_milp(q).status == "infeasible"
    assert solve_scip(q, time_limit=10.0).status == "infeasible"


def test_milp_seeded_dual_runs_alone_without_a_milp_plan(design, monkeypatch):
    """Where the conservative MILP has no plan, the dual NLP's own plan is used (or the MILP's
    status is passed on when that fails too)."""
    p = toy(design, Np=2, sensors=(0, 1, 2))
    gov = Governor(design, GovernorConfig(Np=2))
    real = solve_milp(p)
    none = BaselineSolution(**{**real.__dict__, "status": "infeasible", "U": None, "X": None})
    monkeypatch.setattr(milp_dual, "solve_milp", lambda *a, **k: none)
    md = solve_milp_dual(p, gov)
    alone = gov.solve_dual(p.x0, p.r_x, p.r_u, xi_prev=p.xi_prev, u_prev=p.u_prev)
    assert md.solver == "ipopt" and md.success
    assert md.cost == pytest.approx(alone.cost, rel=1e-9)
    monkeypatch.setattr(Governor, "solve_dual",
                        lambda self, *a, **k: type(alone)(**{**alone.__dict__,
                                                             "status": "infeasible"}))
    assert solve_milp_dual(p, gov).status == "infeasible"


def test_baseline_solution_is_immutable(design):
    """A solution without a plan (finish with U=None): NaN cost, the bounds as given, and no
    field can be reassigned afterwards (a frozen record of the solve)."""
    p = toy(design, Np=1)
    sol = finish(p, "infeasible", None, np.nan, np.inf, np.inf, np.nan, time.perf_counter(),
                 "test", "no plan", {"rows": 0})
    assert sol.U is None and sol.X is None and np.isnan(sol.cost)
    assert (sol.primal_bound, sol.dual_bound, sol.size) == (np.inf, np.inf, {"rows": 0})
    with pytest.raises(dataclasses.FrozenInstanceError):
        sol.status = "optimal"
