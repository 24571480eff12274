"""Bad input to the arm's public entry points is refused with a clear error (issue 15, item 3).

Every probe replaces one argument of a good call by NaN, infinity, an empty array, a wrong shape,
text, a zero or negative count or an unknown name (:func:`ftcbook.book.probes.bad_calls`), and
must raise ``ValueError``/``TypeError`` from the library or a named ``ftcbook`` error.
"""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.arm import computed_torque as ct
from ftcbook.arm import crosscheck as cc
from ftcbook.arm import kinematics as fk
from ftcbook.arm import loop_studies as ls
from ftcbook.arm import multibody as mb
from ftcbook.arm import newton_euler as ne
from ftcbook.arm import observers as obs
from ftcbook.arm.parameters import (
    IRB120_LENGTHS,
    IRB120_MASSES,
    ArmParameters,
    irb120_point_mass,
    rot_x,
)
from ftcbook.book.probes import bad_calls, validation_tests

ARM = irb120_point_mass()
Q = np.array([0.1, 0.3, -0.4])
A2 = np.array([[0.0, 1.0], [0.0, 0.0]])
B2 = np.array([[0.0], [1.0]])
C2 = np.array([[1.0, 0.0]])
PARAMS = {"lengths": np.array(IRB120_LENGTHS), "masses": np.array(IRB120_MASSES),
          "com": np.column_stack([IRB120_LENGTHS, np.zeros(3), np.zeros(3)]),
          "inertia": np.zeros((3, 3, 3))}
TARGET = fk.forward_kinematics(ARM, Q)
OBS = obs.full_order_observer(A2, B2, C2, [-2.0, -3.0])
GAIN = np.array([[1.0, 2.0]])
LOOP = ct.ClosedLoop(ARM, ARM, GAIN, OBS, Q)
S0 = LOOP.state(Q, np.zeros(3), np.column_stack([Q, np.zeros(3)]))
SIM = {"plant": ARM, "model": ARM, "K": GAIN, "observer": OBS, "q0": Q, "z0": np.zeros((3, 2)),
       "q_ref": np.zeros(3), "t_final": 0.05, "n_samples": 6, "rtol": 1e-6}
RUN = ct.simulate(**SIM)
PLANT, CONTEXT = mb.drake_plant(ARM)
QB = Q[None, :]
ELEMENTWISE = "values-nan-inf-empty"

