"""Hierarchical reference governor of the governor paper (Sec. 3, eqs. (18)-(27))."""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.governor import mpcc_route, pointwise, study
from ftcbook.governor.certificate import certify_run
from ftcbook.governor.config import GovernorConfig, Plan
from ftcbook.governor.obstacles import (
    ObstacleOriginError,
    Polytope,
    governor_obstacles,
    polytope_vertices,
    require_origin_inside,
)
from ftcbook.governor.reference_governor import Governor
from ftcbook.governor.runs import fallback_step, run_governor
from ftcbook.governor.segment_lp import dual_certificate_holds, segment_dual_lp, segment_lp
from ftcbook.governor.slow_model import (
    HeldWindowError,
    circle_slow_reference,
    held_window_error,
    mapped_point_matrices,
    mapped_points,
    slow_model,
)
from ftcbook.governor.step import constrained_segments, step_problem, tracking_cost
from ftcbook.mpcc.result import MPCCSolveError
from ftcbook.mpcc.snopt_lcc import solve_snopt_lcc


@pytest.fixture(scope="module")
def design():
    return paper_design()


@pytest.fixture(scope="module")
def model():
    return slow_model(ex.A, ex.B, ex.N_SLOW)


def test_slow_model_matches_fast_steps(model):
    rng = np.random.default_rng(1)
    for N in (1, 2, 5):
        m = slow_model(ex.A, ex.B, N)
        x, u = rng.normal(size=2), rng.normal(size=2)
        xf = x.copy()
        for _ in range(N):
            xf = ex.A @ xf + ex.B @ u
        np.testing.assert_allclose(m.step(x, u), xf, atol=1e-12)
        fs = m.fast_samples(x, u)
        assert fs.shape == (N + 1, 2)
        np.testing.assert_allclose(fs[-1], xf, atol=1e-12)
    U = rng.uniform(-3, 3, (6, 2))
    xbar, ubar = model.fast_reference([1.0, 2.0], U)
    np.testing.assert_allclose(xbar[::model.N], model.simulate([1.0, 2.0], U), atol=1e-12)
    np.testing.assert_allclose(ubar[1::2], U)


def test_held_window_exact_at_slow_samples(design, model):
    rng = np.random.default_rng(2)
    U = rng.uniform(-8, 8, (12, 2))
    assert held_window_error(design, model, [3.0, -1.0], U) < 1e-10
    with pytest.raises(HeldWindowError):
        mapped_point_matrices(design, 1)


def _random_polygon(rng):
    k = rng.integers(3, 12)
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    ang = np.concatenate([ang, np.arange(4) * np.pi / 2])  # keep it bounded
    H = np.column_stack([np.cos(ang), np.sin(ang)])
    return require_origin_inside(H, rng.uniform(0.3, 2.0, ang.size))


def test_dual_matches_lp_on_random_segments():
    rng = np.random.default_rng(3)
    alpha = np.linspace(0, 1, 4001)[:, None]
    outside = inside = 0
    for _ in range(150):
        P = _random_polygon(rng)
        a, b = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        lp, dual = segment_lp(P, a, b), segment_dual_lp(P, a, b)
        assert lp.lambda_ == pytest.approx(dual.lambda_, abs=1e-7)
        dense = P.gauge(alpha * a + (1 - alpha) * b).min()
        assert dense >= lp.lambda_ - 1e-9 and dense <= lp.lambda_ + 5e-3
        # lambda* > 1  <=>  a dual certificate with value > 1 exists
        holds = dual_certificate_holds(P, a, b, dual.mu, dual.nu, level=1.0 + 1e-9)
        assert holds == (lp.lambda_ > 1.0 + 1e-9)
        # the LP's own multipliers are dual optimal too
        assert dual_certificate_holds(P, a, b, lp.mu, lp.nu, level=lp.lambda_ - 1e-7)
        outside += lp.lambda_ > 1
        inside += lp.lambda_ <= 1
        # the polar form: every H' mu lies in {w : V w <= 1}
        V = polytope_vertices(P)
        assert np.all(V @ (P.H.T @ dual.mu) <= 1 + 1e-9)
    assert outside > 20 and inside > 20


