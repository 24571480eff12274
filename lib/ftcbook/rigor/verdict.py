"""The result of a rigorous check: a :class:`Verdict` (proved, refuted or undecided) and the
helpers that turn exact rationals and Arb balls into floats without losing the guarantee.

A verdict states *one* claim (``what``) and how it was decided. ``proved`` and ``refuted`` are
proofs: every number that decided them was exact (a rational of FLINT's ``fmpq``) or a ball of
Arb whose radius accounts for every rounding. ``undecided`` is not a failure of the claim; it
means the method could not decide it: a ball-arithmetic route that did not separate the claim's
threshold at the precision tried (``precision_bits``, with the precision it would probably need in
``needed_bits`` when that can be estimated), or a supplied certificate (a normal, a multiplier)
that does not certify, in exact arithmetic (``precision_bits=None``; ``note`` says why).

Floats printed from a verdict are rounded *outwards* (:func:`float_down`, :func:`float_up`), so
``bounds = (lo, hi)`` is itself a proved enclosure of the measured quantity.
"""

from __future__ import annotations

import functools
import math
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Literal, ParamSpec

from flint import arb, ctx, fmpq

P = ParamSpec("P")
Status = Literal["proved", "refuted", "undecided"]
STATUSES = ("proved", "refuted", "undecided")


class NotProved(AssertionError):
    """Raised by :meth:`Verdict.require` when a claim the caller needs is not proved."""


@dataclass(frozen=True)
class Verdict:
    """Outcome of one rigorous check.

    Attributes
    ----------
    status : {'proved', 'refuted', 'undecided'}
        ``proved``/``refuted`` are proofs (exact or ball arithmetic); ``undecided`` means the
        method could not decide at the precision tried, or the supplied certificate does not
        certify (``note`` says which).
    what : str
        The claim, in words and symbols (e.g. ``"A Omega (+) W subset Omega"``).
    margin : fmpq or None
        A rational *proved to be <=* the measure (below); it *is* the measure when the measure is
        rational and was computed exactly (e.g. a separation gap, a smallest pivot). ``None`` when
        nothing quantitative was proved.
    bounds : (float, float) or None
        ``(lo, hi)`` with ``lo <= measure <= hi`` proved (outward-rounded floats).
    measure : str
        What ``margin`` and ``bounds`` quantify; its sign is the claim's (``>= 0`` or ``> 0``
        means the claim holds, as ``what`` states).
    precision_bits : int or None
        Working precision of the ball arithmetic that decided (or failed to decide); ``None``
        when the verdict is exact (rational arithmetic only).
    needed_bits : int or None
        For ``undecided`` from ball arithmetic: an estimate of the precision that would decide,
        when one can be made (``None`` if unknown, e.g. the quantity sits exactly on the
        threshold).
    seconds : float
        Wall-clock time of the check.
    witness : mapping
        Exact evidence (the failing facet normal, a vector with ``x^T P x <= 0``, the multipliers
        of a Farkas certificate, ...); read-only, excluded from equality and hashing.
    note : str
        Free text: the route, the reason for ``undecided``, a cross-check.
    """

    status: Status
    what: str
    margin: fmpq | None = None
    bounds: tuple[float, float] | None = None
    measure: str = ""
    precision_bits: int | None = None
    needed_bits: int | None = None
    seconds: float = 0.0
    witness: Mapping[str, object] = field(default_factory=dict, compare=False, hash=False)
    note: str = ""

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}; got {self.status!r}")
        if self.status == "undecided" and not self.note:
            raise ValueError("an undecided verdict must say why in note")
        if self.margin is not None and not isinstance(self.margin, fmpq):
            raise ValueError(f"margin must be an fmpq or None; got {type(self.margin).__name__}")
        if self.bounds is not None:
            lo, hi = self.bounds
            if not lo <= hi:
                raise ValueError(f"bounds must satisfy lo <= hi; got {self.bounds}")
        object.__setattr__(self, "witness", MappingProxyType(dict(self.witness)))

    @property
    def proved(self) -> bool:
        """Whether the claim was proved."""
        return self.status == "proved"

    @property
    def refuted(self) -> bool:
        """Whether the claim was refuted."""
        return self.status == "refuted"

    def require(self) -> Verdict:
        """Return ``self`` if proved; raise :class:`NotProved` (with the summary) otherwise."""
        if not self.proved:
            raise NotProved(str(self))
        return self

    def row(self) -> dict[str, object]:
        """A flat dict for a claims table: claim, verdict, proved bounds, precision, seconds."""
        return {"claim": self.what, "verdict": self.status,
                "lower": None if self.bounds is None else self.bounds[0],
                "upper": None if self.bounds is None else self.bounds[1],
                "measure": self.measure,
                "precision": "exact" if self.precision_bits is None
                else f"{self.precision_bits} bits",
                "seconds": self.seconds}

    def __str__(self) -> str:
        bits = "exact" if self.precision_bits is None else f"{self.precision_bits} bits"
        out = f"{self.status}: {self.what} [{bits}, {self.seconds:.3g} s]"
        if self.bounds is not None:
            out += f"; {self.measure or 'measure'} in [{self.bounds[0]:.6g}, {self.bounds[1]:.6g}]"
        if self.needed_bits is not None:
            out += f"; needs ~{self.needed_bits} bits"
        return out + (f" ({self.note})" if self.note else "")


