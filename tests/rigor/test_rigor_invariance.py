"""Exact invariance and mRPI accuracy: cross-checked against the float tests of
ftcbook.sets.invariance, and on sets built to fail (or hold) by 1e-13."""

import numpy as np
import pytest
from flint import fmpq, fmpq_mat
from hypothesis import given, settings
from hypothesis import strategies as st

from ftcbook.rigor.invariance import prove_mrpi_eps, prove_rpi
from ftcbook.rigor.rationals import fmpq_matrix
from ftcbook.sets.invariance import mrpi_outer, spectral_radius, verify_rpi
from ftcbook.sets.zonotope import Zonotope

SEEDS = st.integers(0, 2**32 - 1)
FAST = settings(max_examples=20, deadline=None)


def stable(rng, n, rho=(0.3, 0.9)):
    A = rng.normal(size=(n, n))
    return A * rng.uniform(*rho) / spectral_radius(A)


def mrpi_case(seed):
    """A random stable 2x2 system, a box W, and Algorithm 1's set for it."""
    rng = np.random.default_rng(seed)
    A = stable(rng, 2)
    W = Zonotope.from_box(rng.uniform(0.05, 1.0, 2), 0.1 * rng.normal(size=2))
    return A, W, mrpi_outer(A, W, 1e-3, outward=False)   # the plain float construction


def scaled(Z, gamma):
    """``c + gamma (Z - c)`` in floats."""
    return Zonotope(Z.center, gamma * Z.generators)


@FAST
@given(SEEDS)
def test_mrpi_set_exact_margin_matches_the_float_one(seed):
    A, W, res = mrpi_case(seed)
    v = prove_rpi(A, W, res.Omega)
    scale = np.abs(res.Omega.generators).sum()
    lo, hi = v.bounds
    assert hi - lo <= 1e-15 * scale  # the exact margin, enclosed to about one ulp
    assert abs(lo - verify_rpi(A, W, res.Omega)) <= 1e-14 * scale
    # Algorithm 1's set is tight: invariant only up to rounding and generator merging.
    assert abs(lo) <= 1e-10 * scale
    gamma = v.witness["inflation"]
    assert gamma is not None and abs(float(gamma) - 1) < 1e-9
    assert v.proved == (gamma <= 1)


@FAST
@given(SEEDS)
def test_set_grown_by_1e13_is_proved_and_shrunk_by_1e13_is_refuted(seed):
    """The tight RPI set ``c + gamma* (Omega - c)`` (exact ``gamma*`` from the witness) grown
    by 1e-13 must be proved; shrunk by 1e-13 it must be refuted, not proved."""
    A, W, res = mrpi_case(seed)
    gamma = float(prove_rpi(A, W, res.Omega).witness["inflation"])
    grown, shrunk = scaled(res.Omega, gamma * (1 + 1e-13)), scaled(res.Omega, gamma * (1 - 1e-13))
    up, down = prove_rpi(A, W, grown), prove_rpi(A, W, shrunk)
    assert up.proved and down.refuted
    assert up.bounds[0] > 0 > down.bounds[1]
    # the float test agrees on the value, to its own rounding
    scale = np.abs(res.Omega.generators).sum()
    for v, Z in ((up, grown), (down, shrunk)):
        assert abs(verify_rpi(A, W, Z) - v.bounds[0]) <= 1e-14 * scale