def test_certificate_catches_corner_cut(design, model):
    # slow points xi_0 and xi_1 of sensor 0 on opposite sides of its obstacle
    Th, Ph = mapped_point_matrices(design, model.N)
    Ob = design.obstacles[0]
    e = np.array([1.0, 0.0])
    s = float(Ob.support(e[None, :])[0])
    # outside along -x and +x: the segment between them runs through the origin (inside)
    pa = np.array([-1.2 * s, 0.0])
    pb = np.array([1.2 * s, 0.0])
    x0 = np.linalg.solve(Th[0], pa)
    x1 = model.step(x0, np.zeros(2))
    u1 = np.linalg.solve(Ph[0], pb - Th[0] @ x1)
    U = np.array([np.zeros(2), u1])
    XI = mapped_points(design, model, model.simulate(x0, U)[:-1], U)
    np.testing.assert_allclose(XI[:, 0], [pa, pb], atol=1e-9)
    cert = certify_run(design, model, x0, U)
    c = cert[1]
    assert c.endpoint_margin[0] > 0 and cert[0].endpoint_margin[0] > 0
    assert c.lp_lambda[0] < 1 and c.dense_margin[0] < 0
    assert not c.certified


def test_pointwise_and_dual_runs(design):
    pw = run_governor("pointwise", 30, design)
    du = run_governor("dual", 30, design)
    for run in (pw, du):
        assert not run.stopped and len(run.records) == 30
        assert all(r.status == "optimal" for r in run.records)
        # slow samples are outside the exact obstacles
        assert all(min(r.certificate.endpoint_margin) > 0 for r in run.records)
        assert run.xbar.shape == (61, 2) and run.ubar.shape == (60, 2)
        np.testing.assert_allclose(run.xbar[::2], run.X, atol=1e-9)
        # each record holds its step's N fast states x, A x + B u, ... and the held input
        for r in run.records[:3]:
            fast = [r.x]
            for _ in range(ex.N_SLOW - 1):
                fast.append(ex.A @ fast[-1] + ex.B @ r.u)
            np.testing.assert_allclose(r.x_fast, np.array(fast), atol=1e-12)
            np.testing.assert_array_equal(r.u_fast, np.tile(r.u, (ex.N_SLOW, 1)))
    # pointwise cuts corners in this stretch (obstacle crossing near step 24-26), dual does not
    assert sum(r.certificate.corner_cut for r in pw.records) >= 1
    assert all(min(r.certificate.lp_lambda) > 1 for r in du.records[1:])
    # the governor's own segments: LP (25) on the 32-gons >= 1 + margin
    gov = Governor(design)
    xi = mapped_points(design, gov.model, du.X[:-1], du.U)
    for k in range(1, 30):
        for i, P in enumerate(gov.obstacles):
            assert segment_lp(P, xi[k - 1, i], xi[k, i]).lambda_ >= 1 + gov.config.margin - 1e-6


def test_dual_forms_agree(design):
    gov_p = Governor(design, GovernorConfig(dual_form="polar"))
    gov_m = Governor(design, GovernorConfig(dual_form="mu"))
    R, Ur = circle_slow_reference(gov_p.model, T=10)
    a = gov_p.solve_dual(R[0], R[1:4], Ur[0:3])
    b = gov_m.solve_dual(R[0], R[1:4], Ur[0:3])
    assert a.status == "optimal" and b.status == "optimal"
    assert a.cost == pytest.approx(b.cost, rel=1e-4, abs=1e-6)