CASES = [
    (ArmParameters, {**PARAMS, "gravity": 9.81},
     {"lengths": "array", "masses": "array", "com": "array", "inertia": "array",
      "gravity": "nonnegative"}),
    (fk.forward_kinematics, {"arm": ARM, "q": Q}, {"q": "array"}),
    (fk.link_transforms, {"arm": ARM, "q": Q}, {"q": "array"}),
    (fk.inverse_kinematics, {"arm": ARM, "p": TARGET, "tol": 1e-12},
     {"p": "array", "tol": "nonnegative"}),
    (fk.front_elbow_up, {"arm": ARM, "p": TARGET}, {"p": "array"}),
    (fk.inverse_kinematics_thesis, {"arm": ARM, "p": TARGET}, {"p": "array"}),
    (ne.inverse_dynamics, {"arm": ARM, "q": Q, "qd": Q, "qdd": Q},
     {"q": "array", "qd": "array", "qdd": "array"}),
    (ne.mass_matrix, {"arm": ARM, "q": Q}, {"q": "array"}),
    (ne.bias_terms, {"arm": ARM, "q": Q, "qd": Q}, {"q": "array", "qd": "array"}),
    (ne.gravity_torques, {"arm": ARM, "q": Q}, {"q": "array"}),
    (ne.forward_dynamics, {"arm": ARM, "q": Q, "qd": Q, "tau": Q},
     {"q": "array", "qd": "array", "tau": "array"}),
    (ne.gravity_stiffness, {"arm": ARM, "q": Q, "h": 1e-6}, {"q": "array", "h": "positive"}),
    (obs.full_order_observer, {"A": A2, "B": B2, "C": C2, "poles": [-2.0, -3.0]},
     {"A": "array", "B": "values", "C": "array", "poles": "array"}),
    (obs.reduced_order_observer, {"A": A2, "B": B2, "C": C2, "poles": [-2.0]},
     {"A": "array", "B": "values", "C": "array", "poles": "array"}),
    (mb.drake_inverse_kinematics, {"arm": ARM, "p_target": TARGET, "q0": Q, "solver": "snopt",
                                   "tol": 1e-8},
     {"p_target": "array", "q0": "array", "solver": "name", "tol": "positive"}),
    (ct.observer_stability_margin, {"arm": ARM, "q": Q, "L": np.array([[10.0], [25.0]])},
     {"q": "array", "L": "array"}),
    # elementwise or batched kernels: NaN propagates as in numpy (their callers check)
    (fk.rot_z, {"theta": [0.1, 0.2]}, {"theta": ELEMENTWISE}),
    (fk.wrap, {"angle": [0.1, 4.0]}, {"angle": ELEMENTWISE}),
    (fk.homogeneous, {"R": np.eye(3), "p": np.zeros(3)},
     {"R": "array-nan-inf", "p": "array-nan-inf"}),
    (fk.link_rotations, {"q": QB}, {"q": "array-nan-inf"}),
    (rot_x, {"angle": 0.3}, {"angle": "real"}),
    (fk.inverse_kinematics_thesis, {"arm": ARM, "p": TARGET, "sign_q1": -1.0},
     {"sign_q1": "real"}),
    (obs.LinearObserver, {"F": OBS.F, "G": OBS.G, "H": OBS.H, "P": OBS.P, "Q": OBS.Q,
                          "kind": "full-order"},
     {"F": "array", "G": "array", "H": "array", "P": "array", "Q": "array", "kind": "name"}),
    (OBS.estimate, {"z": [0.1, 0.2], "y": [0.1]}, {"z": "array", "y": "array"}),
    (OBS.derivative, {"z": [0.1, 0.2], "y": [0.1], "u": [0.0]},
     {"z": "array", "y": "array", "u": "array"}),
    (OBS.initial_state, {"x_hat0": [0.1, 0.2], "y0": [0.1]}, {"x_hat0": "array", "y0": "array"}),
    (ct.ClosedLoop, {"plant": ARM, "model": ARM, "K": GAIN, "observer": OBS, "q_ref": Q},
     {"plant": "name", "model": "name", "K": "array", "observer": "name", "q_ref": "array"}),
    (LOOP.state, {"q": Q, "qd": np.zeros(3), "x_hat": np.column_stack([Q, np.zeros(3)])},
     {"q": "array", "qd": "array", "x_hat": "array"}),
    (LOOP.jacobian, {"s": S0, "h": 1e-6}, {"s": "array", "h": "positive"}),
    (ct.simulate, SIM, {"plant": "name", "K": "array", "observer": "name", "q0": "array",
                        "z0": "array", "q_ref": "array", "t_final": "positive",
                        "n_samples": "count", "rtol": "positive"}),
    (RUN.settling_time, {"tol": 1e-3}, {"tol": "nonnegative"}),
    (cc.kinematics_gap, {"arm": ARM, "q": QB}, {"arm": "name", "q": "array"}),
    (cc.dynamics_gaps, {"arm": ARM, "q": QB, "qd": QB, "qdd": QB},
     {"q": "array", "qd": "array", "qdd": "array"}),
    (ls.ackermann_by_hand, {"A": A2, "B": B2, "poles": [-2.0, -3.0]},
     {"A": "array", "B": "array", "poles": "array"}),
    (ls.observer_race, {"arm": ARM, "K": GAIN, "observers": [OBS], "q0": Q, "rate_error": 1.0,
                        "t_final": 0.05, "n_samples": 6},
     {"K": "array", "observers": "name", "q0": "array", "rate_error": "real",
      "t_final": "positive", "n_samples": "count"}),
    (ls.margin_map, {"arm": ARM, "L": [10.0, 25.0], "n": 3}, {"L": "array", "n": "count"}),
    (ls.scaled_masses, {"arm": ARM, "factor": 1.1, "name": "heavy"},
     {"arm": "name", "factor": "positive"}),
    (ls.model_error_rows, {"plants": {"same": ARM}, "model": ARM, "K": GAIN, "observer": OBS,
                           "q0": Q, "q_ref": np.zeros(3), "target": TARGET, "t_final": 0.05,
                           "n_samples": 6},
     {"plants": "name", "K": "array", "q0": "array", "q_ref": "array", "target": "array",
      "t_final": "positive", "n_samples": "count"}),
    (mb.pinocchio_model, {"arm": ARM}, {"arm": "name"}),
    (mb.drake_plant, {"arm": ARM}, {"arm": "name"}),
    (mb.drake_inverse_dynamics, {"plant": PLANT, "context": CONTEXT, "q": QB, "qd": QB, "qdd": QB},
     {"plant": "name", "q": "array", "qd": "array", "qdd": "array"}),
    (mb.drake_mass_matrix, {"plant": PLANT, "context": CONTEXT, "q": QB}, {"q": "array"}),
    (mb.drake_bias, {"plant": PLANT, "context": CONTEXT, "q": QB, "qd": QB},
     {"q": "array", "qd": "array"}),
    (mb.drake_gravity, {"plant": PLANT, "context": CONTEXT, "q": QB}, {"q": "array"}),
    (mb.drake_tool_position, {"plant": PLANT, "context": CONTEXT, "q": QB},
     {"context": "name", "q": "array"}),
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]
GAPS = {  # probe -> why it is still accepted: argued not to be a defect (issue 15)
    'LinearObserver(H=shape)': 'not a defect: H is (k, m) for an observer of an m-input system; '
                               'nothing else in the observer fixes m, so one more column is '
                               'another valid observer, not bad input',
}



