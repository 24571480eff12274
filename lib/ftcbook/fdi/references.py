"""Nominal references of the plant, ``x_bar_{k+1} = A x_bar_k + B u_bar_k`` (eq. (2)).

The FDI loop follows a reference that obeys the nominal dynamics exactly; these build such
references (from inputs, through given states, on a circle, at a set-point) and check them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite, finite_array, finite_matrix, integer, nonnegative, positive


def _system(A: ArrayLike, B: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``A`` (n, n) and ``B`` (n, m) as finite float arrays."""
    A = finite_matrix(A, None, "A")
    if A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be square; got shape {A.shape}")
    return A, finite_matrix(B, (A.shape[0], None), "B")


def require_nominal_reference(A: ArrayLike, B: ArrayLike, xbar: ArrayLike, ubar: ArrayLike,
                              tol: float = 1e-9) -> None:
    """Raise ``ValueError`` unless ``x_bar_{k+1} = A x_bar_k + B u_bar_k`` (eq. (2)) holds.

    ``xbar`` has shape (T + 1, n), ``ubar`` (T, m).
    """
    A, B = _system(A, B)
    xbar = finite_array(xbar, "xbar")
    ubar = finite_array(ubar, "ubar", nonempty=False)
    nonnegative(tol, "tol")
    n, m = A.shape[0], B.shape[1]
    if xbar.ndim != 2 or xbar.shape[1] != n or ubar.shape != (xbar.shape[0] - 1, m):
        raise ValueError(f"expected x_bar of shape (T+1, {n}) and u_bar of shape (T, {m}); got "
                         f"{xbar.shape} and {ubar.shape}")
    err = np.abs(xbar[1:] - xbar[:-1] @ A.T - ubar @ B.T)
    worst = float(err.max()) if err.size else 0.0
    if worst > tol * max(1.0, float(np.abs(xbar).max())):
        k = int(np.unravel_index(np.argmax(err), err.shape)[0])
        raise ValueError(f"the reference violates the nominal dynamics (2) at k = {k} by "
                         f"{worst:.3g}")


def reference_from_inputs(A: ArrayLike, B: ArrayLike, x0: ArrayLike,
                          ubar: ArrayLike) -> NDArray[np.float64]:
    """States ``x_bar_0..T`` of (2) from ``x_bar_0`` and ``u_bar_0..T-1``; shape (T + 1, n)."""
    A, B = _system(A, B)
    ubar = finite_array(ubar, "ubar", (None, B.shape[1]), nonempty=False)
    x = [finite_array(x0, "x0", (A.shape[0],))]
    for u in ubar:
        x.append(A @ x[-1] + B @ u)
    return np.array(x)


def reference_through(A: ArrayLike, B: ArrayLike,
                      states: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Inputs that make (2) pass exactly through the given states (``B`` must have full row
    rank). Returns ``(x_bar, u_bar)`` with ``u_bar_k = B^+ (x_bar_{k+1} - A x_bar_k)``.

    Raises
    ------
    ValueError
        If some step cannot be reached exactly.
    """
    A, B = _system(A, B)
    X = finite_matrix(states, (None, A.shape[0]), "states")
    U = np.linalg.lstsq(B, (X[1:] - X[:-1] @ A.T).T, rcond=None)[0].T
    require_nominal_reference(A, B, X, U, tol=1e-9)
    return X, U


def circle_reference(A: ArrayLike, B: ArrayLike, radius: float, steps_per_turn: float,
                     T: int, phase: float = 0.0,
                     center: ArrayLike = (0.0, 0.0)) -> tuple[NDArray, NDArray]:
    """Points on a circle, ``x_bar_k = c + radius (cos, sin)(phase + 2 pi k / steps_per_turn)``,
    made a nominal reference by :func:`reference_through`."""
    finite(radius, "radius")
    positive(steps_per_turn, "steps_per_turn")
    finite(phase, "phase")
    finite_array(center, "center", (2,))
    k = np.arange(integer(T, "T", 0) + 1)
    ang = phase + 2 * np.pi * k / steps_per_turn
    X = np.asarray(center, dtype=float) + radius * np.column_stack([np.cos(ang), np.sin(ang)])
    return reference_through(A, B, X)


def setpoint_reference(A: ArrayLike, B: ArrayLike, x_set: ArrayLike,
                       T: int) -> tuple[NDArray, NDArray]:
    """A constant reference ``x_bar_k = x_set`` with ``(I - A) x_set = B u_set`` (eq. (2))."""
    X = np.tile(finite_array(x_set, "x_set", (None,)), (integer(T, "T", 0) + 1, 1))
    return reference_through(A, B, X)
