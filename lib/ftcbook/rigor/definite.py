"""Positive and negative definiteness proved exactly, by an exact LDL^T of the rationalised matrix.

A symmetric ``S`` is positive definite iff symmetric Gaussian elimination *without pivoting*
meets only positive pivots ``d_0, ..., d_{n-1}`` (they are the ratios of consecutive leading
principal minors, Sylvester's criterion). On the rationals of the float matrix every pivot is
exact, so the test decides: all ``d_k > 0`` proves ``S > 0``; the first ``d_k <= 0`` refutes it,
with the exact witness ``x = L_k^{-T} e_k`` (``L_k`` the unit lower factor of the leading
``(k+1)``-block), for which ``x^T S x = d_k <= 0``.

For a float matrix ``P`` the claim is about its quadratic form: ``x^T P x > margin ||x||^2`` for
all ``x != 0``, i.e. ``S = (P + P^T)/2 - margin I > 0`` (symmetrised exactly). The proved enclosure
of ``lambda_min(S)`` comes from exact arithmetic too: Gershgorin's discs and an exact LDL^T of
``S - mu I`` for a float estimate ``mu`` (lower), the Rayleigh quotient of a rationalised vector
(upper). Matrix inequalities (the LMIs of chapter 5) are the same test on the assembled matrix.
"""

from __future__ import annotations

import numpy as np
from flint import fmpq
from numpy.typing import ArrayLike

from ftcbook.book.checks import finite
from ftcbook.rigor.rationals import checked, fmpq_vector
from ftcbook.rigor.verdict import Verdict, exact_fraction, float_down, float_up, timed

Matrix = list[list[fmpq]]


def ldl_pivots(S: Matrix) -> tuple[list[fmpq], list[fmpq] | None]:
    """Pivots of the symmetric elimination of ``S`` (exact, no pivoting), up to and including
    the first ``<= 0``, and the witness ``x`` with ``x^T S x = that pivot`` (``None`` if all
    pivots are positive)."""
    n = len(S)
    A = [row[:] for row in S]
    L = [[fmpq(int(i == j)) for j in range(n)] for i in range(n)]
    pivots: list[fmpq] = []
    for k in range(n):
        d = A[k][k]
        pivots.append(d)
        if d <= 0:
            x = [fmpq(0)] * n
            x[k] = fmpq(1)
            for i in range(k - 1, -1, -1):
                x[i] = -sum((L[j][i] * x[j] for j in range(i + 1, k + 1)), fmpq(0))
            return pivots, x
        for i in range(k + 1, n):
            li = A[i][k] / d
            L[i][k] = li
            if li:
                row_k, row_i = A[k], A[i]
                for j in range(k + 1, n):
                    row_i[j] -= li * row_k[j]
    return pivots, None


def quadratic(S: Matrix, x: list[fmpq]) -> fmpq:
    """``x^T S x`` (exact)."""
    return sum((x[i] * sum((S[i][j] * x[j] for j in range(len(x))), fmpq(0))
                for i in range(len(x))), fmpq(0))


def _shifted(S: Matrix, mu: fmpq) -> Matrix:
    return [[v - mu if i == j else v for j, v in enumerate(row)] for i, row in enumerate(S)]


def _gershgorin(S: Matrix) -> fmpq:
    return min(row[i] - sum((abs(v) for j, v in enumerate(row) if j != i), fmpq(0))
               for i, row in enumerate(S))


def _lambda_min_bounds(S: Matrix, Sf: np.ndarray, x: list[fmpq] | None) -> tuple[fmpq, fmpq]:
    """Exact rationals ``lo <= lambda_min(S) <= hi`` (module docstring)."""
    w, V = np.linalg.eigh(Sf)
    lo = _gershgorin(S)
    slack = 8 * len(S) * np.finfo(float).eps * max(np.abs(w).max(), np.finfo(float).tiny)
    mu = exact_fraction(float(w[0] - slack))
    if mu > lo and ldl_pivots(_shifted(S, mu))[1] is None:
        lo = mu
    v = fmpq_vector(V[:, 0], "eigenvector")
    hi = quadratic(S, v) / sum((c * c for c in v), fmpq(0))
    if x is not None:
        hi = min(hi, quadratic(S, x) / sum((c * c for c in x), fmpq(0)))
    return lo, hi


