"""RPI outer approximations: invariance margin, accuracy, simulated trajectories, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftcbook.fdi import example as ge
from ftcbook.sets.invariance import homothetic_rpi, mrpi_outer, spectral_radius, verify_rpi
from ftcbook.sets.zonotope import Zonotope

SEEDS = st.integers(0, 2**32 - 1)
FAST = settings(max_examples=25, deadline=None)


def random_system(seed: int, n: int, p: int | None = None, rho_max: float = 0.9):
    """A random Schur-stable ``A`` (spectral radius in [0.2, rho_max]) and a random ``W``."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    A *= rng.uniform(0.2, rho_max) / spectral_radius(A)
    p = n if p is None else p
    W = Zonotope(0.1 * rng.normal(size=p), rng.normal(size=(p, p + int(rng.integers(0, 3)))))
    return A, W, rng


def f_inf_support(A, W, D, B=None, tol=1e-13):
    """Support of the minimal RPI set by summing ``h_{A^i W}`` until the terms are below ``tol``.

    Returns the support of ``F_S`` (a subset of ``F_inf``) and a bound on the rest.
    """
    Wx = W if B is None else W.linear_map(B)
    n = A.shape[0]
    offset = np.linalg.solve(np.eye(n) - A, Wx.center)
    G = Wx.generators
    h = D @ offset
    P = G
    while True:
        term = np.abs(D @ P).sum(axis=1)
        h = h + term
        P = A @ P
        if term.max() < tol * (1 - spectral_radius(A)):
            return h, np.abs(D).sum(axis=1) * tol * 10


def simulate(A, W, B, x0, steps, rng):
    """Trajectories from the rows of ``x0`` with disturbances at the vertices of the cube
    (odd steps) and uniformly inside it (even steps); all states visited."""
    Wx = W if B is None else W.linear_map(B)
    x = np.array(x0, dtype=float)
    out = []
    for t in range(steps):
        xi = rng.uniform(-1, 1, size=(x.shape[0], Wx.n_generators))
        if t % 2:
            xi = np.sign(xi)
        x = x @ A.T + Wx.center + xi @ Wx.generators.T
        out.append(x)
    return np.vstack(out)


@FAST
@given(SEEDS, st.sampled_from([2, 3]), st.sampled_from([1e-1, 1e-2, 1e-3]))
def test_mrpi_outer_is_invariant_and_eps_accurate(seed, n, eps):
    A, W, _ = random_system(seed, n)
    res = mrpi_outer(A, W, eps)
    assert res.method == "rkkm2005"
    assert 0 <= res.alpha < 1 and res.s >= 1 and 0 < res.eps <= eps * (1 + 1e-12)
    assert verify_rpi(A, W, res.Omega) >= -1e-9
    # F_inf subset Omega subset F_inf (+) B_inf(eps): compare supports in random directions.
    D = np.random.default_rng(seed).normal(size=(64, n))
    h_inf, rest = f_inf_support(A, W, D)
    h = res.Omega.support(D)
    assert np.all(h >= h_inf - 1e-9)
    assert np.all(h <= h_inf + rest + res.eps * np.abs(D).sum(axis=1) + 1e-9)


@FAST
@given(SEEDS, st.sampled_from([2, 3]))
def test_thin_disturbance_through_B(seed, n):
    """``w = B d`` with ``B`` of rank 1: the tail construction ``F_s (+) A^s X``."""
    A, W, rng = random_system(seed, n, p=1)
    B = rng.normal(size=(n, 1))
    res = mrpi_outer(A, W, 1e-2, B=B)
    assert res.method == "rkkm2005+tail" and res.eps <= 1e-2
    assert verify_rpi(A, W, res.Omega, B=B) >= -1e-9
    D = rng.normal(size=(64, n))
    h_inf, rest = f_inf_support(A, W, D, B=B)
    h = res.Omega.support(D)
    assert np.all(h >= h_inf - 1e-9)
    assert np.all(h <= h_inf + rest + res.eps * np.abs(D).sum(axis=1) + 1e-9)


@settings(max_examples=15, deadline=None)
@given(SEEDS, st.sampled_from([2, 3]), st.booleans())
def test_simulated_trajectories_stay_inside(seed, n, thin):
    """From 0 when ``0 in W`` (then every reachable state is in ``F_inf``); from points of
    ``Omega`` otherwise (``F_inf`` need not contain 0, so trajectories from 0 only converge)."""
    A, W, rng = random_system(seed, n, p=1 if thin else None, rho_max=0.95)
    B = rng.normal(size=(n, 1)) if thin else None
    W0 = Zonotope(np.zeros(W.dim), W.generators)
    for Wk in (W0, W):
        res = mrpi_outer(A, Wk, 1e-3, B=B)
        x0 = np.zeros((40, n)) if Wk is W0 else res.Omega.sample(40, rng)
        X = simulate(A, Wk, B, x0, steps=300, rng=rng)
        assert np.all(res.Omega.contains(X, tol=1e-9))


