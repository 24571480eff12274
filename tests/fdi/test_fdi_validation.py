"""Bad input to the FDI scheme's public entry points is refused with a clear error (issue 15).

Each probe replaces one argument of a good call by a bad value
(:func:`ftcbook.book.probes.bad_calls`) and must raise ``ValueError``/``TypeError`` from the
library or a named ``ftcbook`` error.
"""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.book.probes import bad_calls, validation_tests
from ftcbook.fdi import delayed_feedback as dfb
from ftcbook.fdi import example as ex
from ftcbook.fdi import (
    gains,
    lifted,
    recovery,
    references,
    residuals,
    scoring,
    separation,
    signals,
)
from ftcbook.fdi.design import design_fdi, paper_design
from ftcbook.fdi.simulation import simulate_fdi

DESIGN = paper_design()
XBAR, UBAR = references.circle_reference(ex.A, ex.B, 25.0, 200, 8)
TAU, M, P = DESIGN.tau, ex.B.shape[1], DESIGN.p
RNG = np.random.default_rng(0)
S = DESIGN.n_sensors
DESIGN_ARGS = {"A": ex.A, "B": ex.B, "E": ex.E, "C": ex.C, "L": gains.paper_observer_gains(),
               "K": ex.K, "tau": ex.TAU, "W": ex.W_BOUND, "V": [ex.ETA_BOUND] * S,
               "V_fault": [ex.ETA_FAULT_BOUND] * S, "eps": 1e-2}
SIM = simulate_fdi(DESIGN, XBAR, UBAR, faults=[(0, 3, None)], rng=0, n_trials=2, initial="zero")
MEMBERSHIP = DESIGN.healthy_test[0]
EXCLUDED = np.array([[False, True, False], [True, True, True]])

