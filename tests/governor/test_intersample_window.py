"""(21) applied between the slow samples: exact while the window holds one input only."""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.fdi.design import paper_design
from ftcbook.governor.intersample_window import intersample_window_error
from ftcbook.governor.slow_model import held_window_error, slow_model


@pytest.fixture(scope="module")
def design():
    return paper_design(verify=False)


def test_paper_example_breaks_at_the_inter_sample(design):
    rng = np.random.default_rng(0)
    x0, U = rng.uniform(-20, 20, 2), rng.uniform(-10, 10, (8, 2))
    model = slow_model()                               # N = tau = 2
    err = intersample_window_error(design, model, x0, U)
    # Independent: at lN + 3 the newest input of the window is u_{l+1}, not u_l, so the error is
    # the last block column of Phi^tau_{C^i,A,B} times the step of the input.
    last = [P[:, -2:] for P in design.phi_B]
    dU = np.diff(U, axis=0)
    expected = max(np.abs(dU @ P.T).max() for P in last)
    assert err.shape == (1,) and err[0] == pytest.approx(expected, rel=1e-12)
    assert held_window_error(design, model, x0, U) < 1e-10 < err[0]


def test_two_slow_inputs_are_enough(design):
    """The smallest allowed input (T = 2): one window at lN + 3, the step u_1 - u_0 times the
    last block column of Phi^tau."""
    U = np.array([[1.0, -2.0], [3.0, 0.5]])
    try:
        err = intersample_window_error(design, slow_model(), [0.5, -1.0], U)[0]
    except ValueError as refused:
        err = str(refused)
    expected = max(np.abs(P[:, -2:] @ (U[1] - U[0])).max() for P in design.phi_B)
    assert err == pytest.approx(expected, rel=1e-12) and expected > 0.1


def test_longer_hold_is_exact_until_the_window_straddles(design):
    rng = np.random.default_rng(1)
    x0, U = rng.uniform(-5, 5, 2), rng.uniform(-3, 3, (6, 2))
    err = intersample_window_error(design, slow_model(N=4), x0, U)
    assert np.all(err[:2] < 1e-10) and err[2] > 1e-3   # j <= N - tau exact, j = 3 not


def test_constant_input_is_exact_everywhere(design):
    U = np.tile([1.0, -2.0], (5, 1))
    assert intersample_window_error(design, slow_model(), [3.0, 1.0], U).max() < 1e-10


def test_bad_input_is_refused(design):
    with pytest.raises(ValueError, match="model.N"):
        intersample_window_error(design, slow_model(N=1), [0.0, 0.0], np.zeros((4, 2)))
    with pytest.raises(ValueError, match="number of slow inputs"):
        intersample_window_error(design, slow_model(), [0.0, 0.0], np.zeros((1, 2)))
    with pytest.raises(ValueError, match="U must be finite"):
        intersample_window_error(design, slow_model(), [0.0, 0.0], [[np.nan, 0.0]] * 3)
    with pytest.raises(ValueError, match="x0"):
        intersample_window_error(design, slow_model(), [0.0], np.zeros((3, 2)))
