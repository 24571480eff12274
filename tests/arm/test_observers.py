"""The observers of eqs. (3.45)-(3.52): the starting state that gives a wanted estimate."""

import numpy as np
import pytest

from ftcbook.arm.computed_torque import DOUBLE_INTEGRATOR
from ftcbook.arm.observers import full_order_observer, reduced_order_observer

A, B, C = DOUBLE_INTEGRATOR


@pytest.mark.parametrize("kind", ["full", "reduced"])
def test_initial_state_gives_the_wanted_estimate(kind):
    """For an estimate that agrees with the output, ``initial_state`` finds the ``z`` whose
    estimate it is (the reduced-order ``z`` is ``x2_hat - L y``, worked by hand); an estimate
    that disagrees with the measured output by 1e-6 is refused by the reduced-order observer,
    one that disagrees by rounding (below 1e-12) is not."""
    obs = (full_order_observer(A, B, C, [-5.0, -5.0]) if kind == "full"
           else reduced_order_observer(A, B, C, [-5.0]))
    y0 = np.array([0.7])
    x_hat0 = np.array([0.7, -1.3])
    z = obs.initial_state(x_hat0, y0)
    np.testing.assert_allclose(obs.estimate(z, y0), x_hat0, rtol=0, atol=1e-14)
    if kind == "reduced":
        np.testing.assert_allclose(z, [-1.3 - 5.0 * 0.7], rtol=0, atol=1e-14)   # L = 5
        with pytest.raises(ValueError, match="no reduced-order observer state"):
            obs.initial_state([0.7 + 1e-6, -1.3], y0)
        # a disagreement at the level of rounding (1e-13 < 1e-12) is tolerated, not refused
        z = obs.initial_state([0.7 + 1e-13, -1.3], y0)
        np.testing.assert_allclose(z, [-1.3 - 5.0 * 0.7], rtol=0, atol=1e-14)
    else:
        np.testing.assert_allclose(z, x_hat0, rtol=0, atol=1e-14)
