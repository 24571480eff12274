"""Our Newton-Euler dynamics and kinematics against Drake and Pinocchio, on both arm models."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest

from ftcbook.arm.kinematics import forward_kinematics, inverse_kinematics, wrap
from ftcbook.arm.multibody import (
    drake_bias,
    drake_gravity,
    drake_inverse_dynamics,
    drake_inverse_kinematics,
    drake_mass_matrix,
    drake_plant,
    drake_tool_position,
    pinocchio_model,
)
from ftcbook.arm.newton_euler import (
    bias_terms,
    forward_dynamics,
    gravity_torques,
    inverse_dynamics,
    mass_matrix,
)
from ftcbook.arm.parameters import ArmParameters, irb120_distributed, irb120_point_mass

N_STATES = 200
TOL = 1e-10  # N m (torques are O(10) N m) and kg m^2


@dataclass
class Models:
    arm: ArmParameters
    plant: object
    context: object
    model: pin.Model
    data: pin.Data
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray


@pytest.fixture(scope="module", params=[irb120_point_mass, irb120_distributed],
                ids=["point_mass", "distributed"])
def models(request: pytest.FixtureRequest) -> Models:
    arm = request.param()
    plant, context = drake_plant(arm)
    model, data = pinocchio_model(arm)
    rng = np.random.default_rng(20240611)
    q = rng.uniform(-np.pi, np.pi, (N_STATES, 3))
    qd = rng.uniform(-3.0, 3.0, (N_STATES, 3))
    qdd = rng.uniform(-10.0, 10.0, (N_STATES, 3))
    tau = rng.uniform(-50.0, 50.0, (N_STATES, 3))
    return Models(arm, plant, context, model, data, q, qd, qdd, tau)


def _pin_loop(fn, *arrays: np.ndarray) -> np.ndarray:
    return np.array([np.array(fn(*row)) for row in zip(*arrays, strict=True)])


def _symmetric(upper: np.ndarray) -> np.ndarray:
    """Pinocchio's ``crba`` fills only the upper triangle."""
    return np.triu(upper) + np.triu(upper, 1).T


def test_inverse_dynamics(models: Models) -> None:
    m = models
    ours = inverse_dynamics(m.arm, m.q, m.qd, m.qdd)
    drake = drake_inverse_dynamics(m.plant, m.context, m.q, m.qd, m.qdd)
    pino = _pin_loop(lambda q, v, a: pin.rnea(m.model, m.data, q, v, a), m.q, m.qd, m.qdd)
    assert np.abs(ours).max() > 1.0  # the comparison is not vacuous
    np.testing.assert_allclose(ours, drake, rtol=0, atol=TOL)
    np.testing.assert_allclose(ours, pino, rtol=0, atol=TOL)


def test_single_state_shapes(models: Models) -> None:
    m = models
    tau = drake_inverse_dynamics(m.plant, m.context, m.q[0], m.qd[0], m.qdd[0])
    assert tau.shape == (3,)
    np.testing.assert_allclose(tau, inverse_dynamics(m.arm, m.q[0], m.qd[0], m.qdd[0]),
                               rtol=0, atol=TOL)
    assert drake_mass_matrix(m.plant, m.context, m.q[0]).shape == (3, 3)


def test_mass_matrix(models: Models) -> None:
    m = models
    ours = mass_matrix(m.arm, m.q)
    drake = drake_mass_matrix(m.plant, m.context, m.q)
    pino = _pin_loop(lambda q: _symmetric(pin.crba(m.model, m.data, q)), m.q)
    np.testing.assert_allclose(ours, drake, rtol=0, atol=TOL)
    np.testing.assert_allclose(ours, pino, rtol=0, atol=TOL)
    np.testing.assert_allclose(ours, ours.transpose(0, 2, 1), rtol=0, atol=TOL)


def test_bias_terms(models: Models) -> None:
    m = models
    ours = bias_terms(m.arm, m.q, m.qd)
    drake = drake_bias(m.plant, m.context, m.q, m.qd)
    pino = _pin_loop(lambda q, v: pin.nonLinearEffects(m.model, m.data, q, v)
                     - pin.computeGeneralizedGravity(m.model, m.data, q), m.q, m.qd)
    np.testing.assert_allclose(ours, drake, rtol=0, atol=TOL)
    np.testing.assert_allclose(ours, pino, rtol=0, atol=TOL)


def test_gravity_torques(models: Models) -> None:
    m = models
    ours = gravity_torques(m.arm, m.q)
    drake = drake_gravity(m.plant, m.context, m.q)
    pino = _pin_loop(lambda q: pin.computeGeneralizedGravity(m.model, m.data, q), m.q)
    assert np.abs(ours).max() > 1.0
    np.testing.assert_allclose(ours, drake, rtol=0, atol=TOL)
    np.testing.assert_allclose(ours, pino, rtol=0, atol=TOL)


