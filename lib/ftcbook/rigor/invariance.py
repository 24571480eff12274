"""Robust positive invariance and the certified accuracy of the mRPI approximation, proved exactly.

:func:`prove_rpi` decides ``A Omega (+) B W subset Omega`` (Definition 1 of Stoican et al. 2018)
for zonotopes in exact arithmetic: the test of :func:`ftcbook.sets.invariance.verify_rpi`,
``min_a h_Omega(a) - h_{A Omega}(a) - h_{BW}(a) - |a.shift| >= 0`` over the facet normals of
``Omega``, evaluated on exact integer normals (:func:`~ftcbook.rigor.zonotopes.facet_normals`)
with exact support functions, so the verdict is exact either way: the float data of ``A``, ``B``,
``W`` and ``Omega`` *are* rationals, and it is about them that the verdict speaks.

:func:`prove_mrpi_eps` re-checks the accuracy certificate of Algorithm 1 of Rakovic, Kerrigan,
Kouramas & Mayne (2005) as :func:`ftcbook.sets.invariance.mrpi_outer` computes it: ``A^s W0
subset alpha W0`` (``W0 = B W`` centred) and ``eps >= alpha/(1-alpha) max_j h_{F_s}(+-e_j)`` with
``F_s = (+)_{i<s} A^i W0``, for the exact powers ``A^i``.
"""

from __future__ import annotations

import numpy as np
from flint import fmpq
from numpy.typing import ArrayLike

from ftcbook.book.checks import in_interval, integer, positive
from ftcbook.rigor.rationals import Dyadic, align, dyadic, rationals
from ftcbook.rigor.verdict import Verdict, enclose, exact_fraction, over_norm, timed
from ftcbook.rigor.zonotopes import (
    MAX_EXACT_SUBSETS,
    ExactZonotope,
    abs_sums,
    dots,
    facet_normals,
)
from ftcbook.sets.zonotope import Zonotope


def _system(A: ArrayLike, W: Zonotope, B: ArrayLike | None) -> tuple[Dyadic, ExactZonotope]:
    """Exact ``A`` (square) and ``B W`` in the state space (``ValueError`` naming the argument)."""
    Aq = dyadic(A, "A", (None, None))
    n = Aq.shape[0]
    if Aq.shape != (n, n):
        raise ValueError(f"A must be a square matrix; got shape {Aq.shape}")
    Wq = ExactZonotope.of(W, "W")
    if B is None:
        if Wq.dim != n:
            raise ValueError(f"W has dimension {Wq.dim}; expected {n} to match A (or pass B)")
        return Aq, Wq
    return Aq, Wq.linear_map(dyadic(B, "B", (n, Wq.dim)))


def _inflation(den: list[fmpq], num: list[fmpq]) -> fmpq | None:
    """Smallest ``gamma`` with ``gamma den_k >= num_k`` for all ``k`` (``None`` if none)."""
    if any(d < 0 or (d == 0 and q > 0) for d, q in zip(den, num, strict=True)):
        return None
    return max((q / d for d, q in zip(den, num, strict=True) if d > 0), default=fmpq(0))


