"""The separation condition (17): the reference output must avoid the FDI obstacles.

For sensor ``i`` the obstacle is ``-V^{i,F,[tau]} (+) R^{i,H}``; while the reference output
``y_bar^i_k`` stays outside it the healthy and faulty residual sets are disjoint (16). Also the
obstacle in the state plane (Fig. 3) and a small circumscribed H-representation for the governor.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite, finite_array, integer
from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.lifted import require_invertible_theta
from ftcbook.fdi.references import require_nominal_reference
from ftcbook.fdi.residuals import reference_output, sensor_index
from ftcbook.sets.zonotope import Zonotope


def reference_outputs(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike) -> NDArray[np.float64]:
    """``y_bar^i_k`` for every ``k`` and sensor; shape (T + 1, n_sensors, p tau), NaN for
    ``k < tau`` (no full window)."""
    xbar = finite_array(xbar, "xbar")
    ubar = finite_array(ubar, "ubar", nonempty=False)
    require_nominal_reference(design.A, design.B, xbar, ubar)
    T1, tau = xbar.shape[0], design.tau
    out = np.full((T1, design.n_sensors, design.p * tau), np.nan)
    if T1 <= tau:
        return out
    Uw = np.stack([ubar[k - tau:k] for k in range(tau, T1)])
    for i in range(design.n_sensors):
        out[tau:, i] = reference_output(design, i, xbar[:T1 - tau], Uw)
    return out


def separation_margins(design: FDIDesign, xbar: ArrayLike,
                       ubar: ArrayLike) -> NDArray[np.float64]:
    """How far the reference output lies outside each obstacle of (17); shape (T + 1, S).

    ``max_j (H^i_j y_bar^i_k - h^i_j)`` over the facets of ``-V^{i,F,[tau]} (+) R^{i,H}`` (unit
    normals): positive means (17) -- hence the separation (16) -- holds at ``k``, and the value
    is a lower bound on the Euclidean distance to the obstacle. NaN for ``k < tau``.
    """
    Y = reference_outputs(design, xbar, ubar)
    out = np.full(Y.shape[:2], np.nan)
    ok = ~np.isnan(Y[:, 0, 0])
    for i in range(design.n_sensors):
        out[ok, i] = design.obstacle_test[i].margin(Y[ok, i])
    return out


def separation_holds(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike,
                     margin: float = 0.0) -> bool:
    """Whether (17) holds with at least ``margin`` for every sensor and every ``k >= tau``."""
    finite(margin, "margin")
    m = separation_margins(design, xbar, ubar)
    return bool(np.all(m[design.tau:] > margin))


def obstacle_in_state_plane(design: FDIDesign, i: int) -> Zonotope:
    """``(Theta^tau_{C^i,A})^{-1} (-V^{i,F,[tau]} (+) R^{i,H})``: the obstacle as Fig. 3 draws it.

    The reference avoids it when ``x_bar_{k-tau} + Theta^{-1} Phi u_bar`` stays outside
    (:func:`state_plane_point`). Raises :class:`ftcbook.fdi.lifted.ThetaNotInvertible` if
    ``Theta`` is not square and invertible.
    """
    T = require_invertible_theta(design.C[sensor_index(design, i)], design.A, design.tau)
    return np.linalg.inv(T) @ design.obstacles[i]


def state_plane_point(design: FDIDesign, i: int, xbar_past: ArrayLike,
                      ubar_window: ArrayLike) -> NDArray[np.float64]:
    """``x_bar_{k-tau} + (Theta^tau_{C^i,A})^{-1} Phi^tau_{C^i,A,B} u_bar_{[k-tau,k-1]}``."""
    T = require_invertible_theta(design.C[sensor_index(design, i)], design.A, design.tau)
    return np.linalg.solve(T, reference_output(design, i, xbar_past, ubar_window).T).T


def obstacle_halfspaces(design: FDIDesign, i: int,
                        n_directions: int | None = None) -> tuple[NDArray, NDArray]:
    """``(H^i, h^i)``: ``-V^{i,F,[tau]} (+) R^{i,H} subset {zeta : H^i zeta <= h^i}`` (Sec. 3.2).

    Exact by default (the zonotope's facets: about 1400 for the example at ``eps = 1e-3``).
    With ``n_directions`` the obstacle is replaced by the circumscribed polygon whose facet
    normals are ``n_directions`` unit vectors evenly spaced in angle, ``h = h_O(H)`` (support
    function, so each facet touches the obstacle): a superset, hence (17) stays sufficient --
    the small H-representation a governor with the inner LP (25) wants. Planar obstacles only
    in that case.
    """
    Ob = design.obstacles[sensor_index(design, i)]
    if n_directions is None:
        return Ob.halfspaces()
    if Ob.dim != 2:
        raise ValueError(f"n_directions needs a planar obstacle; this one has dim {Ob.dim}")
    if integer(n_directions, "n_directions") < 3:
        raise ValueError(f"n_directions must be >= 3 for a bounded polygon; got {n_directions}")
    ang = 2 * np.pi * np.arange(n_directions) / n_directions
    H = np.column_stack([np.cos(ang), np.sin(ang)])
    return H, Ob.support(H)
