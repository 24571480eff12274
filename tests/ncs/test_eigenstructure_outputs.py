"""Eigenstructure decoupling with fewer outputs than states, without a given Q, without a
disturbance, and with nothing left to place (the other tests all have C = I).

With C = I every row vector lies in the row space of C, so the condition ``H Phi^(tau+1) in
rowspan C`` of case 1 never binds; here it does. The plants are built so that the answer is
known: ``C = [h; h Phi^2]`` makes ``Q = (1, 0)/|h|`` the only admissible direction for tau = 1.
"""

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.linalg import expm

from ftcbook.ncs import eigenstructure as es
from ftcbook.ncs import observer as no

POLES = [0.2, -0.3]


def two_output_plant(seed: int, tau: int):
    """``(Phi, C, Gd)`` with 3 states, 2 outputs ``C = [h; h Phi^(tau+1)]`` and a disturbance
    orthogonal to ``h Phi^i``, i = 0..tau: case 1 holds for ``H = h`` and no other direction."""
    rng = np.random.default_rng(seed)
    Phi = expm(0.5 * rng.normal(size=(3, 3)))
    h = rng.normal(size=3)
    C = np.vstack([h, h @ np.linalg.matrix_power(Phi, tau + 1)])
    Gd = sla.null_space(np.vstack([h @ np.linalg.matrix_power(Phi, i) for i in range(tau + 1)]))
    return Phi, C, Gd[:, :1], h


def plant_of(Phi, C, Gd, seed=0):
    rng = np.random.default_rng(seed)
    return no.make_plant(Phi, rng.normal(size=(3, 1)), Gd, rng.normal(size=(3, 2)), C,
                         rng.normal(size=(C.shape[0], 2)), 0.5)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_left_assignment_with_two_outputs_and_three_states(seed):
    Phi, C, Gd, h = two_output_plant(seed, tau=1)
    Q = es.admissible_q(Phi, C, Gd, 1)
    np.testing.assert_allclose(Q * np.sign(Q[0, 0]), [[1 / np.linalg.norm(h), 0.0]], atol=1e-9)
    d = es.decoupled_observer(Phi, C, Gd, 1, POLES)
    assert d.F.shape == (3, 2)
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(d.L).real), [-0.3, 0.0, 0.2],
                               atol=1e-9)
    np.testing.assert_allclose(d.L, Phi - d.F @ C @ np.linalg.inv(Phi), atol=1e-12)
    assert np.linalg.norm(d.Q @ C @ d.L) < 1e-9 * max(1.0, np.linalg.norm(d.F))
    plant = plant_of(Phi, C, Gd, seed)
    scale = max(1.0, np.linalg.norm(d.F))
    assert np.abs(no.markov_parameters(no.g_rd(plant, d.F, d.Q, 1), 12)).max() < 1e-9 * scale
    assert np.abs(no.markov_parameters(no.g_rf(plant, d.F, d.Q, 1), 6)).max() > 1e-2


def test_a_generic_plant_with_fewer_outputs_has_no_left_design():
    """Two outputs, three states, tau = 0: Q C Gd = 0 and Q C Phi in rowspan C are three
    equations on the two entries of Q and two of X, which a generic plant leaves trivial; with
    C = I the same plant has a design."""
    rng = np.random.default_rng(5)
    Phi, C, Gd = expm(0.5 * rng.normal(size=(3, 3))), rng.normal(size=(2, 3)), rng.normal(
        size=(3, 1))
    with pytest.raises(es.DecouplingInfeasible, match="trivial"):
        es.admissible_q(Phi, C, Gd, 0)
    assert es.admissible_q(Phi, np.eye(3), Gd, 0).shape == (2, 3)


def test_left_assignment_with_two_outputs_and_no_delay():
    """Two outputs, no delay: the free eigenvalues' reduced output matrix has rank 1 of 2 (forced
    by the structure), which scipy's place_poles refuses; the gain is placed on its rank and
    mapped back, so the spectrum is the one asked for and the residual stays decoupled."""
    Phi, C, Gd, _ = two_output_plant(0, tau=0)
    d = es.decoupled_observer(Phi, C, Gd, 0, POLES)
    assert np.linalg.norm(d.Q @ C @ d.L) < 1e-9 and np.linalg.norm(d.Q @ C @ Gd) < 1e-12
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(d.L).real), [-0.3, 0.0, 0.2],
                               atol=1e-9)


def test_right_mode_finds_q_itself():
    """Without Q, the right-eigenvector mode takes the unit Q orthogonal to C Gd (for two
    outputs: (-(C Gd)_2, (C Gd)_1)/|C Gd|); L Gd = 0 and, with no delay, G_rd = 0."""
    rng = np.random.default_rng(7)
    C, Gd, Phi = rng.normal(size=(2, 3)), rng.normal(size=(3, 1)), expm(0.5 * rng.normal(
        size=(3, 3)))
    d = es.decoupled_observer(Phi, C, Gd, 0, POLES, mode="right")
    cg = (C @ Gd).ravel()
    want = np.array([-cg[1], cg[0]]) / np.linalg.norm(cg)
    np.testing.assert_allclose(d.Q * np.sign(d.Q[0, 0] * want[0]), [want], atol=1e-12)
    assert d.mode == "right" and np.linalg.norm(d.L @ Gd) < 1e-12
    np.testing.assert_allclose(np.sort(d.eigenvalues.real), [-0.3, 0.0, 0.2], atol=1e-9)
    assert np.abs(no.markov_parameters(no.g_rd(plant_of(Phi, C, Gd), d.F, d.Q, 0),
                                       12)).max() < 1e-12
    # one period of delay: the delayed terms of Lemma 2 no longer vanish, and it says so
    with pytest.raises(es.DecouplingInfeasible, match=r"right eigenvectors.*is not zero"):
        es.decoupled_observer(Phi, C, Gd, 1, POLES, mode="right")


def test_no_disturbance_leaves_an_ordinary_observer():
    """With no disturbance column the left null space of C Gd is everything (Q = I) and every
    eigenvalue of L is placed."""
    rng = np.random.default_rng(7)
    C, Phi = rng.normal(size=(2, 3)), expm(0.5 * rng.normal(size=(3, 3)))
    d = es.decoupled_observer(Phi, C, np.zeros((3, 0)), 0, [0.2, -0.3, 0.1], mode="right")
    np.testing.assert_array_equal(d.Q, np.eye(2))
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(Phi - d.F @ C).real), [-0.3, 0.1, 0.2],
                               atol=1e-9)


def test_nothing_left_to_place_when_h_has_full_rank():
    """H invertible: ker H is empty, no pole is free, and H L = 0 forces L = 0, F = Phi G^-1."""
    rng = np.random.default_rng(9)
    Phi, G, H = expm(0.5 * rng.normal(size=(3, 3))), rng.normal(size=(3, 3)), rng.normal(
        size=(3, 3))
    a = es.assign_left_eigenvectors(Phi, G, H, [])
    np.testing.assert_allclose(a.F, Phi @ np.linalg.inv(G), atol=1e-10)
    np.testing.assert_allclose(a.L, np.zeros((3, 3)), atol=1e-10)
    with pytest.raises(ValueError, match="expected 0 free"):
        es.assign_left_eigenvectors(Phi, G, H, [0.1])