@timed
def prove_rpi(A: ArrayLike, W: Zonotope, Omega: Zonotope, B: ArrayLike | None = None,
              max_subsets: int = MAX_EXACT_SUBSETS) -> Verdict:
    """Prove or refute ``A Omega (+) B W subset Omega`` exactly (``Omega`` robust positively
    invariant for ``x+ = A x + B d``, ``d in W``; Definition 1 of Stoican et al. 2018).

    What is proved: for the rationals that the float arrays hold, ``h_{A Omega (+) BW}(a) <=
    h_Omega(a)`` on every facet normal ``a`` of ``Omega`` (proved), which is equivalent to the
    inclusion, or ``>`` on one of them (refuted, that normal in the witness). No tolerance: a set
    that is invariant only up to rounding is refuted.

    Parameters
    ----------
    A : array_like, shape (n, n)
    W : Zonotope
        Disturbance set, in ``R^n`` (``B=None``) or ``R^p``.
    Omega : Zonotope
        Full-dimensional candidate in ``R^n``.
    B : array_like, shape (n, p), optional
        Disturbance matrix (as :func:`ftcbook.sets.invariance.verify_rpi`).
    max_subsets : int
        Limit of the exact facet enumeration for ``n >= 3``
        (:func:`~ftcbook.rigor.zonotopes.facet_normals`); the plane has one normal per merged
        generator and no limit.

    Returns
    -------
    Verdict
        ``bounds`` enclose the invariance margin of ``verify_rpi``: ``min_a (h_Omega(a) -
        h_{A Omega (+) BW}(a)) / ||a||_2``, the distance by which the worst facet is kept (or
        crossed); ``margin`` is a rational lower bound of it. ``witness``: ``normal`` (the worst
        facet's primitive integer normal ``a``, one of ``+-a``), ``slack`` (its exact
        ``h_Omega(a) - h_{A Omega (+) BW}(a)`` over both signs, unnormalised), ``facets``
        (normals tested) and ``inflation``: the exact smallest ``gamma`` such that ``c +
        gamma (Omega - c)`` is RPI (``<= 1`` iff proved; ``None`` if no scaling about the centre
        ``c`` works).

    Raises
    ------
    ValueError
        On NaN/inf or ill-shaped input, a lower-dimensional ``Omega``, or too many subsets.
    """
    integer(max_subsets, "max_subsets", 1)
    Aq, BW = _system(A, W, B)
    Om = ExactZonotope.of(Omega, "Omega")
    if Om.dim != Aq.shape[0]:
        raise ValueError(f"Omega must have dimension {Aq.shape[0]} to match A; got {Om.dim}")
    Om = Om.merged()
    N = facet_normals(Om.generators, max_subsets)
    hG = abs_sums(N, Om.generators)
    hAG = abs_sums(N, Aq @ Om.generators)
    hW = abs_sums(N, BW.generators)
    shift = dots(N, Om.center - Aq @ Om.center - BW.center)
    (g, ag, w, t), e = align(hG, hAG, hW, shift)
    den = rationals(g - ag, e)
    num = rationals(w + abs(t), e)
    slack = [d - q for d, q in zip(den, num, strict=True)]
    norm2 = [sum(int(x) ** 2 for x in a) for a in N.tolist()]
    worst = min(range(len(slack)), key=lambda k: slack[k] * abs(slack[k]) / norm2[k])
    lo, hi = over_norm(slack[worst], fmpq(norm2[worst]))
    ok = slack[worst] >= 0
    return Verdict(
        "proved" if ok else "refuted", "A Omega (+) B W subset Omega",
        margin=exact_fraction(lo), bounds=(lo, hi),
        measure="invariance margin min_a (h_Omega(a) - h_{A Omega (+) BW}(a)) / ||a||_2",
        witness={"normal": tuple(int(x) for x in N[worst]), "slack": slack[worst],
                 "facets": len(slack), "inflation": _inflation(den, num)},
        note=f"exact rationals, {len(slack)} exact facet normals")


def _powers(Aq: Dyadic, G: Dyadic, s: int) -> tuple[fmpq, Dyadic]:
    """``max_j sum_{i<s} ||e_j^T A^i G||_1`` (exact) and ``A^s G``."""
    rows = [fmpq(0)] * G.shape[0]
    P = G
    for _ in range(s):
        sums = rationals(np.asarray(np.abs(P.ints).sum(axis=1), dtype=object), P.exp)
        rows = [r + x for r, x in zip(rows, sums, strict=True)]
        P = Aq @ P
    return max(rows), P