def _symmetric_part(P: ArrayLike, name: str, shift: float, sign: int) -> tuple[Matrix, np.ndarray]:
    """``sign (P + P^T)/2 - shift I`` exactly, and as floats (for estimates only)."""
    Pf = checked(P, name, (None, None))
    n = Pf.shape[0]
    if Pf.shape != (n, n):
        raise ValueError(f"{name} must be a square matrix; got shape {Pf.shape}")
    rows = [fmpq_vector(r, name) for r in Pf]
    s, half = exact_fraction(shift), fmpq(sign, 2)
    S = [[half * (rows[i][j] + rows[j][i]) - (s if i == j else 0) for j in range(n)]
         for i in range(n)]
    return S, sign * (Pf + Pf.T) / 2 - shift * np.eye(n)


def _definite(S: Matrix, Sf: np.ndarray, what: str, measure: str) -> Verdict:
    pivots, x = ldl_pivots(S)
    if x is not None and quadratic(S, x) != pivots[-1]:  # pragma: no cover - exact identity
        raise AssertionError("LDL^T witness does not reproduce its pivot")
    lo, hi = _lambda_min_bounds(S, Sf, x)
    ok = x is None
    if ok:
        lo = max(lo, fmpq(0))
    return Verdict("proved" if ok else "refuted", what, margin=lo,
                   bounds=(float_down(lo), float_up(hi)), measure=measure,
                   witness={"pivots": pivots, "smallest_pivot": min(pivots),
                            "vector": x, "quadratic": None if ok else pivots[-1]},
                   note="exact LDL^T of the rationalised, symmetrised matrix")


@timed
def prove_positive_definite(P: ArrayLike, margin: float = 0.0) -> Verdict:
    """Prove or refute ``x^T P x > margin ||x||_2^2`` for all ``x != 0``, exactly.

    What is proved: the rational matrix ``S = (P + P^T)/2 - margin I`` (of the float entries of
    ``P`` and ``margin``) is positive definite, by an exact LDL^T with all pivots ``> 0``; refuted
    with an exact ``x`` (``witness['vector']``) such that ``x^T S x = witness['quadratic'] <= 0``.

    Returns
    -------
    Verdict
        ``bounds`` enclose ``lambda_min(S) = lambda_min((P + P^T)/2) - margin``; ``margin`` is
        its exact rational lower bound (``0`` at least when proved); ``witness``: ``pivots``,
        ``smallest_pivot``, ``vector``, ``quadratic``.
    """
    S, Sf = _symmetric_part(P, "P", finite(margin, "margin"), 1)
    return _definite(S, Sf, "(P + P^T)/2 - margin I > 0",
                     "lambda_min((P + P^T)/2) - margin")


@timed
def prove_negative_definite(M: ArrayLike, margin: float = 0.0) -> Verdict:
    """Prove or refute ``x^T M x < -margin ||x||_2^2`` for all ``x != 0`` (``M < 0`` for
    ``margin = 0``), exactly: :func:`prove_positive_definite` of ``-M``.

    Returns
    -------
    Verdict
        ``bounds`` enclose ``-lambda_max((M + M^T)/2) - margin``; ``witness['vector']`` (when
        refuted) has ``x^T (-(M + M^T)/2 - margin I) x <= 0``.
    """
    S, Sf = _symmetric_part(M, "M", finite(margin, "margin"), -1)
    return _definite(S, Sf, "(M + M^T)/2 + margin I < 0",
                     "-lambda_max((M + M^T)/2) - margin")
