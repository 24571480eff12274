"""The physical checks of :class:`ftcbook.arm.parameters.ArmParameters` on link inertias."""

import numpy as np
import pytest

from ftcbook.arm.parameters import ArmParameters, irb120_distributed


def _with_link_inertia(J):
    arm = irb120_distributed()
    inertia = arm.inertia.copy()
    inertia[1] = J
    return ArmParameters(arm.lengths, arm.masses, arm.com, inertia)


def _rotated(moments):
    c, s = np.cos(0.4), np.sin(0.4)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ \
        np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return R @ np.diag(moments) @ R.T


@pytest.mark.parametrize("moments", [
    [0.0, 0.3 * 0.27 ** 2 / 12, 0.3 * 0.27 ** 2 / 12],   # a thin rod along x: (0, I, I)
    [1e-3, 3e-3, 3.5e-3],                                # a box: 3.5 <= 1 + 3
    [2e-3, 2e-3, 4e-3],                                  # a flat plate: equality holds
    [1e-3, 1e-3, 1e-3],                                  # a sphere
])
def test_physical_inertias_are_accepted(moments):
    """Principal moments that are non-negative and each at most the sum of the other two are
    those of a real body (rod, box, plate, sphere), whatever the link frame's orientation."""
    arm = _with_link_inertia(_rotated(moments))
    np.testing.assert_allclose(np.linalg.eigvalsh(arm.inertia[1]), moments, atol=1e-15)


@pytest.mark.parametrize("moments", [[1e-3, 2e-3, 3.5e-3], [1e-3, 1e-3, 2.5e-3],
                                     [-1e-3, 2e-3, 2e-3]])
def test_unphysical_inertias_are_refused(moments):
    """A largest moment above the sum of the other two (3.5 > 1 + 2, 2.5 > 1 + 1), or a negative
    one, is no body's inertia."""
    with pytest.raises(ValueError, match="inertia of link 2 is not physical"):
        _with_link_inertia(_rotated(moments))
