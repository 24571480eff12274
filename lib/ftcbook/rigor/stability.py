"""Schur and Hurwitz stability proved exactly, from the exact characteristic polynomial.

The float matrix ``A`` is a rational matrix; its characteristic polynomial ``p`` is computed
exactly (``fmpq_mat.charpoly``) and tested in rationals, so the verdict is exact:

* **Schur (discrete time, spectral radius < 1)** by the Schur-Cohn test in its reflection form
  (Jury's table): with ``p`` monic of degree ``n`` and ``k = p(0)``, every root lies in the open
  unit disk iff ``|k| < 1`` and the monic ``(p(z) - k p*(z)) / ((1 - k^2) z)`` of degree ``n-1``
  has the same property (``p*(z) = z^n p(1/z)``; Rouche's theorem on ``|z| = 1``). ``n`` steps of
  exact arithmetic.
* **Hurwitz (continuous time, every Re lambda < 0)** by the Routh array: ``p`` (monic) is Hurwitz
  iff every entry of the first column is ``> 0``. The entries are the ratios
  ``Delta_k / Delta_{k-1}`` of the Hurwitz determinants while those are non-zero, so the *first*
  entry that is ``<= 0`` (zero included) makes some ``Delta_k <= 0`` and refutes stability. No
  epsilon-method is needed: it only serves to *count* the unstable roots after a zero pivot,
  which a yes/no verdict does not require.

The Arb eigenvalue enclosures of :mod:`ftcbook.rigor.enclosures`, an independent route,
cross-check the verdict and supply the two-sided ``bounds`` and the margin; a disagreement
between the routes raises ``RuntimeError``. When they do not decide (or ``cross_check=False``), a
proved verdict gets its margin from the exact test itself: on ``p(r z)`` it proves ``rho(A) < r``
(Schur), on ``p(s - sigma)`` it proves ``max Re lambda < -sigma`` (Hurwitz), for ``r``, ``sigma``
chosen from a float estimate.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from flint import fmpq, fmpq_poly, fmpz_poly
from numpy.typing import ArrayLike

from ftcbook.rigor.enclosures import MAX_PREC, hurwitz_by_enclosure, schur_by_enclosure
from ftcbook.rigor.rationals import fmpq_matrix
from ftcbook.rigor.verdict import Verdict, enclose, exact_fraction, float_down, timed


def charpoly(A: ArrayLike) -> list[fmpq]:
    """Coefficients (constant first) of ``det(z I - A)`` for the float matrix ``A``, exact."""
    M = fmpq_matrix(A, "A")
    if M.nrows() != M.ncols():
        raise ValueError(f"A must be a square matrix; got shape ({M.nrows()}, {M.ncols()})")
    c = M.charpoly().coeffs()
    return [fmpq(x) for x in c] + [fmpq(0)] * (M.nrows() + 1 - len(c))


def schur_cohn(c: list[fmpq | int]) -> tuple[bool, list[fmpq]]:
    """Whether every root of ``sum_i c_i z^i`` (``c[-1] != 0``) has modulus ``< 1``, and the
    reflection coefficients ``k = p(0)/lead(p)`` up to the first with ``|k| >= 1``.

    Fraction-free: ``p`` is kept as a primitive integer polynomial and the step is ``(lead(p) p -
    p(0) p*) / z`` divided by its content (a positive multiple of the monic step of the module
    docstring, so the roots and the ``k`` are the same)."""
    p = fmpq_poly([fmpq(x) for x in c]).numer()
    ks: list[fmpq] = []
    while p.degree() > 0:
        co = p.coeffs()
        a0, an = co[0], co[-1]
        ks.append(fmpq(a0, an))
        if abs(a0) >= abs(an):
            return False, ks
        q = (an * p - a0 * fmpz_poly(co[::-1])).coeffs()[1:]
        g = fmpz_poly(q).content()
        p = fmpz_poly([x // g for x in q])
    return True, ks


def routh(c: list[fmpq | int]) -> tuple[bool, list[fmpq]]:
    """Whether every root of ``sum_i c_i s^i`` (``c[-1] > 0``) has real part ``< 0``, and the
    first column of the Routh array up to its first entry ``<= 0``."""
    a = [fmpq(x) for x in c[::-1]]  # highest degree first
    n = len(a) - 1
    w = n // 2 + 1
    zero = [fmpq(0)] * w
    prev, cur = (a[0::2] + zero)[:w], (a[1::2] + zero)[:w]
    column = [prev[0]]
    for _ in range(n):
        column.append(cur[0])
        if cur[0] <= 0:
            return False, column
        nxt = [(cur[0] * prev[j + 1] - prev[0] * cur[j + 1]) / cur[0] for j in range(w - 1)]
        prev, cur = cur, nxt + [fmpq(0)]
    return True, column


def _scaled(c: list[fmpq], r: fmpq) -> list[fmpq]:
    """Coefficients of ``p(r z)``."""
    return [x * r ** i for i, x in enumerate(c)]


def _shifted(c: list[fmpq], sigma: fmpq) -> list[fmpq]:
    """Coefficients of ``p(s - sigma)``."""
    q = fmpq_poly(c)(fmpq_poly([-sigma, 1]))
    return [fmpq(x) for x in q.coeffs()]


def _best(estimate: fmpq, test: Callable[[fmpq], bool]) -> fmpq:
    """The largest of ``estimate (1 - 2^-k)``, ``k = 30, 10, 1``, rounded down to a float (a
    short rational keeps the test cheap), that ``test`` proves (a margin ``> 0``), else 0."""
    for k in (30, 10, 1):
        m = exact_fraction(float_down(estimate * (1 - fmpq(1, 2 ** k))))
        if m > 0 and test(m):
            return m
    return fmpq(0)


def _from_cross(ok: bool, cross: Verdict | None) -> fmpq | None:
    """The enclosure's proved rational lower bound, when it proved the same claim."""
    return cross.margin if ok and cross is not None and cross.proved else None


