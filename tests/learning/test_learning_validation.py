"""Bad input to the feedback-error-learning chapter's entry points is refused clearly (issue 15).

Each probe replaces one argument of a good call by a bad value
(:func:`ftcbook.book.probes.bad_calls`) and must raise ``ValueError``/``TypeError`` from the
library or a named ``ftcbook`` error.
"""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.book.probes import bad_calls, probe
from ftcbook.learning import feedback_error_learning as fel
from ftcbook.learning.cmac import CMAC

H = 0.01
T = np.arange(200) * H
P = np.sin(2 * np.pi * T / 2.0)
REF = fel.reference_from_positions(P, H)
NET = CMAC(0.0, REF.duration, 50, 4)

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
     {"kp": "nonnegative", "kv": "nonnegative", "alpha": "nonnegative", "inputs": "name"}),
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]
CONTROLLER = fel.FBEController(fel.unit_mass(), REF, NET, 3.5, 3.5, 0.5)
PROBES += bad_calls(CONTROLLER.learn, {"n_iterations": 2, "y0": [0.0, 0.0]},
                    {"n_iterations": "count", "y0": "array"})


@pytest.mark.parametrize(("fn", "good"), [(fn, good) for fn, good, _ in CASES],
                         ids=[fn.__qualname__ for fn, _, _ in CASES])
def test_the_good_calls_work(fn, good):
    """Each probe starts from a call that succeeds, so a refusal is due to the bad argument."""
    assert probe(lambda: fn(**good)) == "accepted"


@pytest.mark.parametrize(("label", "call"), PROBES, ids=[label for label, _ in PROBES])
def test_bad_input_is_refused_clearly(label, call):
    assert probe(call) == "clear"
