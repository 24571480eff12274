"""The robot held against Table 5.1 and the figures' axes (ftcbook.replanning.calibration)."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import minimize

from ftcbook.replanning import calibration as cal
from ftcbook.replanning.discrete_tsm import DiscreteTSM
from ftcbook.replanning.holonomic_robot import (
    RIM_SPEED_LIMIT,
    HolonomicRobot,
    input_uncertainty,
)
from ftcbook.replanning.problem import ReplanningProblem, case_study
from ftcbook.replanning.study import without_replanning

TSM, ROBOT = DiscreteTSM(), HolonomicRobot()


def short_case(n=100):
    """The case study cut to ``n`` samples (the peak speeds fall in the first 60)."""
    d1, d2 = input_uncertainty(n, 1.0, 0)
    return (HolonomicRobot(n_samples=n),
            ReplanningProblem(TSM, np.array([[-1.0, -0.6], [0.0, 0.0]]), d1, d2, 10))


def motor_table(r, k, tf, v=24.0, rated_torque=0.038):
    """An exactly linear motor's table (independent of the module's model code)."""
    to_rpm = 60 / (2 * np.pi)
    i_rated = (rated_torque + tf) / k
    return cal.MotorTable(voltage=v, rated_rpm=(v - r * i_rated) / k * to_rpm,
                          rated_torque=rated_torque, rated_current=i_rated,
                          stall_torque=k * v / r - tf, stall_current=v / r,
                          no_load_rpm=(v - r * tf / k) / k * to_rpm)


def test_motor_fit_recovers_an_exactly_linear_motor():
    fit = cal.fit_dc_motor(motor_table(4.0, 0.06, 0.005))
    assert np.allclose([fit.resistance, fit.constant, fit.friction], [4.0, 0.06, 0.005],
                       rtol=1e-8)
    assert max(abs(v) for v in fit.relative_residuals.values()) < 1e-10


def test_motor_fit_of_table_5_1_is_the_least_squares_optimum():
    fit = cal.fit_dc_motor()
    t = cal.TABLE_5_1
    printed = np.array([t.stall_current, t.stall_torque, t.no_load_rpm, t.rated_current,
                        t.rated_rpm])

    def misfit(p):                       # the same model written out again, by hand
        r, k, tf = p
        w = 60 / (2 * np.pi)
        pred = [t.voltage / r, k * t.voltage / r - tf, (t.voltage - r * tf / k) / k * w,
                (t.rated_torque + tf) / k, (t.voltage - r * (t.rated_torque + tf) / k) / k * w]
        return float(((np.array(pred) / printed - 1) ** 2).sum())

    other = minimize(misfit, [7.0, 0.04, 0.02], method="Nelder-Mead",
                     options={"xatol": 1e-12, "fatol": 1e-16, "maxiter": 20000})
    assert other.success
    ours = [fit.resistance, fit.constant, fit.friction]
    assert np.allclose(ours, other.x, rtol=1e-5)
    assert misfit(ours) <= other.fun * (1 + 1e-9)
    assert np.isclose(misfit(ours), sum(v ** 2 for v in fit.relative_residuals.values()))
    # the rated speed is the entry the other four disagree with, by about 3 %
    assert fit.worst()[0] == "rated_rpm" and -0.04 < fit.worst()[1] < -0.03
    assert np.isclose(fit.speed_rpm(t.voltage, t.rated_torque), fit.predicted["rated_rpm"])
    assert np.isclose(fit.speed_rpm(t.voltage, 0.0), fit.predicted["no_load_rpm"])


def test_motor_table_refuses_bad_entries():
    with pytest.raises(ValueError, match="voltage"):
        cal.MotorTable(voltage=-24.0)
    with pytest.raises(ValueError, match="stall_current"):
        cal.MotorTable(stall_current=float("nan"))
    with pytest.raises(TypeError, match="table"):
        cal.fit_dc_motor({"voltage": 24})


def test_rim_speed_by_hand():
    assert np.isclose(cal.rim_speed(3600.0), 3600 / 16 / 60 * 2 * np.pi * 0.04)
    assert np.isclose(cal.rim_speed(3600.0), RIM_SPEED_LIMIT)
    with pytest.raises(ValueError, match="rpm"):
        cal.rim_speed(0.0)


def test_cost_floor_is_reached_by_full_speed_and_never_beaten():
    h, v, e0, n = 0.03, 0.4, 0.6, 300                  # 0.6 m in exactly 50 steps of 12 mm
    full = np.maximum(0.0, e0 - v * h * np.arange(n + 1))
    assert np.isclose(cal.cost_lower_bound(-e0, v, h, n), (full ** 2).sum(), rtol=1e-12)
    assert np.isclose(cal.cost_lower_bound(e0, v, h, n, stride=10), (full[::10] ** 2).sum())
    rng = np.random.default_rng(3)
    for _ in range(20):                                 # any speed profile within the bound
        speed = rng.uniform(-v, v, n)
        e = -e0 + np.concatenate([[0.0], np.cumsum(h * speed)])
        assert (e ** 2).sum() >= cal.cost_lower_bound(e0, v, h, n)
    for bad in ({"v_max": 0.0}, {"h": -1.0}, {"e0": float("nan")}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            cal.cost_lower_bound(**{"e0": 1.0, "v_max": 0.2, "h": 0.03, "n": 10, **bad})


def test_time_constant_scales_the_command_and_nothing_else():
    robot, pb = short_case()
    assert cal.time_constant_effect(robot, TSM, pb) < 1e-12
    slow = without_replanning(replace(robot, velocity_time_constant=0.2), TSM, pb)
    fast = without_replanning(replace(robot, velocity_time_constant=0.05), TSM, pb)
    assert np.abs(slow.u - fast.u).max() > 1e-2         # the commands differ ...
    assert np.abs(slow.x1 - fast.x1).max() < 1e-12      # ... the motion does not


def test_reaching_fit_recovers_a_known_scale():
    robot, pb = short_case()
    truth = replace(TSM, alpha1=0.3 * TSM.alpha1, alpha2=0.3 * TSM.alpha2)
    targets = cal.peak_speeds(robot, truth, pb)
    fit = cal.fit_reaching_scale(robot, TSM, pb, targets)
    assert np.isclose(fit.scale, 0.3, rtol=1e-3)
    assert np.allclose(fit.ratio, 1.0, atol=1e-3)
    assert np.isclose(fit.tsm.alpha2, fit.scale * TSM.alpha2)


def test_reaching_fit_to_the_figures_beats_a_grid():
    robot, pb = short_case()
    targets = np.array([0.2, 0.4])
    fit = cal.fit_reaching_scale(robot, TSM, pb, targets)

    def misfit(c):
        law = replace(TSM, alpha1=c * TSM.alpha1, alpha2=c * TSM.alpha2)
        return float((np.log(cal.peak_speeds(robot, law, pb) / targets) ** 2).sum())

    grid = np.geomspace(0.02, 2.0, 25)
    assert misfit(fit.scale) <= min(misfit(c) for c in grid) + 1e-9
    assert fit.ratio[0] > 1 > fit.ratio[1]              # one scale cannot meet both peaks
    for bad in ([0.2, -0.4], [0.2], [0.2, np.inf]):
        with pytest.raises(ValueError, match="targets"):
            cal.fit_reaching_scale(robot, TSM, pb, bad)


def test_figure_quantities_by_hand():
    e1 = np.array([[-1.0, -0.5], [-0.4, 0.2], [0.1, 0.0], [0.05, -0.01]])
    v = np.array([[0.0, 0.0], [0.3, -0.6], [0.2, 0.1], [0.0, 0.0]])
    q = cal.figure_quantities(e1, v, period=2, window=(1, 3))
    assert np.allclose(q["peak_speed"], [0.3, 0.6]) and np.allclose(q["overshoot"], [0.1, 0.2])
    assert np.allclose(q["window_low"], [-0.4, 0.0]) and np.allclose(q["window_high"], [0.1, 0.2])
    assert np.allclose(q["J_inner"], [1.0 + 0.16 + 0.01 + 0.0025, 0.25 + 0.04 + 0.0001])
    assert np.allclose(q["J_outer"], [1.01, 0.25])
    again = cal.runs_features({"a": (e1, v)}, 2, (1, 3))["a"]
    assert all(np.array_equal(again[k], q[k]) for k in q)
    with pytest.raises(ValueError, match="window"):
        cal.figure_quantities(e1, v, window=(2, 9))
    with pytest.raises(ValueError, match="v"):
        cal.figure_quantities(e1, v[:, :1])


def test_manifold_start_bound_by_hand():
    assert np.isclose(cal.manifold_start_bound(-0.8, 0.2, 2.0, 11 / 9),
                      0.2 - 2 * 0.8 ** (11 / 9))
    with pytest.raises(ValueError, match="e0"):
        cal.manifold_start_bound(0.5, 0.2, 2.0, 11 / 9)


def test_calibration_of_the_case_study():
    pb = case_study()
    c = cal.calibrate(ROBOT, TSM, pb)
    r = cal.FIGURE_READINGS
    floor = sum(cal.cost_lower_bound(r[k].value + r[k].tick, r[v].value, 0.03, 300)
                for k, v in (("ex_start", "vx_peak"), ("ey_start", "vy_peak")))
    assert np.isclose(c.bound_inner, floor) and c.bound_inner > r["J_top"].value > c.bound_outer
    assert np.isclose(c.default["J_inner"].sum(), pb.cost(np.zeros((pb.n_slow, 2))))
    assert np.allclose(c.default["s0"], TSM.manifold(pb.e0[0], pb.e0[1]))
    assert c.s0_bound < r["sx_low"].value                   # fig. 5.8 against (5.46)
    assert c.fitted["J_inner"].sum() > c.default["J_inner"].sum() > r["J_top"].value
    ratios = c.peak_ratios()
    assert np.isclose(ratios["default"], c.default["peak_speed"][1] / c.default["peak_speed"][0])
    rows = cal.calibration_rows(c, ROBOT, TSM)
    by_name = {row[0]: row for row in rows}
    assert by_name["J per inner sample (5.47), m²"][2] == f"{c.default['J_inner'].sum():.1f}"
    assert by_name["rim speed at rated load (m/s)"][2] == f"{RIM_SPEED_LIMIT:.3f}"
    assert all(len(row) == 4 for row in rows)


def test_table_5_1_as_printed():
    """Thesis Table 5.1 (GR 42x25), transcribed by hand from the scan."""
    t = cal.TABLE_5_1
    assert (t.voltage, t.rated_rpm, t.rated_torque, t.rated_current) == (24.0, 3600.0, 0.038, 0.9)
    assert (t.stall_torque, t.stall_current, t.no_load_rpm) == (0.20, 4.0, 4200.0)


def test_figure_readings_are_ordered_axis_limits_on_their_ticks():
    """Each reading is a whole number of ticks, and each axis's bottom lies below its top
    (the pairs read from one figure: 5.10's axis, 5.11's inset)."""
    r = cal.FIGURE_READINGS
    for name, reading in r.items():
        ticks = reading.value / reading.tick
        assert abs(ticks - round(ticks)) < 1e-9, name
    for low, high in (("ex_replanned_bottom", "ex_replanned_top"),
                      ("ey_inset_low", "ey_inset_high")):
        assert r[low].value < r[high].value
    assert r["ex_replanned_bottom"].value == -0.5 and r["ex_replanned_top"].value == 0.0