def test_forward_dynamics(models: Models) -> None:
    m = models
    ours = forward_dynamics(m.arm, m.q, m.qd, m.tau)
    pino = _pin_loop(lambda q, v, t: pin.aba(m.model, m.data, q, v, t), m.q, m.qd, m.tau)
    # Accelerations go through M^{-1}; compare relative to their size (M can be ill-conditioned).
    scale = np.maximum(1.0, np.abs(pino).max(axis=1, keepdims=True))
    np.testing.assert_array_less(np.abs(ours - pino) / scale, 1e-9)
    # and the round trip through our inverse dynamics recovers the torques
    np.testing.assert_allclose(inverse_dynamics(m.arm, m.q, m.qd, ours), m.tau, rtol=0, atol=1e-8)


def test_tool_frame(models: Models) -> None:
    m = models
    p = drake_tool_position(m.plant, m.context, m.q)
    np.testing.assert_allclose(p, forward_kinematics(m.arm, m.q), rtol=0, atol=1e-12)


# Well-conditioned configurations (elbow bent, tool away from joint 1's axis): near the
# singularities SNOPT's 4e-7 m position tolerance allows joint errors of ~1e-5 rad.
IK_CONFIGS = np.array([[0.3, 0.4, 1.2], [-2.0, -0.6, -1.5], [2.8, 0.6, 1.4], [-0.9, 2.3, -0.8]])


@pytest.mark.parametrize("solver", ["snopt", "ipopt"])
def test_inverse_kinematics(models: Models, solver: str) -> None:
    m = models
    rng = np.random.default_rng(7)
    for q_true in IK_CONFIGS:
        target = forward_kinematics(m.arm, q_true)
        q0 = q_true + rng.uniform(-0.4, 0.4, 3)
        q = drake_inverse_kinematics(m.arm, target, q0, solver=solver)
        np.testing.assert_allclose(forward_kinematics(m.arm, q), target, rtol=0, atol=1e-6)
        branches = inverse_kinematics(m.arm, target)
        gap = np.abs(wrap(branches - q)).max(axis=1)
        assert gap.min() < 1e-5, f"{q} is not a branch of {branches}"


def test_inverse_kinematics_unreachable(models: Models) -> None:
    far = np.array([2.0 * (models.arm.lengths[0] + models.arm.reach), 0.0, 0.0])
    with pytest.raises(RuntimeError, match="snopt"):
        drake_inverse_kinematics(models.arm, far, np.zeros(3))


def test_bad_input(models: Models) -> None:
    m = models
    q = m.q[:5]
    with pytest.raises(ValueError, match="shape"):
        drake_inverse_dynamics(m.plant, m.context, q[:, :2], q, q)
    with pytest.raises(ValueError, match="finite"):
        drake_inverse_dynamics(m.plant, m.context, q, np.where(q > 0, np.nan, q), q)
    with pytest.raises(ValueError, match="batch sizes"):
        drake_inverse_dynamics(m.plant, m.context, q, q[:3], q)
    with pytest.raises(ValueError, match="shape"):
        drake_mass_matrix(m.plant, m.context, np.zeros((2, 2, 3)))
    with pytest.raises(ValueError, match="finite"):
        drake_gravity(m.plant, m.context, [0.0, np.inf, 0.0])
    with pytest.raises(ValueError, match="shape"):
        drake_bias(m.plant, m.context, np.zeros(4), np.zeros(4))
    with pytest.raises(ValueError, match="finite"):
        drake_inverse_kinematics(m.arm, [np.nan, 0.0, 0.0], np.zeros(3))
    with pytest.raises(ValueError, match="shape"):
        drake_inverse_kinematics(m.arm, [0.5, 0.0], np.zeros(3))
    with pytest.raises(ValueError, match="solver"):
        drake_inverse_kinematics(m.arm, [0.5, 0.0, 0.0], np.zeros(3), solver="cplex")


def test_plant_frames_are_named_by_joint(models: Models) -> None:
    """Joint ``i`` (1..3) hangs from the frame ``joint_i_parent``, fixed on link ``i - 1`` (the
    world for joint 1) at ``arm.origins[i - 1]``; one pose's tool position is the (3,) forward
    kinematics."""
    m = models
    ctx = m.plant.CreateDefaultContext()
    for i in range(1, 4):
        joint = m.plant.GetJointByName(f"joint_{i}")
        assert joint.frame_on_parent().name() == f"joint_{i}_parent"
        parent = m.plant.world_frame() if i == 1 else m.plant.GetBodyByName(f"link_{i - 1}")\
            .body_frame()
        offset = joint.frame_on_parent().CalcPose(ctx, parent).translation()
        np.testing.assert_allclose(offset, m.arm.origins[i - 1], rtol=0, atol=1e-15)
    q = m.q[3]
    p = drake_tool_position(m.plant, m.context, q)
    assert p.shape == (3,)
    np.testing.assert_allclose(p, forward_kinematics(m.arm, q), rtol=0, atol=1e-12)
