"""Tests of the scenario read from figs 3.12–3.17: MATLAB's auto limits, the separated design
loop against closed forms and an independent integration, the target sweep at its edges, and
the margins over the box of targets."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftcbook.arm import thesis_scenario as ts
from ftcbook.arm.computed_torque import DOUBLE_INTEGRATOR, observer_stability_margin
from ftcbook.arm.observers import full_order_observer, reduced_order_observer
from ftcbook.arm.parameters import irb120_point_mass
from ftcbook.control.linear_design import state_feedback_gain

A, B, C = DOUBLE_INTEGRATOR
K = state_feedback_gain(A, B, [-1 + 1j, -1 - 1j])
FULL = full_order_observer(A, B, C, [-5.0, -5.0])
Q0 = np.radians([20.0, 30.0, -20.0])


def test_tick_limits():
    assert ts.tick_limits([3.0, 92.4], 10) == (0.0, 100.0)
    assert ts.tick_limits([-113.2, 0.0], 20) == (-120.0, 0.0)
    assert str(ts.tick_limits([-113.2, 0.0], 20)[1]) == "0.0"          # not "-0.0"
    assert ts.tick_limits([90.0, 90.0 + 1e-12], 10) == (90.0, 90.0)     # on a tick stays on it
    assert ts.tick_limits([-0.5, 0.5], 0.25) == (-0.5, 0.5)
    with pytest.raises(ValueError, match="values"):
        ts.tick_limits([1.0, np.nan], 10)
    with pytest.raises(ValueError, match="step"):
        ts.tick_limits([1.0], 0.0)


def test_printed_axes_as_scanned():
    figs = [a.figure for a in ts.PRINTED_AXES]
    assert figs == ["3.12", "3.13", "3.14", "3.15", "3.16", "3.17"]
    for a in ts.PRINTED_AXES:                      # every range is a whole number of ticks
        n = (a.high - a.low) / a.step
        assert n == int(n) and 5 <= n <= 12


def test_separated_run_full_order_against_closed_forms():
    r = np.radians([90.0, 90.0, -110.0])
    run = ts.separated_run(K, FULL, Q0, np.zeros((3, 2)), r, t_final=8.0, n_samples=1601)
    t = run.t[:, None]
    # error dynamics (A - LC) with a double pole at -5 from e0 = (q0, 0): closed form
    e1 = Q0 * (1 - 5 * t) * np.exp(-5 * t)
    e2 = -25 * Q0 * t * np.exp(-5 * t)
    assert np.allclose(run.q - run.q_hat, e1, atol=1e-12)
    assert np.allclose(run.qd - run.qd_hat, e2, atol=1e-12)

    # the joint itself, integrated independently: x'' = -2 (x_hat - r) - 2 xd_hat
    def rhs(tt, s):
        q, qd = s[:3], s[3:]
        a1 = Q0 * (1 - 5 * tt) * np.exp(-5 * tt)
        a2 = -25 * Q0 * tt * np.exp(-5 * tt)
        return np.r_[qd, -2 * (q - a1 - r) - 2 * (qd - a2)]

    sol = solve_ivp(rhs, (0, 8), np.r_[Q0, np.zeros(3)], t_eval=run.t, rtol=1e-11, atol=1e-13)
    assert np.allclose(sol.y[:3].T, run.q, atol=1e-8)
    assert np.allclose(run.q[-1], r, atol=1e-3) and np.allclose(run.tau[0], 2 * r)   # v(0)


def test_separated_run_reduced_order_error():
    red = reduced_order_observer(A, B, C, [-3.0])
    run = ts.separated_run(K, red, Q0, np.zeros((3, 1)), np.zeros(3), t_final=4.0, n_samples=401)
    assert np.array_equal(run.q_hat, run.q)                 # the angle is measured
    # z = 0 gives the rate estimate 3 y: error -3 q0 at the start, decaying as exp(-3 t)
    assert np.allclose(run.qd - run.qd_hat, -3 * Q0 * np.exp(-3 * run.t[:, None]), atol=1e-12)


def test_separated_run_refuses_bad_input():
    with pytest.raises(ValueError, match="z0"):
        ts.separated_run(K, FULL, Q0, np.zeros((3, 1)), np.zeros(3))
    with pytest.raises(ValueError, match="q_ref"):
        ts.separated_run(K, FULL, Q0, np.zeros((3, 2)), [0.0, np.inf, 0.0])
    with pytest.raises(ValueError, match="K"):
        ts.separated_matrix([1.0, 2.0, 3.0], FULL)
    with pytest.raises(TypeError, match="observer"):
        ts.separated_matrix(K, "full")


def test_targets_from_axes_edges():
    grid = np.linspace(60.0, 120.0, 121)                  # 0.5° steps
    axes = ts.PRINTED_AXES[:1]                             # fig. 3.12, joint 1
    (row,) = ts.targets_from_axes(K, FULL, Q0, np.zeros((3, 2)), grid, axes=axes,
                                  t_final=30.0, n_samples=6001)
    assert row["count"] > 0 and row["contiguous"] and 85 < row["low"] < row["high"] < 100

    def agrees(r1):
        run = ts.separated_run(K, FULL, Q0, np.zeros((3, 2)), np.radians([r1, 0.0, 0.0]),
                               t_final=30.0, n_samples=6001)
        return ts.run_axes(run, axes)[0]["agrees"]

    # a direct run at each edge agrees; one grid step beyond, it does not
    assert agrees(row["low"]) and agrees(row["high"])
    assert not agrees(row["low"] - 0.5) and not agrees(row["high"] + 0.5)
    # joint 1's rate (fig. 3.15) peaks near 0.64 times the step: no target here reaches 100 °/s
    (rate,) = ts.targets_from_axes(K, FULL, Q0, np.zeros((3, 2)), grid,
                                   axes=ts.PRINTED_AXES[3:4], t_final=30.0, n_samples=6001)
    assert rate["count"] == 0 and rate["low"] is None and not rate["contiguous"]


def test_round_target():
    assert ts.round_target(87.7, 97.2) == 90.0
    assert ts.round_target(-116.5, -97.3) == -110.0        # centre -106.9: -110 is nearer
    with pytest.raises(ValueError, match="no multiple"):
        ts.round_target(91.0, 99.0)
    with pytest.raises(ValueError, match="interval"):
        ts.round_target(5.0, 1.0)


def test_box_margins_match_pointwise():
    arm = irb120_point_mass()
    L = np.array([10.0, 25.0])
    box = [[88.0, 97.6], [-116.5, -97.3]]
    m = ts.box_margins(arm, L, box, n=3)
    corner = observer_stability_margin(arm, np.radians([0.0, 97.6, -116.5]), L)
    assert m.shape == (3, 3) and np.isclose(m[2, 0], corner)
    centre = observer_stability_margin(arm, np.radians([0.0, 92.8, -106.9]), L)
    assert np.isclose(m[1, 1], centre) and m.max() < 0
    with pytest.raises(ValueError, match="low, high"):
        ts.box_margins(arm, L, [[97.6, 88.0], [-116.5, -97.3]])


def test_axes_table_sets_each_runs_limits_beside_the_printed_ones():
    """One row per printed axis: its limits as printed, then each run's auto limits (those of
    :func:`run_axes`), in the order of the runs; no run is refused."""
    t = np.linspace(0.0, 1.0, 11)
    ramp = np.radians(np.column_stack([95.0 * t, 55.0 * t, -110.0 * t]))
    rate = np.radians(np.column_stack([110.0 * t - 50, 180.0 * t - 90, 150.0 * t - 115]))
    a = ts.ClosedLoopRun(t, ramp, rate, ramp, rate, np.zeros((11, 3)))
    b = ts.ClosedLoopRun(t, 0.5 * ramp, 0.5 * rate, 0.5 * ramp, 0.5 * rate, np.zeros((11, 3)))
    table, per_run = ts.axes_table({"a": a, "b": b})
    assert [row["printed"] for row in table] == ["[0, 100]", "[0, 100]", "[-120, 0]",
                                                 "[-60, 120]", "[-100, 200]", "[-120, 40]"]
    assert [row["a"] for row in table] == ["[0, 100]", "[0, 60]", "[-120, 0]",
                                           "[-60, 60]", "[-100, 100]", "[-120, 40]"]
    assert [row["b"] for row in table] == ["[0, 50]", "[0, 30]", "[-60, 0]",
                                           "[-40, 40]", "[-50, 50]", "[-60, 20]"]
    assert list(table[0]) == ["figure", "state", "printed", "a", "b"]
    assert per_run["a"] == ts.run_axes(a)
    with pytest.raises(ValueError, match="runs must name at least one run"):
        ts.axes_table({})
