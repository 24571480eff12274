"""Zonotope operations against brute force: vertex enumeration, convex hulls, sampled points."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from ftcbook.sets.zonotope import Zonotope

SEEDS = st.integers(0, 2**32 - 1)
FAST = settings(max_examples=40, deadline=None)


def random_zonotope(seed: int, n: int, m: int) -> Zonotope:
    rng = np.random.default_rng(seed)
    return Zonotope(rng.normal(size=n), rng.normal(size=(n, m)))


def brute_vertices(Z: Zonotope) -> np.ndarray:
    """All ``2^m`` points ``c + G xi``, ``xi in {-1, 1}^m`` (a superset of the vertices)."""
    xi = np.array(list(itertools.product([-1.0, 1.0], repeat=Z.n_generators)))
    return Z.center + xi @ Z.generators.T


def unique_rows(X: np.ndarray, decimals: int = 7) -> np.ndarray:
    return np.unique(np.round(X, decimals), axis=0)


@FAST
@given(SEEDS, st.integers(1, 4), st.integers(0, 7))
def test_support_is_max_over_vertices(seed, n, m):
    Z = random_zonotope(seed, n, m)
    D = np.random.default_rng(seed + 1).normal(size=(20, n))
    V = brute_vertices(Z)
    np.testing.assert_allclose(Z.support(D), (V @ D.T).max(axis=0), atol=1e-10)
    assert np.all((Z.sample(200, seed) @ D.T) <= Z.support(D) + 1e-10)
    assert isinstance(Z.support(D[0]), float)


@FAST
@given(SEEDS, st.integers(1, 4), st.integers(0, 6))
def test_interval_hull_and_reduce_parallel(seed, n, m):
    rng = np.random.default_rng(seed)
    Z = random_zonotope(seed, n, m)
    lo, hi = Z.interval_hull()
    eye = np.eye(n)
    np.testing.assert_allclose(hi, Z.support(eye), atol=1e-12)
    np.testing.assert_allclose(lo, -Z.support(-eye), atol=1e-12)
    # Duplicate some generators with random signed scalings, add zero ones: same set.
    G = Z.generators
    extra = G[:, rng.integers(0, m, size=3)] * rng.uniform(-2, 2, size=3) if m else G
    Z2 = Zonotope(Z.center, np.hstack([G, extra, np.zeros((n, 2))]))
    R = Z2.reduce_parallel()
    assert R.n_generators == Z.reduce_parallel().n_generators <= m
    D = rng.normal(size=(30, n))
    np.testing.assert_allclose(R.support(D), Z2.support(D), atol=1e-9)


@FAST
@given(SEEDS, st.integers(1, 4), st.integers(1, 5), st.integers(1, 3))
def test_linear_map_sum_product_power(seed, n, m, k):
    rng = np.random.default_rng(seed)
    Z1, Z2 = random_zonotope(seed, n, m), random_zonotope(seed + 7, n, m + 1)
    M = rng.normal(size=(3, n))
    d3, dn = rng.normal(size=(10, 3)), rng.normal(size=(10, n))
    np.testing.assert_allclose((M @ Z1).support(d3), Z1.support(d3 @ M), atol=1e-10)
    np.testing.assert_allclose(Z1.linear_map(M).center, M @ Z1.center)
    S = Z1 + Z2
    np.testing.assert_allclose(S.support(dn), Z1.support(dn) + Z2.support(dn), atol=1e-10)
    np.testing.assert_allclose(Z1.minkowski_sum(Z2).generators, S.generators)
    np.testing.assert_allclose((2.5 * Z1).support(dn), 2.5 * Z1.support(dn), atol=1e-10)
    np.testing.assert_allclose((-Z1).support(dn), Z1.support(-dn), atol=1e-10)
    v = rng.normal(size=n)
    np.testing.assert_allclose((Z1 + v).support(dn), Z1.support(dn) + dn @ v, atol=1e-10)
    P = Z1.cartesian_product(Z2)
    d2 = rng.normal(size=(10, 2 * n))
    np.testing.assert_allclose(P.support(d2), Z1.support(d2[:, :n]) + Z2.support(d2[:, n:]),
                               atol=1e-10)
    Pk = Z1.power(k)
    ref = Z1
    for _ in range(k - 1):
        ref = ref.cartesian_product(Z1)
    np.testing.assert_allclose(Pk.center, ref.center)
    np.testing.assert_allclose(Pk.generators, ref.generators)
    assert Pk.dim == k * n and Pk.n_generators == k * m


@FAST
@given(SEEDS, st.integers(2, 3), st.integers(3, 7))
def test_halfspaces_match_convex_hull(seed, n, m):
    Z = random_zonotope(seed, n, m)
    H, h = Z.halfspaces()
    np.testing.assert_allclose(np.linalg.norm(H, axis=1), 1.0)
    hull = ConvexHull(brute_vertices(Z))
    eq = hull.equations[:, :n] / np.linalg.norm(hull.equations[:, :n], axis=1, keepdims=True)
    off = -hull.equations[:, n] / np.linalg.norm(hull.equations[:, :n], axis=1)
    ours = unique_rows(np.column_stack([H, h]), 6)
    theirs = unique_rows(np.column_stack([eq, off]), 6)
    np.testing.assert_allclose(ours, theirs, atol=2e-6)
    # Exact count for generators in general position: 2 C(m, n-1) facets.
    assert H.shape[0] == 2 * len(list(itertools.combinations(range(m), n - 1)))


@FAST
@given(SEEDS, st.integers(0, 8))
def test_vertices_2d_are_the_hull_in_ccw_order(seed, m):
    Z = random_zonotope(seed, 2, m)
    V = Z.vertices_2d()
    if m == 0:
        np.testing.assert_allclose(V, Z.center[None])
        return
    if m == 1:
        assert V.shape == (2, 2)
        return
    hull = ConvexHull(brute_vertices(Z))
    np.testing.assert_allclose(unique_rows(V), unique_rows(hull.points[hull.vertices]), atol=1e-6)
    x, y = V[:, 0], V[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert area == pytest.approx(hull.volume, rel=1e-9)  # positive: counter-clockwise
    assert V.shape[0] == 2 * m


@FAST
@given(SEEDS, st.integers(1, 3), st.integers(1, 6))
def test_contains_inside_and_beyond_support(seed, n, m):
    rng = np.random.default_rng(seed)
    Z = random_zonotope(seed, n, m)
    if not Z.is_full_dimensional():
        return
    inside = Z.sample(50, rng)
    D = rng.normal(size=(20, n))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    # The maximiser of each direction, pushed outwards by 1e-3.
    arg = Z.center + np.sign(D @ Z.generators) @ Z.generators.T
    outside = arg + 1e-3 * D
    for method in ("halfspaces", "lp"):
        assert np.all(Z.contains(inside, method=method))
        assert np.all(Z.contains(arg, tol=1e-8, method=method))
        assert not np.any(Z.contains(outside, method=method))
    assert Z.contains(Z.center) is True


def test_degenerate_zonotope_uses_lp():
    Z = Zonotope([1.0, 0.0], [[1.0, 2.0], [1.0, 2.0]])  # the segment from (-2,-3) to (4,3)
    assert not Z.is_full_dimensional()
    assert np.all(Z.contains([[1.0, 0.0], [4.0, 3.0], [-2.0, -3.0]]))
    assert not np.any(Z.contains([[1.0, 0.1], [4.1, 3.1]]))
    with pytest.raises(ValueError, match="full-dimensional"):
        Z.halfspaces()
    with pytest.raises(ValueError, match="full-dimensional"):
        Z.contains([0.0, 0.0], method="halfspaces")
    np.testing.assert_allclose(Z.vertices_2d(), [[-2.0, -3.0], [4.0, 3.0]])
    assert Z.reduce_parallel().n_generators == 1


def test_box_constructors_and_drake():
    Z = Zonotope.box([-1.0, 0.0, 2.0], [1.0, 4.0, 2.0])
    np.testing.assert_allclose(Z.center, [0.0, 2.0, 2.0])
    assert Z.n_generators == 2  # the flat side has no generator
    B = Zonotope.from_box([0.5, 0.1], center=[1.0, -1.0])
    lo, hi = B.interval_hull()
    np.testing.assert_allclose(lo, [0.5, -1.1])
    np.testing.assert_allclose(hi, [1.5, -0.9])
    Z2 = random_zonotope(3, 2, 5)
    poly = Z2.to_drake()
    pts = np.vstack([Z2.sample(30, 0), Z2.center + 10 * np.random.default_rng(1).normal(
        size=(30, 2))])
    ours = Z2.contains(pts)
    theirs = np.array([poly.PointInSet(p, 1e-9) for p in pts])
    np.testing.assert_array_equal(ours, theirs)


def test_facet_limit_and_bad_inputs():
    Z = random_zonotope(0, 5, 40)
    with pytest.raises(ValueError, match="max_subsets"):
        Z.halfspaces(max_subsets=1000)
    with pytest.raises(ValueError, match="center"):
        Zonotope([], np.zeros((0, 1)))
    with pytest.raises(ValueError, match="generators"):
        Zonotope([0.0, 0.0], [])
    with pytest.raises(ValueError, match="generators"):
        Zonotope([0.0, 0.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="generators"):
        Zonotope([0.0, 0.0], np.ones((3, 2)))
    with pytest.raises(ValueError, match="finite"):
        Zonotope([0.0, np.nan], np.eye(2))
    with pytest.raises(ValueError, match="lower <= upper"):
        Zonotope.box([1.0], [0.0])
    with pytest.raises(ValueError, match="half_widths"):
        Zonotope.from_box([])
    Z2 = random_zonotope(0, 2, 3)
    with pytest.raises(ValueError, match="shape"):
        Z2.linear_map(np.ones((2, 3)))
    with pytest.raises(ValueError, match="directions"):
        Z2.support(np.ones(3))
    with pytest.raises(ValueError, match="dimensions differ"):
        Z2 + random_zonotope(0, 3, 3)
    with pytest.raises(ValueError, match="points"):
        Z2.contains(np.ones((4, 3)))
    with pytest.raises(ValueError, match="method"):
        Z2.contains(np.ones(2), method="qhull")
    with pytest.raises(ValueError, match="integer k >= 1"):
        Z2.power(0)
    with pytest.raises(ValueError, match="planar"):
        random_zonotope(0, 3, 3).vertices_2d()
    with pytest.raises(ValueError, match="ambiguous"):
        Z2 - Z2


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 60), st.integers(1, 4))
def test_group_rows_is_numpys_unique(seed, rows, cols):
    # Few distinct values, so that equal rows (and -0.0 against 0.0) are common.
    from ftcbook.sets.directions import group_rows

    X = np.random.default_rng(seed).integers(-2, 3, size=(rows, cols)) * 0.5
    X[X == 0] *= -1.0
    first, label = group_rows(X)
    _, first_np, label_np = np.unique(X, axis=0, return_index=True, return_inverse=True)
    np.testing.assert_array_equal(first, first_np)
    if label is None:       # no two rows equal: each its own group, the label its rank
        label = np.argsort(first)
    np.testing.assert_array_equal(label, label_np.ravel())


def test_generators_must_be_a_matrix_and_are_read_only():
    """Generators of more than two dimensions are refused even when the first matches the
    centre; the stored centre and generators cannot be written, also when given as arrays the
    caller keeps (they are copies)."""
    with pytest.raises(ValueError, match="generators must be a 2-D array"):
        Zonotope(np.zeros(2), np.ones((2, 2, 1)))
    with pytest.raises(ValueError, match="generators must be a 2-D array"):
        Zonotope(np.zeros(2), np.ones(2))
    G = np.eye(2)
    Z = Zonotope([1.0, 2.0], G)
    assert not Z.generators.flags.writeable and not Z.center.flags.writeable
    G[0, 0] = 5.0
    np.testing.assert_array_equal(Z.generators, np.eye(2))
    with pytest.raises(ValueError, match="read-only"):
        Z.generators[0, 0] = 3.0