@FAST
@given(SEEDS, st.sampled_from([2, 3]))
def test_random_sets_agree_with_verify_rpi(seed, n):
    """Generic (not tight) candidates with ``B``: same sign and value as the float margin."""
    rng = np.random.default_rng(seed)
    A = stable(rng, n, (0.2, 0.95))
    W = Zonotope(0.1 * rng.normal(size=1), rng.uniform(0.1, 1, (1, 2)))
    B = rng.normal(size=(n, 1))
    Om = Zonotope(0.05 * rng.normal(size=n), rng.uniform(0.5, 3) * rng.normal(size=(n, 6)))
    v, f = prove_rpi(A, W, Om, B=B), verify_rpi(A, W, Om, B=B)
    scale = np.abs(Om.generators).sum()
    assert abs(v.bounds[0] - f) <= 1e-13 * scale
    if abs(f) > 1e-9 * scale:
        assert v.proved == (f > 0)
    # the witness is exact: h_Omega - h_{A Omega + BW} on the worst normal, from fmpq_mat alone
    a = fmpq_mat(1, n, [fmpq(x) for x in v.witness["normal"]])
    Aq, Bq = fmpq_matrix(A, "A"), fmpq_matrix(B, "B")
    G, c = fmpq_matrix(Om.generators, "G"), fmpq_matrix(Om.center[:, None], "c")
    GW, cW = fmpq_matrix(W.generators, "GW"), fmpq_matrix(W.center[:, None], "cW")

    def h(M):
        row = a * M
        return sum((abs(row[0, j]) for j in range(row.ncols())), fmpq(0))

    t = (a * (c - Aq * c - Bq * cW))[0, 0]
    assert v.witness["slack"] == h(G) - h(Aq * G) - h(Bq * GW) - abs(t)


def test_planar_set_with_parallel_generators():
    """Exactly parallel generators are merged exactly; the box of half-width 2 is RPI for
    ``x+ = x/2 + w``, ``|w|_inf <= 1``, with margin 0 (touching)."""
    A = 0.5 * np.eye(2)
    W = Zonotope.from_box([1.0, 1.0])
    Om = Zonotope([0.0, 0.0], [[1.0, 1.0, 0.0], [0.0, 0.0, 2.0]])  # [1,0] twice
    v = prove_rpi(A, W, Om)
    assert v.proved and v.bounds == (0.0, 0.0) and v.witness["slack"] == 0
    assert v.witness["facets"] == 2 and v.witness["inflation"] == 1
    tiny = Zonotope([0.0, 0.0], [[1.0, 1.0 - 2**-52, 0.0], [0.0, 0.0, 2.0]])
    w = prove_rpi(A, W, tiny)
    assert w.refuted and w.witness["slack"] == -fmpq(1, 2**53)  # (1 - 1/2) * 2^-52


def test_higher_dimension_limit_and_full_dimension():
    rng = np.random.default_rng(0)
    A = stable(rng, 3)
    W = Zonotope.from_box([0.1, 0.1, 0.1])
    big = Zonotope(np.zeros(3), rng.normal(size=(3, 300)))
    with pytest.raises(ValueError, match="max_subsets"):
        prove_rpi(A, W, big)
    flat = Zonotope(np.zeros(3), np.eye(3)[:, :2])
    with pytest.raises(ValueError, match="not full-dimensional"):
        prove_rpi(A, W, flat)


@FAST
@given(SEEDS)
def test_mrpi_eps_certificate(seed):
    """``eps`` is proved with the exact ``alpha*`` when given with 1e-12 to spare, refuted when
    1e-13 below the exact value; ``alpha*`` and ``eps*`` match the float ones to rounding."""
    A, W, res = mrpi_case(seed)
    v = prove_mrpi_eps(A, W, res.s, res.eps * (1 + 1e-12))
    assert v.proved and 0 < v.bounds[0] <= 2e-12 * res.eps
    a_star, e_star = v.witness["alpha_exact"], v.witness["eps_exact"]
    assert abs(float(a_star) / res.alpha - 1) < 1e-13
    assert abs(float(e_star) / res.eps - 1) < 1e-13
    # independent float check of max_j h_{F_s}(+-e_j) = e* (1 - a*) / a*
    G = W.generators
    M = sum(np.abs(np.linalg.matrix_power(A, i) @ G).sum(axis=1) for i in range(res.s)).max()
    assert abs(float(e_star * (1 - a_star) / a_star) / M - 1) < 1e-12
    assert prove_mrpi_eps(A, W, res.s, float(e_star) * (1 - 1e-13)).refuted
    assert prove_mrpi_eps(A, W, res.s, res.eps * 1.001, alpha=float(a_star) * (1 + 1e-13)).proved
    low = prove_mrpi_eps(A, W, res.s, res.eps * 1.001, alpha=float(a_star) * (1 - 1e-13))
    assert low.refuted and not low.witness["alpha_holds"]


