"""Exact LDL^T definiteness: eigenvalues of +-1e-14, margins, witnesses, float cross-checks."""

import numpy as np
import pytest
from flint import fmpq, fmpq_mat
from hypothesis import given, settings
from hypothesis import strategies as st

from ftcbook.rigor import prove_negative_definite, prove_positive_definite
from ftcbook.rigor.rationals import fmpq_matrix

SEEDS = st.integers(0, 2**32 - 1)
FAST = settings(max_examples=25, deadline=None)


def with_spectrum(seed, values):
    """``Q diag(values) Q^T`` for a random orthogonal ``Q`` (rounded to floats)."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(len(values), len(values))))
    return Q @ np.diag(values) @ Q.T


def exact_quadratic(P, x):
    """``x^T ((P + P^T)/2) x`` from fmpq_mat, independent of the module."""
    Pq = fmpq_matrix(P, "P")
    X = fmpq_mat(len(x), 1, x)
    return (X.transpose() * (Pq + Pq.transpose()) * X)[0, 0] / 2


@pytest.mark.parametrize("n", [4, 12])
def test_smallest_eigenvalue_minus_1e14_is_refuted(n):
    P = with_spectrum(n, np.r_[-1e-14, np.linspace(1, 2, n - 1)])
    v = prove_positive_definite(P)
    assert v.refuted
    x = v.witness["vector"]
    assert exact_quadratic(P, x) == v.witness["quadratic"] <= 0
    lo, hi = v.bounds
    lam = np.linalg.eigvalsh((P + P.T) / 2)[0]
    assert lo <= hi < 0 and lo - 1e-15 <= lam <= hi + 1e-15
    w = prove_negative_definite(-P)
    assert w.refuted and w.bounds == v.bounds


@pytest.mark.parametrize("n", [4, 12])
def test_smallest_eigenvalue_plus_1e14_is_proved(n):
    P = with_spectrum(n + 1, np.r_[1e-14, np.linspace(1, 2, n - 1)])
    v = prove_positive_definite(P)
    assert v.proved and v.margin >= 0
    lo, hi = v.bounds
    assert 0 <= lo <= hi and hi < 2e-14
    # product of the pivots is the determinant of the exact symmetric part
    S = fmpq_matrix(P, "P")
    S = (S + S.transpose()) / 2
    prod = fmpq(1)
    for d in v.witness["pivots"]:
        prod *= d
    assert prod == S.det()
    assert prove_negative_definite(-P).proved


def test_margin_and_quadratic_form():
    P = 2.0 * np.eye(3)
    assert prove_positive_definite(P, margin=2.0).refuted  # lambda_min - margin = 0 exactly
    v = prove_positive_definite(P, margin=1.999)
    assert v.proved and 0 < v.bounds[0] <= 0.001 + 1e-15 and v.bounds[1] >= 0.001 - 1e-15
    skew = np.array([[1.0, 10.0], [-10.0, 1.0]])  # symmetric part I: x^T P x = |x|^2
    assert prove_positive_definite(skew).proved
    assert prove_positive_definite(skew, margin=1.0).refuted


def test_indefinite_witness_by_hand():
    """``[[1, 2], [2, 1]]``: pivots 1 and 1 - 4 = -3, witness ``x = (-2, 1)``: ``x^T S x = -3``."""
    v = prove_positive_definite([[1.0, 2.0], [2.0, 1.0]])
    assert v.refuted and v.witness["pivots"] == [1, -3]
    assert v.witness["vector"] == [-2, 1] and v.witness["quadratic"] == -3
    assert exact_quadratic(np.array([[1.0, 2.0], [2.0, 1.0]]), [-2, 1]) == -3
    assert v.bounds[0] <= -1 <= v.bounds[1]  # lambda_min = -1


@FAST
@given(SEEDS, st.integers(2, 8))
def test_random_symmetric_matches_eigvalsh(seed, n):
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    P = M @ M.T - rng.uniform(0, 2) * np.eye(n)
    lam = np.linalg.eigvalsh((P + P.T) / 2)[0]
    v = prove_positive_definite(P)
    scale = np.abs(P).max()
    if abs(lam) > 1e-9 * scale:
        assert v.proved == (lam > 0)
    lo, hi = v.bounds
    assert lo - 1e-12 * scale <= lam <= hi + 1e-12 * scale
    assert hi - lo <= 1e-6 * scale  # the enclosure is tight, not just valid
    w = prove_negative_definite(-P)
    assert w.status == v.status


def test_definite_bad_input():
    with pytest.raises(ValueError, match="P must be finite"):
        prove_positive_definite([[1.0, np.nan], [0.0, 1.0]])
    with pytest.raises(ValueError, match="P must be a square"):
        prove_positive_definite(np.ones((2, 3)))
    with pytest.raises(ValueError, match="M must have shape"):
        prove_negative_definite([1.0, 2.0])
    with pytest.raises(ValueError, match="margin must be a finite"):
        prove_positive_definite(np.eye(2), margin=np.inf)
