"""Zonotopes: the exact set representation for sums of linearly mapped boxes.

A zonotope is ``Z = {c + G xi : ||xi||_inf <= 1}`` with centre ``c`` (n,) and generator matrix
``G`` (n, m). Every set of the governor paper (Stoican et al. 2018) is built from boxes by linear
maps, Cartesian products and Minkowski sums: the noise and disturbance boxes ``V^i``, ``W``, their
``tau``-fold products ``P^{[tau]}`` (Sec. 2.2), the RPI sets ``S~^i`` (Sec. 2.3) and the residual
sets ``R^{i,H}`` of Corollary 5. Zonotopes are closed under all three operations, exactly and
cheaply: a linear map multiplies ``G``, a Minkowski sum concatenates generators, a Cartesian product
stacks them block-diagonally. The support function has a closed form,
``h_Z(a) = a.c + sum_j |a.g_j|``, which is all that inclusion tests between such sets need.

Drake's ``pydrake.geometry.optimization`` has no zonotope, no affine image of an ``HPolyhedron``,
no support function and only a *lazy* ``MinkowskiSum`` (a convex set whose membership is an
optimisation problem, with no H- or V-representation); :meth:`Zonotope.to_drake` hands the exact
H-representation (facet enumeration, :meth:`Zonotope.halfspaces`) to Drake for the operations it
does have (``HPolyhedron.PointInSet``, ``Intersection``, ``ChebyshevCenter``, use in
``MathematicalProgram`` constraints).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from itertools import combinations, islice
from math import comb
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog

from ftcbook.book.checks import as_batch, integer, positive
from ftcbook.sets.directions import PARALLEL_TOL, direction_keys, group_rows, unit_signed_columns

if TYPE_CHECKING:  # pragma: no cover
    from pydrake.geometry.optimization import HPolyhedron

MAX_FACET_SUBSETS = 2_000_000
"""Largest number of ``(n-1)``-subsets of generators that :meth:`Zonotope.halfspaces` enumerates
(a ``d``-dimensional zonotope with ``m`` non-parallel generators has at most ``2 C(m, d-1)``
facets; beyond this limit, reduce the order or use :meth:`Zonotope.contains` with ``method='lp'``).
"""
_CHUNK = 50_000


def _finite(a: NDArray, name: str) -> None:
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite; it holds NaN or infinity")


def _matrix(M: ArrayLike, cols: int, name: str) -> NDArray[np.float64]:
    M = np.asarray(M, dtype=float)
    if M.ndim != 2 or M.shape[1] != cols or M.shape[0] == 0:
        raise ValueError(f"{name} must be a 2-D array of shape (p, {cols}) with p >= 1; "
                         f"got shape {M.shape}")
    _finite(M, name)
    return M


def _normals(sub: NDArray) -> NDArray:
    """Unit normals of the hyperplanes spanned by ``sub[k]`` (shape (K, n, n-1)), dropping
    linearly dependent subsets: the generalised cross product (signed ``(n-1)``-minors)."""
    K, n, _ = sub.shape
    rows = np.arange(n)
    N = np.empty((K, n))
    for i in range(n):
        minor = sub[:, rows != i, :]
        N[:, i] = (-1) ** i * (np.linalg.det(minor) if n > 2 else minor[:, 0, 0])
    scale = np.prod(np.linalg.norm(sub, axis=1), axis=1)
    norm = np.linalg.norm(N, axis=1)
    ok = norm > 1e-10 * scale
    return N[ok] / norm[ok, None]


class Zonotope:
    """The zonotope ``{c + G xi : ||xi||_inf <= 1}``.

    Parameters
    ----------
    center : array_like, shape (n,)
        Centre ``c``, ``n >= 1``.
    generators : array_like, shape (n, m)
        Generator matrix ``G``, one generator per column. ``m = 0`` (shape ``(n, 0)``) is the point
        ``{c}``; a 1-D or empty list is refused because its shape is ambiguous.

    Notes
    -----
    Instances are immutable (the arrays are read-only). ``M @ Z`` is :meth:`linear_map`,
    ``Z1 + Z2`` the Minkowski sum, ``Z + v`` a translation, ``s * Z`` a scaling about the origin.
    """

    __array_ufunc__ = None  # let ``ndarray @ Zonotope`` fall through to ``__rmatmul__``

    def __init__(self, center: ArrayLike, generators: ArrayLike) -> None:
        c = np.array(center, dtype=float)
        if c.ndim != 1 or c.shape[0] == 0:
            raise ValueError(f"center must be a non-empty 1-D array of shape (n,); "
                             f"got shape {c.shape}")
        G = np.array(generators, dtype=float)
        if G.ndim != 2 or G.shape[0] != c.shape[0]:
            raise ValueError(f"generators must be a 2-D array of shape ({c.shape[0]}, m), one "
                             f"generator per column (use shape ({c.shape[0]}, 0) for a point); "
                             f"got shape {G.shape}")
        _finite(c, "center")
        _finite(G, "generators")
        c.flags.writeable = False
        G.flags.writeable = False
        self._c = c
        self._G = G

    @classmethod
    def _trusted(cls, c: NDArray[np.float64], G: NDArray[np.float64]) -> Zonotope:
        """A zonotope from arrays the library computed from a validated one (finite, shapes
        right, float64, owned): no copy and no check, the fast path of :meth:`reduce_parallel`
        and :func:`ftcbook.sets.invariance.mrpi_outer`."""
        Z = cls.__new__(cls)
        c.flags.writeable = False
        G.flags.writeable = False
        Z._c, Z._G = c, G
        return Z

    # ------------------------------------------------------------------ constructors
    @classmethod
    def box(cls, lower: ArrayLike, upper: ArrayLike) -> Zonotope:
        """The axis-aligned box ``[lower, upper]`` (zero-width sides give no generator)."""
        lo = np.atleast_1d(np.asarray(lower, dtype=float))
        hi = np.atleast_1d(np.asarray(upper, dtype=float))
        if lo.ndim != 1 or lo.shape != hi.shape or lo.shape[0] == 0:
            raise ValueError(f"lower and upper must be non-empty 1-D arrays of equal shape; "
                             f"got {lo.shape} and {hi.shape}")
        _finite(lo, "lower")
        _finite(hi, "upper")
        if np.any(hi < lo):
            raise ValueError(f"box needs lower <= upper; violated at indices "
                             f"{np.flatnonzero(hi < lo).tolist()}")
        half = (hi - lo) / 2
        keep = half > 0
        return cls((lo + hi) / 2, np.diag(half)[:, keep])

    @classmethod
    def from_box(cls, half_widths: ArrayLike, center: ArrayLike | None = None) -> Zonotope:
        """The box ``center + [-half_widths, half_widths]`` (centre 0 by default)."""
        r = np.atleast_1d(np.asarray(half_widths, dtype=float))
        if r.ndim != 1 or r.shape[0] == 0:
            raise ValueError(f"half_widths must be a non-empty 1-D array; got shape {r.shape}")
        _finite(r, "half_widths")
        if np.any(r < 0):
            raise ValueError("half_widths must be >= 0")
        c = np.zeros_like(r) if center is None else np.atleast_1d(np.asarray(center, float))
        if c.shape != r.shape:
            raise ValueError(f"center must have shape {r.shape}; got {c.shape}")
        return cls.box(c - r, c + r)

    # ------------------------------------------------------------------ attributes
    @property
    def center(self) -> NDArray[np.float64]:
        """Centre ``c``, shape (n,) (read-only)."""
        return self._c

    @property
    def generators(self) -> NDArray[np.float64]:
        """Generator matrix ``G``, shape (n, m) (read-only)."""
        return self._G

    @property
    def dim(self) -> int:
        """Ambient dimension ``n``."""
        return self._c.shape[0]

    @property
    def n_generators(self) -> int:
        """Number of generators ``m``."""
        return self._G.shape[1]

    def rank(self, tol: float | None = None) -> int:
        """Dimension of the affine hull (rank of ``G``)."""
        if tol is not None:
            positive(tol, "tol")
        if self.n_generators == 0:
            return 0
        return int(np.linalg.matrix_rank(self._G, tol=tol))

    def is_full_dimensional(self) -> bool:
        """Whether the zonotope has a non-empty interior (``rank G = n``)."""
        return self.rank() == self.dim

    def __repr__(self) -> str:
        return f"Zonotope(dim={self.dim}, n_generators={self.n_generators})"

    # ------------------------------------------------------------------ set operations
    def linear_map(self, M: ArrayLike) -> Zonotope:
        """Image ``M Z = {M x : x in Z}`` for ``M`` of shape (p, n): centre ``Mc``, generators
        ``MG``."""
        M = _matrix(M, self.dim, "M")
        return Zonotope(M @ self._c, M @ self._G)

    def __rmatmul__(self, M: ArrayLike) -> Zonotope:
        return self.linear_map(M)

    def scale(self, factor: float) -> Zonotope:
        """Homothety about the origin, ``factor * Z``."""
        f = float(factor)
        if not np.isfinite(f):
            raise ValueError(f"factor must be finite; got {factor}")
        return Zonotope(f * self._c, f * self._G)

    def __mul__(self, factor: float) -> Zonotope:
        if isinstance(factor, (int, float, np.integer, np.floating)):
            return self.scale(float(factor))
        return NotImplemented

    __rmul__ = __mul__

    def __neg__(self) -> Zonotope:
        return Zonotope(-self._c, self._G)

    def translate(self, v: ArrayLike) -> Zonotope:
        """``Z + {v}``."""
        v = np.asarray(v, dtype=float)
        if v.shape != (self.dim,):
            raise ValueError(f"translation must have shape ({self.dim},); got {v.shape}")
        _finite(v, "translation")
        return Zonotope(self._c + v, self._G)

    def minkowski_sum(self, other: Zonotope) -> Zonotope:
        """``Z (+) other``: centres add, generators concatenate (exact)."""
        if not isinstance(other, Zonotope):
            raise ValueError(f"minkowski_sum needs a Zonotope; got {type(other).__name__}")
        if other.dim != self.dim:
            raise ValueError(f"dimensions differ: {self.dim} and {other.dim}")
        return Zonotope(self._c + other._c, np.hstack([self._G, other._G]))

    def __add__(self, other: Zonotope | ArrayLike) -> Zonotope:
        if isinstance(other, Zonotope):
            return self.minkowski_sum(other)
        return self.translate(other)

    __radd__ = __add__

    def __sub__(self, v: ArrayLike) -> Zonotope:
        if isinstance(v, Zonotope):
            raise ValueError("Z1 - Z2 is ambiguous (Pontryagin difference is not a zonotope); "
                             "write Z1 + (-Z2) for the Minkowski sum with the reflection")
        return self.translate(-np.asarray(v, dtype=float))

    def cartesian_product(self, other: Zonotope) -> Zonotope:
        """``Z x other`` in ``R^{n + n'}``: generators stacked block-diagonally."""
        if not isinstance(other, Zonotope):
            raise ValueError(f"cartesian_product needs a Zonotope; got {type(other).__name__}")
        G = np.zeros((self.dim + other.dim, self.n_generators + other.n_generators))
        G[: self.dim, : self.n_generators] = self._G
        G[self.dim:, self.n_generators:] = other._G
        return Zonotope(np.concatenate([self._c, other._c]), G)

    def power(self, k: int) -> Zonotope:
        """The ``k``-fold Cartesian product ``Z^{[k]} = Z x ... x Z`` (notation of Sec. 2.2)."""
        if isinstance(k, bool) or int(k) != k or k < 1:
            raise ValueError(f"power needs an integer k >= 1; got {k}")
        k = int(k)
        return Zonotope(np.tile(self._c, k), np.kron(np.eye(k), self._G))

    # ------------------------------------------------------------------ queries
    def support(self, directions: ArrayLike) -> float | NDArray[np.float64]:
        """Support function ``h_Z(a) = a.c + ||G^T a||_1``.

        Parameters
        ----------
        directions : array_like, shape (n,) or (B, n)
            One direction or a batch, one per row (need not be unit vectors).

        Returns
        -------
        float or ndarray, shape (B,)
        """
        D2, single = as_batch(directions, self.dim, "directions")
        h = D2 @ self._c + np.abs(D2 @ self._G).sum(axis=1)
        return float(h[0]) if single else h

    def interval_hull(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Smallest enclosing box, returned as ``(lower, upper)``."""
        r = np.abs(self._G).sum(axis=1)
        return self._c - r, self._c + r

    def sample(self, k: int, rng: np.random.Generator | int | None = None) -> NDArray[np.float64]:
        """``k`` points ``c + G xi`` with ``xi`` uniform in the cube (inside, not uniform in Z)."""
        rng = np.random.default_rng(rng)
        xi = rng.uniform(-1.0, 1.0, size=(integer(k, "k", 0), self.n_generators))
        return self._c + xi @ self._G.T

    def reduce_parallel(self, tol: float = PARALLEL_TOL) -> Zonotope:
        """The same set with parallel generators merged and zero generators removed.

        Generators ``g_j = s_j |g_j| u`` along a common unit direction ``u`` sum to one generator
        ``(sum_j |g_j|) u``, which is exact. Directions are compared after normalising and fixing
        the sign (the first component with ``|u_i| > 1e-6`` positive) and rounding to ``tol``;
        generators shorter than ``tol`` times the longest are dropped. Directions that agree only
        to ``~tol`` (e.g. ``A^i g`` for large ``i``, all aligned with the dominant eigenvector)
        are merged too, which moves the boundary by at most ``~tol`` times their length.
        """
        tol = float(tol)
        if not (math.isfinite(tol) and tol > 0):
            raise ValueError(f"tol must be > 0 and finite; got {tol}")
        G = self._G
        if G.shape[1] == 0:
            return self
        norms = np.sqrt(np.einsum("ij,ij->j", G, G))
        top = norms.max()
        keep = norms > tol * top if top > 0 else np.zeros_like(norms, bool)
        if not keep.all():
            G, norms = G[:, keep], norms[keep]
        if G.shape[1] == 0:
            return Zonotope(self._c, np.zeros((self.dim, 0)))
        U = unit_signed_columns(G, norms)
        first_of, label = group_rows(direction_keys(U, tol))
        if label is None:       # nothing to merge: groups of one, in sorted order
            return Zonotope._trusted(self._c, U[:, first_of] * norms[first_of])
        length = np.bincount(label, weights=norms)
        # Representative direction: the first member of each group (exact when truly parallel).
        return Zonotope._trusted(self._c, U[:, first_of] * length)

    def vertices_2d(self) -> NDArray[np.float64]:
        """Vertices of a planar zonotope in counter-clockwise order, shape (k, 2).

        ``k = 2 m'`` with ``m'`` the number of non-parallel generators (a segment gives 2
        vertices, a point 1); the polygon is not closed (repeat the first row to draw it).
        """
        if self.dim != 2:
            raise ValueError(f"vertices_2d needs a planar zonotope; this one has dim {self.dim}")
        Z = self.reduce_parallel()
        G = Z.generators
        if G.shape[1] == 0:
            return Z.center[None, :].copy()
        # Orient every generator into the upper half-plane, sort by angle in [0, pi).
        flip = (G[1] < 0) | ((G[1] == 0) & (G[0] < 0))
        G = np.where(flip, -G, G)
        G = G[:, np.argsort(np.arctan2(G[1], G[0]))]
        if G.shape[1] == 1:
            return np.stack([Z.center - G[:, 0], Z.center + G[:, 0]])
        start = Z.center + G.sum(axis=1)  # the rightmost-top extreme point
        steps = np.hstack([-2 * G, 2 * G]).T
        return start + np.vstack([np.zeros(2), np.cumsum(steps[:-1], axis=0)])

    def halfspaces(self, max_subsets: int = MAX_FACET_SUBSETS) -> tuple[NDArray, NDArray]:
        """Exact H-representation ``{x : H x <= h}`` by facet enumeration.

        Each facet normal of a full-dimensional ``d``-dimensional zonotope is orthogonal to
        ``d-1`` linearly independent generators; conversely every such ``(d-1)``-subset spans a
        hyperplane whose normal ``a`` gives the facet pair ``+-a . x <= h_Z(+-a)``. The normals are
        the generalised cross products (signed ``(d-1)``-minors) of all subsets, computed in one
        batch; parallel generators are merged first (:meth:`reduce_parallel`) and duplicate
        normals (coplanar subsets) removed.

        Parameters
        ----------
        max_subsets : int
            Refuse to enumerate more than this many ``(d-1)``-subsets.

        Returns
        -------
        H : ndarray, shape (F, n)
            Unit outward normals.
        h : ndarray, shape (F,)
            Offsets, ``h = h_Z(H)``.

        Raises
        ------
        ValueError
            If the zonotope is not full-dimensional, or the enumeration exceeds ``max_subsets``.
        """
        Z = self.reduce_parallel()
        N = np.vstack(list(Z.facet_normal_chunks(max_subsets)))
        first = np.argmax(np.abs(N) > 1e-6, axis=1)
        N = N * np.sign(N[np.arange(N.shape[0]), first])[:, None]
        uniq, _ = group_rows(np.round(N, 10))
        N = N[np.sort(uniq)]
        H = np.vstack([N, -N])
        return H, Z.support(H)

    def facet_normal_chunks(self, max_subsets: int = MAX_FACET_SUBSETS,
                            chunk: int = _CHUNK) -> Iterator[NDArray[np.float64]]:
        """Unit facet normals (one of each pair ``+-a``), in chunks of at most ``chunk`` subsets.

        The streaming form of :meth:`halfspaces` for tests that need one pass over the facets
        (e.g. :func:`ftcbook.sets.invariance.verify_rpi`) without holding them all: normals may
        repeat across chunks, and parallel generators are *not* merged here (call
        :meth:`reduce_parallel` first). Raises ``ValueError`` as :meth:`halfspaces` does.
        """
        integer(max_subsets, "max_subsets", 1)
        n, m = self.dim, self.n_generators
        rank = self.rank()
        if rank < n:
            raise ValueError(f"halfspaces needs a full-dimensional zonotope; this one has rank "
                             f"{rank} in R^{n} (no bounded H-representation with an interior)")
        if n == 1:
            yield np.ones((1, 1))
            return
        count = comb(m, n - 1)
        if count > max_subsets:
            raise ValueError(f"facet enumeration needs C({m}, {n - 1}) = {count} generator "
                             f"subsets, more than max_subsets={max_subsets}; reduce the order "
                             f"or use contains(..., method='lp')")
        G = self._G
        combos = combinations(range(m), n - 1)
        for start in range(0, count, chunk):
            k = min(chunk, count - start)
            idx = np.fromiter((i for sub in islice(combos, k) for i in sub), dtype=np.intp,
                              count=k * (n - 1)).reshape(k, n - 1)
            yield _normals(G[:, idx].transpose(1, 0, 2))

    def contains(self, points: ArrayLike, tol: float = 1e-9,
                 method: str = "auto") -> bool | NDArray[np.bool_]:
        """Whether points lie in the zonotope (up to ``tol``).

        Parameters
        ----------
        points : array_like, shape (n,) or (B, n)
        tol : float
            With ``method='halfspaces'``, a point passes when its signed distance to every facet
            plane is ``<= tol``; with ``'lp'``, when ``min ||c + G xi - p||_1 <= tol`` over the
            unit cube (one HiGHS LP per point).
        method : {'auto', 'halfspaces', 'lp'}
            ``'auto'`` uses the H-representation when the zonotope is full-dimensional and its
            enumeration is within :data:`MAX_FACET_SUBSETS`, otherwise LPs.

        Returns
        -------
        bool or ndarray of bool, shape (B,)
        """
        P2, single = as_batch(points, self.dim, "points")
        if not (np.isfinite(tol) and tol >= 0):
            raise ValueError(f"tol must be >= 0 and finite; got {tol}")
        if method not in ("auto", "halfspaces", "lp"):
            raise ValueError(f"method must be 'auto', 'halfspaces' or 'lp'; got {method!r}")
        if method == "auto":
            Z = self.reduce_parallel()
            method = ("halfspaces" if Z.rank() == self.dim
                      and comb(Z.n_generators, self.dim - 1) <= MAX_FACET_SUBSETS else "lp")
        if method == "halfspaces":
            H, h = self.halfspaces()
            step = max(1, 4_000_000 // H.shape[0])  # bound the (points x facets) block
            inside = np.concatenate([np.all(P2[i:i + step] @ H.T - h <= tol, axis=1)
                                     for i in range(0, P2.shape[0], step)])
        else:
            inside = self._contains_lp(P2, tol)
        return bool(inside[0]) if single else inside

    def _contains_lp(self, P: NDArray, tol: float) -> NDArray[np.bool_]:
        n, m = self.dim, self.n_generators
        # variables (xi, s+, s-): min 1.(s+ + s-) s.t. G xi - s+ + s- = p - c, |xi| <= 1, s >= 0.
        cost = np.concatenate([np.zeros(m), np.ones(2 * n)])
        A_eq = np.hstack([self._G, -np.eye(n), np.eye(n)])
        bounds = [(-1.0, 1.0)] * m + [(0.0, None)] * (2 * n)
        out = np.empty(P.shape[0], dtype=bool)
        for k, p in enumerate(P):
            res = linprog(cost, A_eq=A_eq, b_eq=p - self._c, bounds=bounds, method="highs")
            if res.status != 0:
                raise ValueError(f"membership LP failed for point {k} (HiGHS status "
                                 f"{res.status}: {res.message})")
            out[k] = res.fun <= tol
        return out

    def to_drake(self) -> HPolyhedron:
        """The same set as a ``pydrake.geometry.optimization.HPolyhedron`` (via
        :meth:`halfspaces`, so it must be full-dimensional)."""
        from pydrake.geometry.optimization import HPolyhedron

        H, h = self.halfspaces()
        return HPolyhedron(H, h)
