"""The discrete terminal sliding-mode loop (thesis eqs 5.8–5.23) and its robot plant."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from ftcbook.control.signed_power import signed_power
from ftcbook.replanning.discrete_tsm import (
    DiscreteTSM,
    convergence_time_printed,
    guarded_inverse_power,
    reaching_band,
    reaching_limit,
    time_to_reach,
)
from ftcbook.replanning.holonomic_robot import HolonomicRobot, input_uncertainty, simulate

TSM = DiscreteTSM()
ROBOT = HolonomicRobot()


def run(e1_0, e2_0, r_star=None, d=(0.0, 0.0), n=300):
    r_star = np.zeros((n + 2, 2)) if r_star is None else r_star
    v0 = (r_star[1] - r_star[0]) / ROBOT.h
    x0 = np.array([r_star[0] + e1_0, v0 + e2_0])
    return simulate(ROBOT, TSM, r_star, r_star[: n + 1], x0, *d)


def test_disturbance_free_loop_stays_on_the_manifold():
    e1_0 = np.array([-1.0, 0.6])
    on = run(e1_0, -TSM.beta * signed_power(e1_0, TSM.gamma))   # s_0 = 0
    assert np.abs(on.s[0]).max() < 1e-15
    band = reaching_band(TSM)
    assert np.abs(on.s).max() <= band * 1.001
    assert np.abs(on.e1[-1]).max() < 0.01 * np.abs(e1_0).max()   # and e1 decays along it


def test_off_the_manifold_s_shrinks_until_the_band_then_stays():
    tr = run(np.array([-1.0, -0.6]), np.array([0.0, 0.0]))
    a = np.abs(tr.s)
    band = reaching_band(TSM)
    inside = a <= band * 1.001
    first = inside.argmax(axis=0)
    for i in range(2):
        assert inside[first[i]:, i].all()
        assert np.all(np.diff(a[: first[i] + 1, i]) < 0)


def test_sliding_variable_obeys_eq_5_22_with_a_moving_set_point():
    n = 300
    t = np.arange(n + 2) * ROBOT.h
    r_star = np.column_stack([0.5 * np.sin(0.7 * t), 0.2 * t])
    tr = run(np.array([0.3, -0.2]), np.array([0.1, 0.0]), r_star=r_star, n=n)
    ds = tr.s[1:] - tr.s[:-1]
    assert np.allclose(ds, -TSM.reaching(tr.s[:-1]), atol=1e-12)


def test_increment_matches_explicit_controller_and_plant():
    d1, d2 = input_uncertainty(300, 2.0, seed=3)
    tr = run(np.array([-1.0, -0.6]), np.zeros(2), d=(d1, d2))
    e2 = tr.x2 - 0.0
    pred = e2[:-1] + TSM.increment(tr.eps1, tr.eps2) + d2
    assert np.allclose(pred, e2[1:], atol=1e-12)


@given(st.floats(-2, 2), st.floats(-2, 2))
def test_jacobian_matches_finite_differences(e1, e2):
    s = TSM.manifold(e1, e2)
    if abs(s) < 1e-2 or abs(e1) < 1e-3 or abs(e1 + TSM.h * e2) < 1e-3:
        return  # derivatives of the fractional powers are steep there
    P, Q = TSM.jacobian(e1, e2)
    eps = 1e-7
    fd1 = (TSM.increment(e1 + eps, e2) - TSM.increment(e1 - eps, e2)) / (2 * eps)
    fd2 = (TSM.increment(e1, e2 + eps) - TSM.increment(e1, e2 - eps)) / (2 * eps)
    assert np.isclose(P, fd1, rtol=1e-5, atol=1e-7)
    assert np.isclose(-Q, fd2, rtol=1e-5, atol=1e-7)


def test_guard_is_bounded_continuous_and_exact_outside():
    a, tau = TSM.a, 0.05
    s = np.concatenate([[0.0], np.logspace(-12, 1, 400)])
    g = guarded_inverse_power(s, a, tau)
    assert np.all(np.isfinite(g)) and g.max() <= np.pi / (2 * tau) + 1e-12
    assert np.isclose(g[0], np.pi / (2 * tau))
    outside = s ** (1 - a) > tau
    assert np.allclose(g[outside], s[outside] ** (a - 1))
    edge = tau ** (1 / (1 - a))
    lo, hi = guarded_inverse_power([edge * (1 - 1e-9), edge * (1 + 1e-9)], a, tau)
    assert np.isclose(lo, hi, rtol=1e-6)
    assert np.isinf(guarded_inverse_power(0.0, a, None))


def test_convergence_time_formula_and_its_sign():
    beta, e0 = 2.0, 1.0

    def hit(gamma, tol):
        def ev(t, y):
            return abs(y[0]) - tol
        ev.terminal = True
        sol = solve_ivp(lambda t, y: -beta * signed_power(y, gamma), (0, 50), [e0],
                        events=ev, rtol=1e-11, atol=1e-14)
        return sol.t_events[0][0] if len(sol.t_events[0]) else np.inf

    g_lt = 9 / 11
    assert np.isclose(hit(g_lt, 1e-9), time_to_reach(e0, beta, g_lt, 1e-9), rtol=1e-6)
    assert np.isclose(time_to_reach(e0, beta, g_lt, 1e-40), time_to_reach(e0, beta, g_lt),
                      rtol=1e-6)   # finite: the tail to zero is short for γ < 1
    assert np.isclose(convergence_time_printed(e0, beta, g_lt), -time_to_reach(e0, beta, g_lt))
    g_gt = 11 / 9
    assert np.isinf(time_to_reach(e0, beta, g_gt))
    assert np.isclose(hit(g_gt, 1e-3), time_to_reach(e0, beta, g_gt, 1e-3), rtol=1e-6)
    assert hit(g_gt, 1e-3) > 3 * convergence_time_printed(e0, beta, g_gt)


def test_reaching_law_contracts_only_below_its_limit():
    lim = reaching_limit(TSM)
    for factor, grows in ((0.99, False), (1.01, True)):
        s = np.array([factor * lim])
        assert (abs(s - TSM.reaching(s))[0] > s[0]) == grows


@pytest.mark.parametrize("kwargs, match", [
    ({"q": 10, "p": 9}, "odd integer"),
    ({"q": 9, "p": 11}, "must exceed 1"),
    ({"n1": 5, "m1": 3}, "below 1"),
    ({"n2": 3, "m2": 5}, "must exceed 1"),
    ({"n1": 3, "m1": 4}, "odd integer"),
    ({"beta": 0.0}, "beta must be a positive"),
    ({"alpha2": -1.0}, "alpha2 must be a positive"),
    ({"h": 0.0}, "sampling time h"),
    ({"h": -0.03}, "sampling time h"),
])
def test_invalid_parameters_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DiscreteTSM(**kwargs)


def test_non_invertible_input_gain_is_refused_and_matrix_gain_works():
    e1, e2, f = np.array([0.2, -0.1]), np.array([0.0, 0.3]), np.array([0.1, 0.2])
    with pytest.raises(ValueError, match="invertible"):
        TSM.control(e1, e2, f, np.array([1.0, 0.0]))
    with pytest.raises(ValueError, match="not invertible"):
        TSM.control(e1, e2, f, np.array([[1.0, 2.0], [2.0, 4.0]]))
    G = np.array([[2.0, 0.5], [0.1, 3.0]])
    u = TSM.control(e1, e2, f, G)
    assert np.allclose(f + G @ u, f + np.diag([1.0, 1.0]) @ TSM.control(e1, e2, f, 1.0))
    with pytest.raises(ValueError, match="h must be positive"):
        HolonomicRobot(h=0.0)
    with pytest.raises(ValueError, match="velocity_time_constant"):
        HolonomicRobot(velocity_time_constant=-1.0)
    with pytest.raises(ValueError, match="controller assumes"):
        simulate(HolonomicRobot(h=0.01), TSM, np.zeros((4, 2)), np.zeros((3, 2)),
                 np.zeros((2, 2)))


def test_discrete_manifold_times_by_hand():
    """de1/dt = -beta sig(e1)^gamma from |e0| to tol: (|e0|^(1-g) - tol^(1-g))/(beta (1-g))."""
    assert time_to_reach(-1.0, 2.0, 0.5) == pytest.approx(1.0, rel=1e-15)
    assert time_to_reach(1.0, 2.0, 0.5, tol=0.25) == pytest.approx(0.5, rel=1e-15)
    assert time_to_reach(1.0, 2.0, 1.0, tol=np.exp(-4)) == pytest.approx(2.0, rel=1e-14)
    assert time_to_reach(1.0, 2.0, 11 / 9, tol=0.5) == pytest.approx(
        (2 ** (2 / 9) - 1) * 9 / 4, rel=1e-14)
    assert time_to_reach(1.0, 2.0, 11 / 9) == np.inf
    # eq. (5.14) as printed: -(1/beta) |e0|^(1-g)/(1-g) = -8^(2/3)/(2 * 2/3) = -3
    assert convergence_time_printed(-8.0, 2.0, 1 / 3) == pytest.approx(-3.0, rel=1e-14)
