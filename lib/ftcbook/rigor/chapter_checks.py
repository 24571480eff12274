"""Rigorous checks the chapters need beyond the generic ones: the observer inequality (4.22) of
chapter 5 (Yan 2017, Sec. 4.3.2) decided on the exact matrix, and Assumption 1's equality
``P E = C^T`` (4.17) imposed exactly on a solver's ``P``.

The matrix of (4.22),

    M = P L C - P A - 1/2 P^T P - c I - 1/2 P E E^T P,     c = (delta_f^2 + delta_u^2 delta_g^2)/2,

is a polynomial in the data, so evaluating it in floats adds rounding to the very quantity whose
sign is at stake. Here it is assembled in FLINT rationals from the exact values of the float
entries, and its symmetric part is decided by the exact LDL^T of :mod:`ftcbook.rigor.definite`.
"""

from __future__ import annotations

import numpy as np
from flint import fmpq, fmpq_mat
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite
from ftcbook.rigor.definite import ldl_pivots, quadratic
from ftcbook.rigor.rationals import checked, fmpq_matrix
from ftcbook.rigor.verdict import Verdict, exact_fraction, float_down, float_up, timed

__all__ = ["exact_observer_matrix", "impose_output_equality", "prove_observer_inequality"]


def _observer_data(P: ArrayLike, L: ArrayLike, A: ArrayLike, E: ArrayLike, C: ArrayLike,
                   ) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
    """The five matrices of (4.22) as float arrays of matching shapes (ValueError otherwise)."""
    A = checked(A, "A", (None, None))
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square; got shape {A.shape}")
    P = checked(P, "P", (n, n))
    E = checked(E, "E")
    if E.size % n:
        raise ValueError(f"E must have {n} rows; got {E.size} entries")
    E = E.reshape(n, -1)
    C = checked(C, "C", (E.shape[1], n))
    L = checked(L, "L")
    if L.size % n:
        raise ValueError(f"L must have {n} rows; got {L.size} entries")
    L = L.reshape(n, -1)
    if L.shape[1] != C.shape[0]:
        raise ValueError(f"L must have {C.shape[0]} columns to match C; got {L.shape}")
    return P, L, A, E, C


def exact_observer_matrix(P: ArrayLike, L: ArrayLike, A: ArrayLike, E: ArrayLike, C: ArrayLike,
                          c: float) -> fmpq_mat:
    """The matrix ``M`` of eq. (4.22) (not symmetrised) in exact rationals of the float data.

    Same arguments as :func:`ftcbook.smc.lyapunov_sdp.observer_matrix`; no rounding anywhere.
    """
    P, L, A, E, C = _observer_data(P, L, A, E, C)
    cq = exact_fraction(finite(c, "c"))
    n = A.shape[0]
    Pq, Lq, Aq, Eq, Cq = (fmpq_matrix(m, name) for m, name in
                          ((P, "P"), (L, "L"), (A, "A"), (E, "E"), (C, "C")))
    half = fmpq(1, 2)
    eye = fmpq_mat(n, n, [fmpq(int(i == j)) for i in range(n) for j in range(n)])
    return (Pq * Lq * Cq - Pq * Aq - Pq.transpose() * Pq * half - eye * cq
            - Pq * Eq * Eq.transpose() * Pq * half)


