"""The observer gains of the example, matched to their sensors (Sec. 4, eq. (31)).

The governor paper prints three Luenberger gains (4a) "with poles assigned between 0.9 and 0.95"
without a legible sensor label; :func:`match_printed_gains` pairs them with the sensors by the
error poles (5) they give and recovers the poles whose pole placement rounds to each of them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import permutations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, integer
from ftcbook.control.linear_design import observer_gain
from ftcbook.fdi import example as ex


@dataclass(frozen=True)
class GainMatch:
    """A printed observer gain matched to the sensor whose error poles it places in range.

    Attributes
    ----------
    printed_index : int
        Position of the gain in :data:`ftcbook.fdi.example.PRINTED_OBSERVER_GAINS`.
    sensor : int
        Sensor index (0-based; the paper's sensor ``sensor + 1``).
    gain : ndarray, shape (n, p)
        The printed gain ``L``.
    poles : ndarray of complex, shape (n,)
        Eigenvalues of ``A - L C^sensor`` with the printed gain (sorted).
    range_violation : float
        Largest distance of a pole outside the stated range (0 inside, inf if complex).
    reproducing_poles : ndarray, shape (n,)
        ``poles`` rounded to the fewest decimals whose pole-placement gain
        (:func:`ftcbook.control.linear_design.observer_gain`) rounds back to the printed gain.
    redesigned_gain : ndarray, shape (n, p)
        That pole-placement gain, unrounded.
    """

    printed_index: int
    sensor: int
    gain: NDArray[np.float64]
    poles: NDArray[np.complex128]
    range_violation: float
    reproducing_poles: NDArray[np.float64]
    redesigned_gain: NDArray[np.float64]


def observer_error_poles(A: ArrayLike, L: ArrayLike, C: ArrayLike) -> NDArray[np.complex128]:
    """Eigenvalues of ``A - L C``, the poles of the estimation error (5), sorted by real part."""
    A = finite_array(A, "A")
    L = np.atleast_2d(finite_array(L, "L"))
    C = np.atleast_2d(finite_array(C, "C"))
    n = A.shape[0]
    if A.shape != (n, n) or L.shape[0] != n or C.shape != (L.shape[1], n):
        raise ValueError(f"expected A (n, n), L (n, p), C (p, n); got {A.shape}, {L.shape}, "
                         f"{C.shape}")
    return np.sort_complex(np.linalg.eigvals(A - L @ C))


def pole_range_violation(poles: ArrayLike, pole_range: tuple[float, float]) -> float:
    """How far real poles fall outside ``[lo, hi]`` (0 if inside; inf if any pole is complex)."""
    if isinstance(poles, (str, bytes)):
        raise TypeError(f"poles must be numbers; got {poles!r}")
    p = np.asarray(poles, dtype=complex)
    if p.ndim != 1 or p.size == 0 or not np.all(np.isfinite(p)):
        raise ValueError(f"poles must be a non-empty finite vector; got {poles!r}")
    lo, hi = finite_array(pole_range, "pole_range", (2,))
    if np.any(np.abs(p.imag) > 1e-9):
        return float("inf")
    r = p.real
    return float(max(0.0, np.max(lo - r), np.max(r - hi)))


def match_printed_gains(A: ArrayLike = ex.A, C: Sequence[ArrayLike] = ex.C,
                        gains: Sequence[ArrayLike] = ex.PRINTED_OBSERVER_GAINS,
                        pole_range: tuple[float, float] = ex.OBSERVER_POLE_RANGE,
                        gain_decimals: int = 3) -> tuple[GainMatch, ...]:
    """Assign each printed gain to a sensor by the poles it places (Sec. 4, eq. (31)).

    The paper prints three gains "with poles assigned between 0.9 and 0.95" but the OCR of the
    sensor labels is scrambled. For every pairing of gains with sensors (all permutations) the
    total :func:`pole_range_violation` is computed; the pairing with the smallest total wins and
    must be unique. For each match, the poles are rounded to 1, 2, ... decimals until
    pole placement by :func:`ftcbook.control.linear_design.observer_gain` gives a gain that rounds
    (to ``gain_decimals``) to the printed one: those are the poles the authors placed.

    Returns
    -------
    tuple of GainMatch
        Ordered by sensor.

    Raises
    ------
    ValueError
        If the numbers of gains and sensors differ, no pairing keeps every gain finite-violation
        (real poles), or two pairings tie.
    """
    integer(gain_decimals, "gain_decimals", low=1)
    A = np.asarray(A, dtype=float)
    gains = [np.atleast_2d(np.asarray(g, dtype=float)) for g in gains]
    C = [np.atleast_2d(np.asarray(c, dtype=float)) for c in C]
    if len(gains) != len(C):
        raise ValueError(f"expected one gain per sensor; got {len(gains)} gains, {len(C)} sensors")
    cost = np.array([[pole_range_violation(observer_error_poles(A, g, c), pole_range)
                      for c in C] for g in gains])
    totals = {perm: sum(cost[j, perm[j]] for j in range(len(gains)))
              for perm in permutations(range(len(C)))}
    best = min(totals.values())
    winners = [p for p, v in totals.items() if v == best]
    if not np.isfinite(best):
        raise ValueError("no assignment of the printed gains gives real error poles for every "
                         "sensor; the gains do not come from real pole placement")
    if len(winners) > 1:
        raise ValueError(f"the assignment of printed gains to sensors is ambiguous: {winners}")
    perm = winners[0]
    out = []
    for j, g in enumerate(gains):
        i = perm[j]
        poles = observer_error_poles(A, g, C[i])
        for d in range(1, 7):
            cand = np.round(poles.real, d)
            try:
                L = observer_gain(A, C[i], cand)
            except ValueError:
                continue
            if np.array_equal(np.round(L, gain_decimals), np.round(g, gain_decimals)):
                break
        else:
            cand, L = poles.real, observer_gain(A, C[i], poles.real)
        out.append(GainMatch(j, i, g, poles, float(cost[j, i]), cand, L))
    return tuple(sorted(out, key=lambda m: m.sensor))


def paper_observer_gains(source: str = "printed") -> tuple[NDArray[np.float64], ...]:
    """Observer gains of the example in sensor order.

    ``source='printed'`` gives the printed gains as matched by :func:`match_printed_gains`;
    ``'redesigned'`` the unrounded pole-placement gains for the reproducing poles.
    """
    matches = match_printed_gains()
    if source == "printed":
        return tuple(m.gain for m in matches)
    if source == "redesigned":
        return tuple(m.redesigned_gain for m in matches)
    raise ValueError(f"source must be 'printed' or 'redesigned'; got {source!r}")
