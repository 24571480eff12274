"""Bad input to the feedback-error-learning chapter's entry points is refused clearly (issue 15).

Each probe replaces one argument of a good call by a bad value
(:func:`ftcbook.book.probes.bad_calls`) and must raise ``ValueError``/``TypeError`` from the
library or a named ``ftcbook`` error.
"""

from __future__ import annotations

import numpy as np

from ftcbook.arm.parameters import irb120_point_mass
from ftcbook.book.probes import bad_calls, validation_tests
from ftcbook.learning import batch, study, verdicts
from ftcbook.learning import feedback_error_learning as fel
from ftcbook.learning import sensitivity as sn
from ftcbook.learning import yardsticks as ys
from ftcbook.learning.cmac import CMAC

H = 0.01
T = np.arange(200) * H
P = np.sin(2 * np.pi * T / 2.0)
REF = fel.reference_from_positions(P, H)
NET = CMAC(0.0, REF.duration, 50, 4)
CONTROLLER = fel.FBEController(fel.unit_mass(), REF, NET, 3.5, 3.5, 0.5)
PASS = CONTROLLER.run_pass(train=False)
OMEGA = np.linspace(0.0, 10.0, 21)
SMALL = study.Setup(duration=2.0, period=2.0, levels=60, t_step=1.0)
LIMITED = fel.PassResult(REF.y, np.ones(REF.n_steps), 0.4 * np.ones(REF.n_steps))
OURS = sn.Reading("", "", SMALL, verdicts.Passes())

CASES = [
    (CMAC, {"low": [0.0, -1.0], "high": [1.0, 1.0], "levels": 10, "n_tilings": 4},
     {"low": "array", "high": "array", "levels": "count", "n_tilings": "count"}),
    (NET.predict, {"u": [0.5, 1.0]}, {"u": "values-empty"}),
    (NET.update, {"u": [0.5], "delta": [0.1]}, {"u": "values-empty", "delta": "values-empty"}),
    (NET.train, {"u": [0.5], "target": [0.1], "rate": 0.5},
     {"u": "values-empty", "target": "values-empty", "rate": "positive"}),
    (fel.pendulum, {"inertia": 1.0, "gravity_torque": 2.0, "friction": 0.1},
     {"inertia": "positive", "gravity_torque": "real", "friction": "nonnegative"}),
    (fel.reference_from_positions, {"p": P, "h": H}, {"p": "values", "h": "positive"}),
    (fel.reference_from_input, {"plant": fel.unit_mass(), "x": np.ones(50), "y0": [0.0, 0.0],
                                "h": H},
     {"x": "values", "y0": "array", "h": "positive"}),
    (REF.with_step, {"t_step": 1.0, "jump": 0.5}, {"t_step": "nonnegative", "jump": "real"}),
    (fel.FBEController, {"plant": fel.unit_mass(), "reference": REF, "cmac": NET, "kp": 3.5,
                         "kv": 3.5, "alpha": 0.5, "inputs": "time"},
     {"plant": "name", "reference": "name", "cmac": "name", "kp": "nonnegative",
      "kv": "nonnegative", "alpha": "nonnegative", "inputs": "name"}),
    (fel.FBEController, {"plant": fel.unit_mass(), "reference": REF, "cmac": NET, "kp": 3.5,
                         "kv": 3.5, "alpha": 0.5, "limit_rate": 0.0, "bound": 1e6},
     {"limit_rate": "nonnegative", "bound": "positive"}),
    (CONTROLLER.learn, {"n_iterations": 2, "y0": [0.0, 0.0]},
     {"n_iterations": "count", "y0": "array"}),
    (CONTROLLER.run_pass, {"y0": [0.0, 0.0], "train": False, "feedforward": np.zeros(REF.n_steps)},
     {"y0": "array", "feedforward": "array"}),
    (PASS.rms_error, {"reference": REF}, {"reference": "name"}),
    (fel.Reference, {"h": H, "y": REF.y, "ydot": REF.ydot},
     {"h": "positive", "y": "array", "ydot": "array"}),
    (fel.arm_joint, {"arm": irb120_point_mass(), "friction": 0.1},
     {"arm": "name", "friction": "nonnegative"}),
    (fel.best_feedforward, {"controller": CONTROLLER, "solver": "CLARABEL"},
     {"controller": "name", "solver": "name"}),
    (fel.feedforward_residual, {"controller": CONTROLLER}, {"controller": "name"}),
    (ys.affine_feedforward, {"controller": CONTROLLER}, {"controller": "name"}),
    (ys.floor_rows, {"controllers": {"pd": CONTROLLER}}, {"controllers": "name"}),
    (ys.energy_above, {"signal": np.sin(T), "h": H, "frequency": 1.0},
     {"signal": "values", "h": "positive", "frequency": "nonnegative"}),
    (ys.loop_real_part, {"kp": 3.5, "kv": 3.5, "omega": OMEGA},
     {"kp": "positive", "kv": "nonnegative", "omega": "values"}),
    (ys.sign_change, {"kp": 3.5, "kv": 1.0, "omega": OMEGA},
     {"kp": "positive", "kv": "nonnegative", "omega": "values"}),
    (batch.learn_many, {"controllers": [CONTROLLER], "n_iterations": 1, "y0s": [[0.0, 0.0]]},
     {"n_iterations": "count"}),
    (REF.with_step, {"t_step": 1.0, "jump": 0.5, "impulse": True}, {"jump": "real"}),
    (SMALL.case, {"role": "step"}, {"role": "name"}),
    (study.feedback_ratio, {"result": LIMITED, "reference": REF, "lo": 0.0, "hi": 1.0},
     {"result": "name", "reference": "name", "lo": "real", "hi": "real"}),
    (verdicts.Passes, {"fig46": 8, "fig411": 50}, {"fig46": "count", "fig411": "count"}),
    (sn.role_key, {"setup": SMALL, "role": "matched"}, {"role": "name"}),
    (sn.train, {"reads": [OURS], "roles": ["matched"], "n_iterations": 1},
     {"n_iterations": "count"}),
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]
GAPS: dict[str, str] = {}  # probe -> why it is not refused clearly yet (issue 15): none left



test_the_good_calls_work, test_bad_input_is_refused_clearly = validation_tests(CASES, PROBES, GAPS)


def test_every_recorded_gap_is_a_probe():
    """A gap names a probe that exists (a stale entry would hide nothing and mislead)."""
    assert set(GAPS) <= {label for label, _ in PROBES}
