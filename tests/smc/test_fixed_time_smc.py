"""The fixed-time terminal sliding mode: sign-keeping powers, the guard, the law and its bounds."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from ftcbook.smc.fault_matrix import ThesisExample, Variant, simulate_example
from ftcbook.smc.fixed_time_smc import FixedTimeTSM, polyakov_bound

TSM = ThesisExample().tsm


@given(st.floats(-3, 3), st.floats(-3, 3))
def test_manifold_uses_real_odd_powers(e1, e2):
    s = TSM.manifold(e1, e2)
    # odd symmetry, and agreement with the real roots (cube root for gamma2 = 7/5 is not needed)
    assert np.isclose(TSM.manifold(-e1, -e2), -s, atol=1e-12)
    real = e1 + 0.2 * np.sign(e1) * abs(e1) ** (23 / 11) + 10 * np.sign(e2) * abs(e2) ** 1.4
    assert np.isclose(s, real, rtol=1e-12, atol=1e-12) and np.isfinite(s)


# finite differences are poor where |e2|^(2/5) has no derivative: e2 stays away from 0, so that
# every drawn example asserts (an `if` around the assertion let examples pass untested)
@given(st.floats(-2, 2), st.floats(-2, 2).filter(lambda v: abs(v) > 1e-3), st.floats(-2, 2),
       st.floats(0.5, 1.5), st.floats(-1, 1))
def test_law_gives_the_reaching_dynamics(e1, e2, f, g, d):
    """ds/dt along de2/dt = f + g u + d equals -mu (b1 s^x1 + b2 s^x2), eq. (4.12)."""
    u = TSM.control(e1, e2, f, g, 0.0, d)
    de2 = f + g * u + d
    h = 1e-7
    ds = (TSM.manifold(e1 + h * e2, e2 + h * de2)
          - TSM.manifold(e1 - h * e2, e2 - h * de2)) / (2 * h)
    expected = -TSM.guard(e2) * TSM.reaching(TSM.manifold(e1, e2))
    assert np.isclose(ds, expected, rtol=1e-4, atol=1e-5)


def test_guard_is_continuous_and_its_ratio_bounded():
    e2 = np.concatenate([[0.0], np.logspace(-14, 0, 400)])
    w = e2 ** 0.4
    mu = TSM.guard(e2)
    assert mu[0] == 0 and np.all((mu >= 0) & (mu <= 1))
    assert np.allclose(mu[w >= TSM.tau], 1.0)
    ratio = TSM.guard_ratio(e2)
    assert np.isclose(ratio[0], np.pi / (2 * TSM.tau))
    assert np.allclose(ratio[1:], mu[1:] / w[1:], rtol=1e-9)
    assert ratio.max() <= np.pi / (2 * TSM.tau) + 1e-9


def test_polyakov_bound_dominates_exact_reaching_times():
    bound = TSM.reaching_time_bound()
    times = [TSM.reaching_time(s0) for s0 in np.logspace(-4, 6, 30)]
    assert max(times) < bound and times == sorted(times)
    # exact time against direct integration of ds/dt = -(b1 s^x1 + b2 s^x2)
    sol = solve_ivp(lambda t, s: -TSM.reaching(s), (0, 5), [3.0], dense_output=True,
                    events=lambda t, s: s[0] - 1e-9, rtol=1e-10, atol=1e-12)
    exact = TSM.reaching_time(3.0) - TSM.reaching_time(1e-9)
    assert np.isclose(sol.t_events[0][0], exact, rtol=1e-5)
    assert np.isfinite(TSM.sliding_time()) and TSM.sliding_time(1.0) < TSM.sliding_time()


def test_nominal_loop_reaches_the_manifold_in_finite_time():
    ex = dataclasses.replace(ThesisExample(), zeta0=(0.0, 0.0), theta_hat0=1.0, x_hat0=(0.0, 0.0),
                             theta=(1.0, 1.0), reference=(1.0, 1.0), t_final=10.0, t_switch=5.0)
    run = simulate_example(ex, [Variant("nominal")], sample_time=None)["nominal"]
    s0 = abs(run.s[0])
    t_reach = run.t[np.argmax(np.abs(run.s) < 1e-6)]
    assert s0 > 0.5 and np.abs(run.s[run.t >= t_reach]).max() < 1e-5
    assert t_reach <= TSM.reaching_time_bound()


def test_invalid_parameters_are_refused():
    ok = dict(alpha1=0.2, alpha2=10.0, gamma1=(23, 11), gamma2=(7, 5), beta1=1.0, beta2=1.0,
              xi1=(11, 15), xi2=(13, 7))
    for key, bad, msg in [("gamma1", (9, 5), "gamma1 = 9/5 must exceed 2"),
                          ("gamma2", (5, 7), "gamma2 = 5/7 must exceed 1"),
                          ("gamma2", (4, 3), "odd integer"),
                          ("xi1", (13, 7), "xi1 = 13/7 must be below 1"),
                          ("xi2", (11, 15), "xi2 = 11/15 must exceed 1"),
                          ("alpha2", 0.0, "alpha2 must be a positive"),
                          ("beta1", -1.0, "beta1 must be a positive"),
                          ("beta2", np.nan, "beta2 must be a positive")]:
        with pytest.raises(ValueError, match=msg):
            FixedTimeTSM(**{**ok, key: bad})
    with pytest.raises(ValueError, match="tau must be a positive"):
        FixedTimeTSM(**ok, tau=0.0)
    with pytest.raises(ValueError, match="non-zero"):
        TSM.control(0.1, 0.1, 0.0, 0.0)
    with pytest.raises(ValueError, match="p k < 1"):
        polyakov_bound(1, 1, 1.2, 1.5, 1)
    with pytest.raises(ValueError, match="q k > 1"):
        polyakov_bound(1, 1, 0.5, 0.9, 1)
    with pytest.raises(ValueError, match="alpha must be a positive"):
        polyakov_bound(0, 1, 0.5, 1.5, 1)


@given(st.floats(-3, 3).filter(lambda v: abs(v) > 1e-6))
def test_manifold_velocity_puts_the_point_on_s_equal_zero(e1):
    e2 = TSM.manifold_velocity(e1)
    assert abs(TSM.manifold(e1, e2)) < 1e-12 * (1 + abs(e1) ** (23 / 11))
    assert np.sign(e2) == -np.sign(e1)   # the manifold runs through the 2nd and 4th quadrants


@given(st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2), st.floats(0.5, 1.5),
       st.floats(-1, 1), st.floats(-1, 1))
def test_lyapunov_rate_is_the_closed_form_plus_the_disturbance_error(e1, e2, f, g, d, d_hat):
    """s ds/dt = -mu s (b1 s^x1 + b2 s^x2) + s a2 g2 |e2|^(g2-1) (d - d_hat), from (4.10)."""
    s = TSM.manifold(e1, e2)
    extra = s * 10 * 1.4 * abs(e2) ** 0.4 * (d - d_hat)
    closed = -TSM.guard(e2) * s * TSM.reaching(s) + extra
    got = TSM.lyapunov_rate(e1, e2, f, g, 0.0, d, d_hat)
    assert np.isclose(got, closed, rtol=1e-9, atol=1e-9 * (1 + abs(closed)))


def test_lyapunov_rate_matches_v_along_a_trajectory():
    """d(s^2/2)/dt by finite differences of an integrated closed loop (f = x1, g = 1.2, d = 0.3,
    d_hat = 0.3): independent of the chain rule in lyapunov_rate."""
    def rhs(_, y):
        e1, e2 = y
        return [e2, (1 + e1) + 1.2 * TSM.control(e1, e2, 1 + e1, 1.2, 0.0, 0.3) + 0.3]

    t = np.linspace(0, 0.2, 401)
    sol = solve_ivp(rhs, (0, 0.2), [0.8, 0.4], t_eval=t, rtol=1e-11, atol=1e-13)
    e1, e2 = sol.y
    V = 0.5 * TSM.manifold(e1, e2) ** 2
    fd = np.gradient(V, t, edge_order=2)
    rate = TSM.lyapunov_rate(e1, e2, 1 + e1, 1.2, 0.0, 0.3, 0.3)
    assert np.all(rate < 0)
    assert np.allclose(fd[2:-2], rate[2:-2], rtol=1e-4)


def test_lyapunov_rate_vanishes_on_the_manifold_and_on_e2_zero():
    e1 = np.array([-1.0, -0.3, 0.5, 2.0])
    on = TSM.lyapunov_rate(e1, TSM.manifold_velocity(e1), 1.0, 1.3)
    assert np.all(np.abs(on) < 1e-12)
    off = TSM.lyapunov_rate(e1, 0.0, 1.0, 1.3)       # the guard: mu(0) = sin 0 = 0
    assert np.all(off == 0.0) and np.all(TSM.manifold(e1, 0.0) != 0)
    assert TSM.lyapunov_rate(1.0, 0.3, 2.0, 1.3) < -1


@pytest.mark.parametrize("bad", ["e1", "e2", "d", "d_hat"])
def test_lyapunov_rate_refuses_non_finite_input(bad):
    args = {"e1": 0.1, "e2": 0.2, "f": 0.0, "g": 1.0, "xdd": 0.0, "d": 0.0, "d_hat": 0.0}
    args[bad] = np.nan
    with pytest.raises(ValueError, match=bad):
        TSM.lyapunov_rate(**args)
    with pytest.raises(ValueError, match="e1"):
        TSM.manifold_velocity([0.0, np.inf])
