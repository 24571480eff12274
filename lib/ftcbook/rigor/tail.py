"""The tail construction of :func:`ftcbook.sets.invariance.mrpi_outer`, proved exactly.

When the disturbance set ``W0 = B W - c`` is not full-dimensional (the lifted tracking error
``S^tau_z`` of Sec. 2.3, with ``B = Psi`` of rank 3 in ``R^4``), ``mrpi_outer`` (method
``'rkkm2005+tail'``) returns ``Omega = c* + F_s (+) A^s X`` with ``F_s = (+)_{i<s} A^i W0``,
``X = (1-a)^{-1} (+)_{j<s_x} A^j W'``, ``W' = W0 (+) r B_inf`` and ``A^{s_x} W' subset a W'``.
Its float set has hundreds of generators in ``R^4`` (millions of facet subsets), so the direct
test of :func:`ftcbook.rigor.invariance.prove_rpi` is out of reach. The construction is proved
instead, in exact rationals, for the float data ``A``, ``B``, ``W`` and the same ``s``, ``s_x``:

1. ``A^{s_x} W' subset a W'`` with ``a < 1``, on the exact facets of ``W'`` (a few generators).
   Then ``X`` is RPI for ``W'`` (Rakovic et al. 2005, Theorem 1 with ``alpha = a``), and since
   ``W0 subset W'`` and ``A F_s (+) W0 = F_s (+) A^s W0``, the exact ``Omega_e = c* + F_s (+)
   A^s X`` satisfies ``A Omega_e (+) W0 subset Omega_e``: it is RPI and contains ``F_inf``.
2. ``Omega_e subset F_inf (+) B_inf(eps_e)`` with ``eps_e = max_j h_{A^s X}(+-e_j)`` (exact),
   since ``c* + F_s subset F_inf``.
3. ``Omega_e subset Omega (+) box(delta)`` for the float ``Omega``, with ``delta`` bounded exactly:
   each exact generator ``g`` is written ``lambda m + e`` for the float generator ``m`` it was
   merged into (nearest direction; ``sum |lambda| <= 1`` per ``m``, exactly), and ``delta`` adds
   the ``|e|`` and the centre's error. This covers the rounding of the float products and the
   near-parallel merging of :meth:`~ftcbook.sets.zonotope.Zonotope.reduce_parallel`.

So the float set, enlarged by ``delta`` per coordinate, contains the minimal RPI set: the
property the residual bounds use.
"""

from __future__ import annotations

import math

import numpy as np
from flint import fmpq, fmpq_mat
from numpy.typing import ArrayLike, NDArray

from ftcbook.rigor.rationals import Dyadic, dyadic, rationals
from ftcbook.rigor.verdict import Verdict, exact_fraction, timed
from ftcbook.rigor.zonotopes import ExactZonotope, abs_sums, facet_normals
from ftcbook.sets.invariance import AUX_ALPHA, MRPIOuter
from ftcbook.sets.zonotope import Zonotope, direction_keys, unit_signed_columns

MAX_SX = 10_000
"""Largest ``s_x`` the exact search of step 1 tries."""


def _floats(D: Dyadic) -> NDArray[np.float64]:
    """Nearest-ish floats of a dyadic array whose integers may exceed the float range."""
    out = np.empty(D.shape)
    flat = out.reshape(-1)
    for k, v in enumerate(D.ints.ravel().tolist()):
        v = int(v)
        cut = max(0, abs(v).bit_length() - 60)
        flat[k] = math.ldexp(v >> cut if v >= 0 else -((-v) >> cut), cut + D.exp)
    return out


def _fmpq_columns(D: Dyadic, scale: fmpq | None = None) -> list[list[fmpq]]:
    """The columns of ``D`` times ``scale`` as lists of exact rationals."""
    n, m = D.shape
    vals = rationals(D.ints, D.exp)
    scale = fmpq(1) if scale is None else scale
    return [[vals[i * m + j] * scale for i in range(n)] for j in range(m)]


def _alpha(N: NDArray[np.object_], As: Dyadic, G: Dyadic) -> fmpq:
    """``max_a h_{A^s W'}(a) / h_{W'}(a)`` over the normals ``N`` of ``W' = G B_inf``."""
    return max(x / y for x, y in zip(abs_sums(N, As).to_fmpq(), abs_sums(N, G).to_fmpq(),
                                     strict=True))


def _directions(G: NDArray[np.float64]) -> NDArray[np.float64]:
    """The keys by which :meth:`Zonotope.reduce_parallel` groups the columns of ``G``."""
    return direction_keys(unit_signed_columns(G, np.sqrt(np.einsum("ij,ij->j", G, G))))


