"""How small an invariant set can be: lower bounds on support functions, for the scales of
Figs. 2a/2b of the governor paper (Stoican et al., IFAC SAFEPROCESS 2018).

For ``x+ = F x + G d`` with ``F`` stable and ``d`` in a zonotope ``D = c + Gd xi``, every
bounded robust positively invariant set contains the minimal one, ``F_inf = (+)_{j>=0} F^j G D``
(Definition 1; Kolmanovsky & Gilbert 1998), hence every such set has support at least that of
the finite sum ``F_s``:

    h_{F_s}(a) = sum_{j<s} ( a^T F^j G c + ||a^T F^j G Gd||_1 )  <=  h_Omega(a).

:func:`support_lower_bound` evaluates it; :func:`smallest_halfwidth_over_poles` minimises it
over the observer gains that place the error poles (5) on a grid of a pole range, to say whether
*any* admissible gain could give a set that fits a figure's axes; :func:`fig2_scales` gathers
the numbers for the paper's example.
"""

from __future__ import annotations

from itertools import combinations_with_replacement

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, integer
from ftcbook.control.linear_design import observer_gain
from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.example import OBSERVER_POLE_RANGE
from ftcbook.sets.zonotope import Zonotope

PRINTED_AXES = {"2a": ((-0.5, 0.5), (-0.5, 0.5)), "2b": ((-3.0, 3.0), (-3.0, 2.5)),
                "3": ((-35.0, 35.0), (-35.0, 20.0))}
"""Axis ranges ``((x_lo, x_hi), (y_lo, y_hi))`` of Figs. 2a, 2b and 3 as the tick labels of the
scan give them (Fig. 3: the highest legible tick of its vertical axis is 20)."""


def _terms(F: NDArray, Gc: NDArray, Gg: NDArray, D: NDArray, terms: int) -> NDArray:
    """``sum_{j<terms} a^T F^j Gc + ||a^T F^j Gg||_1`` for a batch: ``F`` (P, n, n), ``Gc``
    (P, n), ``Gg`` (P, n, g), directions ``D`` (k, n); result (P, k)."""
    V = np.broadcast_to(D, (F.shape[0],) + D.shape).copy()         # rows a^T F^j
    total = np.zeros(V.shape[:2])
    for _ in range(terms):
        total += np.einsum("pkn,pn->pk", V, Gc) + np.abs(V @ Gg).sum(axis=2)
        V = V @ F
    return total


def support_lower_bound(F: ArrayLike, G: ArrayLike, disturbance: Zonotope,
                        directions: ArrayLike, terms: int = 800) -> NDArray[np.float64]:
    """``h_{F_s}(a)`` for ``s = terms``, per direction: a lower bound on the support of every
    bounded RPI set of ``x+ = F x + G d``, ``d in disturbance`` (module docstring)."""
    F = finite_array(F, "F")
    n = F.shape[0]
    if F.shape != (n, n):
        raise ValueError(f"F must be square; got shape {F.shape}")
    G = finite_array(G, "G", (n, disturbance.dim))
    D = finite_array(directions, "directions")
    D = D[None, :] if D.ndim == 1 else D
    if D.shape[1] != n:
        raise ValueError(f"directions must have {n} columns; got shape {D.shape}")
    integer(terms, "terms", 1)
    if np.max(np.abs(np.linalg.eigvals(F))) >= 1:
        raise ValueError("F must be stable (spectral radius < 1) for a bounded RPI set")
    return _terms(F[None], (G @ disturbance.center)[None], (G @ disturbance.generators)[None],
                  D, terms)[0]


def smallest_halfwidth_over_poles(A: ArrayLike, C: ArrayLike, E: ArrayLike, noise: Zonotope,
                                  disturbance: Zonotope, direction: ArrayLike,
                                  pole_range: tuple[float, float], n_grid: int = 51,
                                  terms: int = 800) -> tuple[float, NDArray[np.float64]]:
    """Smallest :func:`support_lower_bound` of the estimation error (5) along ``direction``
    over the gains ``L`` placing the poles of ``A - L C`` on a grid of ``pole_range``.

    The error obeys ``x~+ = (A - L C) x~ + [-L, E] (eta, w)``; each multiset of ``n`` real
    poles from ``n_grid`` equally spaced values (repeated poles included) gives one gain
    (:func:`ftcbook.control.linear_design.observer_gain`). Returns the smallest bound and its
    poles. A grid minimum: the bound at other poles of the range is not checked.
    """
    A = finite_array(A, "A")
    n = A.shape[0]
    C = np.atleast_2d(finite_array(C, "C"))
    E = finite_array(E, "E").reshape(n, -1)
    lo, hi = finite_array(pole_range, "pole_range", (2,))
    if not -1 < lo <= hi < 1:
        raise ValueError(f"pole_range must satisfy -1 < low <= high < 1; got {pole_range!r}")
    integer(n_grid, "n_grid", 2)
    a = finite_array(direction, "direction", (n,))
    d = noise.cartesian_product(disturbance)
    poles = np.array(list(combinations_with_replacement(np.linspace(lo, hi, n_grid), n)))
    gains = np.stack([observer_gain(A, C, p) for p in poles])         # (P, n, p)
    F = A[None] - gains @ C[None]
    Gfull = np.concatenate([-gains, np.broadcast_to(E, (len(poles),) + E.shape)], axis=2)
    h = _terms(F, Gfull @ d.center, Gfull @ d.generators, a[None], terms)[:, 0]
    k = int(np.argmin(h))
    return float(h[k]), poles[k]


def fig2_scales(design: FDIDesign, sensor: int = 1) -> dict[str, object]:
    """The numbers behind the scale of Figs. 2a/2b for a design (module docstring).

    Returns ``halfwidth`` (of ``S~^sensor`` along ``x~_1``), ``lower`` (the bound of every RPI
    set of that error there), ``best`` and ``best_poles`` (:func:`smallest_halfwidth_over_poles`
    over the paper's pole range), ``projections`` (half-widths of the projections of
    ``S^tau_z`` on its blocks, largest per component) and ``projection_lower`` (the bound of
    every RPI set of (12) on the newest block).
    """
    i = integer(sensor, "sensor", 0, design.n_sensors - 1)
    e1 = np.eye(design.n)[0]
    F = design.A - design.L[i] @ design.C[i]
    G = np.hstack([-design.L[i], design.E])
    d = design.V[i].cartesian_product(design.W)
    best, poles = smallest_halfwidth_over_poles(design.A, design.C[i], design.E, design.V[i],
                                                design.W, e1, OBSERVER_POLE_RANGE)
    D_z = design.estimation_box.cartesian_product(design.W)
    return {"halfwidth": float(design.estimation[i].Omega.interval_hull()[1][0]),
            "lower": float(support_lower_bound(F, G, d, e1)[0]),
            "best": best, "best_poles": poles,
            "projections": np.max([P.interval_hull()[1] for P in design.tracking_projections],
                                  axis=0),
            "projection_lower": support_lower_bound(design.Gamma, design.Psi, D_z,
                                                    np.eye(design.n, design.n * design.tau))}