@timed
def prove_mrpi_eps(A: ArrayLike, W: Zonotope, s: int, eps: float, alpha: float | None = None,
                   B: ArrayLike | None = None) -> Verdict:
    """Prove or refute the accuracy certificate of Algorithm 1 (Rakovic et al. 2005, eqs. (5)
    and (9)), exactly, for the ``s``, ``alpha`` and ``eps`` that
    :func:`ftcbook.sets.invariance.mrpi_outer` returns (method ``'rkkm2005'``).

    What is proved, with ``W0 = B W - c`` (centred, full-dimensional) and the exact powers of
    ``A``: (i) ``A^s W0 subset alpha W0`` and ``alpha < 1``, which make ``(1-alpha)^{-1} F_s``
    RPI and ``F_inf subset (1-alpha)^{-1} F_s`` (``F_s = (+)_{i<s} A^i W0``); (ii) ``eps >=
    alpha/(1-alpha) max_j h_{F_s}(+-e_j)``, which gives ``(1-alpha)^{-1} F_s subset F_inf (+)
    B_inf(eps)``. Both are about the exact construction with these ``s`` and ``alpha``; the
    returned ``Omega`` is that set computed in floats (and with near-parallel generators merged),
    whose invariance :func:`prove_rpi` proves separately.

    Parameters
    ----------
    A : array_like, shape (n, n)
    W : Zonotope
    s : int
        Number of terms, ``>= 1``.
    eps : float
        The certified accuracy to prove, ``> 0``.
    alpha : float, optional
        The contraction to prove; ``None`` uses the exact smallest one, ``alpha* = max_a
        h_{A^s W0}(a) / h_{W0}(a)`` over the facets of ``W0`` (the float ``alpha`` of
        ``mrpi_outer`` can fall below ``alpha*`` by rounding, and then (i) is refuted).
    B : array_like, shape (n, p), optional

    Returns
    -------
    Verdict
        ``margin`` is the exact ``eps - alpha/(1-alpha) max_j h_{F_s}(+-e_j)`` when (i) holds;
        ``witness``: ``alpha_exact`` (``alpha*``), ``alpha`` (the one tested), ``alpha_holds``
        (whether (i) holds), ``bound`` (the right side of (ii)) and ``eps_exact``
        (``alpha*/(1-alpha*) max_j h_{F_s}(+-e_j)``, the best ``eps`` provable with ``s``).

    Raises
    ------
    ValueError
        On ill-shaped or non-finite input, ``s < 1``, ``eps <= 0``, ``alpha`` outside
        ``[0, 1)``, or a ``B W`` that is not full-dimensional (method ``'rkkm2005+tail'``).
    """
    s = integer(s, "s", 1)
    eps_q = exact_fraction(positive(eps, "eps"))
    a_in = None if alpha is None else exact_fraction(in_interval(alpha, "alpha", 0, 1,
                                                                 (True, False)))
    Aq, BW = _system(A, W, B)
    G = BW.merged().generators
    try:
        N = facet_normals(G)
    except ValueError as err:
        raise ValueError(f"B W must be full-dimensional for the certificate of Algorithm 1 "
                         f"(the tail method is not covered): {err}") from err
    M, As = _powers(Aq, G, s)
    ratios = [x / y for x, y in zip(abs_sums(N, As).to_fmpq(), abs_sums(N, G).to_fmpq(),
                                    strict=True)]
    a_star = max(ratios)
    a = a_star if a_in is None else a_in
    holds = a >= a_star and a < 1
    bound = a / (1 - a) * M if a < 1 else None
    margin = eps_q - bound if holds else None
    what = f"A^{s} W0 subset alpha W0 and eps >= alpha/(1-alpha) max_j h_F{s}(+-e_j)"
    if not holds:
        why = "alpha >= 1" if a >= 1 else "A^s W0 is not inside alpha W0 (alpha < alpha*)"
    else:
        why = "eps is below the bound" if margin < 0 else ""
    return Verdict(
        "proved" if holds and margin >= 0 else "refuted", what, margin=margin,
        bounds=None if margin is None else enclose(margin),
        measure="eps - alpha/(1-alpha) max_j h_{F_s}(+-e_j)",
        witness={"alpha_exact": a_star, "alpha": a, "alpha_holds": holds, "bound": bound,
                 "eps_exact": a_star / (1 - a_star) * M if a_star < 1 else None},
        note="exact rationals" + (f"; {why}" if why else ""))
