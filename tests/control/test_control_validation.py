"""Bad input to pole placement and signed powers is refused with a clear error (issue 15).

Each probe replaces one argument of a good call by a bad value
(:func:`ftcbook.book.probes.bad_calls`) and must raise ``ValueError``/``TypeError`` from the
library or a named ``ftcbook`` error.
"""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.book.probes import bad_calls, validation_tests
from ftcbook.control import linear_design as ld
from ftcbook.control.signed_power import odd_ratio, signed_power

A = np.array([[0.0, 1.0], [0.0, 0.0]])
B = np.array([[0.0], [1.0]])
C = np.array([[1.0, 0.0]])

CASES = [
    (ld.controllability_matrix, {"A": A, "B": B}, {"A": "array", "B": "values"}),
    (ld.observability_matrix, {"A": A, "C": C}, {"A": "array", "C": "array"}),
    (ld.state_feedback_gain, {"A": A, "B": B, "poles": [-1.0, -2.0]},
     {"A": "array", "B": "values", "poles": "array"}),
    (ld.observer_gain, {"A": A, "C": C, "poles": [-1.0, -2.0]},
     {"A": "array", "C": "array", "poles": "array"}),
    (odd_ratio, {"p": 5, "q": 3}, {"p": "count", "q": "count"}),
    # elementwise: NaN in x gives NaN out, as in numpy (callers check their inputs)
    (signed_power, {"x": [0.5, -2.0], "a": 0.5}, {"x": "values-nan-inf-empty", "a": "real"}),
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]


test_the_good_calls_work, test_bad_input_is_refused_clearly = validation_tests(CASES, PROBES)


@pytest.mark.parametrize("poles", [[np.nan, -2.0], [np.inf, -2.0], [-1.0 + np.nan * 1j, -2.0]])
def test_nan_poles_are_refused(poles):
    """Regression: an observer gain for NaN poles was NaN."""
    with pytest.raises(ValueError, match="poles must be finite"):
        ld.observer_gain(A, C, poles)
    with pytest.raises(ValueError, match="poles must be finite"):
        ld.state_feedback_gain(A, B, poles)
