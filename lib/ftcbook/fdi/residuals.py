"""Residuals (9), the faulty residual set (15), the FDI decision and the switch (Sec. 2-3).

The residual of sensor ``i`` compares its last ``tau`` outputs with what the reference predicts,
``r^i_k = y^i_{[k-tau+1,k]} - y_bar^i``; the decision flags the sensor when ``r^i_k`` leaves
``R^{i,H}`` (:attr:`ftcbook.fdi.design.FDIDesign.healthy`), and the switch SW of Fig. 1 feeds
back an estimator not flagged.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, integer, nonnegative
from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.membership import MEMBERSHIP_TOL
from ftcbook.sets.zonotope import Zonotope


def _windows(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike) -> tuple[NDArray, NDArray]:
    xbar = finite_array(xbar, "xbar_past")
    ubar = finite_array(ubar, "ubar_window")
    n, m, tau = design.n, design.B.shape[1], design.tau
    if xbar.shape[-1] != n:
        raise ValueError(f"x_bar_(k-tau) must have last axis {n}; got shape {xbar.shape}")
    if ubar.shape[-2:] != (tau, m):
        raise ValueError(f"u_bar_[k-tau,k-1] must end with shape ({tau}, {m}) (tau inputs, "
                         f"oldest first); got {ubar.shape}")
    return xbar, ubar.reshape(*ubar.shape[:-2], tau * m)


def sensor_index(design: FDIDesign, i: object) -> int:
    """``i`` as a sensor index of ``design``: an integer in ``0..n_sensors - 1``."""
    return integer(i, "sensor index i", 0, design.n_sensors - 1)


def reference_output(design: FDIDesign, i: int, xbar_past: ArrayLike,
                     ubar_window: ArrayLike) -> NDArray[np.float64]:
    """``y_bar^i = Theta^tau_{C^i,A} x_bar_{k-tau} + Phi^tau_{C^i,A,B} u_bar_{[k-tau,k-1]}``.

    The left-hand side of (17): the outputs of sensor ``i`` over ``[k-tau+1, k]`` that the
    reference predicts. ``xbar_past`` has shape (..., n), ``ubar_window`` (..., tau, m).
    """
    i = sensor_index(design, i)
    x, u = _windows(design, xbar_past, ubar_window)
    return x @ design.theta[i].T + u @ design.phi_B[i].T


def residual(design: FDIDesign, i: int, y_window: ArrayLike, xbar_past: ArrayLike,
             ubar_window: ArrayLike) -> NDArray[np.float64]:
    """Residual (9): ``r^i_k = y^i_{[k-tau+1,k]} - y_bar^i``.

    ``y_window`` has shape (..., tau, p) (oldest first), the others as in
    :func:`reference_output`; the result has shape (..., p tau).
    """
    y = finite_array(y_window, "y_window")
    if y.shape[-2:] != (design.tau, design.p):
        raise ValueError(f"y^i_[k-tau+1,k] must end with shape ({design.tau}, {design.p}); "
                         f"got {y.shape}")
    return y.reshape(*y.shape[:-2], -1) - reference_output(design, i, xbar_past, ubar_window)


def faulty_residual_set(design: FDIDesign, i: int, xbar_past: ArrayLike,
                        ubar_window: ArrayLike) -> Zonotope:
    """``R^{i,F}_k = V^{i,F,[tau]} (+) {-y_bar^i}`` of eq. (15), for one time instant."""
    ybar = reference_output(design, i, xbar_past, ubar_window)
    if ybar.ndim != 1:
        raise ValueError("faulty_residual_set takes one time instant: x_bar_(k-tau) of shape "
                         f"(n,) and u_bar of shape (tau, m); got y_bar of shape {ybar.shape}")
    return design.V_fault[i].power(design.tau) - ybar


def fault_flags(design: FDIDesign, residuals: ArrayLike,
                tol: float = MEMBERSHIP_TOL) -> NDArray[np.bool_]:
    """The FDI decision ``r^i_k not in R^{i,H}`` (Sec. 3): True means sensor ``i`` is faulty.

    ``residuals`` has shape (..., n_sensors, p tau); the result (..., n_sensors).
    """
    r = finite_array(residuals, "residuals")
    nonnegative(tol, "tol")
    if r.shape[-2:] != (design.n_sensors, design.p * design.tau):
        raise ValueError(f"residuals must end with shape ({design.n_sensors}, "
                         f"{design.p * design.tau}); got {r.shape}")
    return np.stack([~design.healthy_test[i].contains(r[..., i, :], tol)
                     for i in range(design.n_sensors)], axis=-1)


def select_estimator(excluded: ArrayLike, previous: ArrayLike | None = None) -> NDArray[np.intp]:
    """The switch SW of Fig. 1: the lowest-index estimator not excluded.

    ``excluded`` has shape (..., n_sensors). Where every estimator is excluded the result is
    ``previous`` (or -1 without it): the paper assumes at least one healthy sensor.
    """
    finite_array(excluded, "excluded")
    if previous is not None:
        finite_array(previous, "previous", nonempty=False)
    ex_ = np.asarray(excluded, dtype=bool)
    ok = ~ex_
    first = np.argmax(ok, axis=-1)
    none = ~ok.any(axis=-1)
    fallback = -1 if previous is None else np.asarray(previous)
    return np.where(none, fallback, first).astype(np.intp)
