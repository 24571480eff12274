"""Tests of chapter 4's helpers: link table, IK branch choice, cross-checks, pipeline rows, the
loop studies (Ackermann by hand, observer race, margin map, model error) and the figures."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from ftcbook.arm import crosscheck, loop_studies, workspace
from ftcbook.arm import figures as arm_figures
from ftcbook.arm import kinematics as kin
from ftcbook.arm import newton_euler as ne
from ftcbook.arm.computed_torque import (
    DOUBLE_INTEGRATOR,
    ClosedLoopRun,
    observer_stability_margin,
    simulate,
)
from ftcbook.arm.observers import full_order_observer, reduced_order_observer
from ftcbook.arm.parameters import irb120_point_mass, irb120_rows
from ftcbook.control.linear_design import state_feedback_gain

A, B, C = DOUBLE_INTEGRATOR
K = state_feedback_gain(A, B, [-1 + 1j, -1 - 1j])
POINT = irb120_point_mass()
Q0 = np.radians([20.0, 30.0, -20.0])


def test_irb120_rows():
    rows = irb120_rows()
    assert [r["link"] for r in rows] == [1, 2, 3]
    assert np.allclose([r["length (m)"] for r in rows], [0.29, 0.27, 0.374])
    assert np.isclose(rows[2]["mass (kg)"], 2.944 + 1.328 + 0.546 + 0.137)
    assert "flange" in rows[2]["where from"]


def test_front_elbow_up_branch():
    target = np.array([0.45, 0.35, -0.35])
    q = kin.front_elbow_up(POINT, target)
    assert np.allclose(np.degrees(q), [37.9, 107.7, -93.4], atol=0.1)
    assert np.allclose(kin.forward_kinematics(POINT, q), target, atol=1e-12)
    assert np.isclose(q[0], np.arctan2(-target[2], target[0])) and q[2] < 0
    with pytest.raises(kin.UnreachableTargetError):
        kin.front_elbow_up(POINT, [1.2, 0.0, 0.0])
    # a target on joint 2 is too close for the front branches; turned away, it is 0.58 m off
    assert len(kin.inverse_kinematics(POINT, [0.29, 0.0, 0.0])) == 2
    with pytest.raises(kin.UnreachableTargetError, match="facing away"):
        kin.front_elbow_up(POINT, [0.29, 0.0, 0.0])


def test_settling_time():
    t = np.linspace(0, 1, 11)
    err = np.r_[np.ones(4), np.zeros(7)][:, None] * np.ones((1, 3))
    zero = np.zeros((11, 3))
    run = ClosedLoopRun(t, err, zero, zero, zero, zero)
    assert np.isclose(run.settling_time(1e-3), 0.4)
    assert ClosedLoopRun(t, zero, zero, zero, zero, zero).settling_time() == 0.0
    assert ClosedLoopRun(t, zero + 1, zero, zero, zero, zero).settling_time() == np.inf


def test_ackermann_by_hand():
    hand = loop_studies.ackermann_by_hand(A, B, [-1 + 1j, -1 - 1j])
    assert np.allclose(hand["char"], [1, 2, 2]) and np.allclose(hand["Q_c"], [[0, 1], [1, 0]])
    assert np.allclose(hand["K"], [[2, 2]])
    A3 = np.diag([1.0, 1.0], 1)                         # triple integrator
    B3 = np.array([[0.0], [0.0], [1.0]])
    K3 = loop_studies.ackermann_by_hand(A3, B3, [-1, -2, -3])["K"]
    assert np.allclose(K3, [[6, 11, 6]])
    assert np.allclose(np.sort(np.linalg.eigvals(A3 - B3 @ K3).real), [-3, -2, -1])
    with pytest.raises(ValueError, match="need 3 poles"):
        loop_studies.ackermann_by_hand(A3, B3, [-1, -2])


def test_margin_map_values():
    L = np.array([[10.0], [25.0]])
    angles, margin = loop_studies.margin_map(POINT, L, n=5)
    assert np.allclose(np.degrees(angles), [-180, -90, 0, 90, 180]) and margin.shape == (5, 5)
    assert np.isclose(margin[3, 1], observer_stability_margin(POINT, [0, np.pi / 2, -np.pi / 2], L))
    assert margin[3, 2] < 0 < margin[1, 2]          # arm straight up: unstable; hanging: stable


def test_scaled_masses_scale_gravity():
    heavy = loop_studies.scaled_masses(POINT, 1.05, "+5 %")
    q = np.radians([10.0, 40.0, -30.0])
    assert heavy.name == "+5 %" and np.allclose(heavy.lengths, POINT.lengths)
    assert np.allclose(ne.gravity_torques(heavy, q), 1.05 * ne.gravity_torques(POINT, q))


def test_observer_race_same_initial_error():
    full = full_order_observer(A, B, C, [-5.0, -5.0])
    reduced = reduced_order_observer(A, B, C, [-5.0])
    race = loop_studies.observer_race(POINT, K, (full, reduced), Q0, t_final=10.0, n_samples=201)
    assert set(race) == {"full-order", "reduced-order"}
    for run in race.values():
        assert np.allclose(run.q_hat[0], Q0) and np.allclose(run.qd_hat[0], -1.0)
    assert race["reduced-order"].settling_time() < race["full-order"].settling_time() < 10


def test_model_error_rows_exact_model_settles():
    fast = full_order_observer(A, B, C, [-12.0, -12.0])
    target = np.array([0.45, 0.35, -0.35])
    q_ref = kin.front_elbow_up(POINT, target)
    rows = loop_studies.model_error_rows({"exact": POINT}, POINT, K, fast, Q0, q_ref, target,
                                         t_final=25.0, n_samples=51)
    assert rows[0]["plant (controller: point masses)"] == "exact"
    assert rows[0]["final angle error (°)"] < 1e-3 and rows[0]["final tool error (mm)"] < 1e-2


def test_crosscheck_gaps(arm):
    rng = np.random.default_rng(0)
    assert crosscheck.kinematics_gap(arm, rng.uniform(-np.pi, np.pi, (20, 3))) < 1e-12
    q, qd, qdd = rng.uniform(-np.pi, np.pi, (3, 10, 3))
    gaps = crosscheck.dynamics_gaps(arm, q, qd, qdd)
    assert len(gaps) == 6 and max(gaps.values()) < 1e-10


def test_bench_rows_units():
    m = {"name": "m", "seconds_per_state": {"inverse_dynamics": {
        "ours_batched": 3e-7, "pinocchio_loop": 1e-6, "drake_loop": 5e-6,
        "ours_single_state_loop": 1.5e-4}},
        "ratios": {"ours_batched/pinocchio": 0.3, "ours_batched/drake": 0.06,
                   "mass_matrix_ours_batched/pinocchio": 0.5}}
    (row,) = crosscheck.bench_rows({"models": {"m": m}})
    assert np.isclose(row["ours, batched (µs)"], 0.3) and np.isclose(row["Drake loop (µs)"], 5)
    assert np.isclose(row["ours, one state per call (µs)"], 150) and row["ours / Pinocchio"] == 0.3
    assert set(crosscheck.BENCH_FORMAT) <= set(row)


def test_workspace_rows():
    r = {"fraction_exact": 0.855, "median_error_m": 1.14e-16,
         "fraction_exact_where_forearm_outward": 1.0}
    rows = workspace.thesis_ik_rows({"thesis": {"repaired": r}, "n_reachable": 5324,
                                     "max_fk_error_m": 4.4e-13})
    assert rows[0]["exact (error < 1 µm)"] == "85.5 %" and rows[0]["median error"] == "1.14e-16 m"
    assert rows[0]["exact where target in front of joint 2 and forearm outward"] == "100.0 %"
    assert rows[1]["exact (error < 1 µm)"] == "100 % of 5324 reachable targets"
    (d,) = workspace.drake_ik_rows([{"solver": "ipopt", "targets": 10, "solved": 9,
                                     "max_fk_error_m": 1e-8, "max_gap_to_a_branch_rad": 1e-5,
                                     "failures": []}])
    assert d["failures"] == "—" and d["solved"] == 9


def test_figures_keep_the_thesis_numbers():
    full = full_order_observer(A, B, C, [-5.0, -5.0])
    run = simulate(POINT, POINT, K, full, Q0, np.zeros((3, 2)), np.zeros(3), t_final=2.0,
                   n_samples=21)
    fig = arm_figures.observer_loop_figure(run, t_max=2.0)
    titles = [ax.get_title() for ax in fig.axes]
    assert [t.split(":")[0] for t in titles] == [f"fig. 3.{k}" for k in (12, 13, 14, 15, 16, 17)]
    fig3d = arm_figures.arm_poses_figure(POINT, run, [0.3, 0.3, 0.0], frames=(0, 10, 20))
    assert fig3d.axes[0].get_title() == "cf. fig. 3.11: the arm at t = 0, 1, 2 s"
    assert np.allclose(arm_figures.arm_points(POINT, np.zeros(3))[-1], [0.934, 0, 0])
    plt.close("all")


def test_figures_draw_the_run():
    """The time axes say how much of the run is shown (its last time), and the 3-D tool path is
    the forward kinematics of the run drawn as (x, z, y): y, up, on the vertical axis."""
    full = full_order_observer(A, B, C, [-5.0, -5.0])
    run = simulate(POINT, POINT, K, full, Q0, np.zeros((3, 2)), np.zeros(3), t_final=2.0,
                   n_samples=21)
    fig = arm_figures.observer_loop_figure(run, t_max=1.5)
    assert [ax.get_xlabel() for ax in fig.axes[3:]] == ["time (s)  [first 1.5 s of 2 s shown]"] * 3
    np.testing.assert_allclose(fig.axes[0].lines[0].get_xydata(),
                               np.column_stack([run.t, np.degrees(run.q[:, 0])]))
    fig3d = arm_figures.arm_poses_figure(POINT, run, [0.3, 0.3, 0.0], frames=(0, 10))
    (path,) = [line for line in fig3d.axes[0].lines if line.get_label() == "tool path"]
    tool = kin.forward_kinematics(POINT, run.q)
    np.testing.assert_allclose(np.array(path.get_data_3d()).T, tool[:, [0, 2, 1]])
    plt.close("all")


def test_polynomial_text():
    assert loop_studies.polynomial_text(np.poly([-1 + 1j, -1 - 1j]).real) == "λ² + 2λ + 2"
    assert loop_studies.polynomial_text([1, -2, 2]) == "λ² − 2λ + 2"
    assert loop_studies.polynomial_text([-1, 0, 3.5, -1], var="s") == "−s³ + 3.5s − 1"
    assert loop_studies.polynomial_text([2, 1, 0]) == "2λ² + λ" and \
        loop_studies.polynomial_text([0.0]) == "0"
    with pytest.raises(ValueError, match="coeffs"):
        loop_studies.polynomial_text([1.0, np.nan])


def test_figures_show_printed_axes_and_box():
    from matplotlib.patches import Rectangle

    from ftcbook.arm.thesis_scenario import PRINTED_AXES
    full = full_order_observer(A, B, C, [-5.0, -5.0])
    run = simulate(POINT, POINT, K, full, Q0, np.zeros((3, 2)), np.zeros(3), t_final=1.0,
                   n_samples=11)
    fig = arm_figures.observer_loop_figure(run, t_max=1.0, printed=PRINTED_AXES, reference=run)
    limits = sorted({line.get_ydata()[0] for line in fig.axes[5].lines if line.get_ls() == ":"})
    assert limits == [-120, 40] and len(fig.axes[0].lines) == 5   # x, estimate, ref, two limits
    angles, margin = loop_studies.margin_map(POINT, np.array([10.0, 25.0]), n=9)
    fig = arm_figures.margin_figure(angles, margin, mark=np.zeros(3), box=[[88, 98], [-116, -97]])
    (rect,) = [p for p in fig.axes[0].patches if isinstance(p, Rectangle)]
    assert np.allclose([rect.get_x(), rect.get_y(), rect.get_width(), rect.get_height()],
                       [88, -116, 10, 19])
    plt.close("all")