@FAST
@given(SEEDS, st.sampled_from([2, 3]))
def test_decreasing_eps_nests_up_to_the_smaller_eps(seed, n):
    """``Omega(eps2) subset F_inf (+) B(eps2) subset Omega(eps1) (+) B(eps2)`` for eps2 < eps1.

    Strict nesting ``Omega(eps2) subset Omega(eps1)`` is *not* guaranteed by Algorithm 1 (with
    ``s2`` not a multiple of ``s1`` it fails for about 2% of random systems, by less than eps2).
    """
    A, W, _ = random_system(seed, n)
    D = np.random.default_rng(seed).normal(size=(64, n))
    prev = None
    for eps in (1e-1, 1e-2, 1e-3):
        res = mrpi_outer(A, W, eps)
        h = res.Omega.support(D)
        if prev is not None:
            assert np.all(h <= prev + res.eps * np.abs(D).sum(axis=1) + 1e-12)
        prev = h


def test_paper_estimation_error_sets_are_nested_and_invariant():
    """The three ``S~^i`` of the example (Sec. 4): ``x~+ = (A - L C) x~ + [-L, E] (eta, w)``."""
    box = Zonotope.from_box([ge.ETA_BOUND, ge.W_BOUND])
    D = np.random.default_rng(0).normal(size=(64, 2))
    for L in ge.PRINTED_OBSERVER_GAINS:
        for C in ge.C:
            A = ge.A - L @ C
            B = np.hstack([-L, ge.E])
            sets = [mrpi_outer(A, box, eps, B=B) for eps in (1e-2, 1e-3, 1e-4)]
            for r in sets:
                assert verify_rpi(A, box, r.Omega, B=B) >= -1e-9
            h = [r.Omega.support(D) for r in sets]
            assert np.all(h[1] <= h[0] + 1e-12) and np.all(h[2] <= h[1] + 1e-12)


def test_homothetic_copy_of_an_rpi_set():
    A, W, _ = random_system(5, 2)
    res = mrpi_outer(A, W, 1e-3)
    gamma, Omega = homothetic_rpi(A, W, res.Omega)
    assert gamma <= 1 + 1e-9
    assert verify_rpi(A, W, Omega) >= -1e-9
    gamma2, Omega2 = homothetic_rpi(A, W, 3.0 * res.Omega)
    assert gamma2 == pytest.approx(gamma / 3)
    rot = 0.9 * np.array([[0.0, -1.0], [1.0, 0.0]]) @ np.array([[1.0, 3.0], [0.0, 1.0]]) * 0.3
    assert spectral_radius(rot) < 1
    with pytest.raises(ValueError, match="not contractive"):
        homothetic_rpi(rot, W, Zonotope.from_box([1.0, 1.0]))


def test_point_disturbance():
    A = np.array([[0.5, 0.1], [0.0, 0.2]])
    W = Zonotope([1.0, 1.0], np.zeros((2, 0)))
    res = mrpi_outer(A, W, 1e-3)
    assert res.method == "point" and res.Omega.n_generators == 0
    np.testing.assert_allclose(A @ res.Omega.center + 1.0, res.Omega.center)


def test_bad_input_is_refused():
    W = Zonotope.from_box([1.0, 1.0])
    A = np.array([[0.5, 0.0], [0.0, 0.5]])
    with pytest.raises(ValueError, match="spectral radius 1.01"):
        mrpi_outer(np.diag([1.01, 0.5]), W, 1e-2)
    with pytest.raises(ValueError, match="spectral radius 1 "):
        mrpi_outer(np.array([[1.0, 0.1], [0.0, 1.0]]), W, 1e-2)
    with pytest.raises(ValueError, match="eps"):
        mrpi_outer(A, W, 0.0)
    with pytest.raises(ValueError, match="eps"):
        mrpi_outer(A, W, -1e-3)
    with pytest.raises(ValueError, match="square"):
        mrpi_outer(np.ones((2, 3)), W, 1e-2)
    with pytest.raises(ValueError, match="dimension 2; expected 3"):
        mrpi_outer(np.eye(3) * 0.5, W, 1e-2)
    with pytest.raises(ValueError, match=r"B must have shape \(2, 2\)"):
        mrpi_outer(A, W, 1e-2, B=np.ones((3, 2)))
    with pytest.raises(ValueError, match="Zonotope"):
        mrpi_outer(A, np.eye(2), 1e-2)
    with pytest.raises(ValueError, match="generators"):
        mrpi_outer(A, Zonotope([0.0, 0.0], []), 1e-2)
    with pytest.raises(ValueError, match="full-dimensional"):
        verify_rpi(A, W, Zonotope([0.0, 0.0], [[1.0], [1.0]]))
    with pytest.raises(ValueError, match="dimension 2"):
        verify_rpi(A, W, Zonotope.from_box([1.0, 1.0, 1.0]))


def brute_force_search(A, W, eps):
    """Algorithm 1 of RKKM05 scanned one ``s`` at a time, from scratch: ``A^s G`` by repeated
    products, ``alpha_o(s)`` on the enumerated facets of ``W``, ``M(s)`` summed term by term."""
    G = W.generators
    H, h = Zonotope(np.zeros(A.shape[0]), G).halfspaces()
    P, row = G.copy(), np.zeros(A.shape[0])
    for s in range(1, 100_000):
        row += np.abs(P).sum(axis=1)  # now sum_{i < s} |A^i G| row sums
        P = A @ P  # A^s G
        alpha = float(np.max(np.abs(H @ P).sum(axis=1) / h))
        M = float(row.max())
        if alpha < 1 and alpha * M <= eps * (1 - alpha):
            return s, alpha, alpha / (1 - alpha) * M
    raise AssertionError("no s found")


