"""The chapter-7 study and yardsticks: every measure checked on passes whose answer is known."""

import math

import numpy as np
import pytest

from ftcbook.learning import feedback_error_learning as fel
from ftcbook.learning import study, yardsticks
from ftcbook.learning.cmac import CMAC

H = 0.01


def flat_reference(n=100):
    """p_d = v_d = 0 over n steps of H."""
    return fel.Reference(H, np.zeros((n + 1, 2)), np.zeros((n, 2)))


def pass_with(ref, p=None, v=None, x_a=None, x_q=None):
    n = ref.n_steps
    y = np.column_stack([np.zeros(n + 1) if p is None else p, np.zeros(n + 1) if v is None else v])
    return fel.PassResult(y, np.zeros(n) if x_a is None else x_a,
                          np.zeros(n) if x_q is None else x_q)


def curve_of(passes, rms, peak):
    return fel.LearningCurve(np.asarray(rms, float), np.asarray(peak, float),
                             np.zeros(len(rms)), "completed", None, passes)


def test_setup_reads_the_chapter_parameters():
    s = study.Setup()
    ref = s.reference()
    assert s.n_steps == 1000 and ref.n_steps == 1000 and ref.h == 0.01
    np.testing.assert_allclose(ref.y[1:], ref.y[:-1] + H * ref.ydot, atol=1e-12)
    assert ref.y[0, 0] == 0.0 and abs(ref.y[250, 0] - 1.0) < 1e-12  # a quarter period: the crest
    step = s.step_reference()
    jump = step.y[:, 0] - ref.y[:, 0]
    assert np.all(jump[600:] == 0.5) and np.all(jump[:600] == 0.0)
    with pytest.raises(ValueError, match="h must be positive"):
        study.Setup(h=0.0)


def test_cases_are_the_five_of_the_chapter():
    cases = study.Setup().cases()
    assert list(cases) == ["y(0) = y_d(0)", "starting mismatch", "reference step",
                           "step + mismatch, limiting β = 0.2",
                           "step + mismatch, limiting β = 0.02"]
    betas = [ctl.beta for ctl, _ in cases.values()]
    assert betas == [0.0, 0.0, 0.0, 0.2, 0.02]
    ref = study.Setup().reference()
    np.testing.assert_array_equal(cases["starting mismatch"][1], ref.y[0] + [0.5, 0.0])
    assert cases["y(0) = y_d(0)"][1] is None
    ctl = cases["y(0) = y_d(0)"][0]
    assert (ctl.kp, ctl.kv, ctl.alpha, ctl.cmac.n_tilings, ctl.cmac.levels[0]) == \
        (0.5, 0.5, 0.5, 6, 300)
    state = study.Setup().controller(study.Setup().reference(), inputs="state")
    x = state.reference.state_inputs()
    assert state.cmac.dim == 3 and np.all(state.cmac.low < x.min(0))


def test_update_reach_is_local():
    # u = 0.5 is level 30 of 60; the tiles holding it cover levels 25..35, i.e. [25/60, 36/60).
    lo, hi, peak = study.update_reach(CMAC(0.0, 1.0, 60, 6), 0.5)
    assert peak == 6.0 and 25 / 60 - 1e-12 <= lo and hi < 36 / 60


def test_front_and_window_errors():
    ref = flat_reference(100)
    p = np.zeros(101)
    p[30:] = 0.1  # the error exceeds 0.05 from t = 0.30 s on
    p[70] = 0.4
    r = pass_with(ref, p=p)
    assert study.error_front(r, ref, tol=0.05) == pytest.approx(0.30)
    assert study.error_front(pass_with(ref), ref) == ref.duration
    win = study.window_errors([r, pass_with(ref)], ref, width=0.5)
    np.testing.assert_allclose(win, [[0.1, 0.4], [0.0, 0.0]])
    rows = study.front_rows(win, [0.3, 1.0], width=0.5)
    assert rows[1] == {"max error, 0–0.5 s": 0.1, "max error, 0.5–1 s": 0.4,
                       "first |error| > 0.05 (s)": 0.3}


def test_windowed_rms_peak_and_recovery():
    ref = flat_reference(100)
    v = np.where(np.arange(101) >= 50, 0.2, 0.0)
    p = np.where(np.arange(101) < 80, 0.3, 0.01)
    x_a = np.linspace(-1.0, 0.5, 100)
    r = pass_with(ref, p=p, v=v, x_a=x_a)
    assert study.velocity_rms(r, ref, 0.5) == pytest.approx(0.2)
    assert study.velocity_rms(r, ref, 0.0, 0.5) == 0.0
    assert study.position_rms(r, ref, 0.0, 0.8) == pytest.approx(0.3)
    assert study.peak_feedforward(r, ref) == 1.0
    assert study.peak_feedforward(r, ref, 0.5) == pytest.approx(0.5)
    assert study.recovery_time(r, ref, 0.5, tol=0.1) == pytest.approx(0.30)
    assert math.isinf(study.recovery_time(r, ref, 0.5, tol=0.001))


def test_feedback_share():
    ref = flat_reference(10)
    ones = np.ones(10)
    assert study.feedback_share(pass_with(ref, x_q=ones)) == 1.0
    assert study.feedback_share(pass_with(ref, x_a=ones)) == 0.0
    assert study.feedback_share(pass_with(ref, x_a=ones, x_q=ones)) == pytest.approx(0.5)


