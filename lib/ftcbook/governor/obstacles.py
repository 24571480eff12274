"""The FDI obstacles of (17) as polytopes ``{zeta : H zeta <= h}`` for the governor (Sec. 3.2).

``O^i = -V^{i,F,[tau]} (+) R^{i,H}`` is written in H-representation with ``h > 0``: the gauge form
of the LP (25) needs the origin strictly inside (:func:`require_origin_inside`). The governor uses
circumscribed 32-gons (:func:`ftcbook.fdi.separation.obstacle_halfspaces`); the certificate uses
the exact ~1400-facet representations. Remark 6 enlarges a polytope by ``delta``
(:meth:`Polytope.inflated`), and the polar form of the dual of (25) needs its vertices
(:func:`polytope_vertices`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, finite_matrix, finite_vector, nonnegative
from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.separation import obstacle_halfspaces


class ObstacleOriginError(ValueError):
    """An obstacle ``{H zeta <= h}`` does not contain the origin strictly (some ``h_j <= 0``)."""



@dataclass(frozen=True)
class Polytope:
    """An obstacle ``{zeta : H zeta <= h}`` with ``h > 0`` (origin strictly inside)."""

    H: NDArray[np.float64]
    h: NDArray[np.float64]

    def __post_init__(self) -> None:
        H = finite_matrix(self.H, None, "H")
        finite_vector(self.h, "h", H.shape[0])

    def gauge(self, points: ArrayLike) -> NDArray[np.float64]:
        """``max_j H_j zeta / h_j``: ``<= 1`` inside, ``> 1`` outside (shape of leading axes)."""
        P = finite_array(points, "points")
        return np.max(P @ (self.H / self.h[:, None]).T, axis=-1)

    def inflated(self, delta: float) -> Polytope:
        """``{H zeta <= h + delta |H_j|_2}``, a superset of ``O (+) delta B_2`` (Remark 6)."""
        nonnegative(delta, "delta")
        return Polytope(self.H, self.h + delta * np.linalg.norm(self.H, axis=1))


def require_origin_inside(H: ArrayLike, h: ArrayLike, name: str = "obstacle") -> Polytope:
    """Return ``Polytope(H, h)`` after checking ``h > 0`` (the gauge form of (25) needs it).

    Raises
    ------
    ObstacleOriginError
        If some ``h_j <= 0`` (the origin is not an interior point).
    ValueError
        On shape mismatches or non-finite entries.
    """
    H = np.atleast_2d(np.asarray(H, dtype=float))
    h = np.asarray(h, dtype=float).reshape(-1)
    if H.shape[0] != h.shape[0]:
        raise ValueError(f"{name}: H has {H.shape[0]} rows but h has {h.shape[0]} entries")
    if not (np.all(np.isfinite(H)) and np.all(np.isfinite(h))):
        raise ValueError(f"{name}: H and h must be finite")
    if np.any(h <= 0):
        raise ObstacleOriginError(f"{name}: min h = {h.min():.3g} <= 0, the origin is not "
                                  "strictly inside; translate the obstacle first")
    return Polytope(H, h)


def governor_obstacles(design: FDIDesign, n_directions: int | None = 32,
                       inflate: Sequence[float] | float = 0.0) -> tuple[Polytope, ...]:
    """The obstacles of (17) as :class:`Polytope`: circumscribed ``n_directions``-gons
    (``None``: the exact H-representations), optionally inflated per sensor (Remark 6)."""
    S = design.n_sensors
    delta = finite_array(inflate, "inflate")
    if np.any(delta < 0) or delta.size not in (1, S) or delta.ndim > 1:
        raise ValueError(f"inflate must be one number >= 0 or {S} of them; got {inflate!r}")
    delta = np.broadcast_to(delta, (S,))
    out = []
    for i in range(S):
        H, h = obstacle_halfspaces(design, i, n_directions)
        out.append(require_origin_inside(H, h, f"obstacle {i}").inflated(float(delta[i])))
    return tuple(out)


def polytope_vertices(P: Polytope) -> NDArray[np.float64]:
    """Vertices of the bounded polytope ``P`` (origin inside), by halfspace intersection.

    They give the polar ``{w : V w <= 1} = {H' mu : mu >= 0, h' mu = 1}``, the set of
    separating normals of the dual of (25).
    """
    from scipy.spatial import HalfspaceIntersection

    hs = HalfspaceIntersection(np.column_stack([P.H, -P.h]), np.zeros(P.H.shape[1]))
    V = hs.intersections
    keep = []
    for v in V:
        if not any(np.linalg.norm(v - k) < 1e-9 * max(1.0, np.linalg.norm(v)) for k in keep):
            keep.append(v)
    V = np.array(keep)
    if np.any(P.H @ V.T > P.h[:, None] + 1e-7 * np.abs(P.h)[:, None]):
        raise ValueError("vertex enumeration failed: a vertex violates the halfspaces")
    return V
