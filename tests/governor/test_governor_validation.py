"""Bad input to the governor's public entry points is refused with a clear error (issue 15).

Each probe replaces one argument of a good call by a bad value
(:func:`ftcbook.book.probes.bad_calls`) and must raise ``ValueError``/``TypeError`` from the
library or a named ``ftcbook`` error, before any solver sees the data.
"""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.book.checks import SolverExit
from ftcbook.book.probes import bad_calls, validation_tests
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.governor import (
    baseline_runs,
    certificate,
    curvature,
    dual,
    milp,
    milp_dual,
    mpcc_route,
    obstacles,
    pointwise,
    program,
    runs,
    scip,
    segment_lp,
    slow_model,
    step,
)
from ftcbook.governor.config import GovernorConfig, segment_qp_fallback, solved_plan
from ftcbook.governor.milp import PWLCost
from ftcbook.governor.reference_governor import Governor

DESIGN = paper_design()
MODEL = slow_model.slow_model(ex.A, ex.B, ex.N_SLOW)
GOV = Governor(DESIGN)
X0 = np.array([25.0, 0.0])
RX, RU = slow_model.circle_slow_reference(MODEL, 25.0, 200, 3)
RX, RU = RX[1:], RU
SQUARE = obstacles.require_origin_inside(np.vstack([np.eye(2), -np.eye(2)]), np.ones(4))
A_, B_ = np.array([2.0, 0.5]), np.array([3.0, -0.5])
PROB = step.step_problem(GOV, X0, RX, RU, u_prev=RU[0])
XI = PROB.mapped(RU)
SEGS = PROB.segments()
PLAN = GOV.solve("pointwise", X0, RX, RU)
LP = segment_lp.segment_dual_lp(SQUARE, A_, B_)
KKT, _, KKT_INIT = mpcc_route.kkt_program(PROB, RU, SEGS)
STEP_FIELDS = {name: getattr(PROB, name) for name in (
    "model", "theta", "phi", "obstacles", "x0", "r_x", "r_u", "xi_prev", "u_prev", "u_bound",
    "x_bound", "Q", "R", "margin")}


def pointwise_solve(k, x, r_x, r_u, warm, xi_prev, u_prev, x_prev):
    """A ``solve`` for :func:`runs.receding_horizon`: the point-wise plan."""
    plan = GOV.solve("pointwise", x, r_x, r_u, warm, xi_prev, u_prev)
    return plan, plan


CONFIG = {name: getattr(GovernorConfig(), name) for name in (
    "N", "Np", "u_bound", "x_bound", "Q", "R", "margin", "n_directions", "facet_iterations",
    "nlp_solver", "dual_form", "mpcc_sigma0", "mpcc_shrink", "mpcc_sigma_min", "mpcc_tol")}
