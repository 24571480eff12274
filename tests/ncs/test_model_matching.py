"""Tests of the isolation filters: exact inverse (13) and H-infinity model matching (14)."""

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftcbook.ncs import model_matching as mm
from ftcbook.ncs.observer import frequency_gain, markov_parameters


def random_stable(seed, n=3, p=2, m=2):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    A *= rng.uniform(0.3, 0.9) / max(abs(np.linalg.eigvals(A)))
    return ct.ss(A, rng.normal(size=(n, m)), rng.normal(size=(p, n)), rng.normal(size=(p, m)),
                 dt=1.0)


@settings(max_examples=10)
@given(seed=st.integers(0, 10_000))
def test_sdp_norm_matches_frequency_sweep(seed):
    G = random_stable(seed)
    gamma = mm.hinf_norm_sdp(G)
    sweep = frequency_gain(G, 20000)[1].max()
    assert sweep <= gamma * (1 + 1e-6) + 1e-7
    assert gamma <= sweep * (1 + 2e-3) + 1e-6  # the sweep can only miss a sharp peak by a little


def test_model_matching_exact_case_and_lower_bound():
    # G = z^-1 I, Lambda = z^-1 I: P = I matches exactly
    G = ct.ss(np.zeros((2, 2)), np.eye(2), np.eye(2), np.zeros((2, 2)), dt=1.0)
    res = mm.fir_model_matching(G, G, 0)
    assert res.gamma < 1e-3 and np.allclose(res.taps[0], np.eye(2), atol=1e-3)
    # one residual, two faults, Lambda = I: J >= 1 for every P, and the optimum is 1
    G1 = ct.ss([[0.5]], [[1.0, 0.5]], [[1.0]], [[0.2, -0.3]], dt=1.0)
    for order in (0, 2):
        r = mm.fir_model_matching(G1, np.eye(2), order)
        sweep = frequency_gain(r.error_system, 4000)[1].max()
        assert abs(r.gamma - 1) < 1e-5 and abs(sweep - r.gamma) < 1e-5


def test_model_matching_improves_on_zero_filter():
    # minimum phase (zeros = eig(A - B D^-1 C) = {-0.1, -0.3}): an FIR P approximates G^-1
    G = ct.ss([[0.5, 0.0], [0.0, 0.2]], np.eye(2), [[0.6, 0.0], [0.1, 0.5]], np.eye(2), dt=1.0)
    r1 = mm.fir_model_matching(G, np.eye(2), 1)
    r = mm.fir_model_matching(G, np.eye(2), 3)
    assert r.gamma < 0.1 and r.gamma <= r1.gamma + 1e-6  # P = 0 gives exactly 1
    assert abs(frequency_gain(r.error_system, 8000)[1].max() - r.gamma) < 2e-3 * r.gamma
    E = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), np.eye(2), dt=1.0) \
        - ct.series(G, r.filter)
    assert abs(frequency_gain(E, 8000)[1].max() - r.gamma) < 2e-3 * r.gamma


def test_non_minimum_phase_zero_bounds_model_matching():
    nmp = ct.ss([[0.5]], [[1.0]], [[-1.5]], [[1.0]], dt=1.0)  # (z - 2)/(z - 0.5)
    r = mm.fir_model_matching(nmp, [[1.0]], 3)
    assert r.gamma > 1 - 1e-5  # (1 - P G)(2) = 1 and the maximum modulus principle


def test_exact_inverse_diagonalises():
    G = ct.ss([[0.5, 0.0], [0.0, 0.2]], np.eye(2), [[1.0, 0.0], [0.3, 1.0], [0.1, 0.2]],
              [[0.0, 0.0], [0.0, 1.0], [0.0, 0.5]], dt=1.0)
    P, delays = mm.exact_inverse(G)
    assert delays == [1, 0]
    mk = markov_parameters(mm.minimal(ct.series(G, P)), 6)
    want = np.zeros((6, 2, 2))
    want[0, 1, 1] = 1.0
    want[1, 0, 0] = 1.0
    assert np.allclose(mk, want, atol=1e-9)


def test_minimal_realisation_keeps_response():
    G = random_stable(2)
    big = ct.ss(np.block([[G.A, np.zeros((3, 2))], [np.zeros((2, 3)), 0.4 * np.eye(2)]]),
                np.vstack([G.B, np.zeros((2, 2))]), np.hstack([G.C, np.ones((2, 2))]), G.D,
                dt=1.0)
    small = mm.minimal(big)
    assert small.nstates == 3
    assert np.allclose(markov_parameters(small, 10), markov_parameters(G, 10), atol=1e-9)


def test_errors():
    G12 = ct.ss([[0.5]], [[1.0, 0.5]], [[1.0]], [[0.2, -0.3]], dt=1.0)
    with pytest.raises(ValueError, match="full column rank is impossible"):
        mm.exact_inverse(G12)
    nmp = ct.ss([[0.5]], [[1.0]], [[-1.5]], [[1.0]], dt=1.0)  # zero at z = 2
    with pytest.raises(ValueError, match="unstable"):
        mm.exact_inverse(nmp)
    with pytest.raises(ValueError, match="poles on or outside"):
        mm.hinf_norm_sdp(ct.ss([[1.2]], [[1.0]], [[1.0]], [[0.0]], dt=1.0))
    with pytest.raises(ValueError, match="discrete-time"):
        mm.hinf_norm_sdp(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))
    with pytest.raises(ValueError, match="order"):
        mm.fir_model_matching(G12, np.eye(2), -1)
    with pytest.raises(ValueError, match="Lambda must be 2 x 2"):
        mm.fir_model_matching(G12, np.eye(3), 1)
    with pytest.raises(ValueError, match="does not reach"):
        mm.exact_inverse(ct.ss([[0.5]], [[1.0, 0.0]], [[1.0], [1.0]], np.zeros((2, 2)), dt=1.0))
    with pytest.raises(ValueError, match="taps"):
        mm.fir_filter(np.zeros((2, 2)), 1.0)


def test_minimal_realisation_of_a_system_without_input_is_its_feedthrough():
    """``B = 0``: no state is reachable, the minimal realisation has none and keeps ``D``."""
    G = ct.ss(0.5 * np.eye(2), np.zeros((2, 1)), np.ones((1, 2)), [[0.3]], dt=1.0)
    small = mm.minimal(G)
    assert small.nstates == 0
    assert np.allclose(markov_parameters(small, 4).ravel(), [0.3, 0.0, 0.0, 0.0])
