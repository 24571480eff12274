"""Tests of the sampled NCS model, the delay-compensated observer (6) and its error (7)."""

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.signal import place_poles

from ftcbook.ncs import eigenstructure as es
from ftcbook.ncs import observer as no


def example():
    return no.sample_plant(np.ones((2, 2)), [[1.0], [0.0]], [[1.0], [1.0]],
                           [[0.0, 1.0], [0.0, 0.0]], np.eye(2), [[0.0, 0.0], [1.0, 0.0]], 1.0)


def random_plant(seed, n=3, m=2):
    rng = np.random.default_rng(seed)
    return no.sample_plant(0.5 * rng.normal(size=(n, n)), rng.normal(size=(n, 1)),
                           rng.normal(size=(n, 1)), rng.normal(size=(n, 2)),
                           rng.normal(size=(m, n)), rng.normal(size=(m, 2)), 0.3)


def test_zoh_against_van_loan_exponential():
    rng = np.random.default_rng(0)
    A, B = rng.normal(size=(3, 3)), rng.normal(size=(3, 4))
    p = no.sample_plant(A, B[:, :1], B[:, 1:2], B[:, 2:], np.eye(3), np.zeros((3, 2)), 0.7)
    M = expm(np.block([[A, B], [np.zeros((4, 7))]]) * 0.7)
    assert np.allclose(p.Phi, M[:3, :3]) and np.allclose(p.Gamma, M[:3, 3:4])
    assert np.allclose(p.Gamma_d, M[:3, 4:5]) and np.allclose(p.Gamma_f, M[:3, 5:])
    assert np.allclose(example().Phi, [[4.1945, 3.1945], [3.1945, 4.1945]], atol=1e-4)


def test_delay_steps():
    assert no.delay_steps(0.1, 1.0) == 1
    assert no.delay_steps(2.0, 1.0) == 2 and no.delay_steps(0.0, 1.0) == 0
    with pytest.raises(ValueError, match="delay >= 0"):
        no.delay_steps(-1.0, 1.0)


@settings(max_examples=15)
@given(seed=st.integers(0, 10_000), tau=st.integers(0, 3))
def test_state_space_g_rd_matches_eq_11(seed, tau):
    p = random_plant(seed)
    rng = np.random.default_rng(seed + 1)
    F = 0.3 * rng.normal(size=(3, 2))
    Q = rng.normal(size=(1, 2))
    z = np.exp(1j * rng.uniform(0, np.pi, 6)) * rng.uniform(1.5, 3.0, 6)
    G = no.g_rd(p, F, Q, tau)
    ss_val = np.array([np.asarray(G(zk)).reshape(1, 1) for zk in z])
    assert np.allclose(ss_val, no.eq11_response(p, F, Q, tau, z), rtol=1e-8, atol=1e-10)


@settings(max_examples=15)
@given(seed=st.integers(0, 10_000), tau=st.integers(0, 2), residual=st.sampled_from(
    ["paper", "delayed"]))
def test_simulation_matches_error_system_and_eq7(seed, tau, residual):
    p = random_plant(seed)
    rng = np.random.default_rng(seed)
    F = 0.2 * rng.normal(size=(3, 2))
    Q = rng.normal(size=(1, 2))
    K = 30
    d, f = rng.normal(size=(K, 1)), rng.normal(size=(K, 2))
    u = rng.normal(size=(K, 1))
    sim = no.simulate(p, F, Q, tau, u, d, f)
    # error dynamics (7), iterated directly
    e = no.propagate_error(p, F, tau, d, f, np.zeros(3))
    assert np.allclose(sim.e, e, atol=1e-9 * max(1, np.abs(e).max()))
    # residual from python-control's forced response of the error system
    out = ct.forced_response(no.error_system(p, F, Q, tau, residual), U=np.hstack([d, f]).T)
    r = sim.r[:, 0] if residual == "paper" else sim.r_w[:, 0]
    assert np.allclose(out.outputs[0], r, atol=1e-9 * max(1, np.abs(r).max()))
    assert np.allclose(out.outputs[1:].T, sim.e, atol=1e-9 * max(1, np.abs(e).max()))