test_the_good_calls_work, test_bad_input_is_refused_clearly = validation_tests(CASES, PROBES, GAPS)


def test_every_recorded_gap_is_a_probe():
    """A gap names a probe that exists (a stale entry would hide nothing and mislead)."""
    assert set(GAPS) <= {label for label, _ in PROBES}


def test_nan_and_infinite_parameters_are_refused():
    """Regression: NaN or infinite lengths, masses, centres of mass and gravity were accepted."""
    for name, bad in (("lengths", [0.29, np.nan, 0.37]), ("masses", [3.0, np.inf, 5.0]),
                      ("com", np.full((3, 3), np.nan))):
        with pytest.raises(ValueError, match=f"{name} must be finite"):
            ArmParameters(**{**PARAMS, name: bad})
    for g in (np.nan, np.inf, -1.0):
        with pytest.raises(ValueError, match="gravity"):
            ArmParameters(**PARAMS, gravity=g)
    assert ArmParameters(**PARAMS, gravity=0.0).gravity == 0.0


def test_negative_ik_tolerance_is_refused():
    """Regression: tol < 0 called a reachable target unreachable."""
    with pytest.raises(ValueError, match="tol must be a non-negative"):
        fk.inverse_kinematics(ARM, TARGET, tol=-1e-3)
    sols = fk.inverse_kinematics(ARM, TARGET, tol=0.0)
    assert np.min(np.abs(sols - Q).max(axis=1)) < 1e-9


def test_zero_finite_difference_step_is_refused():
    """Regression: h = 0 divided by zero in the central differences."""
    with pytest.raises(ValueError, match="h must be a positive"):
        ne.gravity_stiffness(ARM, Q, h=0.0)


def test_nan_observer_poles_are_refused():
    """Regression: the observer gain for NaN poles was NaN."""
    with pytest.raises(ValueError, match="poles must be finite"):
        obs.full_order_observer(A2, B2, C2, [np.nan, -3.0])
