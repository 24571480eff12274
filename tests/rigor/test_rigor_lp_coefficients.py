"""The float LP behind the exact common point of two zonotopes (ftcbook.rigor.separation): it
finds the smallest scaling ``r`` of the coefficient box that still meets the centres' offset."""

import numpy as np

from ftcbook.rigor.separation import _lp_coefficients
from ftcbook.sets.zonotope import Zonotope


def test_coefficients_solve_the_offset_with_the_smallest_scaling():
    """Unit box and the unit box moved by ``(1/2, 0)``: ``xi1 - xi2 = (1/2, 0)`` needs
    ``max |xi| >= 1/4`` (``xi1_1 = 1/4 = -xi2_1``), and the LP reaches it; a move by
    ``(3, 0)`` needs ``r = 3/2 > 1``: no common point, ``None``."""
    Z1 = Zonotope([0.0, 0.0], np.eye(2))
    xi = _lp_coefficients(Z1, Zonotope([0.5, 0.0], np.eye(2)))
    assert np.isclose(np.abs(xi).max(), 0.25, atol=1e-9)
    np.testing.assert_allclose(xi[:2] - xi[2:], [0.5, 0.0], atol=1e-12)
    same = _lp_coefficients(Z1, Z1)
    np.testing.assert_allclose(same, 0.0, atol=1e-12)
    assert _lp_coefficients(Z1, Zonotope([3.0, 0.0], np.eye(2))) is None
