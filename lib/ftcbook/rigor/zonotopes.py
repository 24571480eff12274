"""Zonotopes in exact dyadic arithmetic: exact facet normals and exact support functions.

For ``Z = {c + G xi : ||xi||_inf <= 1}`` the support function ``h_Z(a) = a.c + sum_j |a.g_j|``
needs only products, sums and ``|.|``, all exact on rationals; with integer normals ``a`` and
dyadic generators (:class:`~ftcbook.rigor.rationals.Dyadic`) it is integer arithmetic.

The facet normals of a full-dimensional ``Z`` in ``R^n`` are, up to sign and scale, the
generalised cross products of ``n - 1`` linearly independent generators (the signed
``(n-1)``-minors); in the plane the normal of ``g = (g1, g2)`` is ``(-g2, g1)``. Exact integer
normals make the facet list exact: parallel generators are merged exactly (same primitive
direction, lengths added, which leaves every support value unchanged), duplicate normals are found
by comparing primitive integer vectors, and no tolerance is involved anywhere. Testing a
*superset* of the facet normals is harmless: an inclusion ``X subset Z`` holds iff
``h_X(a) <= h_Z(a)`` on every facet normal of ``Z``, and fails whenever it fails on any direction.

In the plane, :func:`abs_sums` uses the angular order of the generators: with ``u`` the
direction orthogonal to ``a`` (``a.h = det(u, h)``), the sign of ``a.h`` is the side of ``u`` on
which ``h`` lies, so ``sum_h |a.h| = det(u, S_after - S_before)`` from prefix sums of the sorted
generators: ``O((k + m) log m)`` integer operations for ``k`` normals instead of ``k m``.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass
from functools import cmp_to_key
from itertools import combinations
from math import comb

import numpy as np
from flint import fmpz_mat
from numpy.typing import NDArray

from ftcbook.rigor.rationals import Dyadic, dyadic, primitive
from ftcbook.sets.zonotope import Zonotope

MAX_EXACT_SUBSETS = 20_000
"""Largest number of ``(n-1)``-subsets of (merged) generators whose exact minors
:func:`facet_normals` computes in ``R^n``, ``n >= 3`` (the plane needs none). The exact supports
on the resulting normals dominate the cost: about ``3 k m`` big-integer products for ``k``
normals and ``m`` generators, ~1.5 s for the 4950 subsets of 100 generators in ``R^3``."""


@dataclass(frozen=True, eq=False)
class ExactZonotope:
    """A zonotope with exact dyadic centre ``(n,)`` and generators ``(n, m)``."""

    center: Dyadic
    generators: Dyadic

    @classmethod
    def of(cls, Z: Zonotope, name: str) -> ExactZonotope:
        """The exact data of a :class:`~ftcbook.sets.zonotope.Zonotope` (``ValueError`` naming
        ``name`` if ``Z`` is not one)."""
        if not isinstance(Z, Zonotope):
            raise ValueError(f"{name} must be a Zonotope; got {type(Z).__name__}")
        return cls(dyadic(Z.center, f"{name}.center"),
                   dyadic(Z.generators, f"{name}.generators", nonempty=False))

    @property
    def dim(self) -> int:
        """Ambient dimension ``n``."""
        return self.center.shape[0]

    def linear_map(self, M: Dyadic) -> ExactZonotope:
        """``M Z`` (exact)."""
        return ExactZonotope(M @ self.center, M @ self.generators)

    def merged(self) -> ExactZonotope:
        """The same set with exactly parallel generators merged and zero generators dropped."""
        return ExactZonotope(self.center, merge_parallel(self.generators))

    def support_parts(self, normals: NDArray[np.object_]) -> tuple[Dyadic, Dyadic]:
        """``(a.c, sum_j |a.g_j|)`` for each row ``a`` of the integer ``normals`` (exact), so
        that ``h_Z(+-a) = sum_j |a.g_j| +- a.c``."""
        return dots(normals, self.center), abs_sums(normals, self.generators)


def dots(N: NDArray[np.object_], v: Dyadic) -> Dyadic:
    """``a.v`` for each row ``a`` of the integer array ``N`` (exact)."""
    return Dyadic.make(np.asarray(N @ v.ints, dtype=object).reshape(N.shape[0]), v.exp)


def merge_parallel(G: Dyadic) -> Dyadic:
    """Generators with the same primitive direction merged into one (exact), zeros dropped.

    ``g_j = k_j u`` with ``u`` primitive gives ``sum_j |k_j| u``: the same zonotope."""
    lengths: dict[tuple[int, ...], int] = {}
    for col in G.ints.T.tolist():
        u = primitive(col)
        if u is None:
            continue
        i = next(i for i, x in enumerate(u) if x)
        lengths[u] = lengths.get(u, 0) + abs(int(col[i]) // u[i])
    n = G.shape[0]
    out = np.empty((n, len(lengths)), dtype=object)
    for j, (u, k) in enumerate(lengths.items()):
        out[:, j] = [k * x for x in u]
    return Dyadic.make(out, G.exp)


def _rank(G: Dyadic) -> int:
    if G.shape[1] == 0:
        return 0
    return fmpz_mat(G.ints.tolist()).rank()


def facet_normals(G: Dyadic, max_subsets: int = MAX_EXACT_SUBSETS) -> NDArray[np.object_]:
    """Exact integer normals, one of each pair ``+-a``, containing all facet normals of the
    zonotope with generators ``G`` (shape ``(n, m)``; centre irrelevant), as an object array
    ``(k, n)`` of primitive integer vectors.

    Raises
    ------
    ValueError
        If the zonotope is not full-dimensional, or ``n >= 3`` and the ``C(m', n-1)`` subsets of
        its ``m'`` merged generators exceed ``max_subsets``.
    """
    n = G.shape[0]
    U = merge_parallel(G).ints
    rank = _rank(Dyadic(U, 0))
    if rank < n:
        raise ValueError(f"the zonotope is not full-dimensional (rank {rank} in R^{n}): it has "
                         f"no facets to test")
    if n == 1:
        return np.array([[1]], dtype=object)
    if n == 2:
        return np.array([primitive((-int(b), int(a))) for a, b in U.T.tolist()], dtype=object)
    m = U.shape[1]
    count = comb(m, n - 1)
    if count > max_subsets:
        raise ValueError(f"exact facet enumeration needs C({m}, {n - 1}) = {count} generator "
                         f"subsets in R^{n}, more than max_subsets={max_subsets}; reduce the "
                         f"generators or raise max_subsets (about 10 us per subset)")
    cols = [[int(x) for x in c] for c in U.T.tolist()]
    found: set[tuple[int, ...]] = set()
    for sub in combinations(range(m), n - 1):
        p = primitive(_cross([cols[j] for j in sub]))
        if p is not None:
            found.add(p)
    return np.array(sorted(found), dtype=object).reshape(-1, n)


def _cross(vs: list[list[int]]) -> list[int]:
    """Generalised cross product of ``n - 1`` integer vectors of ``R^n``: the signed
    ``(n-1)``-minors, orthogonal to every ``v`` (zero iff they are linearly dependent)."""
    n = len(vs[0])
    if n == 3:
        (a, b, c), (d, e, f) = vs
        return [b * f - c * e, c * d - a * f, a * e - b * d]
    S = [[v[i] for v in vs] for i in range(n)]
    return [(-1) ** i * int(fmpz_mat(S[:i] + S[i + 1:]).det()) for i in range(n)]


def _upper(x: int, y: int) -> tuple[int, int]:
    """``(x, y)`` or ``(-x, -y)``, whichever has angle in ``[0, pi)``."""
    return (x, y) if (y > 0 or (y == 0 and x > 0)) else (-x, -y)


def _by_angle(u: tuple[int, int], v: tuple[int, int]) -> int:
    d = u[0] * v[1] - u[1] * v[0]
    return -1 if d > 0 else (1 if d < 0 else 0)


def _planar_abs_sums(N: NDArray[np.object_], G: NDArray[np.object_]) -> list[int]:
    """``sum_j |a.g_j|`` for each row ``a`` of ``N``, by the angular order (module docstring)."""
    gens = sorted((_upper(int(x), int(y)) for x, y in G.T.tolist() if x or y),
                  key=cmp_to_key(_by_angle))
    px, py = [0], [0]
    for x, y in gens:
        px.append(px[-1] + x)
        py.append(py[-1] + y)
    tx, ty = px[-1], py[-1]
    out = []
    for a0, a1 in N.tolist():
        u = _upper(int(a1), -int(a0))  # a.h = det(u, h)
        # number of generators with det(u, h) <= 0 (sorted: negatives, zeros, positives)
        lo = bisect_right(gens, 0, key=lambda h, u=u: 1 if u[0] * h[1] - u[1] * h[0] > 0 else 0)
        sx, sy = tx - 2 * px[lo], ty - 2 * py[lo]
        out.append(u[0] * sy - u[1] * sx)
    return out


def abs_sums(N: NDArray[np.object_], G: Dyadic) -> Dyadic:
    """``sum_j |a.g_j|`` for each row ``a`` of the integer array ``N`` (``(k, n)``), exact."""
    k, n = N.shape
    if G.shape[1] == 0:
        return Dyadic(np.zeros(k, dtype=object), 0)
    if n == 2:
        vals = np.empty(k, dtype=object)
        vals[:] = _planar_abs_sums(N, G.ints)
    else:
        vals = np.asarray(np.abs(N @ G.ints).sum(axis=1), dtype=object)
    return Dyadic.make(vals, G.exp)
