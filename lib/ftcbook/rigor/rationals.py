"""Floats as the exact rationals they are.

Every finite binary64 float is a rational ``m 2^e`` (``float.as_integer_ratio``), so the book's
floating-point data (matrices, zonotope generators, polytopes) *are* exact rational data, and a
claim about them can be decided exactly. Two exact forms are given:

* ``fmpq`` / ``fmpq_mat`` (FLINT rationals), for elimination, determinants and characteristic
  polynomials (:func:`fmpq_matrix`, :func:`fmpq_vector`);
* :class:`Dyadic`, an integer array (Python ints in a numpy object array) with one common binary
  exponent, ``value = ints * 2**exp``: sums and products of dyadic rationals stay dyadic, so the
  support functions of zonotopes need nothing but integer arithmetic (no gcd), which is what makes
  exact invariance checks of sets with hundreds of generators cost milliseconds.

Both refuse NaN, infinity and wrong shapes with a ``ValueError`` naming the argument
(:func:`ftcbook.book.checks.finite_array`), before any arithmetic.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from math import gcd

import numpy as np
from flint import fmpq, fmpq_mat
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array

__all__ = ["Dyadic", "align", "checked", "dyadic", "fmpq_matrix", "fmpq_vector", "pow2",
           "primitive", "rationals"]


def checked(x: ArrayLike, name: str, shape: Sequence[int | None] | None = None,
            nonempty: bool = True) -> NDArray[np.float64]:
    """``x`` as a finite float array of ``shape`` (``None`` entries: any size); ``ValueError``
    naming ``name`` otherwise."""
    return finite_array(x, name, shape, nonempty=nonempty)


def fmpq_matrix(x: ArrayLike, name: str,
                shape: tuple[int | None, int | None] | None = None) -> fmpq_mat:
    """The 2-D float array ``x`` as the exact ``fmpq_mat`` of its entries."""
    a = checked(x, name, (None, None) if shape is None else shape)
    r, c = a.shape
    return fmpq_mat(r, c, [fmpq(*v.as_integer_ratio()) for v in a.ravel().tolist()])


def fmpq_vector(x: ArrayLike, name: str, size: int | None = None) -> list[fmpq]:
    """The 1-D float array ``x`` as the exact list of its entries."""
    a = checked(x, name, (size,))
    return [fmpq(*v.as_integer_ratio()) for v in a.tolist()]


def _mantissas(a: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Integers ``M`` (``|M| < 2^53``) and exponents ``E`` with ``a = M * 2.0**E`` exactly."""
    m, e = np.frexp(a)
    return (m * 2.0 ** 53).astype(np.int64), e.astype(np.int64) - 53


@dataclass(frozen=True, eq=False)
class Dyadic:
    """The exact dyadic array ``ints * 2**exp`` (``ints``: numpy object array of Python ints).

    Products multiply the integers and add the exponents; sums align the exponents first. No
    operation rounds. ``exp`` is normalised so that not every integer is even (or all are 0).
    """

    ints: NDArray[np.object_]
    exp: int

    @classmethod
    def make(cls, ints: NDArray[np.object_], exp: int) -> Dyadic:
        """Normalised form: strip the common power of two of the integers."""
        flat = [int(v) for v in ints.ravel() if v]
        if not flat:
            return cls(ints, 0)
        shift = min((v & -v).bit_length() - 1 for v in flat)
        if shift:
            ints = ints // (1 << shift)
        return cls(ints, exp + shift)

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the array."""
        return self.ints.shape

    def __matmul__(self, other: Dyadic) -> Dyadic:
        return Dyadic.make(np.asarray(self.ints @ other.ints, dtype=object),
                           self.exp + other.exp)

    def __neg__(self) -> Dyadic:
        return Dyadic(-self.ints, self.exp)

    def __add__(self, other: Dyadic) -> Dyadic:
        (a, b), e = align(self, other)
        return Dyadic.make(a + b, e)

    def __sub__(self, other: Dyadic) -> Dyadic:
        return self + (-other)

    def at_exp(self, exp: int) -> NDArray[np.object_]:
        """The integers for the (smaller or equal) exponent ``exp``."""
        if exp > self.exp:
            raise ValueError(f"cannot represent 2^{self.exp} multiples at exponent {exp}")
        return self.ints * (1 << (self.exp - exp))

    def to_fmpq(self) -> fmpq_mat | list[fmpq] | fmpq:
        """The value as ``fmpq_mat`` (2-D), a list of ``fmpq`` (1-D) or an ``fmpq`` (0-D)."""
        vals = rationals(self.ints, self.exp)
        if self.ints.ndim == 2:
            return fmpq_mat(*self.shape, vals)
        return vals if self.ints.ndim == 1 else vals[0]


def align(*ds: Dyadic) -> tuple[list[NDArray[np.object_]], int]:
    """The integer arrays of ``ds`` at their smallest common exponent, and that exponent."""
    e = min(d.exp for d in ds)
    return [d.at_exp(e) for d in ds], e


def dyadic(x: ArrayLike, name: str, shape: Sequence[int | None] | None = None,
           nonempty: bool = True) -> Dyadic:
    """The float array ``x`` as an exact :class:`Dyadic` (``ValueError`` naming ``name`` for
    NaN, infinity or a wrong shape)."""
    a = checked(x, name, shape, nonempty=nonempty)
    M, E = _mantissas(a)
    nz = M != 0
    e0 = int(E[nz].min()) if nz.any() else 0
    ints = np.empty(a.shape, dtype=object)
    flat = ints.reshape(-1)
    for k, (m, e) in enumerate(zip(M.ravel().tolist(), E.ravel().tolist(), strict=True)):
        flat[k] = m << (e - e0) if m else 0
    return Dyadic.make(ints, e0)


def primitive(v: Sequence[int]) -> tuple[int, ...] | None:
    """The integer vector ``v`` divided by the gcd of its entries, signed so that its first
    non-zero entry is positive (one representative per line through 0); ``None`` for ``v = 0``."""
    g = 0
    for x in v:
        g = gcd(g, int(x))
    if g == 0:
        return None
    first = next(int(x) for x in v if x)
    if first < 0:
        g = -g
    return tuple(int(x) // g for x in v)


def pow2(e: int) -> fmpq:
    """``2**e`` as an exact rational (any integer ``e``)."""
    return fmpq(1 << e) if e >= 0 else fmpq(1, 1 << -e)


def rationals(ints: NDArray[np.object_], exp: int) -> list[fmpq]:
    """The entries of ``ints * 2**exp`` (flattened) as exact rationals."""
    scale = pow2(exp)
    return [fmpq(int(v)) * scale for v in ints.ravel()]
