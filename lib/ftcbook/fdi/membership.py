"""Exact, vectorised point-in-zonotope tests: the FDI decision ``r^i_k in R^{i,H}`` (Sec. 3).

Residuals of the example live in the plane, where a sorted table of polygon edges answers the
test for many points at once; elsewhere the zonotope's halfspaces are tested.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, nonnegative
from ftcbook.sets.zonotope import Zonotope

MEMBERSHIP_TOL = 1e-9
"""A residual counts as inside a set when no facet is exceeded by more than this."""


@dataclass(frozen=True)
class Membership:
    """Exact point-in-zonotope test for a full-dimensional zonotope, vectorised.

    In the plane (residuals of the example live in ``R^{p tau} = R^2``) the polygon's vertices
    are sorted by angle about the centre and each point is tested only against the edge of its
    angular sector (one ``searchsorted``), which is exact for convex polygons and needs no loop
    over facets. Elsewhere all halfspaces are tested.
    """

    zonotope: Zonotope
    H: NDArray[np.float64]
    h: NDArray[np.float64]
    _angles: NDArray[np.float64] | None = field(default=None, repr=False)
    _edge_H: NDArray[np.float64] | None = field(default=None, repr=False)
    _edge_h: NDArray[np.float64] | None = field(default=None, repr=False)

    @classmethod
    def of(cls, Z: Zonotope) -> Membership:
        """Precompute the H-representation (and, in 2-D, the angular edge table) of ``Z``."""
        H, h = Z.halfspaces()
        if Z.dim != 2:
            return cls(Z, H, h)
        V = Z.vertices_2d()
        c = Z.center
        gap = np.linalg.norm(np.roll(V, -1, axis=0) - V, axis=1)
        V = V[gap > 1e-12 * max(1.0, float(np.abs(V).max()))]
        ang = np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0])
        order = np.argsort(ang)
        V, ang = V[order], ang[order]
        nxt = np.roll(V, -1, axis=0)
        edge = nxt - V
        normal = np.column_stack([edge[:, 1], -edge[:, 0]])
        normal /= np.linalg.norm(normal, axis=1)[:, None]
        off = np.einsum("ij,ij->i", normal, V)
        flip = normal @ c > off  # make the normals point outward
        normal[flip] *= -1
        off[flip] *= -1
        return cls(Z, H, h, ang, normal, off)

    def margin(self, points: ArrayLike) -> NDArray[np.float64]:
        """``max_j (H_j r - h_j)`` over all facets, shape (B,): ``<= 0`` inside; for unit
        normals a positive value is a lower bound on the Euclidean distance to the set."""
        P = finite_array(points, "points", nonempty=False)
        if P.ndim == 0 or P.shape[-1] != self.zonotope.dim:
            raise ValueError(f"points must have last axis {self.zonotope.dim}; got {P.shape}")
        P = P.reshape(-1, self.zonotope.dim)
        return np.max(P @ self.H.T - self.h, axis=1)

    def contains(self, points: ArrayLike, tol: float = MEMBERSHIP_TOL) -> NDArray[np.bool_]:
        """Whether each point (last axis of ``points``) lies in the set up to ``tol``."""
        P = finite_array(points, "points", nonempty=False)
        nonnegative(tol, "tol")
        shape = P.shape[:-1]
        if P.ndim == 0 or P.shape[-1] != self.zonotope.dim:
            raise ValueError(f"points must have last axis {self.zonotope.dim}; got {P.shape}")
        P = P.reshape(-1, self.zonotope.dim)
        if self._angles is None:
            return (self.margin(P) <= tol).reshape(shape)
        d = P - self.zonotope.center
        a = np.arctan2(d[:, 1], d[:, 0])
        k = (np.searchsorted(self._angles, a, side="right") - 1) % self._angles.shape[0]
        val = np.einsum("ij,ij->i", self._edge_H[k], P) - self._edge_h[k]
        return (val <= tol).reshape(shape)
