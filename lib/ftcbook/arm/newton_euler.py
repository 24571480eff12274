"""Recursive Newton-Euler inverse dynamics, batched over states (eqs. (3.7)-(3.17) of the thesis).

Craig's outward/inward recursion, written with numpy over a batch of ``B`` states so that one call
does ``B`` inverse dynamics at once (no library offers this for our own link model; Drake and
Pinocchio evaluate one state per call). Gravity enters as an upward acceleration of the base.
From it, the terms of eq. (3.26): ``M(q)`` (columns of unit accelerations), ``V(q, qd)`` and
``G(q)``, and the forward dynamics ``qdd = M^{-1}(tau - V - G)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.arm.parameters import R_FIXED, ArmParameters
from ftcbook.book.checks import as_batch, positive, same_batch

_RFIXED_T = np.ascontiguousarray(R_FIXED.transpose(0, 2, 1))

_CHUNK = 2048
"""States per pass of the recursion. Its temporaries, ``3 x _CHUNK`` doubles each, then stay in
cache and below glibc's ``mmap`` threshold: on whole batches of 10^4 states, the page faults of
freshly mapped temporaries took most of the time. Larger or smaller chunks measured slower."""

# Vectors of a batch are stored component-major, shape (3, *batch), so that each component is one
# contiguous array: the recursion is a few hundred whole-array operations, whatever the batch size.


def _skew(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """The matrix ``[p]x`` with ``[p]x a = p x a``."""
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def _lin(A: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """``A v`` for a constant ``(3, 3)`` matrix and a batch of vectors ``(3, ...)`` (one matmul)."""
    return (A @ v.reshape(3, -1)).reshape(v.shape)


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a x b`` for two batches of vectors ``(3, ...)``."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.multiply(a[1], b[2], out=out[0])
    out[0] -= a[2] * b[1]
    np.multiply(a[2], b[0], out=out[1])
    out[1] -= a[0] * b[2]
    np.multiply(a[0], b[1], out=out[2])
    out[2] -= a[1] * b[0]
    return out


def _wwx(w: NDArray[np.float64], ww: NDArray[np.float64],
         P: NDArray[np.float64]) -> NDArray[np.float64]:
    """``w x (w x P) = w (w . P) - P |w|^2`` for a constant vector ``P``; ``ww = |w|^2``."""
    out = w * (P @ w)
    out -= np.multiply.outer(P, ww)
    return out


def _to_child(RFt: NDArray[np.float64], c: NDArray[np.float64], s: NDArray[np.float64],
              v: NDArray[np.float64]) -> NDArray[np.float64]:
    """``^{i-1}_i R^T v = R_z(q_i)^T R_FIXED^T v``: a vector of frame i-1 expressed in frame i."""
    u = _lin(RFt, v)
    t = s * u[0]
    u[0] *= c
    u[0] += s * u[1]
    u[1] *= c
    u[1] -= t
    return u


def _to_parent(RF: NDArray[np.float64], c: NDArray[np.float64], s: NDArray[np.float64],
               v: NDArray[np.float64]) -> NDArray[np.float64]:
    """``^{i-1}_i R v = R_FIXED R_z(q_i) v``: a vector of frame i expressed in frame i-1.

    Overwrites the first two components of ``v``, which the caller no longer needs.
    """
    t = s * v[0]
    v[0] *= c
    v[0] -= s * v[1]
    v[1] *= c
    v[1] += t
    return _lin(RF, v)


def _rnea(arm: ArmParameters, q: NDArray[np.float64], qd: NDArray[np.float64] | None,
          qdd: NDArray[np.float64], shape: tuple[int, ...],
          gravity: bool) -> NDArray[np.float64]:
    """Newton-Euler recursion on component-major arrays; returns ``tau`` of shape ``(3, *shape)``.

    ``q`` is ``(3, B)``; ``qd`` is ``(3, B)``, or ``None`` for zero rates (every term in ``w`` then
    drops out); ``qdd`` is ``(3, ...)`` broadcastable to ``(3, *shape)``, the last axis of
    ``shape`` being the ``B`` states (the mass matrix puts its unit-acceleration columns before it).
    Links without rotational inertia (the point-mass model) skip eq. (3.15).
    """
    c, s = np.cos(q), np.sin(q)
    vd = np.zeros((3,) + shape)
    if gravity:
        vd[1] = arm.gravity  # base frame is the world; y is up
    w = wd = ww = None  # None: known to be zero
    F, N = [], []
    for i in range(3):
        RFt, P = _RFIXED_T[i], arm.origins[i]
        a = vd
        if wd is not None:
            a = a - _lin(_skew(P), wd)                                         # wd x P
        if w is not None:
            a += _wwx(w, ww, P)                                                # w x (w x P)
        # eq. (3.9): linear acceleration of frame i's origin, in frame i
        vd = _to_child(RFt, c[i], s[i], a)
        w_prev = None if w is None else _to_child(RFt, c[i], s[i], w)
        wd = np.zeros((3,) + shape) if wd is None else _to_child(RFt, c[i], s[i], wd)
        if w_prev is not None and qd is not None:
            wd[0] += w_prev[1] * qd[i]                                         # (3.8)
            wd[1] -= w_prev[0] * qd[i]
        wd[2] += qdd[i]
        if qd is not None:
            w = np.zeros((3,) + shape) if w_prev is None else w_prev
            w[2] += qd[i]                                                      # (3.7)
            ww = w[0] * w[0]
            ww += w[1] * w[1]
            ww += w[2] * w[2]
        Pc = arm.com[i]
        vdc = vd - _lin(_skew(Pc), wd)                                         # (3.10)
        if w is not None:
            vdc += _wwx(w, ww, Pc)
        F.append(arm.masses[i] * vdc)                                          # (3.11)
        inertia = arm.inertia[i]
        Ni = None  # zero
        if inertia.any():
            Ni = _lin(inertia, wd)                                             # (3.15)
            if w is not None:
                Ni += _cross(w, _lin(inertia, w))
        N.append(Ni)
    tau = np.empty((3,) + shape)
    f = n = None
    for i in (2, 1, 0):
        n_i = _lin(_skew(arm.com[i]), F[i])                                    # (3.16)
        if N[i] is not None:
            n_i += N[i]
        if f is None:
            f = F[i]  # no link beyond the last (the end effector adds nothing)
        else:
            Rf = _to_parent(R_FIXED[i + 1], c[i + 1], s[i + 1], f)
            n_i += _to_parent(R_FIXED[i + 1], c[i + 1], s[i + 1], n)
            n_i += _lin(_skew(arm.origins[i + 1]), Rf)
            f = Rf + F[i]                                                      # (3.12)
        n = n_i
        tau[i] = n[2]                                                          # (3.17)
    return tau


def inverse_dynamics(arm: ArmParameters, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                     gravity: bool = True) -> NDArray[np.float64]:
    """Joint torques ``tau = M(q) qdd + V(q, qd) + G(q)`` by the Newton-Euler recursion.

    Parameters
    ----------
    arm : ArmParameters
        Link geometry and mass properties.
    q, qd, qdd : array_like, shape (3,) or (B, 3)
        Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).
    gravity : bool
        Include gravity (eq. (3.9) with the base accelerating upward at ``g``).

    Returns
    -------
    ndarray, shape (3,) or (B, 3)
        Joint torques (N m), eq. (3.17).
    """
    qb, single = as_batch(q, 3, "q")
    qdb, _ = as_batch(qd, 3, "qd")
    qddb, _ = as_batch(qdd, 3, "qdd")
    same_batch(qb, qdb, qddb, names=("q", "qd", "qdd"))
    tau = np.empty_like(qb)
    for k in range(0, len(qb), _CHUNK):
        rows = slice(k, k + _CHUNK)
        tau[rows] = _rnea(arm, qb[rows].T.copy(), qdb[rows].T.copy(), qddb[rows].T.copy(),
                          (len(qb[rows]),), gravity).T
    return tau[0] if single else tau


def mass_matrix(arm: ArmParameters, q: ArrayLike) -> NDArray[np.float64]:
    """``M(q)`` of eq. (3.26), one column per unit joint acceleration.

    Shape ``(3, 3)`` for one ``q``, ``(B, 3, 3)`` for a batch.
    """
    qb, single = as_batch(q, 3, "q")
    M = np.empty((len(qb), 3, 3))
    unit = np.eye(3)[:, :, None]  # qdd[i, j] = 1 if i == j: column j accelerates joint j only
    for k in range(0, len(qb), _CHUNK // 3):
        rows = slice(k, k + _CHUNK // 3)
        # cols[i, j, b]: torque i of state b under a unit acceleration of joint j, no qd, no g
        cols = _rnea(arm, qb[rows].T.copy(), None, unit, (3, len(qb[rows])), False)
        M[rows] = cols.transpose(2, 0, 1)
    return M[0] if single else M


def bias_terms(arm: ArmParameters, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """Coriolis and centrifugal torques ``V(q, qd)`` of eq. (3.26)."""
    return inverse_dynamics(arm, q, qd, np.zeros_like(np.asarray(qd, dtype=float)), gravity=False)


def gravity_torques(arm: ArmParameters, q: ArrayLike) -> NDArray[np.float64]:
    """Gravity torques ``G(q)`` of eq. (3.26)."""
    qb, single = as_batch(q, 3, "q")
    G = np.empty_like(qb)
    for k in range(0, len(qb), _CHUNK):
        rows = slice(k, k + _CHUNK)
        G[rows] = _rnea(arm, qb[rows].T.copy(), None, np.zeros((3, 1)), (len(qb[rows]),), True).T
    return G[0] if single else G


def forward_dynamics(arm: ArmParameters, q: ArrayLike, qd: ArrayLike,
                     tau: ArrayLike) -> NDArray[np.float64]:
    """Joint accelerations of eq. (3.26): ``qdd = M(q)^{-1} (tau - V(q, qd) - G(q))``."""
    qb, single = as_batch(q, 3, "q")
    qdb, _ = as_batch(qd, 3, "qd")
    taub, _ = as_batch(tau, 3, "tau")
    same_batch(qb, qdb, taub, names=("q", "qd", "tau"))
    h = inverse_dynamics(arm, qb, qdb, np.zeros_like(qb))   # V + G in one pass
    M = mass_matrix(arm, qb)
    qdd = np.linalg.solve(M, (taub - h)[..., None])[..., 0]
    return qdd[0] if single else qdd


def gravity_stiffness(arm: ArmParameters, q: ArrayLike, h: float = 1e-6) -> NDArray[np.float64]:
    """``dG/dq``, the Hessian of the potential energy, by central differences of ``G(q)``.

    Symmetric; ``(3, 3)`` or ``(B, 3, 3)``. Accurate to about ``h^2`` times the third derivative.
    """
    qb, single = as_batch(q, 3, "q")
    positive(h, "h")
    cols = [(gravity_torques(arm, qb + h * e) - gravity_torques(arm, qb - h * e)) / (2 * h)
            for e in np.eye(3)]
    D = np.stack(cols, axis=-1)
    D = 0.5 * (D + D.transpose(0, 2, 1))
    return D[0] if single else D