def test_mrpi_eps_hand_example():
    """``A = I/2``, ``W`` the unit box, ``s = 2``: ``A^2 W = W/4`` so ``alpha* = 1/4``,
    ``max_j h_{F_2}(e_j) = 1 + 1/2``, ``eps* = (1/4)/(3/4) * 3/2 = 1/2``."""
    v = prove_mrpi_eps(0.5 * np.eye(2), Zonotope.from_box([1.0, 1.0]), 2, 0.5)
    assert v.proved and v.margin == 0
    assert v.witness["alpha_exact"] == fmpq(1, 4) and v.witness["eps_exact"] == fmpq(1, 2)
    assert prove_mrpi_eps(0.5 * np.eye(2), Zonotope.from_box([1.0, 1.0]), 2,
                          0.5 - 2**-54).refuted


def test_invariance_bad_input():
    A, W = 0.5 * np.eye(2), Zonotope.from_box([1.0, 1.0])
    Om = Zonotope.from_box([2.0, 2.0])
    with pytest.raises(ValueError, match="A must be finite"):
        prove_rpi([[np.nan, 0], [0, 0.5]], W, Om)
    with pytest.raises(ValueError, match="A must be a square"):
        prove_rpi(np.ones((2, 3)), W, Om)
    with pytest.raises(ValueError, match="W must be a Zonotope"):
        prove_rpi(A, "W", Om)
    with pytest.raises(ValueError, match="Omega must have dimension 2"):
        prove_rpi(A, W, Zonotope.from_box([1.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="B must have shape"):
        prove_rpi(A, W, Om, B=np.ones((3, 2)))
    with pytest.raises(ValueError, match="B must be finite"):
        prove_rpi(A, W, Om, B=[[np.inf, 0], [0, 1]])
    with pytest.raises(ValueError, match="s must be an integer >= 1"):
        prove_mrpi_eps(A, W, 0, 0.1)
    with pytest.raises(ValueError, match="eps must be a positive"):
        prove_mrpi_eps(A, W, 2, np.nan)
    with pytest.raises(ValueError, match="alpha must be a finite number in"):
        prove_mrpi_eps(A, W, 2, 0.1, alpha=1.0)
    with pytest.raises(ValueError, match="full-dimensional"):
        prove_mrpi_eps(A, Zonotope.from_box([1.0]), 2, 0.1, B=[[1.0], [0.0]])


def test_mrpi_eps_without_contraction_is_refuted():
    """``A = diag(3/2, 1/2)``, ``W`` the unit box, ``s = 1``: ``A W`` is the box of half-widths
    ``3/2, 1/2``, so ``alpha* = 3/2 >= 1``: no contraction, (i) fails and no ``eps`` is
    certified (nor is one with ``alpha* = 1``, ``A = I``)."""
    W = Zonotope.from_box([1.0, 1.0])
    v = prove_mrpi_eps(np.diag([1.5, 0.5]), W, 1, 10.0)
    assert v.refuted and v.witness["alpha_exact"] == fmpq(3, 2)
    assert not v.witness["alpha_holds"] and v.witness["eps_exact"] is None
    assert v.margin is None and "alpha >= 1" in v.note
    one = prove_mrpi_eps(np.eye(2), W, 1, 10.0)
    assert one.refuted and one.witness["alpha_exact"] == 1 and "alpha >= 1" in one.note
