"""The feedback-error learning loop: exactness, cross-checks, learning, divergence, errors."""

import numpy as np
import pytest
import scipy.signal as sig

from ftcbook.arm import newton_euler as ne
from ftcbook.arm.parameters import irb120_point_mass
from ftcbook.learning import feedback_error_learning as fel
from ftcbook.learning.cmac import CMAC

H, T = 0.01, 5.0
N = int(round(T / H))


def sine_reference(period=5.0, amplitude=1.0):
    t = H * np.arange(N + 2)
    return fel.reference_from_positions(amplitude * np.sin(2 * np.pi * t / period), H)


def controller(ref, inputs="time", plant=None, alpha=0.5, k=3.5, beta=0.0):
    if inputs == "time":
        cmac = CMAC(0, ref.duration, 150, 6)
    else:
        x = ref.state_inputs()
        cmac = CMAC(x.min(0) - 0.1, x.max(0) + 0.1, 40, 5)
    return fel.FBEController(plant or fel.unit_mass(), ref, cmac, k, k, alpha,
                             limit_rate=beta, inputs=inputs)


def test_reference_from_positions_is_euler_consistent():
    ref = sine_reference()
    np.testing.assert_allclose(ref.y[1:], ref.y[:-1] + H * ref.ydot, atol=1e-12)


def test_perfect_feedforward_needs_no_feedback_time_input():
    # Random weights define x*(t) = Phi w; the reference is what the plant does under x*. With
    # the CMAC holding w, x_q must vanish exactly and training must change nothing.
    rng = np.random.default_rng(0)
    cmac = CMAC(0, T, 150, 6)
    cmac.weights[:] = rng.normal(scale=0.3, size=cmac.n_weights)
    x_star = cmac.predict(H * np.arange(N))
    ref = fel.reference_from_input(fel.unit_mass(), x_star, [0.2, -0.1], H)
    ctl = fel.FBEController(fel.unit_mass(), ref, cmac, 3.5, 3.5, 0.5, limit_rate=0.0)
    w0 = cmac.weights.copy()
    r = ctl.run_pass()
    assert np.abs(r.x_q).max() == 0.0
    np.testing.assert_array_equal(cmac.weights, w0)
    np.testing.assert_array_equal(r.y, ref.y)


def test_perfect_feedforward_needs_no_feedback_state_input():
    # A constant force 1 (every weight 1/4, exactly representable) on the (y_d, y_d')-input CMAC.
    cmac = CMAC([-1, -1, 0], [20, 10, 2], 30, 4)
    cmac.weights[:] = 0.25
    ref = fel.reference_from_input(fel.unit_mass(), np.ones(N), [0.0, 0.0], H)
    ctl = fel.FBEController(fel.unit_mass(), ref, cmac, 2.0, 2.0, 0.5, inputs="state")
    r = ctl.run_pass()
    assert np.abs(r.x_q).max() == 0.0 and np.all(cmac.weights == 0.25)


def test_perfect_inverse_of_nonlinear_plant_needs_no_feedback():
    # The arm joint driven by its exact inverse: the reference is replayed and x_q stays at
    # rounding level, with the loop run on the fixed feed-forward.
    plant = fel.arm_joint(irb120_point_mass())
    ref = sine_reference(amplitude=0.8)
    ctl = controller(ref, plant=plant)
    x_star = ctl.target()
    replay = fel.reference_from_input(plant, x_star, ref.y[0], H)
    np.testing.assert_allclose(replay.y, ref.y, atol=1e-9)
    w0 = ctl.cmac.weights.copy()
    r = ctl.run_pass(feedforward=x_star)
    assert np.abs(r.x_q).max() < 1e-8
    np.testing.assert_array_equal(ctl.cmac.weights, w0)
    np.testing.assert_array_equal(r.x_a, x_star)
    with pytest.raises(ValueError, match="feedforward must be"):
        ctl.run_pass(feedforward=x_star[:-1])


def test_untrained_loop_matches_discrete_state_space():
    # With A = 0 and no training, the Euler loop is the linear system
    # y[k+1] = (I + h A_cl) y[k] + h B_cl y_d[k]; simulate it independently with scipy.
    ref = sine_reference()
    kp, kv = 2.0, 1.5
    ctl = fel.FBEController(fel.unit_mass(), ref, CMAC(0, T, 50, 2), kp, kv, 0.0)
    r = ctl.run_pass(y0=[0.3, -0.2], train=False)
    a = np.eye(2) + H * np.array([[0, 1], [-kp, -kv]])
    b = H * np.array([[0, 0], [kp, kv]])
    _, _, x = sig.dlsim((a, b, np.eye(2), np.zeros((2, 2)), H), ref.y[:-1], x0=[0.3, -0.2])
    np.testing.assert_allclose(r.y[:-1], x, atol=1e-12)


def test_arm_joint_matches_newton_euler():
    arm = irb120_point_mass()
    plant = fel.arm_joint(arm)
    rng = np.random.default_rng(1)
    for p, v, a in rng.uniform(-1.5, 1.5, (20, 3)):
        tau = ne.inverse_dynamics(arm, [0, p, 0], [0, v, 0], [0, a, 0])
        assert plant.inverse(p, v, a) == pytest.approx(tau[1], rel=1e-10, abs=1e-10)
        assert plant.accel(p, v, float(tau[1])) == pytest.approx(a, abs=1e-9)