def test_time_varying_delay_error_and_decoupling():
    p = example()
    Q = [[1.0, -1.0]]
    gains = {t: es.decoupled_observer(p.Phi, p.C, p.Gamma_d, t, [0.4], Q=Q).F for t in (0, 1, 2)}
    rng = np.random.default_rng(1)
    K = 40
    taus = rng.integers(0, 3, K)
    d, v = rng.uniform(-1, 1, (K, 1)), 0.01 * rng.normal(size=(K, 2))
    f = np.zeros((K, 2))
    x0 = np.array([0.3, 0.1])
    Kc = place_poles(p.Phi, p.Gamma, [0.5, 0.6]).gain_matrix  # the plant is unstable
    sim = no.simulate(p, gains, Q, taus, np.zeros((K, 1)), d, f, x0=x0, noise=v, feedback=Kc)
    e = no.propagate_error(p, gains, taus, d, f, x0, noise=v)
    assert np.allclose(sim.e, e, atol=1e-9 * np.abs(e).max())
    clean = no.simulate(p, gains, Q, taus, np.zeros((K, 1)), d, f, x0=x0, feedback=Kc)
    assert np.abs(clean.r[1:]).max() < 1e-9 and abs(clean.r[0, 0]) > 0.1


def test_published_observer_diverges():
    p = example()
    L = no.observer_matrix(p.Phi, p.C, [[20.41, 19.41], [19.41, 20.41]], 1)
    assert np.max(np.abs(np.linalg.eigvals(L))) > 1.99


def test_errors():
    p = example()
    F = np.eye(2)
    K = 5
    u, d, f = np.zeros((K, 1)), np.zeros((K, 1)), np.zeros((K, 2))
    with pytest.raises(ValueError, match="out of range"):
        no.simulate(p, {0: F, 1: F}, [[1, -1]], [0, 1, 2, 1, 0], u, d, f)
    with pytest.raises(ValueError, match="no gain"):
        no.simulate(p, {0: F, 2: F}, [[1, -1]], [0, 1, 2, 1, 0], u, d, f)
    with pytest.raises(ValueError, match=">= 0"):
        no.simulate(p, F, [[1, -1]], -1, u, d, f)
    with pytest.raises(ValueError, match="whole numbers"):
        no.simulate(p, F, [[1, -1]], [0.5] * K, u, d, f)
    with pytest.raises(ValueError, match="widths"):
        no.simulate(p, F, [[1, -1]], 1, u, d, np.zeros((K, 3)))
    with pytest.raises(ValueError, match="rows"):
        no.simulate(p, F, [[1, -1]], 1, u, np.zeros((K + 1, 1)), f)
    with pytest.raises(ValueError, match="positive"):
        no.sample_plant(np.eye(2), [1, 0], [1, 1], np.eye(2), np.eye(2), np.zeros((2, 2)), 0.0)
    with pytest.raises(ValueError, match="one column per fault"):
        no.sample_plant(np.eye(2), [1, 0], [1, 1], np.eye(2), np.eye(2), np.zeros((2, 3)), 1.0)
    with pytest.raises(ValueError, match="finite"):
        no.sample_plant(np.full((2, 2), np.nan), [1, 0], [1, 1], np.eye(2), np.eye(2),
                        np.zeros((2, 2)), 1.0)
    with pytest.raises(ValueError, match="unobservable"):
        no.sample_plant(np.diag([1.0, 2.0]), [1, 0], [1, 1], np.eye(2), [[1.0, 0.0]],
                        np.zeros((1, 2)), 1.0)
    with pytest.raises(ValueError, match="singular"):
        no.make_plant(np.diag([1.0, 0.0]), [1, 0], [1, 1], np.eye(2), np.eye(2),
                      np.zeros((2, 2)), 1.0)
    with pytest.raises(ValueError, match="one column per output"):
        no.observer_matrix(p.Phi, p.C, np.ones((2, 3)), 1)
    with pytest.raises(ValueError, match="residual must be"):
        no.error_system(p, F, [[1, -1]], 1, residual="other")


def test_whole_float_delays_are_delays():
    """Delays given as whole floats (``1.0``) run exactly as the integers they equal."""
    rng = np.random.default_rng(4)
    p = random_plant(4)
    F = 0.1 * rng.normal(size=(3, 2))
    K = 8
    d, f = rng.normal(size=(K, 1)), rng.normal(size=(K, 2))
    taus = [0, 1, 2, 1, 1, 0, 2, 2]
    ints = no.propagate_error(p, F, taus, d, f, np.ones(3))
    floats = no.propagate_error(p, F, np.array(taus, dtype=float), d, f, np.ones(3))
    assert np.array_equal(ints, floats)
    sim = no.simulate(p, F, [[1.0, -1.0]], np.array(taus, dtype=float), np.zeros((K, 1)), d, f)
    assert np.array_equal(sim.e, no.simulate(p, F, [[1.0, -1.0]], taus, np.zeros((K, 1)),
                                             d, f).e)