def test_infeasible_step_and_fallback(design, monkeypatch):
    tight = run_governor("pointwise", 5, design, GovernorConfig(x_bound=5.0), certify=False)
    assert tight.stopped and tight.records[-1].status == "infeasible"
    assert tight.records[-1].u is None and tight.U.shape == (0, 2)
    plan = np.arange(6.0).reshape(3, 2)
    np.testing.assert_allclose(fallback_step(plan, 0), plan[1])
    with pytest.raises(ValueError, match="no planned input left"):
        fallback_step(plan, 2)
    # a solver failure mid-run applies the shifted plan, then stops when it runs out
    original = Governor.solve
    calls = {"n": 0}

    def failing(self, method, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] >= 3:
            return Plan("infeasible", None, None, float("nan"), 0.0, "test", "forced")
        return original(self, method, *args, **kwargs)

    monkeypatch.setattr(Governor, "solve", failing)
    run = run_governor("pointwise", 8, design)
    st = [r.status for r in run.records]
    assert st == ["optimal", "optimal", "fallback_shifted", "fallback_shifted", "infeasible"]
    assert run.stopped and run.U.shape == (4, 2)
    assert all(r.certified for r in run.records[:4])


def test_bad_input(design, model):
    with pytest.raises(ValueError, match="method"):
        run_governor("bogus", 3, design)
    with pytest.raises(ValueError, match="n_steps"):
        run_governor("dual", 0, design)
    with pytest.raises(ObstacleOriginError):
        require_origin_inside(np.eye(2), [1.0, -0.5])
    with pytest.raises(ValueError):
        GovernorConfig(margin=-1.0)
    with pytest.raises(ValueError):
        GovernorConfig(nlp_solver="cplex")
    with pytest.raises(ValueError):
        slow_model(ex.A, ex.B, 0)
    gov = Governor(design)
    with pytest.raises(ValueError, match="expected x0"):
        gov.solve_pointwise(np.zeros(2), np.zeros((2, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError):
        model.fast_samples(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError):
        Polytope(np.eye(2), np.ones(2)).inflated(-1.0)
    with pytest.raises(ValueError, match="inflate must be one number >= 0 or 3 of them"):
        governor_obstacles(design, inflate=[0.1, 0.2])


@pytest.fixture(scope="module")
def near_obstacle_step(design):
    """State, references, previous point and warm start of step 24 of a dual run (the first
    obstacle crossing of the circle), where the segment constraints are active."""
    du = run_governor("dual", 25, design, certify=False)
    gov = Governor(design)
    k = 24
    R, Ur = circle_slow_reference(gov.model, T=k + 4)
    last = du.records[k - 1]
    assert last.status == "optimal"
    warm = np.vstack([du.U[k - 1:k], du.U[k - 1:k], du.U[k - 1:k]])
    xi_prev = mapped_points(design, gov.model, du.X[k - 1], du.U[k - 1])
    return gov, (du.X[k], R[k + 1:k + 4], Ur[k:k + 3]), dict(U_warm=warm, xi_prev=xi_prev,
                                                           u_prev=du.U[k - 1])


def _segment_lambdas(design, gov, x0, U, xi_prev, exact):
    xi = mapped_points(design, gov.model, gov.model.simulate(x0, U)[:-1], U)
    polys = ([require_origin_inside(t.H, t.h) for t in design.obstacle_test] if exact
             else gov.obstacles)
    out = []
    for i, P in enumerate(polys):
        out.append(segment_lp(P, xi_prev[i], xi[0, i]).lambda_)
        out += [segment_lp(P, xi[k, i], xi[k + 1, i]).lambda_ for k in range(gov.config.Np - 1)]
    return np.array(out)


def test_mpcc_methods_match_dual_near_obstacle(design, near_obstacle_step):
    gov, (x0, r_x, r_u), kw = near_obstacle_step
    dual = gov.solve("dual", x0, r_x, r_u, **kw)
    assert dual.status == "optimal"
    lam_dual = _segment_lambdas(design, gov, x0, dual.U, kw["xi_prev"], exact=False)
    assert lam_dual.min() == pytest.approx(1 + gov.config.margin, abs=1e-6)  # active
    for method in ("mpcc_scholtes", "mpcc_snopt"):
        plan = gov.solve(method, x0, r_x, r_u, **kw)
        assert plan.status == "optimal", plan.detail
        # the exact LP (25) certifies every segment (lambda* > 1), the polygons' one the margin
        assert _segment_lambdas(design, gov, x0, plan.U, kw["xi_prev"], exact=True).min() > 1
        lam = _segment_lambdas(design, gov, x0, plan.U, kw["xi_prev"], exact=False)
        assert lam.min() >= 1 + gov.config.margin - gov.config.mpcc_tol
        # same feasible set in u as the dual (same polygons and margin), so no MPCC plan is
        # better than the dual's local optimum; Scholtes' continuation reaches it, while SNOPT on
        # the exact complementarity stops at a worse stationary point from this start (about 5.1
        # against 0.92): a local answer, still certified
        assert plan.cost >= dual.cost - 1e-4
        if method == "mpcc_scholtes":
            assert plan.cost == pytest.approx(dual.cost, rel=1e-3)


def test_mpcc_failure_falls_back(design, near_obstacle_step, monkeypatch):
    gov, (x0, r_x, r_u), kw = near_obstacle_step

    def fail(*args, **kwargs):
        raise MPCCSolveError("scholtes", 0, "forced", 1e-4, "test")

    monkeypatch.setattr(mpcc_route, "solve_scholtes", fail)
    monkeypatch.setattr(mpcc_route, "solve_snopt_lcc", fail)
    for method in ("mpcc_scholtes", "mpcc_snopt"):
        plan = gov.solve(method, x0, r_x, r_u, **kw)
        assert plan.status == "segment_qp" and plan.solver == "clarabel"
        assert "forced" in plan.detail
        lam = _segment_lambdas(design, gov, x0, plan.U, kw["xi_prev"], exact=False)
        assert lam.min() >= 1 + gov.config.margin - 1e-6
    # an accepted MPCC point that the LP (25) check rejects is not used either
    orig = mpcc_route.segments_clear
    monkeypatch.setattr(mpcc_route, "segments_clear", lambda *a: 1.0)
    monkeypatch.setattr(mpcc_route, "solve_snopt_lcc", solve_snopt_lcc)
    plan = gov.solve("mpcc_snopt", x0, r_x, r_u, **kw)
    assert plan.status == "segment_qp" and "LP (25) check" in plan.detail
    monkeypatch.setattr(mpcc_route, "segments_clear", orig)
    # no segment QP either: 'infeasible', and run_governor applies the shifted plan
    monkeypatch.setattr(pointwise, "facet_qp", lambda *a: (
        Plan("infeasible", None, None, float("nan"), 0.0, "clarabel", "forced QP"), []))
    plan = gov.solve("mpcc_scholtes", x0, r_x, r_u, **kw)
    assert plan.status == "infeasible" and plan.U is None and "forced QP" in plan.detail
    with pytest.raises(ValueError, match="solver"):
        gov.solve_mpcc(x0, r_x, r_u, solver="knitro")


def test_step_problem_shares_the_governors_model_cost_and_segments(design):
    gov = Governor(design)
    R, Ur = circle_slow_reference(gov.model, T=10)
    U = Ur[1:4] + 0.1
    xi_prev = mapped_points(design, gov.model, R[0], Ur[0])
    step = step_problem(gov, R[1], R[2:5], Ur[1:4], xi_prev, Ur[0])
    assert constrained_segments(3, True) == [(-1, 0), (0, 1), (1, 2)]
    assert constrained_segments(3, False) == [(0, 1), (1, 2)]
    assert constrained_segments(1, False) == [(0, 0)]
    assert step.segments() == constrained_segments(3, True)
    X = gov.model.simulate(R[1], U)
    np.testing.assert_array_equal(step.states(U), X)
    np.testing.assert_array_equal(step.mapped(U), mapped_points(design, gov.model, X[:-1], U))
    np.testing.assert_array_equal(step.point(-1, 2, step.mapped(U)), xi_prev[2])
    by_hand = np.sum((X[1:] - R[2:5]) ** 2) + np.sum((U - Ur[1:4]) ** 2)
    assert step.cost(U) == pytest.approx(by_hand, rel=1e-14)
    assert gov.cost(R[1], U, R[2:5], Ur[1:4]) == step.cost(U)
    assert tracking_cost(gov.model, R[1], U, R[2:5], Ur[1:4], 2.0, 0.0) == pytest.approx(
        2 * np.sum((X[1:] - R[2:5]) ** 2), rel=1e-14)
    assert step.level == 1 + gov.config.margin and step.obstacles == gov.obstacles
    with pytest.raises(ValueError, match="expected x0"):
        step_problem(gov, R[1], R[2:4], Ur[1:3])


def test_study_rows_on_small_artifacts(design, model):
    chk = study.slow_model_check(design, model)
    assert chk["slow_gap"] < 1e-9 and chk["window_error"] < 1e-10
    summary = {"steps": 2, "certified_steps": 1, "corner_cuts": 1, "failures": 0,
               "total_cost": 3.5}
    runs = {"settings": {"rate_bound": 0.5, "mpcc_steps": 2},
            "runs": {k: {"summary": summary, "records": [{"cost": 1.0, "polished": k == "dual"},
                                                         {"cost": 2.0, "polished": True}]}
                     for k in study.RUN_LABELS}}
    runs["runs"]["mpcc_scholtes"]["summary"] = {**summary, "statuses": {"optimal": 2}}
    timing = {k: {"per_step": [0.001, 0.003]} for k in study.RUN_LABELS}
    timing["mpcc_scholtes"] = {"per_step": [0.02, 0.02]}
    steps = [{"certified": True, "corner_cut": False, "status": "optimal", "cost": 1.5},
             {"certified": False, "corner_cut": True, "status": "time_limit", "cost": 2.0}]
    base = {k: {"steps": steps} for k in study.BASELINE_LABELS}
    base_t = {k: [{"solve_time": 0.01}, {"solve_time": 0.03}] for k in study.BASELINE_LABELS}
    rows = study.method_rows(runs, timing, base, base_t)
    assert len(rows) == 11 and rows[6]["method"].endswith("≤ 0.5")
    assert rows[0]["solve time median / p95 / max"] == "2.0 / 2.9 / 3 ms"
    assert (rows[-1]["certified"], rows[-1]["corner cuts"], rows[-1]["failures"],
            rows[-1]["total cost"]) == (1, 1, 1, 3.5)
    mc = study.mpcc_comparison(runs, timing)
    assert mc["speed"]["mpcc_scholtes"] == pytest.approx(10.0)
    assert (mc["cost_dual"], mc["polished"]) == (3.0, 1)
    spot = {"spot": [{"nlp_over_scip": 1.1, "milp_over_scip": 1.2, "milp_dual_over_scip": 1.0}]}
    gaps = study.spot_gaps(spot)
    assert gaps["nlp"] == pytest.approx([0.1]) and gaps["seeded"] == [0.0]
    base = {"exact_spot": [{"step": 3, "run_cost": 2.2, "scip": {"cost": 2.0, "status": "optimal",
                                                             "gap": 0.0},
                            "run_over_scip": 1.1}]}
    row = study.exact_spot_rows(base, {"exact_spot": [{"scip": {"solve_time": 4.0}}]})[0]
    assert (row["run / SCIP"], row["SCIP time"]) == ("1.10000", "4.0 s")
    bench = {"period_s": 0.2, "runs": {"budget": {
        "median_s": 0.05, "p99_s": 0.15, "max_s": 0.19, "within_period": 199, "steps": 200,
        "statuses": {"optimal": 197, "fallback_shifted": 3}, "certified_steps": 200,
        "total_cost": 75.0, "slowest": [{"step": 7, "time_s": 0.19,
                                         "phases": {"ipopt solve": 0.15, "NLP build": 0.02}}]}}}
    row = study.realtime_rows(bench)[0]
    assert (row["≤ 0.2 s"], row["fallbacks"], row["worst ms"]) == ("199/200", 3, 190.0)
    assert (row["median ms"], row["p99 ms"]) == (50.0, 150.0)
    slow = study.slowest_rows(bench, "budget")[0]
    assert slow == {"step": 7, "total ms": 190.0, "ipopt solve ms": 150.0, "NLP build ms": 20.0}
    meth = {"steps": 4, "solved": 3, "median_s": 0.01, "max_s": 0.03, "build_median_s": None,
            "median_ratio_to_exact": 0.5}
    bench["same_steps"] = {"methods": dict.fromkeys(study.SAME_LABELS, meth)}
    same = study.same_step_rows(bench)
    assert [r["method"] for r in same] == list(study.SAME_LABELS.values())
    assert (same[0]["solved"], same[0]["worst ms"], same[0]["build ms (median)"]) == \
        ("3/4", 30.0, None)
    counts = {"solves": 4, "correct": 2, "better than published": 0, "local": 1,
              "non-stationary success": 0, "failed": 1}
    tb = {"summary": dict.fromkeys(study.MPCC_ROUTES, counts)}
    tim = {"per_route": dict.fromkeys(study.MPCC_ROUTES, {"median": 0.0125, "max": 0.5})}
    rows = study.mpcc_testbed_rows(tb, tim)
    assert len(rows) == len(study.MPCC_ROUTES) and rows[0]["median / max time"] == "12.5 / 500 ms"
    assert (rows[-1]["correct"], rows[-1]["failed"]) == (2, 1)
    loop = {"summary": {"dual": {"violating_instants": 4, "trials": 10, "false_alarms": 0,
                                 "missed_where_separated": 0, "missed_where_not_separated": 3,
                                 "max_delay_separated": 1}}}
    row = study.fdi_loop_rows(loop)[0]
    assert row["missed (where (17) holds / fails)"] == "0 / 3" and row["trials"] == 10


def test_segments_clear_is_the_smallest_gauge_over_the_plans_segments(design):
    """mpcc_route.segments_clear: the smallest lambda* (25) over every constrained segment and
    polygon, against a dense sampling of the gauge on each segment (near the first obstacle
    crossing of the circle, where the reference's own plan cuts into an obstacle)."""
    gov = Governor(design)
    R, Ur = circle_slow_reference(gov.model, T=30)
    k = 23
    xi_prev = mapped_points(design, gov.model, R[k - 1], Ur[k - 1])
    step = step_problem(gov, R[k], R[k + 1:k + 4], Ur[k:k + 3], xi_prev, Ur[k - 1])
    Us = Ur[k:k + 3]
    xi = step.mapped(Us)
    alpha = np.linspace(0.0, 1.0, 4001)[:, None]
    dense = min(P.gauge(alpha * step.point(a, i, xi) + (1 - alpha) * xi[b, i]).min()
                for a, b in step.segments() for i, P in enumerate(step.obstacles))
    got = mpcc_route.segments_clear(step, Us, step.segments())
    assert got <= dense + 1e-9 and got >= dense - 5e-3
    assert got < 1 + gov.config.margin


def test_solve_dispatches_on_the_methods_value(design, monkeypatch):
    """Governor.solve routes by the method's value (a string built at run time too) and passes
    the solver name to solve_mpcc; an unknown method is a ValueError."""
    gov = Governor(design)
    for name in ("solve_pointwise", "solve_dual"):
        monkeypatch.setattr(gov, name, lambda *a, _n=name, **k: (_n, a, k))
    monkeypatch.setattr(gov, "solve_mpcc", lambda *a, solver, **k: ("solve_mpcc", solver, a, k))

    def route(method, *args, **kwargs):
        try:
            return gov.solve("".join(list(method)), *args, **kwargs)   # a new str object
        except ValueError as err:
            return ("refused", str(err).split(";")[0])

    assert route("pointwise", 1, u=2) == ("solve_pointwise", (1,), {"u": 2})
    assert route("dual", 3) == ("solve_dual", (3,), {})
    assert route("mpcc_scholtes", 4) == ("solve_mpcc", "scholtes", (4,), {})
    assert route("mpcc_snopt", 5) == ("solve_mpcc", "snopt", (5,), {})
    assert route("mpcc", 6)[0] == "refused"
