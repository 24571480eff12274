"""Bad input to the set-point re-planning chapter's entry points is refused clearly (issue 15).

Each probe replaces one argument of a good call by a bad value
(:func:`ftcbook.book.probes.bad_calls`) and must raise ``ValueError``/``TypeError`` from the
library or a named ``ftcbook`` error.
"""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.book.probes import bad_calls, validation_tests
from ftcbook.replanning import discrete_tsm as dt
from ftcbook.replanning import holonomic_robot as hr
from ftcbook.replanning import sweeps
from ftcbook.replanning.nlp import nlp_optimum
from ftcbook.replanning.problem import ReplanningProblem, case_study
from ftcbook.replanning.receding_horizon import receding_horizon

TSM = dt.DiscreteTSM()
ROBOT = hr.HolonomicRobot(n_samples=20)
N = 20
R = np.zeros((N + 1, 2))
PROBLEM = case_study()
E0 = np.array([[1.0, 0.5], [0.0, 0.0]])
D1, D2 = hr.input_uncertainty(300)
ELEMENTWISE = "values-nan-inf-empty"
TSM_ARGS = {name: getattr(TSM, name) for name in (
    "beta", "q", "p", "alpha1", "n1", "m1", "alpha2", "n2", "m2", "h")}
SMALL = ReplanningProblem(TSM, E0, D1[:40], D2[:40], period=10)   # four held offsets
DR0 = np.zeros((SMALL.n_slow, SMALL.axes))
OPT = nlp_optimum(SMALL).dr
RO = SMALL.rollout(DR0)
LAM2 = SMALL.costates(RO)[1]

CASES = [
    (dt.DiscreteTSM, TSM_ARGS, {"beta": "positive", "q": "count", "p": "count",
                                "alpha1": "positive", "n1": "count", "alpha2": "positive",
                                "h": "positive"}),
    # elementwise kernels of the control law propagate NaN as numpy does (their callers check)
    (TSM.manifold, {"e1": [0.1, 0.2], "e2": [0.0, 0.1]},
     {"e1": ELEMENTWISE, "e2": ELEMENTWISE}),
    (TSM.control, {"e1": [0.1, 0.2], "e2": [0.0, 0.1], "f": [0.0, 0.0], "g": 10.0},
     {"e1": ELEMENTWISE, "e2": ELEMENTWISE, "f": ELEMENTWISE, "g": "values"}),
    (dt.guarded_inverse_power, {"s": [0.1, -0.2], "a": 0.5, "tau": 0.1},
     {"s": ELEMENTWISE, "a": "positive", "tau": "positive"}),
    (dt.convergence_time_printed, {"e0": 1.0, "beta": 2.0, "gamma": 0.5},
     {"e0": "real", "beta": "positive", "gamma": "positive"}),
    (dt.time_to_reach, {"e0": 1.0, "beta": 2.0, "gamma": 0.5, "tol": 0.0},
     {"e0": "real", "beta": "positive", "gamma": "positive", "tol": "nonnegative"}),
    (hr.HolonomicRobot, {"h": 0.03, "n_samples": 300, "velocity_time_constant": 0.1},
     {"h": "positive", "n_samples": "count", "velocity_time_constant": "positive"}),
    (hr.input_uncertainty, {"n": 30, "size": 1.0, "seed": 0, "axes": 2},
     {"n": "index", "size": "nonnegative", "seed": "index", "axes": "count"}),
    (hr.simulate, {"robot": ROBOT, "tsm": TSM, "r_star": np.zeros((N + 2, 2)), "r": R,
                   "x0": np.ones((2, 2)), "d1": 0.0, "d2": 0.0},
     {"r_star": "array", "r": "array", "x0": "array", "d1": "values", "d2": "values"}),
    (ReplanningProblem, {"tsm": TSM, "e0": E0, "d1": D1, "d2": D2, "period": 10},
     {"e0": "array", "d1": "array", "d2": "array", "period": "count"}),
    (case_study, {"size": 1.0, "period": 10, "seed": 0},
     {"size": "nonnegative", "period": "count", "seed": "index"}),
    (SMALL.rollout, {"dr": DR0}, {"dr": "array"}),
    (SMALL.cost, {"dr": DR0}, {"dr": "array"}),
    (SMALL.cost_and_gradient, {"dr": DR0, "tau": 0.05}, {"dr": "array", "tau": "positive"}),
    (SMALL.gradient, {"dr": DR0, "tau": None}, {"dr": "array"}),
    (SMALL.costates, {"ro": RO, "tau": 0.05}, {"ro": "name", "tau": "positive"}),
    (SMALL.thesis_stationarity, {"ro": RO, "lam2": LAM2}, {"ro": "name", "lam2": "array"}),
    (nlp_optimum, {"problem": SMALL, "dr0": DR0, "max_iter": 3000, "tol": 1e-10,
                   "speed_limit": None},
     {"problem": "name", "dr0": "array", "max_iter": "count", "tol": "positive"}),
    (nlp_optimum, {"problem": SMALL, "speed_limit": 10.0}, {"speed_limit": "positive"}),
    (sweeps.sweep, {"problem": SMALL, "update": "gradient", "relaxation": 0.5, "tau": 0.05,
                    "tol": 1e-4, "max_iter": 500, "dr0": OPT},
     {"problem": "name", "update": "name", "relaxation": "positive", "tau": "positive",
      "tol": "positive", "max_iter": "count", "dr0": "array"}),
    (sweeps.sweep_quasi_newton, {"problem": SMALL, "dr0": OPT, "gtol": 1e-6, "max_iter": 500,
                                 "fix_first": OPT[0]},
     {"problem": "name", "dr0": "array", "gtol": "positive", "max_iter": "count",
      "fix_first": "array"}),
    (ROBOT.f, {"x2": [0.1, 0.2]}, {"x2": ELEMENTWISE}),
    (ROBOT.step, {"x1": np.zeros(2), "x2": np.zeros(2), "u": np.ones(2), "d1": 0.0, "d2": 0.0},
     {"x1": ELEMENTWISE, "x2": ELEMENTWISE, "u": ELEMENTWISE, "d1": ELEMENTWISE,
      "d2": ELEMENTWISE}),
    (receding_horizon, {"problem": PROBLEM, "window": 5, "gtol": 1e-6, "max_iter": 200},
     {"window": "count", "gtol": "positive", "max_iter": "count"}),
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]
GAPS: dict[str, str] = {}  # probe -> why it is not refused clearly yet (issue 15): none left



# the good calls leave out the last case (the receding-horizon run, a minute long, is
# exercised by the chapter's own tests)
test_the_good_calls_work, test_bad_input_is_refused_clearly = validation_tests(
    CASES[:-1], PROBES, GAPS)


def test_every_recorded_gap_is_a_probe():
    """A gap names a probe that exists (a stale entry would hide nothing and mislead)."""
    assert set(GAPS) <= {label for label, _ in PROBES}


def test_negative_uncertainty_count_is_refused():
    """Regression: a negative number of uncertainty samples was accepted."""
    with pytest.raises(ValueError, match="n must be an integer >= 0"):
        hr.input_uncertainty(-5)
    d1, d2 = hr.input_uncertainty(0)
    assert d1.shape == d2.shape == (0, 2)
