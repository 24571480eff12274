"""Pole placement for state feedback and observers (Sec. 3.4.2-3.4.3 of the thesis).

Gains come from python-control's Ackermann formula (``control.acker``), the method the thesis uses
(eq. (3.37)); controllability and observability are checked first, as in eqs. (3.33)-(3.34) and
(3.41)-(3.44), and a pair that fails the rank test is refused with a ``ValueError``.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array


def _matrices(A: ArrayLike, M: ArrayLike, name: str, transpose: bool) -> tuple[NDArray, NDArray]:
    A = np.atleast_2d(finite_array(A, "A", nonempty=False))
    M = np.atleast_2d(finite_array(M, name, nonempty=False))
    if A.size == 0:
        raise ValueError(f"A must not be empty; got shape {A.shape}")
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square; got shape {A.shape}")
    if transpose and M.shape[1] != n:
        raise ValueError(f"{name} must have {n} columns to match A; got shape {M.shape}")
    if not transpose and M.shape[0] != n:
        raise ValueError(f"{name} must have {n} rows to match A; got shape {M.shape}")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(M))):
        raise ValueError("A and the input/output matrix must be finite")
    return A, M


def _poles(poles: ArrayLike, n: int) -> NDArray[np.complex128]:
    if isinstance(poles, (str, bytes)):
        raise TypeError(f"poles must be numbers; got {poles!r}")
    p = np.atleast_1d(np.asarray(poles, dtype=complex))
    if p.shape != (n,):
        raise ValueError(f"expected {n} poles; got {p.shape[0] if p.ndim == 1 else p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"poles must be finite; got {p.tolist()}")
    for z in p[np.abs(p.imag) > 0]:
        if not np.any(np.isclose(p, np.conj(z))):
            raise ValueError(f"complex pole {z} has no conjugate; the gain would be complex")
    return p


def controllability_matrix(A: ArrayLike, B: ArrayLike) -> NDArray[np.float64]:
    """``Q_c = [B, AB, ..., A^{n-1}B]`` (eq. (3.33))."""
    A, B = _matrices(A, B, "B", transpose=False)
    return np.asarray(control.ctrb(A, B))


def observability_matrix(A: ArrayLike, C: ArrayLike) -> NDArray[np.float64]:
    """``V = [C; CA; ...; CA^{n-1}]`` (eq. (3.41))."""
    A, C = _matrices(A, C, "C", transpose=True)
    return np.asarray(control.obsv(A, C))


def state_feedback_gain(A: ArrayLike, B: ArrayLike, poles: ArrayLike) -> NDArray[np.float64]:
    """Gain ``K`` with ``eig(A - B K) = poles`` by Ackermann's formula (eq. (3.37)), single input.

    Raises ``ValueError`` if ``(A, B)`` is not controllable (rank test of eq. (3.34)).
    """
    A, B = _matrices(A, B, "B", transpose=False)
    if B.shape[1] != 1:
        raise ValueError(f"Ackermann's formula needs a single input; B has {B.shape[1]} columns")
    p = _poles(poles, A.shape[0])
    if np.linalg.matrix_rank(controllability_matrix(A, B)) < A.shape[0]:
        raise ValueError("(A, B) is not controllable: the controllability matrix is rank deficient")
    return np.real_if_close(np.asarray(control.acker(A, B, p))).astype(float).reshape(1, -1)


def observer_gain(A: ArrayLike, C: ArrayLike, poles: ArrayLike) -> NDArray[np.float64]:
    """Gain ``L`` with ``eig(A - L C) = poles``, by duality (eqs. (3.47)-(3.50)), single output.

    Raises ``ValueError`` if ``(A, C)`` is not observable (rank test of eq. (3.42)).
    """
    A, C = _matrices(A, C, "C", transpose=True)
    if C.shape[0] != 1:
        raise ValueError(f"Ackermann's formula needs a single output; C has {C.shape[0]} rows")
    if np.linalg.matrix_rank(observability_matrix(A, C)) < A.shape[0]:
        raise ValueError("(A, C) is not observable: the observability matrix is rank deficient")
    return state_feedback_gain(A.T, C.T, poles).T
