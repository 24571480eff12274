"""Bad input to the arm's public entry points is refused with a clear error (issue 15, item 3).

Every probe replaces one argument of a good call by NaN, infinity, an empty array, a wrong shape,
text, a zero or negative count or an unknown name (:func:`ftcbook.book.probes.bad_calls`), and
must raise ``ValueError``/``TypeError`` from the library or a named ``ftcbook`` error.
"""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.arm import computed_torque as ct
from ftcbook.arm import kinematics as fk
from ftcbook.arm import multibody as mb
from ftcbook.arm import newton_euler as ne
from ftcbook.arm import observers as obs
from ftcbook.arm.parameters import (
    IRB120_LENGTHS,
    IRB120_MASSES,
    ArmParameters,
    irb120_point_mass,
)
from ftcbook.book.probes import bad_calls, probe

ARM = irb120_point_mass()
Q = np.array([0.1, 0.3, -0.4])
A2 = np.array([[0.0, 1.0], [0.0, 0.0]])
B2 = np.array([[0.0], [1.0]])
C2 = np.array([[1.0, 0.0]])
PARAMS = {"lengths": np.array(IRB120_LENGTHS), "masses": np.array(IRB120_MASSES),
          "com": np.column_stack([IRB120_LENGTHS, np.zeros(3), np.zeros(3)]),
          "inertia": np.zeros((3, 3, 3))}
TARGET = fk.forward_kinematics(ARM, Q)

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