def test_overtraining_gathers_the_windowed_measures():
    ref = flat_reference(1000)
    t = H * np.arange(1000)
    grow = {i: pass_with(ref, v=np.full(1001, 0.01 * i), x_a=i * (1.0 + t)) for i in (1, 2)}
    c = curve_of(grow, [0.1, 0.2], [1.0, 2.0])
    ot = study.overtraining(c, c, ref, ref, 6.0, passes=(1, 2))
    assert ot.step_velocity == {1: pytest.approx(0.01), 2: pytest.approx(0.02)}
    assert ot.step_after[2] == pytest.approx(2 * (1 + 9.99))
    assert ot.step_peak[1] == pytest.approx(1 + 6.49)
    assert ot.start_peak[1] == pytest.approx(1 + 0.49) and ot.late_peak[1] == pytest.approx(10.99)
    rows = ot.rows()
    assert list(rows)[0] == "step: velocity RMS error, t ≥ 6.5 s" and len(rows) == 5
    assert "mismatch: max |x_a|, t ≥ 8 s" in rows


def test_limiting_and_curve_rows():
    ref = flat_reference(1000)
    p = np.where(H * np.arange(1001) < 6.0, 0.05, 0.5)  # never back within 0.1 after t = 6
    end = pass_with(ref, p=p)
    c = curve_of({3: end}, [0.3, 0.2, 0.25], [1.0, 1.9, 2.0])
    m = study.limiting(c, ref, 6.0, early=2)
    assert (m.early, m.last, m.peak, m.rms) == (2, 3, (1.9, 2.0), (0.2, 0.25))
    assert m.settle == pytest.approx(0.05) and m.drift == pytest.approx(0.05)
    assert math.isinf(m.recovery) and m.bias == pytest.approx(0.05)
    assert m.row()["re-acquires after"] == "never"
    rows = study.curve_rows({"case": c}, passes=(1, 3), peak_passes=(2,))
    assert rows == {"case": {"RMS error, pass 1": 0.3, "RMS error, pass 3": 0.25,
                             "least RMS error (pass)": "0.2 (2)", "peak |x_a|, pass 2": 1.9}}


def small_controller(plant, n=200, levels=40):
    ref = study.Setup(duration=n * H, period=n * H).reference()
    return fel.FBEController(plant, ref, CMAC(0.0, ref.duration, levels, 4), 3.5, 3.5, 0.5)


def test_affine_feedforward_is_exact_for_a_linear_plant():
    ctl = small_controller(fel.unit_mass())
    fit = yardsticks.affine_feedforward(ctl)
    assert fit.residual_rms < 1e-9  # x* = a_d is affine in the features
    np.testing.assert_allclose(fit.fitted, ctl.target(), atol=1e-9)
    bent = yardsticks.affine_feedforward(small_controller(fel.pendulum(1.0, 5.0)))
    assert bent.residual_rms > 0.01  # the cos p term is not affine in (p_d, v_d, a_d)


def test_floor_rows_bound_the_online_residual():
    ctl = small_controller(fel.unit_mass())
    ctl.learn(5)
    row = yardsticks.floor_rows({"unit mass": ctl})["unit mass"]
    assert row["residual RMS, online"] == pytest.approx(fel.feedforward_residual(ctl))
    assert row["least-squares floor"] <= row["residual RMS, online"]
    assert row["ratio"] == pytest.approx(row["residual RMS, online"] / row["least-squares floor"])


def test_energy_above():
    t = H * np.arange(1000)  # 10 s: whole periods of 0.2 Hz and 5 Hz
    slow, fast = np.sin(2 * np.pi * 0.2 * t), np.sin(2 * np.pi * 5 * t)
    assert yardsticks.energy_above(slow + fast, H, 1.0) == pytest.approx(0.5)
    assert yardsticks.energy_above(slow + 2 * fast, H, 1.0) == pytest.approx(0.8)
    assert yardsticks.energy_above(slow, H, 1.0) < 1e-20
    with pytest.raises(ValueError, match="identically zero"):
        yardsticks.energy_above(np.zeros(10), H, 1.0)
    with pytest.raises(ValueError, match="h must be positive"):
        yardsticks.energy_above(slow, -1.0, 1.0)


def test_loop_real_part_and_its_sign_change():
    w = np.logspace(-2, 2, 400)
    for kp, kv in ((0.5, 0.5), (3.5, 3.5), (4.0, 1.0)):
        re = yardsticks.loop_real_part(kp, kv, w)
        np.testing.assert_array_equal(np.sign(re), np.sign(kp ** 2 + (kv ** 2 - kp) * w ** 2))
    assert yardsticks.sign_change(0.5, 0.5, w) == pytest.approx(1.0, abs=0.03)
    # kp / sqrt(kp - kv^2) = 4 / sqrt(3)
    assert yardsticks.sign_change(4.0, 1.0, w) == pytest.approx(4 / np.sqrt(3), rel=0.03)
    assert math.isnan(yardsticks.sign_change(3.5, 3.5, w))
    assert yardsticks.loop_real_part(2.0, 1.0, 0.0) == 1.0  # L(0) = 1
