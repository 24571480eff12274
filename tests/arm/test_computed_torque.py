"""The observer-based feedback-linearised arm: convergence and model mismatch."""

import numpy as np
import pytest

from ftcbook.arm.computed_torque import DOUBLE_INTEGRATOR, simulate
from ftcbook.arm.observers import full_order_observer
from ftcbook.arm.parameters import ArmParameters, irb120_distributed, irb120_point_mass
from ftcbook.control.linear_design import state_feedback_gain

A, B, C = DOUBLE_INTEGRATOR
K = state_feedback_gain(A, B, [-1 + 1j, -1 - 1j])
OBS = full_order_observer(A, B, C, [-5.0, -5.0])
Q0 = np.radians([20.0, 30.0, -20.0])


def test_exact_model_gives_linear_joint_responses():
    arm = irb120_point_mass()
    z0 = np.column_stack([Q0, np.zeros(3)])  # exact initial estimate: the loop is linear
    run = simulate(arm, arm, K, OBS, Q0, z0, np.zeros(3), t_final=6.0, n_samples=61)
    # theta'' = -2 theta' - 2 theta from rest: theta(t) = theta0 e^{-t} (cos t + sin t)
    expected = np.outer(np.exp(-run.t) * (np.cos(run.t) + np.sin(run.t)), Q0)
    np.testing.assert_allclose(run.q, expected, atol=1e-7)


def test_wrong_initial_estimate_converges_with_exact_model():
    arm = irb120_distributed()
    target = np.radians([40.0, 10.0, -30.0])
    run = simulate(arm, arm, K, OBS, Q0, np.zeros((3, 2)), target, t_final=25.0, n_samples=251,
                   rtol=1e-8)
    assert run.estimation_error()[-1].max() < 1e-6
    assert np.abs(run.q[-1] - target).max() < 1e-6


def test_small_mass_mismatch_leaves_a_bounded_offset():
    model = irb120_point_mass()
    plant = ArmParameters(model.lengths, 1.05 * model.masses, model.com, model.inertia)
    target = np.radians([40.0, 10.0, -30.0])
    run = simulate(plant, model, K, OBS, Q0, np.zeros((3, 2)), target, t_final=25.0,
                   n_samples=251, rtol=1e-8)
    q_end = run.q[-1]
    assert np.abs(run.qd[-1]).max() < 1e-5          # settled
    assert np.abs(q_end - target).max() > 0.1       # low gains: a 5 % mass error moves it far
    # The observer believes theta'' = v while the arm is at rest, so at equilibrium its estimate
    # is biased: y - theta_hat = -v / l2 and theta_hat' = l1 v / l2 (from z' = 0 in eq. (3.52)).
    l1, l2 = OBS.G[:, 0]
    v = -K[0, 0] * (run.q_hat[-1] - target) - K[0, 1] * run.qd_hat[-1]
    assert np.abs(v).max() > 0.1
    np.testing.assert_allclose(q_end - run.q_hat[-1], -v / l2, atol=1e-6)
    np.testing.assert_allclose(run.qd_hat[-1], l1 * v / l2, atol=1e-6)


def test_bad_input():
    arm = irb120_point_mass()
    with pytest.raises(ValueError, match="z0"):
        simulate(arm, arm, K, OBS, Q0, np.zeros((3, 1)), np.zeros(3), 1.0)
    with pytest.raises(ValueError, match="t_final"):
        simulate(arm, arm, K, OBS, Q0, np.zeros((3, 2)), np.zeros(3), -1.0)


def test_gravity_stiffness_matches_pinocchio(arm):
    import pinocchio as pin

    from ftcbook.arm.multibody import pinocchio_model
    from ftcbook.arm.newton_euler import gravity_stiffness

    model, data = pinocchio_model(arm)
    rng = np.random.default_rng(5)
    for q in rng.uniform(-np.pi, np.pi, (20, 3)):
        ref = pin.computeGeneralizedGravityDerivatives(model, data, q)
        np.testing.assert_allclose(gravity_stiffness(arm, q), ref, atol=1e-7)


def test_stability_margin_predicts_the_linearised_loop():
    from ftcbook.arm.computed_torque import ClosedLoop, observer_stability_margin

    arm = irb120_point_mass()
    rng = np.random.default_rng(11)
    poses = np.vstack([np.radians([37.9, 107.7, -93.4]), rng.uniform(-np.pi, np.pi, (6, 3))])
    for q_ref in poses:
        margin = observer_stability_margin(arm, q_ref, OBS.G)
        worst = ClosedLoop(arm, arm, K, OBS, q_ref).equilibrium_eigenvalues().real.max()
        # the error modes solve l^2 + 10 l + margin = 0: unstable exactly when margin < 0
        assert (margin < 0) == (worst > 1e-6), (q_ref, margin, worst)
    assert observer_stability_margin(arm, poses[0], OBS.G) < 0   # a pose the thesis loop loses
    with pytest.raises(ValueError, match="positive gains"):
        observer_stability_margin(arm, np.zeros(3), [10.0])
