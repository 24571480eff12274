"""Small pure pieces of the governor checked on values: the a priori curvature bound (Remark 6)
by brute force, the IPOPT options, the configuration's limits, the circle feed-forward's
refusal, SCIP's status handling and the dual NLP's time budget."""

from __future__ import annotations

import itertools
from types import SimpleNamespace

import numpy as np
import pytest
from pydrake.solvers import IpoptSolver

from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.fdi.separation import reference_outputs
from ftcbook.governor import dual, pointwise
from ftcbook.governor.baseline_solution import SolverFailure
from ftcbook.governor.config import GovernorConfig
from ftcbook.governor.curvature import curvature_bound
from ftcbook.governor.obstacles import polytope_vertices
from ftcbook.governor.program import initial_vector, ipopt_options, lifted_program
from ftcbook.governor.reference_governor import Governor
from ftcbook.governor.scip import scip_solution
from ftcbook.governor.segment_lp import segment_dual_lp
from ftcbook.governor.slow_model import circle_slow_reference, mapped_points, slow_model
from ftcbook.governor.step import step_problem


@pytest.fixture(scope="module")
def design():
    return paper_design(verify=False)


@pytest.mark.parametrize("N", [2, 3])
def test_curvature_bound_is_the_worst_vertex_of_the_simulated_deviation(design, N):
    """The bound equals the largest distance, over every vertex of the box (x, u_0, u_1 - u_0)
    and every inter-sample j, of the simulated fast output y_bar(tau + j) from the point
    (1 - j/N) y_bar(tau) + (j/N) y_bar(N + tau) of the slow segment (deviation linear in the
    box, so the maximum sits at a vertex)."""
    model = slow_model(ex.A, ex.B, N)
    xb, ub, dub = 2.0, 1.5, 0.5
    tau, n, m = design.tau, model.n, model.m
    radii = np.array([xb] * n + [ub] * m + [dub] * m)
    worst = np.zeros(design.n_sensors)
    for signs in itertools.product((-1.0, 1.0), repeat=n + 2 * m):
        v = radii * np.array(signs)
        x0, u0, d = v[:n], v[n:n + m], v[n + m:]
        U = np.array([u0, u0 + d, u0 + d])
        Y = reference_outputs(design, *model.fast_reference(x0, U))
        for j in range(1, N):
            dev = Y[tau + j] - ((1 - j / N) * Y[tau] + (j / N) * Y[N + tau])
            worst = np.maximum(worst, np.linalg.norm(dev, axis=1))
    got = curvature_bound(design, model, u_bound=ub, x_bound=xb, du_bound=dub)
    np.testing.assert_allclose(got, worst, rtol=1e-9, atol=1e-12)
    assert np.all(got > 0)


def test_ipopt_options_are_quiet_tight_and_capped():
    """The documented IPOPT settings: print_level 0, tol 1e-8, at most 300 iterations."""
    assert ipopt_options().options == {IpoptSolver.id().name(): {"print_level": 0, "tol": 1e-8,
                                                                "max_iter": 300}}


def test_config_limits_accept_their_smallest_values():
    """One facet iteration is allowed, none is not; sigma_min may equal sigma0."""
    def accepted(**kw) -> bool:
        try:
            GovernorConfig(**kw)
        except ValueError:
            return False
        return True

    assert (accepted(facet_iterations=1), accepted(facet_iterations=0)) == (True, False)
    with pytest.raises(ValueError, match="facet_iterations"):
        GovernorConfig(facet_iterations=0)
    cfg = GovernorConfig(mpcc_sigma0=0.5, mpcc_sigma_min=0.5)
    assert cfg.mpcc_sigma_min == cfg.mpcc_sigma0 == 0.5
    with pytest.raises(ValueError, match="mpcc_sigma_min"):
        GovernorConfig(mpcc_sigma0=0.5, mpcc_sigma_min=0.6)


def test_circle_reference_refuses_a_singular_slow_input_matrix():
    """A rank-deficient B_slow cannot follow the circle: ValueError saying so."""
    model = slow_model(np.eye(2), np.array([[1.0, 0.0], [0.0, 0.0]]), 2)
    with pytest.raises(ValueError, match="square invertible B_slow"):
        circle_slow_reference(model, T=3)


