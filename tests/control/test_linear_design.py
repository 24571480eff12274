"""Pole placement and observers, cross-checked against scipy's place_poles."""

import numpy as np
import pytest
from scipy.signal import place_poles

from ftcbook.arm.computed_torque import DOUBLE_INTEGRATOR
from ftcbook.arm.observers import full_order_observer, reduced_order_observer
from ftcbook.control.linear_design import observer_gain, state_feedback_gain

A, B, C = DOUBLE_INTEGRATOR


@pytest.mark.parametrize("poles", [[-1 + 1j, -1 - 1j], [-2.0, -3.0], [-0.5, -7.0]])
def test_ackermann_matches_scipy(poles):
    K = state_feedback_gain(A, B, poles)
    np.testing.assert_allclose(K, place_poles(A, B, poles).gain_matrix, atol=1e-10)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A - B @ K)),
                               np.sort_complex(np.array(poles, dtype=complex)), atol=1e-9)


def test_random_controllable_systems():
    rng = np.random.default_rng(3)
    for _ in range(20):
        A3, B3 = rng.normal(size=(3, 3)), rng.normal(size=(3, 1))
        poles = [-1.0, -2.0, -3.0]
        K = state_feedback_gain(A3, B3, poles)
        # Ackermann's formula is ill-conditioned for badly controllable pairs: compare gains
        # relative to scipy's robust placement.
        np.testing.assert_allclose(K, place_poles(A3, B3, poles).gain_matrix, rtol=1e-6)


def test_observer_gain_by_duality():
    L = observer_gain(A, C, [-5.0, -5.0])
    np.testing.assert_allclose(L.ravel(), [10.0, 25.0], atol=1e-12)
    np.testing.assert_allclose(A - L @ C, [[-10.0, 1.0], [-25.0, 0.0]], atol=1e-12)


def test_uncontrollable_and_unobservable_pairs_are_refused():
    with pytest.raises(ValueError, match="not controllable"):
        state_feedback_gain(A, np.array([[1.0], [0.0]]), [-1.0, -2.0])
    with pytest.raises(ValueError, match="not observable"):
        observer_gain(A, np.array([[0.0, 1.0]]), [-1.0, -2.0])


def test_bad_shapes_and_poles():
    with pytest.raises(ValueError, match="rows"):
        state_feedback_gain(A, np.ones((3, 1)), [-1.0, -2.0])
    with pytest.raises(ValueError, match="expected 2 poles"):
        state_feedback_gain(A, B, [-1.0])
    with pytest.raises(ValueError, match="conjugate"):
        state_feedback_gain(A, B, [-1 + 1j, -2.0])


def test_observer_estimates_converge_on_the_double_integrator():
    dt, steps = 1e-3, 4000
    observers = (full_order_observer(A, B, C, [-5.0, -5.0]),
                 reduced_order_observer(A, B, C, [-5.0]))
    for obs in observers:
        x = np.array([0.3, -0.2])
        z = obs.initial_state(np.zeros(2) if obs.kind == "full-order" else [0.3, 0.0], C @ x)
        for k in range(steps):  # explicit Euler is enough at this step
            u = np.array([np.sin(1e-3 * k)])
            z = z + dt * obs.derivative(z, C @ x, u)
            x = x + dt * (A @ x + B @ u)
        assert np.abs(obs.estimate(z, C @ x) - x).max() < 1e-6, obs.kind


def test_reduced_order_observer_needs_identity_output():
    with pytest.raises(ValueError, match=r"C = \[I 0\]"):
        reduced_order_observer(A, B, np.array([[2.0, 0.0]]), [-5.0])
    obs = reduced_order_observer(A, B, C, [-5.0])
    with pytest.raises(ValueError, match="no reduced-order observer state"):
        obs.initial_state([1.0, 0.0], [0.0])


@pytest.mark.parametrize("design", [state_feedback_gain, observer_gain])
def test_an_empty_A_is_refused_with_its_matrix_shape(design):
    """An empty ``A`` is refused by name, with its shape as the matrix it was read as (a 1-D
    ``[]`` is one row of no columns), for state feedback and observers alike."""
    for A, shape in (([], r"\(1, 0\)"), ([[]], r"\(1, 0\)"), (np.zeros((0, 0)), r"\(0, 0\)")):
        with pytest.raises(ValueError, match=rf"^A must not be empty; got shape {shape}$"):
            design(A, [[1.0]], [-1.0])
