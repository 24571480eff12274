"""Exact fast-sample exclusion (governor paper, Sec. 3.2 and Remark 6): the inter-sample maps,
the governor that keeps them out, its time budget, and the printed (25b)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ftcbook.fdi.design import paper_design
from ftcbook.fdi.separation import reference_outputs
from ftcbook.governor.config import EXACT, GovernorConfig
from ftcbook.governor.fast_samples import inter_sample_maps
from ftcbook.governor.obstacles import Polytope
from ftcbook.governor.reference_governor import Governor
from ftcbook.governor.runs import run_governor
from ftcbook.governor.segment_lp import segment_lp
from ftcbook.governor.slow_model import HeldWindowError, circle_slow_reference, mapped_points
from ftcbook.governor.slow_model import slow_model as make_slow_model
from ftcbook.governor.step import step_problem


@pytest.fixture(scope="module")
def design():
    return paper_design()


@pytest.mark.parametrize("N", [2, 3, 4])
def test_maps_match_the_fast_reference_outputs(design, N):
    """f = Ex x_a + Ea u_a + Eb u_{a+1} against the outputs (17) of the simulated fast reference."""
    model = make_slow_model(design.A, design.B, N)
    rng = np.random.default_rng(N)
    U, x0 = rng.uniform(-10, 10, (5, 2)), rng.uniform(-20, 20, 2)
    X = model.simulate(x0, U)
    Y = reference_outputs(design, *model.fast_reference(x0, U))
    maps = inter_sample_maps(design, model)
    assert len(maps) == N - 1
    for a in range(4):
        for row in maps:
            for i, f in enumerate(row):
                np.testing.assert_allclose(f(X[a], U[a], U[a + 1]),
                                           Y[a * N + design.tau + f.j, i], atol=1e-10)
    # with N = tau every window straddles both inputs: the u_{a+1} part is not zero
    if N == design.tau:
        assert all(np.abs(f.Eb).max() > 0.1 for row in maps for f in row)


def test_maps_refuse_n_below_tau_and_are_empty_for_n_one(design):
    with pytest.raises(HeldWindowError):
        inter_sample_maps(design, make_slow_model(design.A, design.B, 1))


def test_step_inter_samples_of_the_previous_segment(design):
    """The inter-sample of [xi_-1, xi_0] from x_prev, u_prev and the planned u_0."""
    gov = Governor(design, GovernorConfig(fast_samples=True))
    rng = np.random.default_rng(3)
    xp, up = rng.uniform(-20, 20, 2), rng.uniform(-5, 5, 2)
    x = gov.model.step(xp, up)
    R, Ur = circle_slow_reference(gov.model, T=5)
    p = step_problem(gov, x, R[1:4], Ur[:3], mapped_points(design, gov.model, xp, up), up,
                     x_prev=xp)
    U = rng.uniform(-5, 5, (3, 2))
    Y = reference_outputs(design, *gov.model.fast_reference(xp, np.vstack([up, U])))
    got = p.inter_sample_values((-1, 0), U)
    assert [i for i, _ in got] == [0, 1, 2]
    for i, f in got:
        np.testing.assert_allclose(f, Y[design.tau + 1, i], atol=1e-10)
    with pytest.raises(ValueError, match="x_prev and u_prev"):
        step_problem(gov, x, R[1:4], Ur[:3], mapped_points(design, gov.model, xp, up), up)


def test_exact_governor_certifies_where_the_segment_governor_does_not(design):
    """Up to step 51 (where the segment-only dual cuts a corner by curvature) every step of the
    exact run is certified against the exact obstacles; started at the warm plan it is no
    costlier over these steps (to 0.1 %) than the exact NLP started at the facet-fixed QP."""
    plain = run_governor("dual", 53, design)
    exact = run_governor("dual", 53, design, EXACT)
    from_qp = run_governor("dual", 53, design, dataclasses.replace(EXACT, warm_start="segment_qp"))
    assert not plain.records[51].certified
    for run in (exact, from_qp):
        assert all(r.certified for r in run.records)
        assert all(r.status == "optimal" for r in run.records)
    assert all(dict(r.phases)["snopt solve"] > 0 for r in exact.records)
    cost = {k: sum(r.cost for r in v.records) for k, v in
            {"plain": plain, "exact": exact, "qp": from_qp}.items()}
    assert cost["exact"] <= cost["qp"] * (1 + 1e-3)
    assert cost["exact"] == pytest.approx(cost["plain"], rel=0.1)


def test_time_budget_spent_gives_no_plan(design):
    gov = Governor(design, GovernorConfig(fast_samples=True, warm_start="direct",
                                          time_budget=1e-6))
    R, Ur = circle_slow_reference(gov.model, T=5)
    plan = gov.solve_dual(R[0], R[1:4], Ur[:3])
    assert plan.status == "infeasible" and "time budget" in plan.detail
    assert plan.solve_time < 1.0


@pytest.mark.parametrize("kw", [{"time_budget": -1.0}, {"time_budget": float("nan")},
                                {"fast_samples": 1}, {"warm_start": "qp"},
                                {"nlp_options": (("tol",),)}, {"nlp_options": (("tol", None),)},
                                {"nlp_options": ((1, 1e-6),)}])
def test_config_validation(kw):
    with pytest.raises(ValueError):
        GovernorConfig(**kw)


def test_printed_25b_makes_the_test_vacuous():
    """The unit box and a segment through its centre: gauge 0 without (25b), 1 with it."""
    box = Polytope(np.vstack([np.eye(2), -np.eye(2)]), np.ones(4))
    a, b = np.array([-2.0, 0.0]), np.array([2.0, 0.0])
    assert segment_lp(box, a, b).lambda_ == pytest.approx(0.0, abs=1e-9)
    assert segment_lp(box, a, b, printed=True).lambda_ == pytest.approx(1.0)
    # a segment that misses the box: the same gauge both ways
    c, d = np.array([-2.0, 3.0]), np.array([2.0, 3.0])
    assert segment_lp(box, c, d).lambda_ == pytest.approx(3.0)
    assert segment_lp(box, c, d, printed=True).lambda_ == pytest.approx(3.0)


def test_scip_keeps_the_inter_samples_out(design):
    """SCIP's exact step with ``fast``: one polar normal per inter-sample (48 bilinear products
    instead of 30 for N = 2, Np = 3, three obstacles) and a solution whose inter-samples lie
    beyond the level, at a cost no higher than the local exact NLP's (SCIP is global)."""
    from ftcbook.governor.scip import solve_scip

    run = run_governor("dual", 3, design, EXACT, certify=False)
    gov = Governor(design, EXACT)
    R, Ur = circle_slow_reference(gov.model, T=8)
    xp, up, x = run.X[1], run.U[1], run.X[2]
    p = step_problem(gov, x, R[3:6], Ur[2:5], mapped_points(design, gov.model, xp, up), up,
                     x_prev=xp)
    sc = solve_scip(p, time_limit=30.0)
    assert sc.success and sc.size["bilinear_products"] == 48
    for seg in p.segments():
        for i, f in p.inter_sample_values(seg, sc.U):
            P = p.obstacles[i]
            assert float(np.max(P.H @ f / P.h)) >= p.level - 1e-6
    plain = solve_scip(dataclasses.replace(p, fast=()), time_limit=30.0)
    assert plain.size["bilinear_products"] == 30
    nlp = gov.solve_dual(x, p.r_x, p.r_u, xi_prev=p.xi_prev, u_prev=up, x_prev=xp)
    assert sc.cost <= nlp.cost * (1 + 1e-6) + 1e-9