def impose_output_equality(P: ArrayLike, E: ArrayLike, C: ArrayLike) -> NDArray[np.float64]:
    """``P`` with its row and column ``j`` replaced by ``C`` so that ``P E = C^T`` holds exactly
    (Assumption 1, eq. (4.17)), for ``E = e_j`` a unit column and ``C`` a single row.

    A solver meets the equality only to its tolerance; the proof of (4.19) uses it exactly, so the
    rigorous check is run on this ``P`` (the entries moved by at most the solver's residual).
    """
    E = checked(E, "E")
    n = E.size
    P = checked(P, "P", (n, n))
    C = checked(C, "C").reshape(-1)
    if C.size != n:
        raise ValueError(f"C must be a single row of {n} entries; got {C.size}")
    j = np.flatnonzero(E.reshape(-1))
    if j.size != 1 or E.reshape(-1)[j[0]] != 1.0:
        raise ValueError(f"E must be a unit column e_j; got {E.reshape(-1).tolist()}")
    if not np.isclose(C[j[0]], P[j[0], j[0]], rtol=1e-6, atol=1e-6):
        raise ValueError(f"P[{j[0]}, {j[0]}] = {P[j[0], j[0]]} is far from C = {C[j[0]]}: "
                         "P is not an Assumption-1 certificate")
    out = 0.5 * (P + P.T)
    out[:, j[0]] = C
    out[j[0], :] = C
    return out


def _lambda_min_bounds(S: list[list[fmpq]], x: list[fmpq] | None) -> tuple[fmpq, fmpq]:
    """Exact ``lo <= lambda_min(S) <= hi``: an exact LDL^T of ``S - mu I`` for a float estimate
    ``mu`` (lower, else ``-inf`` replaced by Gershgorin's bound), Rayleigh quotients (upper)."""
    Sf = np.array([[float(v.p) / float(v.q) for v in row] for row in S])
    w, V = np.linalg.eigh(Sf)
    lo = min(row[i] - sum((abs(v) for k, v in enumerate(row) if k != i), fmpq(0))
             for i, row in enumerate(S))
    slack = 8 * len(S) * np.finfo(float).eps * max(float(np.abs(w).max()), 1.0)
    mu = exact_fraction(float(w[0] - slack))
    shifted = [[v - mu if i == k else v for k, v in enumerate(row)] for i, row in enumerate(S)]
    if mu > lo and ldl_pivots(shifted)[1] is None:
        lo = mu
    vectors = [[exact_fraction(float(c)) for c in V[:, 0]]] + ([x] if x is not None else [])
    hi = min(quadratic(S, v) / sum((c * c for c in v), fmpq(0)) for v in vectors)
    return lo, hi


@timed
def prove_observer_inequality(P: ArrayLike, L: ArrayLike, A: ArrayLike, E: ArrayLike,
                              C: ArrayLike, c: float, sign: int = 1) -> Verdict:
    """Prove or refute ``sym(M) > 0`` (``sign=1``, the condition the proof (4.19) needs) or
    ``sym(M) < 0`` (``sign=-1``, the thesis's printed condition) for ``M`` of eq. (4.22), exactly.

    Returns
    -------
    Verdict
        Exact (``precision_bits=None``). ``margin``: a rational proved ``<= lambda_min(sign
        sym(M))`` (``>= 0`` when proved); ``bounds`` enclose it; ``witness``: ``pivots``,
        ``vector`` and ``quadratic`` (``x^T sign sym(M) x <= 0`` when refuted).
    """
    if sign not in (1, -1):
        raise ValueError(f"sign must be 1 or -1; got {sign!r}")
    M = exact_observer_matrix(P, L, A, E, C, c)
    n = M.nrows()
    S = [[fmpq(sign, 2) * (M[i, j] + M[j, i]) for j in range(n)] for i in range(n)]
    pivots, x = ldl_pivots(S)
    lo, hi = _lambda_min_bounds(S, x)
    ok = x is None
    if ok:
        lo = max(lo, fmpq(0))
    rel = ">" if sign == 1 else "<"
    return Verdict("proved" if ok else "refuted", f"sym(M) {rel} 0 for M of (4.22), c = {c:.6g}",
                   margin=lo, bounds=(float_down(lo), float_up(hi)),
                   measure=f"lambda_min({'' if sign == 1 else '-'}sym(M))",
                   witness={"pivots": pivots, "vector": x,
                            "quadratic": None if ok else pivots[-1]},
                   note="M assembled in exact rationals; exact LDL^T of its symmetric part")
