"""Remark 6 of the governor paper: how far the inter-sample points leave the slow segments.

With ``N = tau`` the residual window of a fast instant between two slow samples straddles two held
inputs, so the fast-rate reference output does not lie on the segment ``[xi_l, xi_{l+1}]``.
:func:`curvature_bound` bounds that distance a priori over the bounds (22b) (and an optional
input-rate bound ``du_bound``, without which the bound is too large to be useful for the
example); ``GovernorConfig.inflate`` enlarges the polygons by it (``h_j + delta |H_j|``, a
superset of ``O (+) delta B_2``). The certificate measures the actual distances with
:func:`point_segment_distance`.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, nonnegative, positive
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import FDIDesign
from ftcbook.governor.slow_model import SlowModel, mapped_point_matrices


def curvature_bound(design: FDIDesign, model: SlowModel, u_bound: float = ex.U_BOUND,
                    x_bound: float = ex.X_BOUND,
                    du_bound: float | None = None) -> NDArray[np.float64]:
    """A priori bound, per sensor, on the distance of the inter-sample points from the segment.

    For ``0 < j < N`` the fast output at ``lN + tau + j`` minus the point
    ``(1 - j/N) xi_l + (j/N) xi_{l+1}`` of the segment is linear in ``(x_l, u_l, u_{l+1} - u_l)``;
    its largest Euclidean norm over the box ``|x| <= x_bound``, ``|u| <= u_bound``,
    ``|u_{l+1} - u_l| <= du_bound`` (default ``2 u_bound``) is attained at a vertex. Zero for
    ``N = 1``. Remark 6 of the paper: enlarge the obstacles by it.
    """
    mapped_point_matrices(design, model.N)  # checks N >= tau
    n, m, N, tau = model.n, model.m, model.N, design.tau
    positive(u_bound, "u_bound")
    positive(x_bound, "x_bound")
    du = 2 * u_bound if du_bound is None else nonnegative(du_bound, "du_bound")
    out = np.zeros(design.n_sensors)
    if N == 1:
        return out
    # columns: unit x, unit u0, unit du  -> deviation
    basis = np.eye(n + 2 * m)
    cols = {i: [] for i in range(design.n_sensors)}
    for e in basis:
        x, u0, d = e[:n], e[n:n + m], e[n + m:]
        xs, us = [x], [u0] * N + [u0 + d] * N
        for s in range(2 * N):
            xs.append(model.A @ xs[-1] + model.B @ us[s])
        for i in range(design.n_sensors):
            T, P = design.theta[i], design.phi_B[i]
            xi0 = T @ xs[0] + P @ np.concatenate(us[:tau])
            xi1 = T @ xs[N] + P @ np.concatenate(us[N:N + tau])
            devs = [T @ xs[j] + P @ np.concatenate(us[j:j + tau])
                    - ((1 - j / N) * xi0 + (j / N) * xi1) for j in range(1, N)]
            cols[i].append(np.stack(devs))
    radii = np.concatenate([[x_bound] * n, [u_bound] * m, [du] * m])
    for i in range(design.n_sensors):
        G = np.stack(cols[i], axis=-1)  # (N-1, p tau, n + 2m)
        best = 0.0
        for signs in itertools.product((-1.0, 1.0), repeat=n + 2 * m):
            v = radii * np.asarray(signs)
            best = max(best, float(np.linalg.norm(G @ v, axis=1).max()))
        out[i] = best
    return out


def point_segment_distance(P: ArrayLike, a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Euclidean distance of the points ``P`` (k, d) from the segment ``[a, b]``."""
    a = finite_array(a, "a", (None,))
    P = np.atleast_2d(finite_array(P, "P"))
    if P.ndim != 2 or P.shape[1] != a.size:
        raise ValueError(f"P must have shape (k, {a.size}); got {P.shape}")
    d = finite_array(b, "b", a.shape) - a
    dd = float(d @ d)
    t = np.zeros(P.shape[0]) if dd == 0 else np.clip((P - a) @ d / dd, 0.0, 1.0)
    return np.linalg.norm(P - (a + t[:, None] * d), axis=1)
