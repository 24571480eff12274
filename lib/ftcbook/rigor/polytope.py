"""Points and segments proved outside a polytope ``P = {x : H x <= h}``, exactly, by Farkas
certificates.

A segment ``x(t) = p + t (q - p)``, ``t in [0, 1]``, misses ``P`` iff (Farkas' lemma) some
``y >= 0`` has ``f(0) = y^T (H p - h) > 0`` and ``f(1) = y^T (H q - h) > 0``: ``f(t) = y^T (H
x(t) - h)`` is affine in ``t``, hence positive on ``[0, 1]``, whereas ``f <= 0`` at every point of
``P``. Conversely the LP ``{t in [0, 1] : H x(t) <= h}`` is infeasible only with such a ``y``.
The book's certificates come from LP duals (the governor's segment exclusion, Sec. 3.2 of
Stoican et al. 2018) and are re-checked here in rationals; without one, or when it fails, the
*exact* one-dimensional feasibility interval of ``t`` decides, giving either a point of ``P`` on
the segment (refuted) or a certificate with at most two non-zero multipliers (proved). A point is
the case ``p = q``.

Every certificate also bounds the distance: for ``x in P``, ``y^T H (x(t) - x) >= f(t) > 0``, so
``||x(t) - x||_inf >= min(f(0), f(1)) / ||H^T y||_1`` (``H^T y = 0`` would mean ``P`` is empty).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from flint import fmpq, fmpq_mat
from numpy.typing import ArrayLike

from ftcbook.rigor.rationals import Dyadic, align, dyadic, pow2
from ftcbook.rigor.verdict import Verdict, enclose, timed

_MEASURE = ("min(y'(Hp - h), y'(Hq - h)) / ||H'y||_1, a lower bound of the inf-norm distance "
            "from the segment to P")
_WHAT = "segment [p, q] outside {H x <= h}"


def _less(a: tuple[int, int], b: tuple[int, int]) -> bool:
    """``a[0]/a[1] < b[0]/b[1]`` for positive denominators."""
    return a[0] * b[1] < b[0] * a[1]


class ExactPolytope:
    """``P = {x : H x <= h}`` held as exact dyadic rationals, for many exclusion proofs.

    Parameters
    ----------
    H : array_like, shape (k, n)
    h : array_like, shape (k,)
    """

    def __init__(self, H: ArrayLike, h: ArrayLike) -> None:
        self.H = dyadic(H, "H", (None, None))
        k, self.dim = self.H.shape
        self.h = dyadic(h, "h", (k,))

    def residual(self, x: Dyadic) -> Dyadic:
        """``H x - h`` (exact)."""
        return self.H @ x - self.h

    def _multipliers(self, y: ArrayLike | None) -> Dyadic | None:
        if y is None:
            return None
        yq = dyadic(y, "y", (self.H.shape[0],))
        if any(v < 0 for v in yq.ints):
            raise ValueError("y must be >= 0 (Farkas multipliers of H x <= h)")
        return yq

    def _certificate(self, y: Dyadic, r0: np.ndarray, r1: np.ndarray, e: int) -> Verdict | None:
        """The proved verdict if the multipliers ``y`` certify (``f(0), f(1) > 0`` for the
        residuals ``r * 2^e``), else ``None``."""
        f0, f1 = int(y.ints @ r0), int(y.ints @ r1)
        if not (f0 > 0 and f1 > 0):
            return None
        wit = {"y": y.to_fmpq(), "f0": fmpq(f0) * pow2(e + y.exp),
               "f1": fmpq(f1) * pow2(e + y.exp)}
        norm = sum(abs(int(v)) for v in y.ints @ self.H.ints)
        if norm == 0:
            return Verdict("proved", _WHAT, witness=wit,
                           note="H'y = 0 and y'h < 0: the polytope is empty")
        m = fmpq(min(f0, f1), norm) * pow2(e - self.H.exp)
        return Verdict("proved", _WHAT, margin=m, bounds=enclose(m), measure=_MEASURE,
                       witness=wit, note="exact rationals")

    def _decide(self, r0: np.ndarray, r1: np.ndarray) -> tuple[Dyadic | None, fmpq | None]:
        """Exact feasibility of ``{t in [0, 1] : r0 + t (r1 - r0) <= 0}`` (integer residuals):
        a certificate ``y`` (at most two non-zeros) when empty, else a feasible ``t``."""
        k = len(r0)
        const = [i for i in range(k) if r0[i] == r1[i] and r0[i] > 0]
        if const:  # a row violated along the whole segment: the best normalised one
            norms = [sum(abs(int(v)) for v in self.H.ints[i]) for i in const]
            best = max(range(len(const)),
                       key=lambda j: fmpq(int(r0[const[j]]), norms[j]) if norms[j] else 0)
            return self._unit({const[best]: 1}), None
        lo, hi, i_lo, i_hi = (0, 1), (1, 1), None, None
        for i in range(k):
            a, b = int(r0[i]), int(r1[i]) - int(r0[i])
            if b > 0 and _less((-a, b), hi):
                hi, i_hi = (-a, b), i
            elif b < 0 and _less(lo, (a, -b)):
                lo, i_lo = (a, -b), i
        if not _less(hi, lo):
            return None, fmpq(*lo)
        if i_hi is None or i_lo is None:
            return self._unit({i_lo if i_hi is None else i_hi: 1}), None
        # lo from row i (slope < 0), hi from row j (slope > 0): cancel t.
        return self._unit({i_lo: int(r1[i_hi]) - int(r0[i_hi]),
                           i_hi: int(r0[i_lo]) - int(r1[i_lo])}), None

    def _unit(self, entries: dict[int, int]) -> Dyadic:
        y = np.zeros(self.H.shape[0], dtype=object)
        for i, v in entries.items():
            y[i] = v
        return Dyadic(y, 0)

    @timed
    def segment_outside(self, p: ArrayLike, q: ArrayLike, y: ArrayLike | None = None) -> Verdict:
        """Prove or refute that the segment ``[p, q]`` misses ``P`` (module docstring).

        What is proved: ``y^T (H p - h) > 0`` and ``y^T (H q - h) > 0`` for the supplied
        ``y >= 0`` or, if it is absent or fails, for an exact ``y`` found from the exact
        ``t``-interval; refuted with an exact ``t`` and point ``x(t)`` in ``P``. ``margin`` is
        the exact ``min(f(0), f(1)) / ||H^T y||_1`` (a lower bound of the inf-norm distance);
        ``witness``: ``y`` (exact; a found ``y`` is integral), ``f0``, ``f1`` (or ``t``,
        ``point``), ``supplied_failed``.
        """
        pq = dyadic(p, "p", (self.dim,))
        qq = dyadic(q, "q", (self.dim,))
        yq = self._multipliers(y)
        (r0, r1), e = align(self.residual(pq), self.residual(qq))
        if yq is not None:
            v = self._certificate(yq, r0, r1, e)
            if v is not None:
                return v
        cert, t = self._decide(r0, r1)
        failed = {"supplied_failed": yq is not None}
        if cert is None:
            P0, Q0 = pq.to_fmpq(), qq.to_fmpq()
            x = [a + t * (b - a) for a, b in zip(P0, Q0, strict=True)]
            res = self.H.to_fmpq() * fmpq_mat(self.dim, 1, x) - fmpq_mat(len(r0), 1,
                                                                       self.h.to_fmpq())
            if any(v > 0 for v in res.entries()):  # pragma: no cover - exact by construction
                raise AssertionError("exact interval test returned a point outside P")
            return Verdict("refuted", _WHAT, witness={"t": t, "point": x, **failed},
                           note="exact point of P on the segment")
        v = self._certificate(cert, r0, r1, e)
        if v is None:  # pragma: no cover - exact by construction
            raise AssertionError("exact interval test returned an invalid certificate")
        note = "; the supplied y does not certify" if yq is not None else ""
        return replace(v, witness={**v.witness, **failed}, note=v.note + note)

    def point_outside(self, p: ArrayLike, y: ArrayLike | None = None) -> Verdict:
        """Prove or refute ``p not in P``: the segment ``[p, p]``; a certificate is any ``y >= 0``
        with ``y^T (H p - h) > 0`` (one violated row ``i`` gives ``y = e_i``)."""
        return replace(self.segment_outside(p, p, y), what="p outside {H x <= h}")


def prove_segment_outside(H: ArrayLike, h: ArrayLike, p: ArrayLike, q: ArrayLike,
                          y: ArrayLike | None = None) -> Verdict:
    """:meth:`ExactPolytope.segment_outside` for one segment."""
    return ExactPolytope(H, h).segment_outside(p, q, y)


def prove_point_outside(H: ArrayLike, h: ArrayLike, p: ArrayLike,
                        y: ArrayLike | None = None) -> Verdict:
    """:meth:`ExactPolytope.point_outside` for one point."""
    return ExactPolytope(H, h).point_outside(p, y)