@pytest.mark.parametrize("inputs", ["time", "state"])
def test_learning_reduces_tracking_error(inputs):
    ctl = controller(sine_reference(), inputs)
    curve = ctl.learn(40)
    assert curve.status == "completed"
    assert curve.rms_error[-1] < 0.05 * curve.rms_error[0]
    # the feed-forward approaches the perfect inverse, and never beats the least-squares floor
    fit = fel.best_feedforward(ctl)
    online = fel.feedforward_residual(ctl)
    assert fit.status == "optimal"
    assert fit.residual_rms <= online + 1e-9
    assert online < 0.2 * np.abs(ctl.target()).max()


def test_least_squares_fit_matches_scipy():
    import scipy.sparse.linalg as spla

    ctl = controller(sine_reference())
    fit = fel.best_feedforward(ctl)
    phi = ctl.cmac.features(ctl.cmac_inputs())
    w = spla.lsqr(phi, ctl.target(), atol=1e-14, btol=1e-14, iter_lim=10000)[0]
    ref_rms = np.sqrt(np.mean((phi @ w - ctl.target()) ** 2))
    assert fit.residual_rms == pytest.approx(ref_rms, rel=1e-4, abs=1e-8)


def test_nonlinear_plant_learned():
    plant = fel.arm_joint(irb120_point_mass())
    ref = sine_reference(amplitude=np.pi / 3)
    m = plant.params["inertia"]
    ctl = fel.FBEController(plant, ref, CMAC(0, T, 150, 6), 16 * m, 5.6 * m, 0.5)
    curve = ctl.learn(60)
    assert curve.rms_error[-1] < 0.05 * curve.rms_error[0]


def test_output_limiting_bounds_the_feedforward_at_a_mismatch():
    ref = sine_reference().with_step(3.0, 0.5)
    y0 = ref.y[0] + [0.5, 0.0]
    free = controller(ref, k=0.5).learn(150, y0=y0)
    limited = controller(ref, k=0.5, beta=0.2).learn(150, y0=y0)
    # without limiting x_a keeps growing at the mismatch points; with it, it settles
    assert free.peak_xa[-1] > 1.5 * free.peak_xa[49]
    assert abs(limited.peak_xa[-1] - limited.peak_xa[99]) < 0.01 * limited.peak_xa[-1]


def test_divergence_is_reported_not_overflowed():
    ref = sine_reference()
    ctl = fel.FBEController(fel.unit_mass(), ref, CMAC(0, T, 30, 30), 0.5, 0.5, 5.0, bound=1e3)
    curve = ctl.learn(50)
    assert curve.status == "diverged" and curve.diverged_at is not None
    assert len(curve.rms_error) == curve.diverged_at - 1
    assert np.all(np.isfinite(curve.rms_error))
    with pytest.raises(fel.DivergenceError, match="diverged in iteration") as info:
        for _ in range(50):
            ctl.run_pass()
    assert info.value.iteration >= curve.diverged_at


def test_step_keeps_velocity_and_raises_position():
    ref = sine_reference()
    stepped = ref.with_step(2.0, 0.5)
    k = int(round(2.0 / H))
    np.testing.assert_array_equal(stepped.ydot, ref.ydot)
    np.testing.assert_allclose(stepped.y[k:, 0] - ref.y[k:, 0], 0.5)
    np.testing.assert_array_equal(stepped.y[:k], ref.y[:k])


def test_error_paths():
    ref = sine_reference()
    cmac = CMAC(0, T, 50, 2)
    with pytest.raises(ValueError, match="kp must be finite and non-negative"):
        fel.FBEController(fel.unit_mass(), ref, cmac, -1.0, 1.0, 0.5)
    with pytest.raises(ValueError, match="inputs must be 'time'"):
        fel.FBEController(fel.unit_mass(), ref, cmac, 1.0, 1.0, 0.5, inputs="space")
    with pytest.raises(ValueError, match="needs a 3-input CMAC"):
        fel.FBEController(fel.unit_mass(), ref, cmac, 1.0, 1.0, 0.5, inputs="state")
    with pytest.raises(ValueError, match="outside the declared range"):
        fel.FBEController(fel.unit_mass(), ref, CMAC(0, 1.0, 50, 2), 1.0, 1.0, 0.5)
    ctl = fel.FBEController(fel.unit_mass(), ref, cmac, 1.0, 1.0, 0.5)
    with pytest.raises(ValueError, match="y0 must be a finite"):
        ctl.run_pass(y0=[np.nan, 0.0])
    with pytest.raises(ValueError, match="n_iterations must be a positive integer"):
        ctl.learn(0)
    with pytest.raises(ValueError, match="t_step must lie inside"):
        ref.with_step(T + 1, 0.5)
    with pytest.raises(ValueError, match="reference must be finite"):
        fel.Reference(H, np.full((3, 2), np.nan), np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"ydot must have shape \(2, 2\)"):
        fel.Reference(H, np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="inertia must be finite"):
        fel.pendulum(0.0, 1.0)
