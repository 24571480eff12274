"""Tests of the observer race over poles: settling times against closed forms, the flip pole
against an independent root, and the loop's flip checked on both sides."""

import numpy as np
import pytest
from scipy.optimize import brentq

from ftcbook.arm import observer_sweep as osw
from ftcbook.arm.computed_torque import DOUBLE_INTEGRATOR
from ftcbook.arm.loop_studies import observer_race
from ftcbook.arm.observers import LinearObserver, full_order_observer, reduced_order_observer
from ftcbook.arm.parameters import irb120_point_mass
from ftcbook.control.linear_design import state_feedback_gain

A, B, C = DOUBLE_INTEGRATOR
K = state_feedback_gain(A, B, [-1 + 1j, -1 - 1j])
Q0 = np.radians([20.0, 30.0, -20.0])
POINT = irb120_point_mass()


def test_settling_times_closed_form():
    full = full_order_observer(A, B, C, [-5.0, -5.0])
    # e0 = (0, 1): e1 = t exp(-5t), e2 = (1 + 5t) exp(-5t) > e1, so e2 sets the time
    t_exact = brentq(lambda t: (1 + 5 * t) * np.exp(-5 * t) - 1e-3, 0.5, 5.0, xtol=1e-14)
    assert np.isclose(osw.error_settling_time(full, [0.0, 1.0], 1e-3), t_exact, atol=1e-9)
    red = reduced_order_observer(A, B, C, [-2.0])
    assert np.isclose(osw.error_settling_time(red, [0.0, 1.0], 1e-3), np.log(1e3) / 2,
                      atol=1e-9)
    assert osw.error_settling_time(red, [0.0, 1e-4], 1e-3) == 0.0


def test_settling_time_refusals():
    red = reduced_order_observer(A, B, C, [-2.0])
    with pytest.raises(ValueError, match="cannot have"):
        osw.error_settling_time(red, [0.1, 1.0])          # it measures the angle
    unstable = LinearObserver(F=[[0.5]], G=[[0.0]], H=[[0.0]], P=[[0.0], [1.0]],
                              Q=[[1.0], [0.0]], kind="reduced-order")
    with pytest.raises(ValueError, match="not stable"):
        osw.error_settling_time(unstable, [0.0, 1.0])
    with pytest.raises(ValueError, match="still above"):
        osw.error_settling_time(red, [0.0, 1.0], 1e-3, t_max=1.0)
    with pytest.raises(ValueError, match="error"):
        osw.error_settling_time(red, [0.0, np.nan])


def test_flip_pole_same_error_and_from_zero():
    same = osw.flip_pole([-5.0, -5.0])
    assert np.isclose(same["ell_star"], np.log(1e3) / same["t_full"], rtol=1e-5)
    assert 3.6 < same["ell_star"] < 3.9                   # the order flips between 2 and 5
    # both from zero, angle error 30°: reduced rate error ell q0, time log(ell q0 / tol) / ell
    q = np.radians(30.0)
    zero = osw.flip_pole([-5.0, -5.0], rate_error=0.0, angle_error=q)
    t = np.linspace(0, 5, 500001)
    e = np.maximum(np.abs(q * (1 - 5 * t) * np.exp(-5 * t)), np.abs(25 * q * t * np.exp(-5 * t)))
    t_full = t[np.nonzero(e > 1e-3)[0][-1] + 1]
    assert np.isclose(zero["t_full"], t_full, atol=2e-5)
    ell = zero["ell_star"]
    assert np.isclose(np.log(ell * q / 1e-3) / ell, zero["t_full"], rtol=1e-5)
    with pytest.raises(ValueError, match="no change of order"):
        osw.flip_pole([-5.0, -5.0], bracket=(6.0, 50.0))


def test_sweep_bracket():
    rows = [{"reduced-order pole": -p, "x": t} for p, t in ((4.0, 1.0), (1.0, 9.0), (2.0, 3.0))]
    assert osw.sweep_bracket(rows, 2.0, "x") == (2.0, 4.0)
    with pytest.raises(ValueError, match="does not cross"):
        osw.sweep_bracket(rows, 20.0, "x")


def test_reduced_sweep_and_loop_flip():
    sweep = osw.reduced_sweep(POINT, K, Q0, [1.0, 1.5])
    for row in sweep:
        ell = -row["reduced-order pole"]
        assert np.isclose(row["separated (s)"], np.log(1e3) / ell, atol=1e-9)
        assert row["in the loop (s)"] > row["separated (s)"]      # gravity coupling slows it
    full = full_order_observer(A, B, C, [-5.0, -5.0])
    flip = osw.loop_flip_pole(POINT, K, full, Q0, osw.sweep_bracket(sweep, 8.75,
                                                                     "in the loop (s)"))
    assert np.isclose(flip["t_full"], 8.75) and 1.0 < flip["ell_star"] < 1.5

    def loop_time(ell):
        red = reduced_order_observer(A, B, C, [-ell])
        return observer_race(POINT, K, (red,), Q0, 1.0, 20.0, 2001)[red.kind].settling_time()

    # just below the flip the full-order observer is first, just above the reduced-order one
    assert loop_time(flip["ell_star"] - 0.05) > flip["t_full"] > loop_time(flip["ell_star"] + 0.05)


def test_full_order_rows_values():
    sweep = [{"reduced-order pole": -1.0, "in the loop (s)": 9.64},
             {"reduced-order pole": -1.5, "in the loop (s)": 5.94}]
    (row,) = osw.full_order_rows(POINT, K, Q0, [5.0], sweep)
    assert np.isclose(row["ℓ*, same error"], np.log(1e3) / row["separated (s)"], rtol=1e-5)
    assert 1.0 < row["ℓ* in the loop"] < 1.5 and row["in the loop (s)"] > 4 * row["separated (s)"]