CASES = [
    (references.require_nominal_reference, {"A": ex.A, "B": ex.B, "xbar": XBAR, "ubar": UBAR,
                                            "tol": 1e-9},
     {"A": "array", "B": "values", "xbar": "array", "ubar": "array", "tol": "nonnegative"}),
    (references.reference_from_inputs, {"A": ex.A, "B": ex.B, "x0": XBAR[0], "ubar": UBAR},
     {"A": "array", "B": "values", "x0": "array", "ubar": "array"}),
    (references.reference_through, {"A": ex.A, "B": ex.B, "states": XBAR},
     {"A": "array", "B": "values", "states": "array"}),
    (references.circle_reference, {"A": ex.A, "B": ex.B, "radius": 25.0, "steps_per_turn": 200,
                                   "T": 8, "phase": 0.0, "center": (0.0, 0.0)},
     {"radius": "real", "steps_per_turn": "positive", "T": "index", "phase": "real",
      "center": "array"}),
    (references.setpoint_reference, {"A": ex.A, "B": ex.B, "x_set": [1.0, 0.0], "T": 5},
     {"x_set": "array", "T": "index"}),
    (signals.box_noise, {"rng": RNG, "bound": [1.0, 2.0], "shape": (3, 2), "mode": "mixed"},
     {"bound": "values", "mode": "name"}),
    (signals.fault_mask, {"faults": [(0, 1, 3)], "n_trials": 2, "T": 5, "n_sensors": S},
     {"n_trials": "count", "T": "index", "n_sensors": "count"}),
    (simulate_fdi, {"design": DESIGN, "xbar": XBAR, "ubar": UBAR, "rng": 0, "n_trials": 2,
                    "initial": "zero", "dwell": 0, "w": np.zeros((2, 8, 1))},
     {"xbar": "array", "ubar": "array", "n_trials": "count", "initial": "name",
      "dwell": "index", "w": "array"}),
    (residuals.reference_output, {"design": DESIGN, "i": 0, "xbar_past": XBAR[0],
                                  "ubar_window": UBAR[:TAU]},
     {"i": "index", "xbar_past": "array", "ubar_window": "array"}),
    (residuals.residual, {"design": DESIGN, "i": 1, "y_window": np.zeros((TAU, P)),
                          "xbar_past": XBAR[0], "ubar_window": UBAR[:TAU]},
     {"i": "index", "y_window": "array", "xbar_past": "array", "ubar_window": "array"}),
    (residuals.faulty_residual_set, {"design": DESIGN, "i": 0, "xbar_past": XBAR[0],
                                     "ubar_window": UBAR[:TAU]},
     {"i": "index", "xbar_past": "array", "ubar_window": "array"}),
    (residuals.fault_flags, {"design": DESIGN, "residuals": np.zeros((S, P * TAU)),
                             "tol": 1e-9},
     {"residuals": "array", "tol": "nonnegative"}),
    (separation.reference_outputs, {"design": DESIGN, "xbar": XBAR, "ubar": UBAR},
     {"xbar": "array", "ubar": "array"}),
    (separation.separation_holds, {"design": DESIGN, "xbar": XBAR, "ubar": UBAR, "margin": 0.0},
     {"xbar": "array", "ubar": "array", "margin": "real"}),
    (separation.obstacle_halfspaces, {"design": DESIGN, "i": 0, "n_directions": 32},
     {"i": "index", "n_directions": "count"}),
    (separation.state_plane_point, {"design": DESIGN, "i": 0, "xbar_past": XBAR[0],
                                    "ubar_window": UBAR[:TAU]},
     {"i": "index", "xbar_past": "array", "ubar_window": "array"}),
    (recovery.fault_error_bound, {"design": DESIGN, "i": 0, "xbar_fault": XBAR[:3]},
     {"i": "index", "xbar_fault": "values"}),
    (recovery.recovery_steps, {"design": DESIGN, "i": 0, "X0": DESIGN.estimation[0].Omega,
                               "max_steps": 50},
     {"i": "index", "max_steps": "index"}),
    (lifted.theta, {"X": ex.C[0], "Y": ex.A, "N": 2}, {"X": "array", "Y": "array", "N": "count"}),
    (lifted.block_power, {"M": ex.A, "k": 2}, {"M": "real", "k": "count"}),
    (lifted.reverse_blocks, {"n": 2, "tau": 2}, {"n": "count", "tau": "count"}),
    (lifted.delayed_loop_spectral_radius, {"A": ex.A, "B": ex.B, "K": ex.K, "tau": 2},
     {"A": "array", "B": "values", "K": "values", "tau": "count"}),
    (lifted.require_stable_delayed_loop, {"A": ex.A, "B": ex.B, "K": ex.K, "tau": 2,
                                          "margin": 0.0},
     {"A": "array", "K": "values", "tau": "count", "margin": "nonnegative"}),
    (lifted.require_observable, {"A": ex.A, "C": ex.C[0]}, {"A": "array", "C": "array"}),
    (lifted.require_invertible_theta, {"C": ex.C[0], "A": ex.A, "tau": 2,
                                       "max_condition": 1e10},
     {"C": "array", "A": "array", "tau": "count", "max_condition": "positive"}),
    (dfb.extended_system, {"A": ex.A, "B": ex.B, "tau": 2},
     {"A": "array", "B": "values", "tau": "count"}),
    (gains.observer_error_poles, {"A": ex.A, "L": DESIGN.L[0], "C": ex.C[0]},
     {"A": "array", "L": "array", "C": "array"}),
    (gains.pole_range_violation, {"poles": [0.5, 0.6], "pole_range": (0.1, 0.9)},
     {"poles": "values", "pole_range": "array"}),
    (gains.paper_observer_gains, {"source": "printed"}, {"source": "name"}),
    (paper_design, {"eps": 1e-2, "gains": "printed", "tau": 2},
     {"eps": "positive", "gains": "name", "tau": "count"}),
    (design_fdi, DESIGN_ARGS, {"A": "array", "B": "values", "K": "values", "tau": "count",
                               "eps": "positive", "W": "values"}),
    (MEMBERSHIP.margin, {"points": np.zeros(2)}, {"points": "array"}),
    (MEMBERSHIP.contains, {"points": np.zeros(2), "tol": 1e-9},
     {"points": "array", "tol": "nonnegative"}),
    (scoring.fault_events, {"sim": SIM, "tau": TAU}, {"tau": "count"}),
    (scoring.score_simulation, {"design": DESIGN, "sim": SIM, "xbar": XBAR,
                                "separated": np.ones((9, S), bool)},
     {"xbar": "array", "separated": "array"}),
    (dfb.lmi_delayed_feedback, {"A": ex.A, "B": ex.B, "tau": 2, "rho": 1.5},
     {"A": "array", "B": "values", "tau": "count", "rho": "positive"}),
    (dfb.minimise_delayed_loop_radius, {"A": ex.A, "B": ex.B, "tau": 2, "starts": [ex.K]},
     {"A": "array", "B": "values", "tau": "count", "starts": "array"}),
    (gains.match_printed_gains, {"A": ex.A, "C": ex.C, "gains": ex.PRINTED_OBSERVER_GAINS,
                                 "pole_range": ex.OBSERVER_POLE_RANGE, "gain_decimals": 3},
     {"A": "array", "C": "array", "gains": "array", "pole_range": "array",
      "gain_decimals": "count"}),
    (residuals.sensor_index, {"design": DESIGN, "i": 1}, {"i": "index"}),
    (residuals.select_estimator, {"excluded": EXCLUDED, "previous": np.zeros(2, int)},
     {"excluded": "values", "previous": "array"}),
    (separation.separation_margins, {"design": DESIGN, "xbar": XBAR, "ubar": UBAR},
     {"xbar": "array", "ubar": "array"}),
    (separation.obstacle_in_state_plane, {"design": DESIGN, "i": 0}, {"i": "index"}),
    (signals.zonotope_points, {"rng": RNG, "Z": DESIGN.W, "k": 3, "mode": "mixed"},
     {"k": "index", "mode": "name"}),
    (simulate_fdi, {"design": DESIGN, "xbar": XBAR, "ubar": UBAR, "faults": [(0, 3, None)],
                    "rng": 0, "n_trials": 2, "noise": "mixed", "initial": "zero"},
     {"faults": "values-empty", "noise": "name"}),
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]
PROBES += [(f"simulate_fdi(rng={label})",
            lambda seed=seed: simulate_fdi(DESIGN, XBAR, UBAR, rng=seed, initial="zero"))
           for label, seed in (("nan", np.nan), ("inf", np.inf), ("text", "x"),
                               ("negative", -1))]

GAPS: dict[str, str] = {}
"""Probes the library still fails (issue 15), as strict xfails: none are left."""



test_the_good_calls_work, test_bad_input_is_refused_clearly = validation_tests(CASES, PROBES, GAPS)


def test_nan_disturbance_is_refused_not_flagged():
    """Regression: a closed-loop run with a NaN disturbance raised 24 fault flags."""
    w = np.zeros((1, 8, 1))
    w[0, 3, 0] = np.nan
    with pytest.raises(ValueError, match="w must be finite"):
        simulate_fdi(DESIGN, XBAR, UBAR, rng=0, initial="zero", w=w)
    clean = simulate_fdi(DESIGN, XBAR, UBAR, rng=0, initial="zero", w=np.zeros((1, 8, 1)))
    assert not clean.flagged.any()


def test_zero_steps_per_turn_is_refused():
    """Regression: a circle reference with zero steps per turn was all NaN."""
    with pytest.raises(ValueError, match="steps_per_turn must be a positive"):
        references.circle_reference(ex.A, ex.B, 25.0, 0, 10)