class _FakeSCIP:
    """A SCIP model stub that ended with ``status`` holding ``nsol`` solutions."""

    def __init__(self, status: str, nsol: int):
        self.status, self.nsol = status, nsol

    def getStatus(self):
        return self.status

    def getNSols(self):
        return self.nsol

    def getPrimalbound(self):
        return 1.0

    def getDualbound(self):
        return 0.5

    def getGap(self):
        return 1.0

    def getNNodes(self):
        return 3

    def getSolvingTime(self):
        return 0.25

    def getBestSol(self):
        return "best"

    def getSolVal(self, sol, v):
        return 0.0


def test_scip_solution_takes_a_plan_only_under_a_solution_status(fast_step):
    """SCIP's best solution is the plan under 'optimal' / 'gaplimit' (status optimal) and
    'timelimit' (status time_limit); under another status (node limit, interrupt) a solution
    is a solver failure, not a plan."""
    step = fast_step[0]
    U = [[object()] * step.m for _ in range(step.Np)]
    for scip_status, status in (("optimal", "optimal"), ("gaplimit", "optimal"),
                                ("timelimit", "time_limit")):
        sol = scip_solution(_FakeSCIP(scip_status, 1), step, U, object(), 0.0, {})
        assert sol.status == status and sol.solver == "scip"
        np.testing.assert_array_equal(sol.U, np.zeros((step.Np, step.m)))
        assert (sol.primal_bound, sol.dual_bound, sol.gap) == (1.0, 0.5, 1.0)
    for scip_status in ("nodelimit", "userinterrupt"):
        with pytest.raises(SolverFailure, match=scip_status):
            scip_solution(_FakeSCIP(scip_status, 2), step, U, object(), 0.0, {})


def test_dual_nlp_failure_after_the_budget_is_infeasible_with_the_time_spent(design,
                                                                             monkeypatch):
    """With the 'direct' start (no QP) an NLP that fails after spending the time budget gives
    'infeasible', its solve time the clock's advance since t0 (5 s on a fake clock)."""
    gov = Governor(design, GovernorConfig(warm_start="direct", time_budget=1.0))
    R, Ur = circle_slow_reference(gov.model, T=10)
    xi_prev = mapped_points(design, gov.model, R[0], Ur[0])
    step = step_problem(gov, R[1], R[2:5], Ur[1:4], xi_prev, Ur[0])
    clock = [1.0]

    class FailingSolver:
        def solver_id(self):
            return IpoptSolver.id()

        def Solve(self, prog, init, opts):
            clock[0] += 5.0
            return SimpleNamespace(is_success=lambda: False,
                                   get_solution_result=lambda: "forced failure")

    monkeypatch.setattr(dual, "time", SimpleNamespace(perf_counter=lambda: clock[0]))
    monkeypatch.setattr(dual, "IpoptSolver", FailingSolver)
    vertices = [polytope_vertices(P) for P in step.obstacles]
    plan = dual.dual_nlp(step, gov.config, vertices, None, 1.0)
    assert plan.status == "infeasible" and plan.U is None
    assert "forced failure within the time budget" in plan.detail
    assert plan.solve_time == pytest.approx(5.0, abs=1e-12)
    assert dict(plan.phases)["ipopt solve"] == pytest.approx(5.0, abs=1e-12)


def _margins(prog, bindings, vec) -> np.ndarray:
    """Sorted signed slacks of constraint rows at the decision vector ``vec`` (>= 0: held)."""
    out = []
    for b in bindings:
        v = np.asarray(prog.EvalBinding(b, vec), dtype=float)
        out.extend(np.minimum(v - b.evaluator().lower_bound(), b.evaluator().upper_bound() - v))
    return np.sort(np.array(out))