def _verdict(ok: bool, what: str, measure: str, margin: fmpq | None, coeffs: dict,
             cross: Verdict | None) -> Verdict:
    """The exact verdict, with the enclosure route's bounds and the cross-check."""
    if cross is not None and cross.status != "undecided" and cross.proved != ok:
        raise RuntimeError(f"exact test and Arb enclosures disagree on '{what}': exact "
                           f"{'proved' if ok else 'refuted'}, {cross}")
    bounds = cross.bounds if cross is not None else None
    if ok and margin is not None:
        lo = enclose(margin)[0]
        bounds = (max(lo, bounds[0]), bounds[1]) if bounds else (lo, math.inf)
    if not ok:
        margin = cross.margin if cross is not None else None
    note = "exact test on the exact characteristic polynomial"
    if cross is not None:
        note += f"; Arb cross-check {cross.status} ({cross.note})"
    return Verdict("proved" if ok else "refuted", what, margin=margin,
                   bounds=bounds, measure=measure, witness={**coeffs, "enclosure": cross},
                   note=note)


@timed
def prove_schur_stable(A: ArrayLike, cross_check: bool = True,
                       max_prec: int = MAX_PREC) -> Verdict:
    """Prove or refute ``rho(A) < 1`` for the float matrix ``A``, exactly (Schur-Cohn on the exact
    characteristic polynomial; module docstring).

    Returns
    -------
    Verdict
        Exact (``precision_bits=None``). ``margin``: a rational proved ``<= 1 - rho(A)``, from
        the Arb enclosure when it decides, else (when proved) ``1 - r`` with ``rho(A) < r``
        proved exactly; ``bounds``: the Arb enclosure of ``1 - rho(A)`` (``cross_check``);
        ``witness``: ``charpoly``, ``reflection`` (the coefficients ``k``), ``enclosure`` (the
        Arb verdict, ``undecided`` if it could not decide at up to ``max_prec`` bits).
    """
    c = charpoly(A)
    ok, ks = schur_cohn(c)
    cross = schur_by_enclosure(A, max_prec=max_prec) if cross_check else None
    margin = _from_cross(ok, cross)
    if margin is None and ok:
        rho = exact_fraction(float(np.max(np.abs(np.linalg.eigvals(np.asarray(A, float))))))
        margin = _best(1 - rho, lambda m: schur_cohn(_scaled(c, 1 - m))[0]) if rho < 1 \
            else fmpq(0)
    return _verdict(ok, "spectral radius of A < 1", "1 - rho(A)", margin,
                    {"charpoly": c, "reflection": ks}, cross)


@timed
def prove_hurwitz(A: ArrayLike, cross_check: bool = True, max_prec: int = MAX_PREC) -> Verdict:
    """Prove or refute that every eigenvalue of the float matrix ``A`` has real part ``< 0``,
    exactly (Routh array of the exact characteristic polynomial; a zero pivot refutes, module
    docstring).

    Returns
    -------
    Verdict
        Exact. ``margin``: a rational proved ``<= -max Re lambda(A)``, from the Arb enclosure
        when it decides, else (when proved) ``sigma`` with ``max Re lambda < -sigma`` proved
        exactly; ``bounds``: the Arb enclosure of ``-max Re lambda(A)``; ``witness``:
        ``charpoly``, ``routh`` (the first column), ``enclosure``.
    """
    c = charpoly(A)
    ok, column = routh(c)
    cross = hurwitz_by_enclosure(A, max_prec=max_prec) if cross_check else None
    margin = _from_cross(ok, cross)
    if margin is None and ok:
        alpha = exact_fraction(float(-np.max(np.linalg.eigvals(np.asarray(A, float)).real)))
        margin = _best(alpha, lambda m: routh(_shifted(c, m))[0]) if alpha > 0 else fmpq(0)
    return _verdict(ok, "every eigenvalue of A has real part < 0", "-max Re lambda(A)", margin,
                    {"charpoly": c, "routh": column}, cross)
