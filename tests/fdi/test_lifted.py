"""Lifted matrices of the governor paper (Sec. 1 notation, eqs. (9)-(12)) vs direct simulation."""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.fdi import example as ex
from ftcbook.fdi.lifted import (
    ThetaNotInvertible,
    UnobservablePair,
    UnstableDelayedLoop,
    block_power,
    delayed_loop_matrices,
    delayed_loop_spectral_radius,
    phi,
    require_invertible_theta,
    require_observable,
    require_stable_delayed_loop,
    reverse_blocks,
    theta,
)

RNG = np.random.default_rng(7)


@pytest.mark.parametrize("N", [1, 2, 3, 5])
def test_theta_phi_predict_output_window(N: int) -> None:
    n, m, p = 3, 2, 2
    A = RNG.normal(size=(n, n)) / 2
    B = RNG.normal(size=(n, m))
    C = RNG.normal(size=(p, n))
    x0 = RNG.normal(size=n)
    u = RNG.normal(size=(N, m))
    x, ys = x0, []
    for k in range(N):
        x = A @ x + B @ u[k]
        ys.append(C @ x)
    predicted = theta(C, A, N) @ x0 + phi(C, A, B, N) @ u.ravel()
    np.testing.assert_allclose(predicted, np.concatenate(ys), atol=1e-12)


def test_phi_block_structure() -> None:
    A, B, C = ex.A, ex.B, ex.C[0]
    P = phi(C, A, B, 3)
    assert P.shape == (3, 6)
    np.testing.assert_allclose(P[0], np.concatenate([C @ B, np.zeros((1, 4))], axis=1)[0])
    np.testing.assert_allclose(P[2, :2], (C @ A @ A @ B)[0])
    np.testing.assert_allclose(P[2, 4:], (C @ B)[0])
    np.testing.assert_allclose(theta(C, A, 2), np.vstack([C @ A, C @ A @ A]))


def test_block_power_and_reverse_blocks() -> None:
    K = ex.K
    D = block_power(K, 3)
    v = RNG.normal(size=6)
    np.testing.assert_allclose(D @ v, np.concatenate([K @ v[i:i + 2] for i in (0, 2, 4)]))
    R = reverse_blocks(2, 3)
    np.testing.assert_allclose(R @ v, np.concatenate([v[4:6], v[2:4], v[0:2]]))
    np.testing.assert_allclose(R @ R, np.eye(6))


@pytest.mark.parametrize("tau", [1, 2, 3])
def test_gamma_psi_match_delayed_recursion(tau: int) -> None:
    A, B, K, E = ex.A, ex.B, ex.K, ex.E
    n = A.shape[0]
    Gamma, Psi = delayed_loop_matrices(A, B, K, E, tau)
    T = 30
    # history z_{-tau+1..0}, estimation errors x~_{-tau+1..T}, disturbances w_0..T-1
    z = {j: RNG.normal(size=n) for j in range(-tau + 1, 1)}
    xt = {j: RNG.normal(size=n) * 0.1 for j in range(-tau + 1, T + 1)}
    w = RNG.uniform(-0.1, 0.1, size=(T, 1))
    zeta = np.concatenate([z[-j] for j in range(tau)])  # newest first
    for k in range(T):
        z[k + 1] = A @ z[k] + B @ K @ (xt[k - tau + 1] - z[k - tau + 1]) + E @ w[k]
        zeta = Gamma @ zeta + Psi @ np.concatenate([xt[k - tau + 1], w[k]])
        np.testing.assert_allclose(zeta, np.concatenate([z[k + 1 - j] for j in range(tau)]),
                                   atol=1e-10)


def test_paper_delayed_loop_is_stable() -> None:
    rho = require_stable_delayed_loop(ex.A, ex.B, ex.K, ex.TAU)
    assert rho == pytest.approx(delayed_loop_spectral_radius(ex.A, ex.B, ex.K, ex.TAU))
    assert 0.9 < rho < 0.95
    assert delayed_loop_spectral_radius(ex.A, ex.B, ex.K, 1) == pytest.approx(
        max(abs(np.linalg.eigvals(ex.A - ex.B @ ex.K))))


def test_destabilising_gain_raises() -> None:
    with pytest.raises(UnstableDelayedLoop, match="does not stabilise"):
        require_stable_delayed_loop(ex.A, ex.B, -ex.K, ex.TAU)
    with pytest.raises(ValueError, match="does not stabilise"):
        require_stable_delayed_loop(ex.A, ex.B, np.zeros((2, 2)), ex.TAU)


def test_theta_invertibility() -> None:
    for C in ex.C:
        with pytest.raises(ThetaNotInvertible, match="tau = 1"):
            require_invertible_theta(C, ex.A, 1)
        T = require_invertible_theta(C, ex.A, 2)
        assert T.shape == (2, 2)
    with pytest.raises(ThetaNotInvertible, match="singular"):
        require_invertible_theta(np.array([[0.0, 1.0]]), ex.A, 2)


def test_observability() -> None:
    for C in ex.C:
        require_observable(ex.A, C)
    with pytest.raises(UnobservablePair, match="not observable"):
        require_observable(ex.A, np.array([[0.0, 1.0]]))


def test_shape_errors() -> None:
    with pytest.raises(ValueError, match="columns to match Y"):
        theta(np.ones((1, 3)), ex.A, 2)
    with pytest.raises(ValueError, match="rows to match Y"):
        phi(ex.C[0], ex.A, np.ones((3, 1)), 2)
    with pytest.raises(ValueError, match="positive integer"):
        theta(ex.C[0], ex.A, 0)
    with pytest.raises(ValueError, match="K must have shape"):
        delayed_loop_matrices(ex.A, ex.B, np.ones((1, 2)), ex.E, 2)
    with pytest.raises(ValueError, match="square"):
        delayed_loop_spectral_radius(np.ones((2, 3)), ex.B, ex.K, 2)
