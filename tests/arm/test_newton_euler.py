"""Newton-Euler dynamics: structural properties, independent of any other library."""

import numpy as np
import pytest

from ftcbook.arm.newton_euler import (
    bias_terms,
    forward_dynamics,
    gravity_torques,
    inverse_dynamics,
    mass_matrix,
)

RNG = np.random.default_rng(7)
Q, QD, QDD = RNG.uniform(-np.pi, np.pi, (3, 200, 3))


def test_batch_equals_one_at_a_time(arm):
    batch = inverse_dynamics(arm, Q, QD, QDD)
    single = np.array([inverse_dynamics(arm, q, qd, qdd) for q, qd, qdd in zip(Q, QD, QDD,
                                                                                strict=True)])
    np.testing.assert_allclose(batch, single, atol=1e-13)


def test_mass_matrix_symmetric_positive_definite(arm):
    M = mass_matrix(arm, Q)
    np.testing.assert_allclose(M, M.transpose(0, 2, 1), atol=1e-13)
    assert np.linalg.eigvalsh(M).min() > 0


def test_decomposition_of_eq_3_26(arm):
    lhs = inverse_dynamics(arm, Q, QD, QDD)
    rhs = np.einsum("nij,nj->ni", mass_matrix(arm, Q), QDD) + bias_terms(arm, Q, QD) \
        + gravity_torques(arm, Q)
    np.testing.assert_allclose(lhs, rhs, atol=1e-12)


def test_power_balance(arm):
    # qd . V(q, qd) = 1/2 qd^T (dM/dt) qd: the Coriolis terms do no work beyond the change of M.
    h = 1e-6
    dM = (mass_matrix(arm, Q + h * QD) - mass_matrix(arm, Q - h * QD)) / (2 * h)
    lhs = np.einsum("ni,ni->n", QD, bias_terms(arm, Q, QD))
    rhs = 0.5 * np.einsum("ni,nij,nj->n", QD, dM, QD)
    np.testing.assert_allclose(lhs, rhs, atol=1e-7)


def test_gravity_is_gradient_of_potential(arm):
    from ftcbook.arm.kinematics import link_transforms

    def potential(q):
        T = link_transforms(arm, q)
        com = np.einsum("nkij,kj->nki", T[:, :3, :3, :3], arm.com) + T[:, :3, :3, 3]
        return arm.gravity * np.einsum("k,nk->n", arm.masses, com[:, :, 1])

    h = 1e-6
    grad = np.stack([(potential(Q + h * e) - potential(Q - h * e)) / (2 * h) for e in np.eye(3)],
                    axis=1)
    np.testing.assert_allclose(gravity_torques(arm, Q), grad, atol=1e-6)


def test_forward_dynamics_inverts_inverse_dynamics(arm):
    tau = inverse_dynamics(arm, Q, QD, QDD)
    np.testing.assert_allclose(forward_dynamics(arm, Q, QD, tau), QDD, atol=1e-9)


def test_bad_input(arm):
    with pytest.raises(ValueError, match="shape"):
        inverse_dynamics(arm, np.zeros(3), np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="batch sizes differ"):
        inverse_dynamics(arm, np.zeros((4, 3)), np.zeros((5, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="finite"):
        mass_matrix(arm, [0.0, np.nan, 0.0])
