"""Exact Schur-Cohn and Routh tests against Arb enclosures and numpy, at margins of 1e-13."""

import numpy as np
import pytest
from flint import fmpq
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import block_diag

import ftcbook.rigor.stability as stability
from ftcbook.rigor import (
    Verdict,
    hurwitz_by_enclosure,
    prove_hurwitz,
    prove_schur_stable,
    schur_by_enclosure,
)
from ftcbook.rigor.stability import charpoly, routh, schur_cohn

SEEDS = st.integers(0, 2**32 - 1)
FAST = settings(max_examples=25, deadline=None)


def rotation(r, theta):
    return r * np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def with_radius(n, rho, seed=0):
    """``Q D Q^T`` with ``D`` block diagonal: one rotation of modulus ``rho``, the rest inside
    ``|z| <= 0.7``; ``Q`` random orthogonal (normal matrix: rounding moves eigenvalues ~1e-16)."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    D = block_diag(rotation(rho, 0.7), *[rotation(0.3 + 0.1 * k, 0.4 * k)
                                         for k in range(n // 2 - 1)])
    return Q @ D @ Q.T


@pytest.mark.parametrize("n", [2, 4, 12])
def test_radius_one_minus_1e13_proved_one_plus_1e13_refuted(n):
    inside, outside = with_radius(n, 1 - 1e-13), with_radius(n, 1 + 1e-13)
    v, w = prove_schur_stable(inside), prove_schur_stable(outside)
    assert v.proved and w.refuted
    for u, A in ((v, inside), (w, outside)):
        rho = np.abs(np.linalg.eigvals(A)).max()  # float agrees at this margin
        assert (rho < 1) == u.proved
        lo, hi = u.bounds  # Arb enclosure of 1 - rho, cross-checked
        assert lo <= hi and hi - lo < 1e-14
        assert lo - 1e-15 <= 1 - rho <= hi + 1e-15
        assert u.witness["enclosure"].status == u.status
    assert 0 < float(v.margin) <= v.bounds[0] and v.bounds[0] > 9e-14


@pytest.mark.parametrize("n", [2, 4, 12])
def test_abscissa_minus_1e13_proved_plus_1e13_refuted(n):
    rng = np.random.default_rng(n)
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    for a, ok in ((-1e-13, True), (1e-13, False)):
        A = Q @ np.diag(np.r_[a, -np.linspace(1, 2, n - 1)]) @ Q.T
        v = prove_hurwitz(A)
        assert v.proved == ok
        lo, hi = v.bounds
        assert lo - 1e-15 <= -a <= hi + 1e-15
        assert v.witness["enclosure"].status == v.status


def test_eigenvalues_on_the_boundary():
    """Eigenvalues exactly at +-i: exact tests refute (zero Routh pivot; |k| = 1), the Arb
    route cannot decide at any precision and says so."""
    J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    h, s = prove_hurwitz(J), prove_schur_stable(J)
    assert h.refuted and s.refuted
    assert h.witness["routh"][-1] == 0 and abs(s.witness["reflection"][-1]) == 1
    e = schur_by_enclosure(J, max_prec=256)
    assert e.status == "undecided" and e.precision_bits == 256 and e.needed_bits is None
    assert e.bounds[0] <= 0 <= e.bounds[1]


def test_zero_routh_pivot_with_stable_root():
    """``(s + 1)(s^2 + 2) = s^3 + s^2 + 2 s + 2``: first column 1, 1, 0: refuted exactly."""
    C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-2.0, -2.0, -1.0]])  # companion
    assert charpoly(C) == [2, 2, 1, 1]
    ok, column = routh(charpoly(C))
    assert not ok and column == [1, 1, 0]
    assert prove_hurwitz(C).refuted
    ok, column = routh([6, 11, 6, 1])  # (s+1)(s+2)(s+3)
    assert ok and column == [1, 6, 10, 6]


def test_schur_cohn_by_hand():
    """``z^2 - z/2`` (roots 0, 1/2): ``k = 0`` then ``z - 1/2``: ``k = -1/2``."""
    assert schur_cohn([0, fmpq(-1, 2), 1]) == (True, [0, fmpq(-1, 2)])
    assert schur_cohn([1, 0, 1])[0] is False  # z^2 + 1
    assert schur_cohn([-2, 1])[0] is False  # z - 2


def test_defective_matrix():
    """A Jordan block at 1/2: Arb cannot isolate the double eigenvalue, the exact test proves
    ``rho < 1`` with a margin just under 1/2."""
    A = np.array([[0.5, 1.0], [0.0, 0.5]])
    v = prove_schur_stable(A, max_prec=128)
    assert v.proved and v.witness["enclosure"].status == "undecided"
    assert 0.49 < float(v.margin) < 0.5 and v.bounds[1] == np.inf


@FAST
@given(SEEDS, st.integers(1, 8))
def test_random_matrices_match_numpy(seed, n):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n)) * rng.uniform(0.1, 0.6)
    rho = np.abs(np.linalg.eigvals(A)).max()
    abscissa = np.linalg.eigvals(A).real.max()
    s, h = prove_schur_stable(A), prove_hurwitz(A)
    if abs(rho - 1) > 1e-9:
        assert s.proved == (rho < 1)
    if abs(abscissa) > 1e-9:
        assert h.proved == (abscissa < 0)
    assert s.bounds[0] - 1e-12 <= 1 - rho <= s.bounds[1] + 1e-12
    assert h.bounds[0] - 1e-12 <= -abscissa <= h.bounds[1] + 1e-12
    assert s.witness["enclosure"].status in (s.status, "undecided")


def test_enclosure_routes_alone():
    A = with_radius(4, 1 - 1e-13)
    v = schur_by_enclosure(A)
    assert v.proved and v.precision_bits == 53
    w = schur_by_enclosure(A, prec=16, max_prec=16)  # 16 bits cannot see 1e-13
    assert w.status == "undecided" and w.precision_bits == 16
    assert 40 < w.needed_bits < 64  # ~ 16 + log2(width at 16 bits / 1e-13)
    assert schur_by_enclosure(A, prec=w.needed_bits, max_prec=w.needed_bits).proved
    assert hurwitz_by_enclosure(-np.eye(3)).proved


def test_routes_that_disagree_raise(monkeypatch):
    fake = Verdict("refuted", "fake", note="test")
    monkeypatch.setattr(stability, "schur_by_enclosure", lambda A, max_prec: fake)
    with pytest.raises(RuntimeError, match="disagree"):
        prove_schur_stable(0.5 * np.eye(2))


def test_stability_bad_input():
    with pytest.raises(ValueError, match="A must be finite"):
        prove_schur_stable([[np.nan]])
    with pytest.raises(ValueError, match="A must be a square"):
        prove_hurwitz(np.ones((2, 3)))
    with pytest.raises(ValueError, match="A must have shape"):
        schur_by_enclosure([1.0, 2.0])
    with pytest.raises(ValueError, match="max_prec must be an integer"):
        schur_by_enclosure(np.eye(2), prec=64, max_prec=32)
