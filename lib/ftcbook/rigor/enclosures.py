"""Eigenvalue enclosures in ball arithmetic (Arb): stability decided at increasing precision.

``acb_mat.eig`` returns complex balls, each proved to contain one eigenvalue of the exact matrix
(the float entries are exact balls), by a certified refinement of approximate eigenpairs (van der
Hoeven and Mourrain's algorithm in Arb); ``multiple=True`` handles clustered eigenvalues. From the
balls, ``1 - |lambda|`` (discrete time) or ``-Re lambda`` (continuous time) is enclosed for every
eigenvalue and the minimum decides: lower end ``> 0`` proves stability, upper end ``< 0``
refutes it, anything else is retried at twice the precision up to ``max_prec`` and then reported
``undecided``, with the precision tried and an estimate of the precision needed.

This route shares nothing with the exact Schur-Cohn and Routh tests of
:mod:`ftcbook.rigor.stability` but the input, which is why those use it as their cross-check.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from flint import acb, acb_mat, arb, ctx, fmpq
from numpy.typing import ArrayLike

from ftcbook.book.checks import integer
from ftcbook.rigor.rationals import checked
from ftcbook.rigor.verdict import Verdict, arb_bounds, exact_fraction, timed

DEFAULT_PREC = 53
MAX_PREC = 1024
"""Default largest working precision (bits) of :func:`schur_by_enclosure` and
:func:`hurwitz_by_enclosure`."""

_KINDS: dict[str, tuple[str, str, Callable[[acb], arb]]] = {
    "schur": ("spectral radius of A < 1", "1 - max |lambda_i(A)|", lambda z: 1 - abs(z)),
    "hurwitz": ("every eigenvalue of A has real part < 0", "-max Re lambda_i(A)",
                lambda z: -z.real),
}


def eigenvalues(A: ArrayLike, prec: int) -> list[acb] | None:
    """Arb balls containing the eigenvalues of the float matrix ``A`` at ``prec`` bits, or
    ``None`` if Arb cannot isolate (or cluster) them at that precision."""
    Af = checked(A, "A", (None, None))
    if Af.shape[0] != Af.shape[1]:
        raise ValueError(f"A must be a square matrix; got shape {Af.shape}")
    old = ctx.prec
    try:
        ctx.prec = prec
        M = acb_mat(Af.tolist())
        for multiple in (False, True):
            try:
                return list(M.eig(multiple=multiple))
            except ValueError:
                continue
        return None
    finally:
        ctx.prec = old


def _minimum(balls: list[arb]) -> tuple[float, float]:
    """Outward float bounds of ``min_i balls[i]``: ``(min_i lo_i, min_i hi_i)``."""
    ends = [arb_bounds(b) for b in balls]
    return min(e[0] for e in ends), min(e[1] for e in ends)


def _rational(x: float) -> fmpq | None:
    return exact_fraction(x) if math.isfinite(x) else None


def _needed(prec: int, lo: float, hi: float, estimate: float) -> int | None:
    """Precision at which an enclosure as wide as ``[lo, hi]`` at ``prec`` bits would exclude
    0, if the measure is near the float ``estimate`` (the width halves per bit); ``None`` if the
    estimate is 0 or the width unknown."""
    if estimate == 0 or not math.isfinite(hi - lo) or hi == lo:
        return None
    return prec + max(1, math.ceil(math.log2((hi - lo) / abs(estimate))) + 2)


_ESTIMATES: dict[str, Callable[[np.ndarray], float]] = {
    "schur": lambda ev: float(np.min(1 - np.abs(ev))),
    "hurwitz": lambda ev: float(np.min(-ev.real)),
}


def _by_enclosure(A: ArrayLike, kind: str, prec: int, max_prec: int) -> Verdict:
    what, measure, f = _KINDS[kind]
    prec = integer(prec, "prec", 2)
    max_prec = integer(max_prec, "max_prec", prec)
    precs = [prec << k for k in range(max_prec.bit_length()) if prec << k < max_prec]
    last, tried = None, max_prec
    for p in [*precs, max_prec]:
        E = eigenvalues(A, p)
        if E is not None:
            old = ctx.prec
            try:
                ctx.prec = p
                lo, hi = _minimum([f(z) for z in E])
            finally:
                ctx.prec = old
            last = (lo, hi)
            if lo > 0 or hi < 0:
                return Verdict("proved" if lo > 0 else "refuted", what,
                               margin=_rational(lo), bounds=(lo, hi), measure=measure,
                               precision_bits=p, note=f"Arb eigenvalue enclosures at {p} bits")
    if last is None:
        return Verdict("undecided", what, measure=measure, precision_bits=tried,
                       note=f"Arb could not isolate the eigenvalues at up to {tried} bits "
                       f"(defective or tightly clustered eigenvalues)")
    estimate = _ESTIMATES[kind](np.linalg.eigvals(checked(A, "A")))
    return Verdict("undecided", what, margin=_rational(last[0]), bounds=last,
                   measure=measure, precision_bits=tried,
                   needed_bits=_needed(tried, *last, estimate),
                   note=f"the enclosure contains 0 at {tried} bits (bits needed estimated "
                   f"from the float eigenvalues)")


@timed
def schur_by_enclosure(A: ArrayLike, prec: int = DEFAULT_PREC,
                       max_prec: int = MAX_PREC) -> Verdict:
    """Prove or refute ``max_i |lambda_i(A)| < 1`` from Arb eigenvalue balls, doubling the
    precision from ``prec`` to ``max_prec`` bits until the enclosure of ``1 - max_i |lambda_i|``
    excludes 0 (``bounds``); ``undecided`` otherwise, with the precision tried and, when an
    enclosure was obtained, the estimated precision needed (``None`` e.g. if ``rho = 1``)."""
    return _by_enclosure(A, "schur", prec, max_prec)


@timed
def hurwitz_by_enclosure(A: ArrayLike, prec: int = DEFAULT_PREC,
                         max_prec: int = MAX_PREC) -> Verdict:
    """Prove or refute ``max_i Re lambda_i(A) < 0`` from Arb eigenvalue balls, as
    :func:`schur_by_enclosure` does for ``-max_i Re lambda_i`` (``bounds``)."""
    return _by_enclosure(A, "hurwitz", prec, max_prec)