@pytest.fixture(scope="module")
def fast_step(design):
    """A step with the fast inter-samples (N = tau = 2) from a random previous state and input,
    and a random plan U."""
    gov = Governor(design, GovernorConfig(fast_samples=True))
    rng = np.random.default_rng(5)
    xp, up = rng.uniform(-20, 20, 2), rng.uniform(-5, 5, 2)
    R, Ur = circle_slow_reference(gov.model, T=5)
    step = step_problem(gov, gov.model.step(xp, up), R[1:4], Ur[:3],
                        mapped_points(design, gov.model, xp, up), up, x_prev=xp)
    return step, rng.uniform(-5, 5, (3, 2)), rng


def test_facet_program_rows_are_the_chosen_facets_of_points_and_inter_samples(fast_step):
    """pointwise.facet_program: its inequality rows at a plan are exactly
    H_j xi - (1 + margin) h_j for both points of each pair and H_j f - (1 + margin) h_j for
    every fast inter-sample f of the segment, j the chosen facet (random choices here)."""
    step, U, rng = fast_step
    pairs = [(0, 1), (1, 2)]
    choice = [int(rng.integers(P.h.size)) for _ in pairs for P in step.obstacles]
    prog, Uv = pointwise.facet_program(step, pairs, choice)
    X = step.states(U)
    vec = np.zeros(prog.num_vars())
    for v in prog.decision_variables():
        kind, idx = v.get_name()[0], tuple(int(s) for s in v.get_name()[2:-1].split(","))
        vec[prog.FindDecisionVariableIndex(v)] = U[idx] if kind == "u" else X[idx[0] + 1, idx[1]]
    xi, lvl, expected, q = step.mapped(U), step.level, [], 0
    for a, b in pairs:
        inner = step.inter_sample_values((a, b), U)
        for i, P in enumerate(step.obstacles):
            j = choice[q]
            q += 1
            expected += [P.H[j] @ f - lvl * P.h[j] for k, f in inner if k == i]
            expected += [P.H[j] @ xi[k, i] - lvl * P.h[j] for k in (a, b)]
    assert len(expected) == 2 * 3 * 2 + 2 * 3     # 3 obstacles, one inter-sample per segment
    np.testing.assert_allclose(_margins(prog, prog.linear_constraints(), vec),
                               np.sort(expected), rtol=1e-9, atol=1e-9)


def test_dual_rows_at_the_lp_duals_are_its_dual_feasibility_and_value(fast_step):
    """dual.add_dual_rows / add_inter_sample_rows at their warm start (the plan's own LP (25)
    duals; for an inter-sample f the facet of largest H_j f / h_j): the segment rows are
    w'(xi_a - xi_b) + nu >= 0 and w' xi_b - nu - (1 + margin) >= 0 with w = H' mu, and the
    inter-sample row is gauge(f) - (1 + margin) >= 0."""
    step, U, _ = fast_step
    prog, Uv, XI, xi_w, init_pairs, states = lifted_program(step, U)
    vertices = [polytope_vertices(P) for P in step.obstacles]
    n0 = len(prog.quadratic_constraints())
    expected = []
    with np.errstate(invalid="ignore"):      # numpy on arrays of Drake expressions
        for i, P in enumerate(step.obstacles):
            dual.add_dual_rows(prog, step, "polar", P, vertices[i], (0, 1, i), XI, xi_w,
                               init_pairs)
            ea, eb = xi_w[0, i], xi_w[1, i]
            lp = segment_dual_lp(P, ea, eb)
            w = P.H.T @ lp.mu
            expected += [w @ (ea - eb) + lp.nu, w @ eb - lp.nu - step.level]
        n1 = len(prog.quadratic_constraints())
        dual.add_inter_sample_rows(prog, step, vertices, [(0, 1)], (states, Uv), U, init_pairs)
    vec = initial_vector(prog, init_pairs)
    gen = prog.quadratic_constraints()      # the bilinear rows
    np.testing.assert_allclose(_margins(prog, gen[n0:n1], vec), np.sort(expected), atol=1e-9)
    inter = [step.obstacles[i].gauge(f[None, :])[0] - step.level
             for i, f in step.inter_sample_values((0, 1), U)]
    np.testing.assert_allclose(_margins(prog, gen[n1:], vec), np.sort(inter), atol=1e-9)
