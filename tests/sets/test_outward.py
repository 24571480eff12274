"""Outward rounding of Algorithm 1 (ftcbook.sets.outward): the float sets that mrpi_outer returns
are RPI as computed, proved in exact rationals (ftcbook.rigor), where the plain float sets of the
same construction can be refuted; and the price is a change of alpha and eps near rounding."""

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftcbook.rigor.invariance import prove_mrpi_eps, prove_rpi
from ftcbook.sets.invariance import mrpi_outer, spectral_radius, verify_rpi
from ftcbook.sets.outward import OutwardBounds, centre_residual, gamma
from ftcbook.sets.zonotope import Zonotope


@pytest.fixture(scope="module")
def book_systems():
    """The three estimation-error systems ``(A - L^i C^i, [-L^i, E], box)`` of the paper's
    design (chapter 1), as the rigorous checks take them."""
    from ftcbook.fdi.design import paper_design
    from ftcbook.rigor.book_checks import error_system

    design = paper_design(eps=1e-3)
    return [error_system(design, i) for i in range(3)]


@pytest.mark.parametrize("i", range(3))
def test_book_sets_are_rpi_as_computed_and_their_eps_holds(book_systems, i):
    A, B, W_BOOK = book_systems[i]
    plain = mrpi_outer(A, W_BOOK, 1e-3, B=B, outward=False)
    res = mrpi_outer(A, W_BOOK, 1e-3, B=B)
    assert res.outward and not plain.outward and res.s == plain.s
    rpi = prove_rpi(A, W_BOOK, res.Omega, B=B)
    assert rpi.proved and float(rpi.margin) > 1e-15      # a margin above rounding
    eps = prove_mrpi_eps(A, W_BOOK, res.s, res.eps, alpha=res.alpha, B=B)
    assert eps.proved and res.eps <= 1e-3
    # the price: alpha rises by less than 1e-11, eps by less than a relative 1e-8
    assert 0 < res.alpha - plain.alpha < 1e-11
    assert 0 < res.eps - plain.eps < 1e-8 * plain.eps


def test_a_plain_float_set_can_be_refuted_where_the_outward_one_is_proved(book_systems):
    # Sensor 1's plain set by the numpy search (blocks by doubling) has the float margin
    # -4.9e-17: rounding, refuted exactly. Both routes' outward sets are proved.
    A, B, W_BOOK = book_systems[0]
    plain = mrpi_outer(A, W_BOOK, 1e-2, B=B, outward=False, route="numpy")
    assert -1e-15 < verify_rpi(A, W_BOOK, plain.Omega, B=B) < 0
    assert prove_rpi(A, W_BOOK, plain.Omega, B=B).refuted
    for route in ("numpy", "compiled"):
        res = mrpi_outer(A, W_BOOK, 1e-2, B=B, route=route)
        assert prove_rpi(A, W_BOOK, res.Omega, B=B).proved


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans())
def test_random_planar_systems_are_rpi_as_computed(seed, centred):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((2, 2))
    A *= rng.uniform(0.3, 0.95) / spectral_radius(A)
    G = rng.standard_normal((2, 2))
    c = np.zeros(2) if centred else rng.standard_normal(2)
    W = Zonotope(c, G)
    res = mrpi_outer(A, W, 1e-3)
    assert res.outward
    assert prove_rpi(A, W, res.Omega).proved
    assert prove_mrpi_eps(A, W, res.s, res.eps, alpha=res.alpha).proved
    # the set is centred at the float fixed point of the centre
    np.testing.assert_allclose(res.Omega.center, np.linalg.solve(np.eye(2) - A, c),
                               rtol=0, atol=1e-12)


def test_outward_needs_a_parallelotope_and_leaves_others_as_algorithm_1():
    A = np.array([[0.6, 0.2], [-0.1, 0.7]])
    W = Zonotope(np.zeros(2), [[1.0, 0.0, 0.5], [0.0, 1.0, 0.5]])   # a hexagon
    res, plain = mrpi_outer(A, W, 1e-3), mrpi_outer(A, W, 1e-3, outward=False)
    assert not res.outward
    assert (res.s, res.alpha, res.eps) == (plain.s, plain.alpha, plain.eps)
    np.testing.assert_array_equal(res.Omega.generators, plain.Omega.generators)


def test_bounds_refuse_facets_that_do_not_invert_the_generators():
    G = np.array([[1.0, 0.0], [0.0, 2.0]])
    with pytest.raises(ValueError, match="D G close to I"):
        OutwardBounds(np.eye(2) * 0.5, G, np.eye(2))        # D = I, not G^{-1}
    b = OutwardBounds(np.eye(2) * 0.5, G, np.linalg.inv(G))
    assert 1 <= b.mu < 1 + 1e-14 and b.rW == pytest.approx(2.0, rel=1e-15)


def test_gamma_bounds_k_roundings_as_higham_lemma_3_1():
    # |prod (1 + d_i)^{+-1} - 1| <= gamma_k for |d_i| <= u = 2^-53, checked in exact rationals at
    # the extremes (1 + u)^k - 1 and 1 - (1 - u)^k; and gamma_k is within a few ulps of k u.
    u = Fraction(1, 2**53)
    for k in (1, 3, 40, 1000):
        g = Fraction(gamma(k))
        assert g >= (1 + u) ** k - 1 and g >= 1 - (1 - u) ** k
        assert abs(g - k * u / (1 - k * u)) <= 4 * u * g


def test_blocks_far_from_the_products_give_no_certificate():
    # Blocks that are not A B_{j-1} leave eps_P unbounded once den = 1 - mu (j + 1) sum ||R_k||
    # falls to 1/2: alpha' and e are infinite and no stopping test can pass. B_1 = 3/4 G, though
    # A G = G / 2, gives ||R_1|| = 1/2 (two columns of 1/4) and den just below 0.
    A, G = np.eye(2) * 0.5, np.eye(2)
    b = OutwardBounds(A, G, np.linalg.inv(G))
    new = np.stack([G, 0.75 * G, 0.375 * G], axis=1)
    alpha, M, e = b.adjust(new, 0, np.array([1.0, 0.75, 0.375]), np.array([0.0, 1.0, 1.75]))
    assert np.isinf(alpha[1:]).all() and np.isinf(e[1:]).all()
    exact = OutwardBounds(A, G, np.linalg.inv(G))
    alpha, M, e = exact.adjust(np.stack([G, G / 2, G / 4], axis=1), 0,
                               np.array([1.0, 0.5, 0.25]), np.array([0.0, 1.0, 1.5]))
    assert np.isfinite(alpha).all() and alpha[2] == pytest.approx(0.25, rel=1e-14)


def test_the_centre_residual_bounds_the_exact_one_and_is_none_only_for_a_centred_w():
    A = np.array([[0.9, 0.2], [-0.1, 0.7]])
    c = np.array([0.3, -1.1])
    offset = np.linalg.solve(np.eye(2) - A, c)
    res = centre_residual(A, offset, c)
    exact = [abs(sum((Fraction(int(i == j)) - Fraction(A[i, j])) * Fraction(offset[j])
                     for j in range(2)) - Fraction(c[i])) for i in range(2)]
    assert res is not None and all(Fraction(r) >= x for r, x in zip(res, exact, strict=True))
    assert (res > 0).all() and res.max() < 1e-14
    assert centre_residual(A, np.zeros(2), np.zeros(2)) is None
