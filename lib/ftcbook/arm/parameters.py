"""The 3-DOF manipulator of the thesis (chapter 3): geometry, masses and link frames.

The thesis takes the world ``y`` axis as vertical. Joint 1 turns about ``y``; a horizontal link
``l1`` carries joint 2, whose horizontal axis is normal to ``l1``; links ``l2`` and ``l3`` move in
the vertical plane that contains ``l1`` (Sec. 3.3, figs 3.6-3.8). Each link frame ``i`` has its
joint axis along its local ``z`` and its link along its local ``x`` (Craig's convention, used by the
Newton-Euler recursion of eqs. (3.7)-(3.17)).

Lengths and masses are those of the ABB IRB 120 in the ROS-Industrial description
(``abb_irb120_support/urdf/irb120_3_58_macro.xacro``): joint offsets 0.29 m, 0.27 m and
0.302 + 0.072 m; link masses 3.067, 3.909 and 2.944 kg, with the wrist links 4-6 (1.328, 0.546,
0.137 kg) lumped into link 3. The thesis says its values are "based on" this robot but lists none.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ftcbook.book.checks import finite, finite_array, finite_matrix, finite_vector, nonnegative

GRAVITY = 9.81
"""Magnitude of gravity, m/s^2, acting along world ``-y``."""


def rot_x(angle: float) -> NDArray[np.float64]:
    """Rotation matrix about ``x`` by ``angle`` radians (a finite number)."""
    angle = finite(angle, "angle")
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


# Fixed parts of the link rotations, ^{i-1}_i R = R_FIXED[i] R_z(theta_i):
# frame 1's z is world y (joint 1 vertical); frame 2's z is horizontal and normal to link 1, so
# theta_2 is the elevation of link 2 above the horizontal; frame 3 turns about the same axis.
R_FIXED = np.stack([rot_x(-np.pi / 2), rot_x(np.pi / 2), np.eye(3)])


@dataclass(frozen=True)
class ArmParameters:
    """Lengths (m), masses (kg), centres of mass and central inertias of the three links.

    ``com[i]`` is link ``i+1``'s centre of mass in its own frame; ``inertia[i]`` its inertia tensor
    about that centre, in the same frame (kg m^2). The thesis model puts each mass at the link's end
    with no inertia (assumptions 2-3 of Sec. 3.2).
    """

    lengths: NDArray[np.float64]
    masses: NDArray[np.float64]
    com: NDArray[np.float64]
    inertia: NDArray[np.float64]
    name: str = "arm"
    gravity: float = GRAVITY
    origins: NDArray[np.float64] = field(init=False)

    def __post_init__(self) -> None:
        lengths = finite_vector(self.lengths, "lengths", 3)
        masses = finite_vector(self.masses, "masses", 3)
        com = finite_matrix(self.com, (3, 3), "com")
        inertia = finite_array(self.inertia, "inertia", (3, 3, 3))
        if np.any(lengths <= 0):
            raise ValueError(f"lengths must be three positive numbers; got {self.lengths!r}")
        if np.any(masses <= 0):
            raise ValueError(f"masses must be three positive numbers; got {self.masses!r}")
        object.__setattr__(self, "gravity", nonnegative(self.gravity, "gravity"))
        if not isinstance(self.name, str):
            raise TypeError(f"name must be a string; got {type(self.name).__name__}")
        for i, J in enumerate(inertia):
            if not np.allclose(J, J.T, atol=1e-12):
                raise ValueError(f"inertia of link {i + 1} is not symmetric")
            eig = np.linalg.eigvalsh(J)
            if eig[0] < -1e-12 or any(eig[k] > eig[(k + 1) % 3] + eig[(k + 2) % 3] + 1e-12
                                      for k in range(3)):
                raise ValueError(
                    f"inertia of link {i + 1} is not physical (principal moments {eig} must be "
                    "non-negative and obey the triangle inequality)"
                )
        # Origin of frame i in frame i-1 (^{i-1}P_i), plus the tool point in frame 3.
        origins = np.array([[0.0, 0.0, 0.0], [lengths[0], 0.0, 0.0], [lengths[1], 0.0, 0.0],
                            [lengths[2], 0.0, 0.0]])
        for name, value in (("lengths", lengths), ("masses", masses), ("com", com),
                            ("inertia", inertia), ("origins", origins)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def reach(self) -> float:
        """Largest distance of the tool from joint 2 (m)."""
        return float(self.lengths[1] + self.lengths[2])


IRB120_LENGTHS = (0.29, 0.27, 0.302 + 0.072)
IRB120_MASSES = (3.067, 3.909, 2.944 + 1.328 + 0.546 + 0.137)
IRB120_SOURCES = ("joint 2 offset 0.29 m; link_1 mass", "joint 3 offset 0.27 m; link_2 mass",
                  "0.302 + 0.072 m to the flange; links 3–6 masses")
"""Where each link's length and mass come from in the ROS-Industrial description."""


def irb120_rows() -> list[dict[str, object]]:
    """One row per link: length (m), mass (kg) and where in the URDF they come from."""
    return [{"link": i + 1, "length (m)": length, "mass (kg)": mass, "where from": source}
            for i, (length, mass, source) in enumerate(zip(IRB120_LENGTHS, IRB120_MASSES,
                                                           IRB120_SOURCES, strict=True))]

# Central inertia tensors of links 1-3 as listed in the ROS-Industrial URDF (kg m^2). The thesis
# geometry is not the real robot's, so we apply them in our link frames as realistic magnitudes.
_URDF_INERTIA = np.array([
    [[0.0142175, -1.28579e-05, -2.31364e-05],
     [-1.28579e-05, 0.0144041, 1.93404e-05],
     [-2.31364e-05, 1.93404e-05, 0.0104533]],
    [[0.0603111, 9.83431e-06, 5.72407e-05],
     [9.83431e-06, 0.041569, -0.00050497],
     [5.72407e-05, -0.00050497, 0.0259548]],
    [[0.00835606, -8.01545e-05, 0.00142884],
     [-8.01545e-05, 0.016713, -0.000182227],
     [0.00142884, -0.000182227, 0.0126984]],
])


def irb120_point_mass() -> ArmParameters:
    """The thesis model: IRB 120 lengths, each link's mass a point at its end, no inertia."""
    lengths = np.array(IRB120_LENGTHS)
    com = np.zeros((3, 3))
    com[:, 0] = lengths
    return ArmParameters(lengths, np.array(IRB120_MASSES), com, np.zeros((3, 3, 3)),
                         name="point mass (thesis)")


def irb120_distributed() -> ArmParameters:
    """IRB 120 lengths and masses with each centre of mass at mid-link and the URDF inertias."""
    lengths = np.array(IRB120_LENGTHS)
    com = np.zeros((3, 3))
    com[:, 0] = lengths / 2
    return ArmParameters(lengths, np.array(IRB120_MASSES), com, _URDF_INERTIA.copy(),
                         name="distributed (URDF inertias)")
