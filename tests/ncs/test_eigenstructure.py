"""Tests of the eigenstructure-assignment decoupling (Lemma 2 of the NCS FDI paper)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.signal import place_poles

from ftcbook.ncs import eigenstructure as es
from ftcbook.ncs import observer as no

PHI = expm(np.ones((2, 2)))
GD = np.array([[1.0], [1.0]])


def random_plant(seed: int, n: int, m: int, q: int = 1):
    rng = np.random.default_rng(seed)
    Phi = expm(0.6 * rng.normal(size=(n, n)))
    C = rng.normal(size=(m, n))
    Gd = rng.normal(size=(n, q))
    Gf = rng.normal(size=(n, 2))
    D = rng.normal(size=(m, 2))
    return no.make_plant(Phi, rng.normal(size=(n, 1)), Gd, Gf, C, D, 0.5)


def test_example_q_and_published_gain():
    Q = es.admissible_q(PHI, np.eye(2), GD, 1)
    assert Q.shape == (1, 2)
    assert np.allclose(np.abs(Q), np.sqrt(0.5)) and Q[0, 0] * Q[0, 1] < 0
    L = no.observer_matrix(PHI, np.eye(2), [[20.41, 19.41], [19.41, 20.41]], 1)
    assert np.allclose(np.sort(np.linalg.eigvals(L).real), [0.0, 2.0], atol=1e-4)


@settings(max_examples=25)
@given(seed=st.integers(0, 10_000), extra=st.integers(0, 1), tau=st.integers(0, 2),
       poles=st.lists(st.floats(-0.9, 0.9), min_size=5, max_size=5, unique=True))
def test_left_assignment_decouples_random_systems(seed, extra, tau, poles):
    n = tau + 2 + extra  # C = I: tau + 1 disturbance conditions leave n - tau - 1 rows of Q
    plant = random_plant(seed, n, n)
    plant = no.make_plant(plant.Phi, plant.Gamma, plant.Gamma_d, plant.Gamma_f, np.eye(n),
                          plant.D, plant.T)
    Q = es.admissible_q(plant.Phi, plant.C, plant.Gamma_d, tau)
    poles = np.array(poles)
    if np.min(np.abs(np.subtract.outer(poles, poles)) + np.eye(5)) < 0.05:
        poles = np.linspace(-0.8, 0.8, 5)
    free = poles[: n - Q.shape[0]]
    d = es.decoupled_observer(plant.Phi, plant.C, plant.Gamma_d, tau, free, Q=Q)
    # spectrum by numpy: the assigned zeros plus the requested eigenvalues
    want = np.sort_complex(np.concatenate([np.zeros(Q.shape[0]), free]).astype(complex))
    assert np.allclose(np.sort_complex(np.linalg.eigvals(d.L)), want, atol=1e-6)
    assert np.linalg.norm(Q @ plant.C @ d.L) < 1e-8 * max(1, np.linalg.norm(d.F))
    # G_rd = 0: impulse response and frequency grid
    Grd = no.g_rd(plant, d.F, Q, tau)
    scale = max(1.0, np.linalg.norm(d.F)) * np.linalg.norm(plant.Gamma_d)
    assert np.abs(no.markov_parameters(Grd, 12)).max() < 1e-8 * scale
    assert no.frequency_gain(Grd, 200)[1].max() < 1e-8 * scale
    # ... and G_rf is not identically zero
    assert np.abs(no.markov_parameters(no.g_rf(plant, d.F, Q, tau), 6)).max() > 1e-6


@settings(max_examples=20)
@given(seed=st.integers(0, 10_000))
def test_left_assignment_against_place_poles(seed):
    rng = np.random.default_rng(seed)
    Phi = expm(0.5 * rng.normal(size=(3, 3)))
    G = rng.normal(size=(2, 3))
    H = rng.normal(size=(1, 2)) @ G @ np.linalg.inv(Phi)  # H Phi in the row space of G
    a = es.assign_left_eigenvectors(Phi, G, H, [0.1, -0.4])
    assert np.allclose(np.sort(np.linalg.eigvals(a.L).real), [-0.4, 0.0, 0.1], atol=1e-7)
    assert np.linalg.norm(H @ a.L) < 1e-9 * max(1, np.linalg.norm(a.F))
    # scipy's place_poles reaches the same spectrum, but not the left eigenvector H
    K = place_poles(Phi.T, G.T, [0.1, -0.4, 0.0]).gain_matrix.T
    assert np.allclose(np.sort(np.linalg.eigvals(Phi - K @ G).real), [-0.4, 0.0, 0.1], atol=1e-8)


def test_right_assignment_example_and_insufficiency_of_case_2():
    d = es.decoupled_observer(PHI, np.eye(2), GD, 1, [0.3], Q=[[1, -1]], mode="right")
    assert np.linalg.norm(d.L @ GD) < 1e-10
    plant = no.make_plant(PHI, [[1.0], [0.0]], GD, np.eye(2), np.eye(2), np.zeros((2, 2)), 1.0)
    assert no.frequency_gain(no.g_rd(plant, d.F, [[1, -1]], 1), 100)[1].max() < 1e-10
    # a 3-state system where every printed condition of case 2 holds but G_rd != 0
    plant = random_plant(3, 3, 3)
    Phi, Gd = plant.Phi, plant.Gamma_d
    Q = np.linalg.svd(np.hstack([Gd, Phi @ Gd]).T)[2][-1:]  # Q Gd = 0 and Q Phi Gd = 0
    dr = es.decoupled_observer(Phi, np.eye(3), Gd, 1, [0.2, -0.3], Q=Q, mode="right")
    res = es.lemma2_residuals(Phi, np.eye(3), Gd, 1, dr.F, Q)
    assert res["H Gamma_d"] < 1e-10 and res["L Gamma_d"] < 1e-8
    assert res["H F C Phi^(i-tau-1) Gamma_d"] < 1e-8
    p3 = no.make_plant(Phi, plant.Gamma, Gd, plant.Gamma_f, np.eye(3), np.zeros((3, 2)), 0.5)
    assert np.abs(no.markov_parameters(no.g_rd(p3, dr.F, Q, 1), 8)).max() > 1e-3


def test_printed_sum_condition_is_not_enough_for_tau_2():
    # Q meets the printed (summed) condition but not the term-by-term one: G_rd != 0
    plant = random_plant(7, 3, 3)
    Phi, Gd, tau = plant.Phi, plant.Gamma_d, 2
    S = Phi @ Gd + Phi @ Phi @ Gd
    Q = np.linalg.svd(np.hstack([Gd, S]).T)[2][-1:]
    with pytest.raises(es.DecouplingInfeasible):
        es.decoupled_observer(Phi, np.eye(3), Gd, tau, [0.2, 0.1], Q=Q)
    a = es.assign_left_eigenvectors(Phi, np.eye(3) @ np.linalg.matrix_power(
        np.linalg.inv(Phi), tau), Q, [0.2, 0.1])
    res = es.lemma2_residuals(Phi, np.eye(3), Gd, tau, a.F, Q)
    assert res["H F C sum Phi^(i-tau-1) Gamma_d (sum, as printed)"] < 1e-8
    assert res["H F C Phi^(i-tau-1) Gamma_d"] > 1e-3
    assert np.abs(no.markov_parameters(no.g_rd(plant, a.F, Q, tau), 8)).max() > 1e-3


def test_too_many_delay_conditions_is_infeasible():
    plant = random_plant(1, 3, 3)
    with pytest.raises(es.DecouplingInfeasible, match="trivial"):
        es.admissible_q(plant.Phi, np.eye(3), plant.Gamma_d, 2)


def test_errors():
    with pytest.raises(ValueError, match="singular"):
        es.check_system(np.diag([1.0, 0.0]), np.eye(2), GD, 1)
    with pytest.raises(ValueError, match="unobservable"):
        es.check_system(np.diag([0.5, 0.7]), [[1.0, 0.0]], GD, 1)
    with pytest.raises(ValueError, match="non-negative integer"):
        es.check_system(PHI, np.eye(2), GD, 1.5)
    with pytest.raises(ValueError, match="columns"):
        es.check_system(PHI, np.eye(3), GD, 1)
    with pytest.raises(ValueError, match="rows"):
        es.check_system(PHI, np.eye(2), np.ones((3, 1)), 1)
    with pytest.raises(ValueError, match="finite"):
        es.check_system(PHI * np.nan, np.eye(2), GD, 1)
    with pytest.raises(es.DecouplingInfeasible, match="no Q"):
        es.admissible_q(PHI, np.eye(2), np.eye(2), 1)
    with pytest.raises(es.DecouplingInfeasible, match="row space"):
        es.assign_left_eigenvectors(PHI, [[1.0, 0.0]], [[1.0, 0.0]], [0.2])
    with pytest.raises(es.DecouplingInfeasible, match="not zero"):
        es.decoupled_observer(PHI, np.eye(2), GD, 1, [0.3], Q=[[1.0, 0.0]])
    with pytest.raises(ValueError, match="unit circle"):
        es.decoupled_observer(PHI, np.eye(2), GD, 1, [1.5], Q=[[1, -1]])
    with pytest.raises(ValueError, match="expected 1 free"):
        es.decoupled_observer(PHI, np.eye(2), GD, 1, [0.1, 0.2], Q=[[1, -1]])
    with pytest.raises(ValueError, match="conjugate"):
        es.assign_left_eigenvectors(expm(np.eye(3)), np.eye(3), [[1.0, 0, 0]], [0.1 + 0.1j, 0.2])
    with pytest.raises(es.DecouplingInfeasible, match="rank deficient"):
        es.assign_right_eigenvectors(PHI, [[1.0, -1.0]], GD, [0.2])
    with pytest.raises(ValueError, match="mode"):
        es.decoupled_observer(PHI, np.eye(2), GD, 1, [0.3], mode="both")


def test_decoupling_tolerance_is_relative_with_floor_one():
    """Step 1 accepts ``Q C Gamma_d`` only within ``1e-9 max(1, ||Q C|| ||Gamma_d||)``: with unit
    norms a residue of 1.5e-9 is refused, and so is 1.5e-6 when the norms' product is 1e3."""
    gd = np.array([[1.0], [0.0]])
    for scale in (1.0, 1e3):
        with pytest.raises(es.DecouplingInfeasible, match="is not zero"):
            es.decoupled_observer(PHI, np.eye(2), scale * gd, 1, [0.2], Q=[[1.5e-9, 1.0]])


def test_left_assignment_refuses_unstable_poles_unless_told():
    """Poles on or outside the unit circle are refused by default; with ``require_stable=False``
    they are placed: the gain still makes ``H`` a left eigenvector for 0 and the rest of the
    spectrum is the requested one, unstable pole included."""
    rng = np.random.default_rng(8)
    Phi = expm(0.5 * rng.normal(size=(3, 3)))
    G = rng.normal(size=(2, 3))
    H = rng.normal(size=(1, 2)) @ G @ np.linalg.inv(Phi)
    with pytest.raises(ValueError, match="unit circle"):
        es.assign_left_eigenvectors(Phi, G, H, [1.3, -0.4])
    a = es.assign_left_eigenvectors(Phi, G, H, [1.3, -0.4], require_stable=False)
    assert np.allclose(np.sort(np.linalg.eigvals(a.L).real), [-0.4, 0.0, 1.3], atol=1e-7)
    assert np.linalg.norm(H @ a.L) < 1e-9 * max(1, np.linalg.norm(a.F))