def _delta(columns: list[list[fmpq]], M: NDArray[np.float64]) -> list[fmpq]:
    """Exact ``sum |e|`` per coordinate for ``g = lambda m + e``: each exact generator ``g`` is
    assigned to the float generator ``m`` (column of ``M``) that ``reduce_parallel`` would have
    merged it into (same rounded direction; else the nearest direction), ``lambda`` its signed
    share of ``m``'s length, scaled so that ``sum |lambda| <= 1`` exactly per ``m``; a zero
    ``g`` needs none."""
    n = M.shape[0]
    G = np.array([[float(x) for x in col] for col in columns]).T          # (n, k) approximate
    norms = np.linalg.norm(G, axis=0)
    live = np.flatnonzero(norms > 0)
    index = {tuple(key): k for k, key in enumerate(_directions(M))}
    Mu = M / np.linalg.norm(M, axis=0)
    keys = _directions(G[:, live])
    pick = np.array([index.get(tuple(key), -1) for key in keys], dtype=int)
    if (pick < 0).any():
        lost = np.flatnonzero(pick < 0)
        cos = Mu.T @ (G[:, live[lost]] / norms[live[lost]])
        pick[lost] = np.argmax(np.abs(cos), axis=0)
    sign = np.sign(np.einsum("ij,ij->j", Mu[:, pick], G[:, live]))
    share = sign * norms[live] / np.linalg.norm(M[:, pick], axis=0)
    lam = [exact_fraction(float(x)) for x in share]
    total = [fmpq(0)] * M.shape[1]
    for j, k in enumerate(pick.tolist()):
        total[k] += abs(lam[j])
    Mq = [[exact_fraction(float(x)) for x in M[:, k]] for k in range(M.shape[1])]
    delta = [fmpq(0)] * n
    for t, (j, k) in enumerate(zip(live.tolist(), pick.tolist(), strict=True)):
        lj = lam[t] / total[k] if total[k] > 1 else lam[t]
        for i in range(n):
            delta[i] += abs(columns[j][i] - lj * Mq[k][i])
    return delta


@timed
def prove_tail_construction(A: ArrayLike, W: Zonotope, B: ArrayLike, result: MRPIOuter,
                            max_sx: int = MAX_SX) -> Verdict:
    """Prove steps 1-3 of the module docstring for a ``'rkkm2005+tail'`` result of
    ``mrpi_outer(A, W, eps, B=B)``.

    Returns
    -------
    Verdict
        ``proved`` when ``A^{s_x} W' subset a W'`` with ``a < 1`` holds exactly (so the exact
        construction is RPI and contains ``F_inf``); ``margin`` is ``1 - a``. ``witness``:
        ``s_x``, ``a`` (the contraction used: the float one if it is proved, else the exact
        smallest), ``alpha_exact``, ``eps_exact`` (step 2), ``delta`` (the largest coordinate of
        step 3's ``delta``), ``delta_vector`` and ``generators`` (exact ones compared).

    Raises
    ------
    ValueError
        If ``result`` is not a tail result, shapes disagree, or no ``s_x <= max_sx`` has
        ``alpha <= AUX_ALPHA`` exactly.
    """
    if not isinstance(result, MRPIOuter) or result.method != "rkkm2005+tail":
        raise ValueError("result must be an MRPIOuter of method 'rkkm2005+tail'")
    Aq = dyadic(A, "A", (None, None))
    n = Aq.shape[0]
    Wx = ExactZonotope.of(W, "W").linear_map(dyadic(B, "B", (n, W.dim)))
    # the float G and r exactly as mrpi_outer takes them (r is any positive number for the proof)
    Gf = W.linear_map(np.asarray(B, dtype=float)).generators
    if Gf.shape[1] != n or not np.abs(Gf).sum(axis=0).all():
        Gf = Zonotope(np.zeros(n), Gf).reduce_parallel().generators
    r = float(np.abs(Gf).sum(axis=1).max())
    G0, rq = Wx.generators, dyadic(np.array([r]), "r")
    e = min(G0.exp, rq.exp)
    eye = np.zeros((n, n), dtype=object)
    for i in range(n):
        eye[i, i] = int(rq.at_exp(e)[0])
    GW = Dyadic.make(np.hstack([G0.at_exp(e), eye]), e)          # W' = W0 (+) r B_inf
    N = facet_normals(GW)
    P, a_star, aux = GW, None, exact_fraction(AUX_ALPHA)
    sx = 0
    while a_star is None or a_star > aux:
        sx += 1
        if sx > max_sx:
            raise ValueError(f"no s_x <= {max_sx} has alpha <= {AUX_ALPHA} exactly")
        P = Aq @ P
        a_star = _alpha(N, P, GW)
    a_float = exact_fraction(result.alpha)
    a = a_float if a_float >= a_star else a_star
    # exact generators: F_s (A^i G0, i < s) and A^s X = (1-a)^{-1} A^{s+j} W', j < s_x
    cols: list[list[fmpq]] = []
    m, Q = G0.shape[1], GW                  # W' = [G0, r I]: its first m columns are A^i G0
    for _ in range(result.s):
        cols += _fmpq_columns(Dyadic.make(Q.ints[:, :m], Q.exp))
        Q = Aq @ Q
    tail = []
    for _ in range(sx):
        tail += _fmpq_columns(Q, 1 / (1 - a))
        Q = Aq @ Q
    eps_e = max(sum((abs(c[i]) for c in tail), fmpq(0)) for i in range(n))
    cols += tail
    # centre: (I - A)^{-1} c_W, exact, against the float centre of Omega
    c = (fmpq_mat(n, n, [fmpq(int(i == j)) for i in range(n) for j in range(n)])
         - Aq.to_fmpq()).solve(fmpq_mat(n, 1, Wx.center.to_fmpq()))
    cf = [exact_fraction(float(x)) for x in result.Omega.center]
    delta = _delta(cols, result.Omega.generators)
    delta = [d + abs(c[i, 0] - cf[i]) for i, d in enumerate(delta)]
    holds = a < 1
    return Verdict(
        "proved" if holds else "refuted",
        f"A^{sx} W' subset a W' (a < 1): F_{result.s} (+) A^{result.s} X is RPI, contains F_inf "
        f"and lies in the float Omega enlarged by delta",
        margin=1 - a, measure="1 - a",
        witness={"s_x": sx, "a": a, "alpha_exact": a_star, "eps_exact": eps_e,
                 "delta": max(delta), "delta_vector": tuple(delta), "generators": len(cols)},
        note="exact rationals; invariance by the construction (RKKM 2005, Thm 1), no facet "
             "enumeration of Omega")
