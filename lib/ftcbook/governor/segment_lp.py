"""The inner LP (25) of a segment and its dual (26) (governor paper, Sec. 3.2).

The LP (25) of a segment ``[a, b]`` and an obstacle ``{H zeta <= h}`` (``h > 0``),

    lambda* = min {lambda : H (alpha a + (1 - alpha) b) <= lambda h, 0 <= alpha <= 1},

is the smallest gauge of the obstacle along the segment, and the segment misses the closed
obstacle iff ``lambda* > 1``. We drop the paper's (25b) ``1 <= lambda`` (with it the LP is a
feasibility test whose value is ``max(1, lambda*)``, which cannot tell "touches" from "misses").
Its LP dual, with ``mu >= 0`` for the ``N_i`` facet rows and ``nu >= 0`` for ``alpha <= 1``
(``alpha >= 0`` kept as a sign constraint), is (:func:`segment_dual_lp`)

    max_{mu, nu}  mu' H b - nu   s.t.  h' mu = 1,  mu' H (a - b) + nu >= 0,  mu, nu >= 0.

The LP is feasible and bounded (gauge >= 0 on a bounded polytope), so strong duality holds and
``lambda* >= 1 + margin`` iff some dual-feasible ``(mu, nu)`` has value ``>= 1 + margin``
(weak duality gives "if", strong duality "only if"; :func:`dual_certificate_holds`). The
minimum of the convex piecewise-linear gauge along the segment also has a closed form
(:func:`min_gauge_on_segment`), used to check plans without a solver.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog

from ftcbook.book.checks import finite, finite_array, nonnegative
from ftcbook.governor.obstacles import Polytope


class LPFailure(RuntimeError):
    """The LP (25) or its dual did not solve to optimality (HiGHS status attached)."""


@dataclass(frozen=True)
class SegmentLP:
    """Solution of the LP (25) of one segment: ``lambda_``, ``alpha`` and its dual (mu, nu)."""

    lambda_: float
    alpha: float
    mu: NDArray[np.float64]
    nu: float


def _segment(P: Polytope, a: ArrayLike,
             b: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The end points ``a``, ``b`` as finite vectors of ``P``'s dimension."""
    d = P.H.shape[1]
    return finite_array(a, "a", (d,)), finite_array(b, "b", (d,))


def segment_lp(P: Polytope, a: ArrayLike, b: ArrayLike, printed: bool = False) -> SegmentLP:
    """Solve the LP (25) for the segment ``alpha a + (1 - alpha) b``, ``alpha in [0, 1]``.

    ``min lambda s.t. H (b + alpha (a - b)) <= lambda h, 0 <= alpha <= 1`` (the paper's (25b)
    ``1 <= lambda`` dropped, module docstring; ``printed=True`` keeps it, so that
    ``lambda* = max(1, gauge)``). HiGHS; the multipliers of the facet rows and of
    ``alpha <= 1`` are returned as ``mu >= 0``, ``nu >= 0``.

    Raises
    ------
    LPFailure
        If HiGHS does not report an optimal solution.
    """
    a, b = _segment(P, a, b)
    Hd = P.H @ (a - b)
    # variables (alpha, lambda); rows: alpha H d - lambda h <= -H b
    A_ub = np.column_stack([Hd, -P.h])
    floor = 1.0 if printed else None
    res = linprog(c=[0.0, 1.0], A_ub=A_ub, b_ub=-(P.H @ b),
                  bounds=[(0.0, 1.0), (floor, None)], method="highs")
    if res.status != 0:
        raise LPFailure(f"LP (25) failed: HiGHS status {res.status} ({res.message})")
    mu = np.maximum(-np.asarray(res.ineqlin.marginals), 0.0)
    nu = max(-float(res.upper.marginals[0]), 0.0)
    return SegmentLP(lambda_=float(res.x[1]), alpha=float(res.x[0]), mu=mu, nu=nu)


def segment_dual_lp(P: Polytope, a: ArrayLike, b: ArrayLike) -> SegmentLP:
    """Solve the dual of (25) explicitly (module docstring) and return its value and (mu, nu).

    ``max mu' H b - nu s.t. h' mu = 1, mu' H (a - b) + nu >= 0, mu >= 0, nu >= 0``; the value
    equals ``lambda*`` of :func:`segment_lp` by strong duality (``alpha`` is NaN here).

    Raises
    ------
    LPFailure
        If HiGHS does not report an optimal solution.
    """
    a, b = _segment(P, a, b)
    Nf = P.H.shape[0]
    c = -np.concatenate([P.H @ b, [-1.0]])
    A_ub = -np.concatenate([P.H @ (a - b), [1.0]])[None, :]
    A_eq = np.concatenate([P.h, [0.0]])[None, :]
    res = linprog(c=c, A_ub=A_ub, b_ub=[0.0], A_eq=A_eq, b_eq=[1.0],
                  bounds=[(0.0, None)] * (Nf + 1), method="highs")
    if res.status != 0:
        raise LPFailure(f"dual of LP (25) failed: HiGHS status {res.status} ({res.message})")
    return SegmentLP(lambda_=-float(res.fun), alpha=float("nan"), mu=res.x[:Nf],
                     nu=float(res.x[Nf]))


def dual_certificate_holds(P: Polytope, a: ArrayLike, b: ArrayLike, mu: ArrayLike, nu: float,
                           level: float = 1.0, tol: float = 1e-9) -> bool:
    """Whether ``(mu, nu)`` is dual feasible for (25) with value ``>= level`` (up to ``tol``):
    then, by weak duality, ``lambda* >= level`` and (``level > 1``) the segment misses ``P``."""
    a, b = _segment(P, a, b)
    mu = finite_array(mu, "mu")
    finite(nu, "nu")
    finite(level, "level")
    nonnegative(tol, "tol")
    return bool(np.all(mu >= -tol) and nu >= -tol and abs(P.h @ mu - 1.0) <= tol
                and mu @ P.H @ (a - b) + nu >= -tol and mu @ P.H @ b - nu >= level - tol)


def min_gauge_on_segment(P: Polytope, a: ArrayLike, b: ArrayLike) -> float:
    """``lambda* = min_{alpha in [0,1]} max_j H_j (b + alpha (a - b)) / h_j`` (LP (25)), exactly.

    The objective is convex and piecewise linear in ``alpha``: its minimum is at ``alpha in
    {0, 1}`` or at a crossing of two pieces; all are evaluated (``O(N_f^2)``, no solver).
    """
    a, b = _segment(P, a, b)
    G = P.H / P.h[:, None]
    c0, c1 = G @ b, G @ (a - b)  # piece j: c0_j + alpha c1_j
    dc = c1[:, None] - c1[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        al = (c0[None, :] - c0[:, None]) / dc
    cand = np.concatenate([[0.0, 1.0], al[np.isfinite(al) & (al > 0) & (al < 1)]])
    return float(np.min(np.max(c0[None, :] + cand[:, None] * c1[None, :], axis=1)))
