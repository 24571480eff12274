"""Forward and inverse kinematics of the thesis's 3-DOF arm (Sec. 3.1-3.3 of the thesis).

Forward kinematics chains the homogeneous transforms of eq. (3.5); inverse kinematics is the
geometric solution of Sec. 3.3, written with ``atan2`` so that every branch is returned, next to
the thesis's printed formulas (3.18)-(3.25), kept verbatim so the chapter can test them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.arm.parameters import R_FIXED, ArmParameters
from ftcbook.book.checks import as_batch, finite, finite_array, nonnegative


class UnreachableTargetError(ValueError):
    """The requested tool position lies outside the arm's workspace."""


def rot_z(theta: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices about ``z`` (eq. (3.3)), shape ``theta.shape + (3, 3)``."""
    t = np.asarray(theta, dtype=float)
    c, s = np.cos(t), np.sin(t)
    z, o = np.zeros_like(t), np.ones_like(t)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1),
                     np.stack([z, z, o], -1)], -2)


def homogeneous(R: NDArray[np.float64], p: NDArray[np.float64]) -> NDArray[np.float64]:
    """Homogeneous transforms [[R, p], [0, 1]] (eq. (3.5)); batched over leading axes."""
    R = np.asarray(R, dtype=float)
    p = np.asarray(p, dtype=float)
    T = np.zeros(R.shape[:-2] + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def link_rotations(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``^{i-1}_i R`` for the three joints, shape ``(B, 3, 3, 3)`` for ``q`` of shape ``(B, 3)``."""
    q = finite_array(q, "q", (None, 3))
    return np.einsum("iab,nibc->niac", R_FIXED, rot_z(q))


def link_transforms(arm: ArmParameters, q: ArrayLike) -> NDArray[np.float64]:
    """World poses ``^0_i T`` of frames 1, 2, 3 and the tool, shape ``(B, 4, 4, 4)``."""
    qb, single = as_batch(q, 3, "q")
    R = link_rotations(qb)
    local = [homogeneous(R[:, i], np.broadcast_to(arm.origins[i], (len(qb), 3)))
             for i in range(3)]
    local.append(homogeneous(np.broadcast_to(np.eye(3), (len(qb), 3, 3)),
                             np.broadcast_to(arm.origins[3], (len(qb), 3))))
    out = np.empty((len(qb), 4, 4, 4))
    T = np.broadcast_to(np.eye(4), (len(qb), 4, 4))
    for i, Ti in enumerate(local):
        T = T @ Ti
        out[:, i] = T
    return out[0] if single else out


def forward_kinematics(arm: ArmParameters, q: ArrayLike) -> NDArray[np.float64]:
    """Tool position in the world frame for joint angles ``q`` (rad), ``(3,)`` or ``(B, 3)``.

    Closed form of the transform chain: with ``r = l1 + l2 cos q2 + l3 cos(q2+q3)`` and
    ``h = l2 sin q2 + l3 sin(q2+q3)``, the tool is at ``(r cos q1, h, -r sin q1)``.
    """
    qb, single = as_batch(q, 3, "q")
    l1, l2, l3 = arm.lengths
    q1, q2, q23 = qb[:, 0], qb[:, 1], qb[:, 1] + qb[:, 2]
    r = l1 + l2 * np.cos(q2) + l3 * np.cos(q23)
    h = l2 * np.sin(q2) + l3 * np.sin(q23)
    p = np.stack([r * np.cos(q1), h, -r * np.sin(q1)], axis=-1)
    return p[0] if single else p


def wrap(angle: ArrayLike) -> NDArray[np.float64]:
    """Angles wrapped into ``(-pi, pi]``."""
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


def inverse_kinematics(arm: ArmParameters, p: ArrayLike, tol: float = 1e-12) -> NDArray[np.float64]:
    """All joint solutions that put the tool at ``p`` (geometric solution of Sec. 3.3).

    Joint 1 faces the target (``q1 = atan2(-pz, px)``) or turns away from it (``q1 + pi``, the arm
    reaching back over its base); for each, the planar two-link problem in the arm's vertical plane
    has an elbow-up and an elbow-down solution. Returns an array ``(k, 3)`` of the ``k <= 4``
    distinct solutions, angles in ``(-pi, pi]``.

    Raises
    ------
    UnreachableTargetError
        If no branch reaches ``p``.
    ValueError
        If ``p`` is not a finite 3-vector, or lies on joint 1's axis (infinitely many ``q1``).
    """
    pb, single = as_batch(p, 3, "p")
    if not single:
        raise ValueError(f"p must be one point of shape (3,); got {np.shape(p)}")
    nonnegative(tol, "tol")
    px, py, pz = pb[0]
    l1, l2, l3 = arm.lengths
    rho = np.hypot(px, pz)
    if rho < 1e-9:
        raise ValueError("p lies on joint 1's axis: every q1 solves it; fix q1 and solve the plane")
    solutions = []
    for q1, m in ((np.arctan2(-pz, px), rho - l1), (np.arctan2(pz, -px), -rho - l1)):
        n2 = m * m + py * py
        c3 = (n2 - l2 * l2 - l3 * l3) / (2 * l2 * l3)
        if c3 > 1 + tol or c3 < -1 - tol:
            continue
        c3 = min(1.0, max(-1.0, c3))
        for q3 in {np.arccos(c3), -np.arccos(c3)}:
            q2 = np.arctan2(py, m) - np.arctan2(l3 * np.sin(q3), l2 + l3 * np.cos(q3))
            solutions.append(wrap([q1, q2, q3]))
    if not solutions:
        raise UnreachableTargetError(
            f"target {pb[0].tolist()} is out of reach: its distance from joint 2 must lie in "
            f"[{abs(l2 - l3):.4f}, {l2 + l3:.4f}] m on some branch of joint 1"
        )
    return np.unique(np.round(np.array(solutions), 12), axis=0)


def front_elbow_up(arm: ArmParameters, p: ArrayLike) -> NDArray[np.float64]:
    """The branch of :func:`inverse_kinematics` with joint 1 facing the target and the elbow up
    (the smaller, negative, elbow angle ``q3``).

    Raises
    ------
    UnreachableTargetError
        If no front-facing branch reaches ``p``.
    """
    p = np.asarray(p, dtype=float)
    sols = inverse_kinematics(arm, p)
    front = sols[np.abs(wrap(sols[:, 0] - np.arctan2(-p[2], p[0]))) < 1e-9]
    if not len(front):
        raise UnreachableTargetError(f"target {p.tolist()} is reachable only facing away")
    return front[np.argmin(front[:, 2])]


def inverse_kinematics_thesis(arm: ArmParameters, p: ArrayLike, sign_q1: float = 1.0,
                              corrected: bool = False) -> NDArray[np.float64]:
    """The thesis's printed inverse kinematics, eqs. (3.18)-(3.25), verbatim (vectorised).

    ``sign_q1`` picks the ``±`` of eq. (3.18). Upper half (``py >= 0``) uses eqs. (3.22)-(3.23),
    lower half eqs. (3.24)-(3.25). Returns NaN where an ``arccos``/``arcsin`` argument leaves
    [-1, 1]. Kept to test the formulas; use :func:`inverse_kinematics` to solve.

    With ``corrected=True`` the two smallest repairs are applied: the angle of eqs. (3.22)/(3.24),
    which ``arccos(P_y/n)`` measures from the vertical, is turned into the elevation that
    eq. (3.23) assumes (``pi/2 - theta_2``), and eq. (3.25) gets the ``- theta_2`` of eq. (3.23).
    """
    pb, single = as_batch(p, 3, "p")
    if finite(sign_q1, "sign_q1") not in (1.0, -1.0):
        raise ValueError(f"sign_q1 must be +1 or -1 (the ± of eq. (3.18)); got {sign_q1!r}")
    px, py, pz = pb.T
    l1, l2, l3 = arm.lengths
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = np.hypot(px, pz)
        q1 = sign_q1 * np.arccos(px / rho)                                   # (3.18)
        m = rho - l1                                                          # (3.19)
        n = np.hypot(py, m)                                                   # (3.20)
        phi = np.arccos((l2**2 + n**2 - l3**2) / (2 * l2 * n))                # (3.21)
        upper = py >= 0
        q2 = np.where(upper, np.arccos(py / n) - phi, np.arccos(py / n) + phi)  # (3.22)/(3.24)
        if corrected:
            q2 = np.pi / 2 - q2
        s = np.arcsin((py - l2 * np.sin(q2)) / l3)
        q3 = np.where(upper | corrected, s - q2, s)                           # (3.23)/(3.25)
    q = np.stack([q1, q2, q3], axis=-1)
    return q[0] if single else q