@FAST
@given(SEEDS, st.sampled_from([2, 3]), st.sampled_from([1e-2, 1e-4]), st.booleans(),
       st.sampled_from(["numpy", "compiled"]))
def test_batched_search_agrees_with_a_one_by_one_scan(seed, n, eps, fixed_batches, route):
    # Spectral radii up to 0.97 make s cross the batches, where the running sums M(s) are carried
    # from one batch to the next: always so with the first batch fixed at 64 blocks, and
    # wherever the predicted first batch falls short.
    from ftcbook.sets import invariance

    A, W, _ = random_system(seed, n, rho_max=0.97)
    W0 = Zonotope(np.zeros(n), W.reduce_parallel().generators)
    predict = invariance._first_batch
    try:
        if fixed_batches:
            invariance._first_batch = lambda rho, shrink: 64
        res = mrpi_outer(A, W0, eps, outward=False, route=route)
    finally:
        invariance._first_batch = predict
    s, alpha, certified = brute_force_search(A, W0, eps)
    assert res.s == s
    assert res.alpha == pytest.approx(alpha, rel=1e-9, abs=1e-15)
    assert res.eps == pytest.approx(certified, rel=1e-9, abs=1e-15)


def test_first_batch_covers_the_predicted_s():
    from ftcbook.sets.invariance import _first_batch

    # rho^s* = shrink at s* = log(1e-3) / log(0.95) = 134.7; 1.25 s* = 168.3 -> 256 blocks
    assert _first_batch(0.95, 1e-3) == 256
    assert _first_batch(0.5, 0.1) == 64            # 1.25 * 3.3 blocks: the floor of 64
    assert _first_batch(0.95, 1.5) == 64 and _first_batch(0.0, 1e-3) == 64   # no prediction


@pytest.mark.parametrize("route", ["numpy", "compiled"])
def test_search_crosses_batches_on_a_slow_mode(route):
    # A slow real mode (0.98) needs s well beyond the first batch of 64 blocks (the compiled
    # search: beyond its first buffer, which then doubles).
    A = np.array([[0.98, 0.1], [0.0, 0.5]])
    W = Zonotope.from_box([1.0, 0.5])
    res = mrpi_outer(A, W, 1e-3, outward=False, route=route)
    s, alpha, certified = brute_force_search(A, W, 1e-3)
    assert res.s == s and res.s > 128
    assert res.alpha == pytest.approx(alpha, rel=1e-12)
    assert res.eps == pytest.approx(certified, rel=1e-12)
    with pytest.raises(ValueError, match=r"no s <= 100 satisfies"):
        mrpi_outer(A, W, 1e-3, max_s=100, route=route)


@FAST
@given(SEEDS, st.sampled_from([2, 3, 4]))
def test_parallelotope_facets_in_closed_form(seed, n):
    # H = G^{-1}, h = 1 describes the same parallelotope as the enumerated facets: equal
    # gauge functions max_a a.x / h(a) at random points.
    from ftcbook.sets.invariance import _facets

    rng = np.random.default_rng(seed)
    G = rng.normal(size=(n, n))
    H, h = _facets(G)
    He, he = Zonotope(np.zeros(n), G).halfspaces()
    X = rng.normal(size=(50, n))
    np.testing.assert_array_equal(h, np.ones(n))
    np.testing.assert_allclose(np.abs(X @ H.T).max(axis=1), (X @ He.T / he).max(axis=1),
                               rtol=1e-9)
    singular = G.copy()
    singular[:, -1] = singular[:, 0]
    assert _facets(singular) is None and _facets(G[:, :-1]) is None


@pytest.mark.parametrize("generators, want", [
    ([[1.0, 0.0, 1.0, 2.0], [0.0, 1.0, 1.0, 2.0]], 3),           # (1, 1) and (2, 2) merge: C(3, 1)
    ([[1.0, 0.0, 1.0, 1.0, 0.0], [0.0, 1.0, 1.0, -1.0, 0.0]], 4),  # zero generator dropped: C(4, 1)
    ([[1.0, 0.0, 0.0, 1.0, 2.0], [0.0, 1.0, 0.0, 3.0, -1.0], [0.0, 0.0, 1.0, 2.0, 5.0]], 10),
])
def test_facet_subsets_counts_the_reduced_generator_subsets(generators, want):
    """C(m, d-1) for the m non-parallel generators of a d-dimensional zonotope; a generic
    zonotope has twice as many facets (checked against the H-representation)."""
    from ftcbook.sets.invariance import facet_subsets

    Z = Zonotope(np.zeros(len(generators)), np.array(generators, dtype=float))
    assert facet_subsets(Z) == want
    H, _ = Z.halfspaces()
    assert H.shape[0] == 2 * want
