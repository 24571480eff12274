"""Forward and inverse kinematics: transform chain, branches, reachability, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftcbook.arm.kinematics import (
    UnreachableTargetError,
    forward_kinematics,
    homogeneous,
    inverse_kinematics,
    inverse_kinematics_thesis,
    link_transforms,
    rot_z,
    wrap,
)
from ftcbook.arm.parameters import irb120_point_mass

ARM = irb120_point_mass()
angles = st.floats(-np.pi, np.pi, allow_nan=False)


def test_rot_z_is_a_rotation():
    R = rot_z(np.linspace(-4, 4, 17))
    eye = np.einsum("nij,nkj->nik", R, R)
    np.testing.assert_allclose(eye, np.broadcast_to(np.eye(3), eye.shape), atol=1e-15)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-15)


def test_homogeneous_inverse_matches_transpose_form():
    R, p = rot_z(0.7), np.array([0.1, -0.2, 0.3])
    T = homogeneous(R, p)
    Tinv = homogeneous(R.T, -R.T @ p)   # ^{i+1}_i T = (^i_{i+1} T)^{-1}
    np.testing.assert_allclose(T @ Tinv, np.eye(4), atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(angles, angles, angles)
def test_closed_form_matches_transform_chain(q1, q2, q3):
    q = np.array([q1, q2, q3])
    np.testing.assert_allclose(link_transforms(ARM, q)[3, :3, 3], forward_kinematics(ARM, q),
                               atol=1e-14)


@settings(max_examples=300, deadline=None)
@given(angles, angles, angles)
def test_ik_recovers_every_configuration(q1, q2, q3):
    q = np.array([q1, q2, q3])
    p = forward_kinematics(ARM, q)
    if np.hypot(p[0], p[2]) < 1e-6:
        return  # on joint 1's axis: tested separately
    sols = inverse_kinematics(ARM, p)
    assert 1 <= len(sols) <= 4
    np.testing.assert_allclose(forward_kinematics(ARM, sols), np.tile(p, (len(sols), 1)),
                               atol=1e-9)
    gap = np.abs(wrap(sols - q)).max(axis=1).min()
    assert gap < 1e-6, f"the configuration {q} is not among the IK branches {sols}"


def test_four_branches_inside_the_workspace():
    """Close to the base both joint-1 branches reach the target: four different solutions,
    each put at the target by the forward kinematics, joint 1 facing it or turned by pi, and
    each joint-1 branch with its elbow at +q3 and -q3 (the law of cosines' two roots)."""
    p = np.array([0.1, 0.2, 0.05])
    sols = inverse_kinematics(ARM, p)
    assert sols.shape == (4, 3)
    np.testing.assert_allclose(forward_kinematics(ARM, sols), np.tile(p, (4, 1)), atol=1e-12)
    gaps = np.abs(wrap(sols[:, None, :] - sols[None, :, :])).max(axis=2) + 10 * np.eye(4)
    assert gaps.min() > 0.1
    facing = np.arctan2(-p[2], p[0])
    np.testing.assert_allclose(np.sort(sols[:, 0]), np.sort([facing, facing, *2 * [wrap(
        facing + np.pi)]]), atol=1e-12)
    l1, l2, l3 = ARM.lengths
    for q1, m in ((facing, np.hypot(p[0], p[2]) - l1), (wrap(facing + np.pi),
                                                         -np.hypot(p[0], p[2]) - l1)):
        branch = sols[np.abs(wrap(sols[:, 0] - q1)) < 1e-9]
        c3 = (m**2 + p[1] ** 2 - l2**2 - l3**2) / (2 * l2 * l3)
        np.testing.assert_allclose(np.sort(branch[:, 2]), [-np.arccos(c3), np.arccos(c3)],
                                   atol=1e-12)


def test_unreachable_target_raises():
    with pytest.raises(UnreachableTargetError, match="out of reach"):
        inverse_kinematics(ARM, [2.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="axis"):
        inverse_kinematics(ARM, [0.0, 0.3, 0.0])


@pytest.mark.parametrize("bad", [[1.0, 2.0], [[1.0, 2.0, 3.0]], [np.nan, 0.1, 0.2],
                                 [np.inf, 0.0, 0.0]])
def test_bad_targets_raise(bad):
    with pytest.raises(ValueError):
        inverse_kinematics(ARM, bad)


@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros((4, 2)), [0.0, np.nan, 0.0]])
def test_bad_joint_angles_raise(bad):
    with pytest.raises(ValueError):
        forward_kinematics(ARM, bad)


def test_thesis_formulas_fail_off_their_special_cases():
    # A pose in the upper half with the forearm raised: the printed (3.22)-(3.23) miss it.
    q = np.array([-0.4, 0.5, 0.6])
    p = forward_kinematics(ARM, q)
    errors = [np.linalg.norm(forward_kinematics(ARM, inverse_kinematics_thesis(ARM, p, s)) - p)
              for s in (1.0, -1.0)]
    assert min(errors) > 1e-3