CASES = [
    (GovernorConfig, {**CONFIG, "du_bound": 5.0, "inflate": 0.1},
     {"N": "count", "Np": "count", "u_bound": "positive", "x_bound": "positive",
      "Q": "positive", "R": "nonnegative", "margin": "nonnegative", "n_directions": "count",
      "facet_iterations": "count", "nlp_solver": "name", "dual_form": "name",
      "mpcc_sigma0": "positive", "mpcc_shrink": "positive", "mpcc_sigma_min": "positive",
      "mpcc_tol": "positive", "du_bound": "positive", "inflate": "real"}),
    (slow_model.slow_model, {"A": ex.A, "B": ex.B, "N": 2},
     {"A": "array", "B": "values", "N": "count"}),
    (MODEL.fast_samples, {"x": X0, "u": np.zeros(2)}, {"x": "array", "u": "array"}),
    (MODEL.simulate, {"x0": X0, "U": RU}, {"x0": "array", "U": "array-empty"}),
    (MODEL.fast_reference, {"x0": X0, "U": RU}, {"x0": "array", "U": "array-empty"}),
    (slow_model.circle_slow_reference,
     {"model": MODEL, "radius": 25.0, "steps_per_turn": 200, "T": 3, "phase": 0.0},
     {"radius": "positive", "steps_per_turn": "positive", "T": "count", "phase": "real"}),
    (slow_model.mapped_point_matrices, {"design": DESIGN, "N": 2}, {"N": "count"}),
    (slow_model.held_window_error, {"design": DESIGN, "model": MODEL, "x0": X0, "U": RU},
     {"x0": "array", "U": "array"}),
    (step.tracking_cost, {"model": MODEL, "x0": X0, "U": RU, "r_x": RX, "r_u": RU, "Q": 1.0,
                          "R": 1.0},
     {"x0": "array", "U": "array", "r_x": "array", "r_u": "array", "Q": "positive",
      "R": "nonnegative"}),
    (step.step_problem, {"governor": GOV, "x0": X0, "r_x": RX, "r_u": RU, "u_prev": RU[0]},
     {"x0": "array", "r_x": "array", "r_u": "array", "u_prev": "array"}),
    (GOV.solve, {"method": "pointwise", "x0": X0, "r_x": RX, "r_u": RU},
     {"method": "name", "x0": "array", "r_x": "array", "r_u": "array"}),
    (curvature.point_segment_distance, {"P": np.zeros(2), "a": A_, "b": B_},
     {"P": "array", "a": "array", "b": "array"}),
    (curvature.curvature_bound, {"design": DESIGN, "model": MODEL, "u_bound": 10.0,
                                 "x_bound": 50.0, "du_bound": None},
     {"u_bound": "positive", "x_bound": "positive"}),
    (obstacles.require_origin_inside, {"H": SQUARE.H, "h": SQUARE.h},
     {"H": "values", "h": "array"}),
    (obstacles.governor_obstacles, {"design": DESIGN, "n_directions": 32, "inflate": 0.0},
     {"n_directions": "count", "inflate": "real"}),
    (segment_lp.segment_lp, {"P": SQUARE, "a": A_, "b": B_}, {"a": "array", "b": "array"}),
    (segment_lp.segment_dual_lp, {"P": SQUARE, "a": A_, "b": B_}, {"a": "array", "b": "array"}),
    (segment_lp.min_gauge_on_segment, {"P": SQUARE, "a": A_, "b": B_},
     {"a": "array", "b": "array"}),
    (runs.fallback_step, {"last_plan": np.zeros((3, 2)), "age": 0},
     {"last_plan": "values", "age": "index"}),
    (runs.run_governor, {"method": "pointwise", "n_steps": 1, "design": DESIGN,
                         "steps_per_turn": 200, "radius": 25.0, "certify": False},
     {"method": "name", "n_steps": "count", "steps_per_turn": "positive", "radius": "positive"}),
    (PWLCost, {"e_min": 1e-3, "ratio": 1.25}, {"e_min": "positive", "ratio": "positive"}),
    (step.constrained_segments, {"Np": 3, "has_prev": True}, {"Np": "count"}),
    (step.StepProblem, {**STEP_FIELDS, "du_bound": 5.0},
     {"x0": "array", "r_x": "array", "r_u": "array", "u_prev": "array", "u_bound": "positive",
      "x_bound": "positive", "Q": "positive", "R": "nonnegative", "margin": "nonnegative",
      "du_bound": "positive"}),
    (PROB.states, {"U": RU}, {"U": "array"}),
    (PROB.mapped, {"U": RU}, {"U": "array"}),
    (PROB.cost, {"U": RU}, {"U": "array"}),
    (PROB.segment_gauges, {"U": RU}, {"U": "array"}),
    (PROB.bounds_violation, {"U": RU}, {"U": "array"}),
    (PROB.point, {"k": 1, "i": 0, "xi": XI}, {"k": "index-negative", "i": "index"}),
    (PWLCost().points, {"e_max": 10.0}, {"e_max": "positive"}),
    (PWLCost().envelope, {"e": np.array([0.5, 2.0]), "e_max": 10.0},
     {"e": "values-empty", "e_max": "positive"}),
    (milp.Rows, {"nv": 4}, {"nv": "count"}),
    (milp.milp_layout(PROB).ux, {"ell": 1}, {"ell": "index"}),
    # time_limit = inf is HiGHS's "no limit"
    (milp.solve_milp, {"problem": PROB, "time_limit": 10.0, "mip_rel_gap": 1e-6},
     {"time_limit": "positive-inf", "mip_rel_gap": "nonnegative"}),
    (milp.facet_choice_ok, {"problem": PROB, "U": RU, "tol": 1e-7},
     {"U": "array", "tol": "nonnegative"}),
    (milp_dual.solve_milp_dual, {"problem": PROB, "governor": GOV, "time_limit": 10.0},
     {"time_limit": "positive-inf"}),
    (scip.solve_scip, {"problem": PROB, "time_limit": 10.0, "gap": 1e-6, "U_start": RU},
     {"time_limit": "positive", "gap": "nonnegative", "U_start": "array"}),
    (scip.point_bounds, {"problem": PROB, "ell": 1, "i": 0}, {"ell": "index", "i": "index"}),
    (certificate.certify_run, {"design": DESIGN, "model": MODEL, "x0": X0, "U": RU,
                               "n_dense": 20},
     {"x0": "array", "U": "array-empty", "n_dense": "count"}),
    (baseline_runs.solve_step, {"method": "milp", "problem": PROB, "governor": GOV},
     {"method": "name"}),
    (baseline_runs.run_baseline, {"method": "milp", "n_steps": 1, "design": DESIGN,
                                  "steps_per_turn": 200, "radius": 25.0, "certify": False},
     {"method": "name", "n_steps": "count", "steps_per_turn": "positive", "radius": "positive"}),
    (obstacles.Polytope, {"H": SQUARE.H, "h": SQUARE.h}, {"H": "values", "h": "array"}),
    (SQUARE.gauge, {"points": A_}, {"points": "array"}),
    (SQUARE.inflated, {"delta": 0.1}, {"delta": "nonnegative"}),
    (segment_lp.dual_certificate_holds, {"P": SQUARE, "a": A_, "b": B_, "mu": LP.mu,
                                         "nu": LP.nu, "level": 1.0, "tol": 1e-9},
     {"a": "array", "b": "array", "mu": "array", "nu": "real", "level": "real",
      "tol": "nonnegative"}),
    (pointwise.pointwise_plan, {"step": PROB, "config": GOV.config, "U_warm": RU},
     {"U_warm": "array"}),
    (pointwise.segment_qp, {"step": PROB, "config": GOV.config, "U_warm": RU},
     {"U_warm": "array"}),
    (pointwise.facet_qp, {"step": PROB, "config": GOV.config, "U_warm": RU,
                          "pairs": pointwise.point_pairs(PROB)}, {"U_warm": "array"}),
    (pointwise.facet_choice, {"step": PROB, "xi_w": XI, "pairs": pointwise.point_pairs(PROB)},
     {"xi_w": "array"}),
    (dual.dual_plan, {"step": PROB, "config": GOV.config, "vertices": GOV.vertices,
                      "U_warm": RU}, {"U_warm": "array"}),
    (mpcc_route.mpcc_plan, {"step": PROB, "config": GOV.config, "solver": "scholtes",
                            "U_warm": RU}, {"solver": "name", "U_warm": "array"}),
    (mpcc_route.segments_clear, {"step": PROB, "Us": RU, "segs": SEGS}, {"Us": "array"}),
    (mpcc_route.kkt_program, {"step": PROB, "start": RU, "segs": SEGS}, {"start": "array"}),
    (mpcc_route.run_mpcc, {"mp": KKT, "init": KKT_INIT, "solver": "scholtes",
                           "config": GOV.config}, {"init": "array", "solver": "name"}),
    (mpcc_route.mpcc_attempt, {"step": PROB, "config": GOV.config, "start": RU, "segs": SEGS,
                               "solver": "scholtes", "t0": 0.0},
     {"start": "array", "solver": "name", "t0": "real"}),
    (program.lifted_program, {"step": PROB, "start": RU}, {"start": "array"}),
    (program.warm_start, {"step": PROB, "U_warm": RU}, {"U_warm": "array"}),
    (runs.check_run, {"method": "pointwise", "methods": ("pointwise", "dual"), "n_steps": 1},
     {"method": "name", "n_steps": "count"}),
    (runs.receding_horizon, {"gov": GOV, "n_steps": 1, "solve": pointwise_solve,
                             "steps_per_turn": 200, "radius": 25.0, "x0": X0,
                             "progress": None},
     {"n_steps": "count", "steps_per_turn": "positive", "radius": "positive", "x0": "array"}),
    (solved_plan, {"step": PROB, "U": RU, "solve_time": 0.1, "solver": "s", "detail": "d",
                   "iterations": 1},
     {"U": "array", "solve_time": "nonnegative", "iterations": "index"}),
    (segment_qp_fallback, {"qp": PLAN, "solve_time": 0.1, "solver": "s", "why": "w"},
     {"solve_time": "nonnegative"}),
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]


