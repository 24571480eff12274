"""Small helpers of the FDI scheme on hand-made inputs: the reference check, bounded noise,
membership of an empty batch, the axes transcribed from the paper's figures."""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.fdi.figure_scale import PRINTED_AXES
from ftcbook.fdi.membership import Membership
from ftcbook.fdi.references import require_nominal_reference
from ftcbook.fdi.signals import box_noise
from ftcbook.sets.zonotope import Zonotope

A = np.array([[1.0, 0.1], [0.0, 1.0]])
B = np.array([[0.0], [0.1]])


def _constant_input_reference(T: int, u: float) -> np.ndarray:
    """``x_{k+1} = A x_k + B u`` from the origin, written out by hand."""
    x = np.zeros((T + 1, 2))
    for k in range(T):
        x[k + 1] = A @ x[k] + B[:, 0] * u
    return x


def test_reference_check_refuses_an_input_of_the_wrong_length():
    """An input sequence shorter than the states' (even one that numpy would broadcast and
    that satisfies the dynamics, a single constant input) is refused by its shape."""
    x = _constant_input_reference(5, 0.3)
    require_nominal_reference(A, B, x, np.full((5, 1), 0.3))          # consistent: accepted
    with pytest.raises(ValueError, match=r"expected x_bar of shape \(T\+1, 2\)"):
        require_nominal_reference(A, B, x, np.full((1, 1), 0.3))
    with pytest.raises(ValueError, match="expected x_bar"):
        require_nominal_reference(A, B, x[:, :1], np.full((5, 1), 0.3))


def test_zero_and_empty_noise_bounds():
    """A zero bound is a noiseless component (zeros, in every mode); an empty bound goes with
    zero components; a negative bound is refused."""
    rng = np.random.default_rng(0)
    for mode in ("vertex", "uniform", "mixed"):
        w = box_noise(rng, [0.0, 2.0], (50, 3, 2), mode)
        assert np.all(w[..., 0] == 0) and np.all(np.abs(w[..., 1]) <= 2.0)
        assert np.abs(w[..., 1]).max() > 0
    assert box_noise(rng, np.zeros(0), (4, 0), "uniform").shape == (4, 0)
    with pytest.raises(ValueError, match="bound"):
        box_noise(rng, [-1e-9, 1.0], (3, 2), "uniform")


def test_membership_of_an_empty_batch():
    """No points: no answers (an empty array, not an error), in 2-D and elsewhere."""
    for Z in (Zonotope([0.0, 0.0], np.eye(2)), Zonotope(np.zeros(3), np.eye(3))):
        M = Membership.of(Z)
        assert M.contains(np.zeros((0, Z.dim))).shape == (0,)
        assert M.contains(np.zeros((4, 0, Z.dim))).shape == (4, 0)
        assert M.contains(np.zeros((2, Z.dim))).tolist() == [True, True]


def test_printed_axes_are_the_tick_labels_of_the_scan():
    """The axis ranges read off the paper's Figs. 2a, 2b and 3 (by hand, from the scan)."""
    assert PRINTED_AXES == {"2a": ((-0.5, 0.5), (-0.5, 0.5)),
                            "2b": ((-3.0, 3.0), (-3.0, 2.5)),
                            "3": ((-35.0, 35.0), (-35.0, 20.0))}
