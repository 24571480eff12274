"""Bad input to the governor's public entry points is refused with a clear error (issue 15).

Each probe replaces one argument of a good call by a bad value
(:func:`ftcbook.book.probes.bad_calls`) and must raise ``ValueError``/``TypeError`` from the
library or a named ``ftcbook`` error, before any solver sees the data.
"""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.book.checks import SolverExit
from ftcbook.book.probes import bad_calls, probe
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.governor import curvature, obstacles, runs, segment_lp, slow_model, step
from ftcbook.governor.config import GovernorConfig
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
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]


@pytest.mark.parametrize(("fn", "good"), [(fn, good) for fn, good, _ in CASES],
                         ids=[fn.__qualname__ for fn, _, _ in CASES])
def test_the_good_calls_work(fn, good):
    """Each probe starts from a call that succeeds, so a refusal is due to the bad argument."""
    assert probe(lambda: fn(**good)) == "accepted"


@pytest.mark.parametrize(("label", "call"), PROBES, ids=[label for label, _ in PROBES])
def test_bad_input_is_refused_clearly(label, call):
    assert probe(call) == "clear"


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