def all_of(what: str, verdicts: Iterable[Verdict]) -> Verdict:
    """The conjunction of claims: refuted if any is, proved if all are, undecided otherwise.

    ``bounds``/``margin`` are those of the weakest member (smallest lower bound); the members are
    kept in ``witness['parts']``; ``seconds`` is their sum.
    """
    parts = tuple(verdicts)
    if not parts:
        raise ValueError("verdicts must not be empty")
    if any(v.refuted for v in parts):
        status: Status = "refuted"
    else:
        status = "proved" if all(v.proved for v in parts) else "undecided"
    ranked = [v for v in parts if v.bounds is not None]
    weakest = min(ranked, key=lambda v: v.bounds[0]) if ranked else parts[0]
    bits = [v.precision_bits for v in parts if v.precision_bits is not None]
    needed = [v.needed_bits for v in parts if v.needed_bits is not None]
    note = ("" if status != "undecided" else
            f"{sum(not v.proved for v in parts)} of {len(parts)} parts not proved")
    return Verdict(status, what, weakest.margin, weakest.bounds, weakest.measure,
                   max(bits) if bits else None, max(needed) if needed else None,
                   sum(v.seconds for v in parts), {"parts": parts}, note)


# ---------------------------------------------------------------------- outward rounding
def _nearest(q: fmpq) -> float:
    """``q`` rounded to the nearest float (Python's int division is correctly rounded);
    +-inf beyond the float range."""
    try:
        return int(q.p) / int(q.q)
    except OverflowError:
        return math.inf if q > 0 else -math.inf


def exact_fraction(x: float) -> fmpq:
    """The float ``x`` as the rational it is (every finite binary float is one)."""
    return fmpq(*float(x).as_integer_ratio())


def float_down(q: fmpq) -> float:
    """Largest float ``<= q``."""
    f = _nearest(q)
    if f == math.inf:
        return sys.float_info.max
    if math.isfinite(f) and exact_fraction(f) > q:
        f = math.nextafter(f, -math.inf)
    return f


def float_up(q: fmpq) -> float:
    """Smallest float ``>= q``."""
    f = _nearest(q)
    if f == -math.inf:
        return -sys.float_info.max
    if math.isfinite(f) and exact_fraction(f) < q:
        f = math.nextafter(f, math.inf)
    return f


def enclose(q: fmpq) -> tuple[float, float]:
    """Floats ``(lo, hi)`` with ``lo <= q <= hi`` (equal when ``q`` is a float)."""
    return float_down(q), float_up(q)


def arb_exact(x: arb) -> fmpq:
    """An exact arb (a midpoint or an end point) as a rational."""
    man, exp = (int(v) for v in x.man_exp())
    return fmpq(man << exp) if exp >= 0 else fmpq(man, 1 << -exp)


def arb_bounds(x: arb) -> tuple[float, float]:
    """Floats ``(lo, hi)`` enclosing every value of the ball ``x`` (outward rounded)."""
    if not x.is_finite():
        return -math.inf, math.inf
    return float_down(arb_exact(x.lower())), float_up(arb_exact(x.upper()))


def over_norm(x: fmpq, norm2: fmpq, bits: int = 128) -> tuple[float, float]:
    """Floats enclosing ``x / sqrt(norm2)`` (``norm2 > 0``), from a ball of ``bits`` bits."""
    old = ctx.prec
    try:
        ctx.prec = bits
        return arb_bounds(arb(x) / arb(norm2).sqrt())
    finally:
        ctx.prec = old


def timed(fn: Callable[P, Verdict]) -> Callable[P, Verdict]:
    """Decorate a function returning a :class:`Verdict` so that its ``seconds`` is the
    wall-clock time of the whole call (validation and conversion included)."""

    @functools.wraps(fn)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> Verdict:
        t0 = time.perf_counter()
        v = fn(*args, **kwargs)
        return replace(v, seconds=time.perf_counter() - t0)

    return wrapper