GAPS: dict[str, str] = {}
"""Probes the library still fails (issue 15), as strict xfails: none are left."""



test_the_good_calls_work, test_bad_input_is_refused_clearly = validation_tests(CASES, PROBES, GAPS)


@pytest.mark.parametrize("name", ["R", "Q", "u_bound", "x_bound", "margin", "mpcc_tol"])
def test_nan_weights_and_bounds_are_refused(name):
    """Regression: R = nan gave an optimal certified step with a NaN cost, Q = nan an
    'infeasible' step, u_bound = nan a SystemExit from Drake."""
    with pytest.raises(ValueError, match=f"{name} must be"):
        GovernorConfig(**{name: float("nan")})


def test_a_drake_assertion_becomes_a_named_error():
    """Regression: Drake stopped the process through SystemExit on a NaN bound; the library
    turns it into :class:`SolverExit` (here the config check is bypassed on purpose)."""
    config = GovernorConfig()
    object.__setattr__(config, "u_bound", float("nan"))
    gov = Governor(DESIGN, config)
    problem = step.step_problem(GOV, X0, RX, RU)
    object.__setattr__(problem, "u_bound", float("nan"))
    from ftcbook.governor.pointwise import pointwise_plan

    with pytest.raises(SolverExit, match="Drake tried to stop the process"):
        pointwise_plan(problem, gov.config)


def test_zero_steps_per_turn_is_refused():
    """Regression (with fdi.references.circle_reference): no all-NaN circle."""
    with pytest.raises(ValueError, match="steps_per_turn must be a positive"):
        slow_model.circle_slow_reference(MODEL, 25.0, 0, 10)
