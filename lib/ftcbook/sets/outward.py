"""Rounding bounds that make Algorithm 1's float set RPI as computed ("outward rounding").

:func:`ftcbook.sets.invariance.mrpi_outer` computes ``Omega = F_s / (1 - alpha)`` in floats. The
exact set with the same ``s`` and the exact ``alpha`` is RPI (Rakovic et al. 2005, Theorem 1),
but with no margin to spare: an invariance margin of ``-5e-17`` is what the float set shows, and
an exact check may refute it. :class:`OutwardBounds` raises ``alpha`` (and the certified ``eps``)
by bounds on every rounding of the search, so that the *float* set is RPI with margin.

Every bound is in the gauge ``||x||_P = max_i |d_i x|`` of the polytope ``P = {x : |D x| <= 1}``
whose rows ``d_i`` are the float facet normals of ``W = G B_inf`` (``D = G^{-1}`` rounded), which
is exact by definition; ``P subset mu W`` with ``mu = 1 / (1 - ||D G - I||_inf)``. With ``a_j``
an upper bound of ``max_{x in W} ||A^j x||_P`` (the search's own supports, raised by their
rounding; Higham 2002, Sec. 3.5, ``gamma_k = k u / (1 - k u)``):

* the float blocks ``B_j`` of ``[G, AG, ...]`` differ from ``A^j G`` by ``E_j = sum_{k <= j}
  A^{j-k} R_k``, with the residuals ``R_k = B_k - A B_{k-1}`` bounded in floats, so the columns
  of all ``E_j``, ``j <= s``, sum to at most ``eps_P = mu (sum_j a_j) (sum_k ||R_k||_P)`` in
  the gauge (solved for the ``a_j`` of the exact blocks), plus ``(3 n + 3) u`` of every
  generator for the final division and a merge-free pass of ``reduce_parallel`` (norm,
  division, product);
* the exact set's margin on a normal ``a`` is ``(alpha' - alpha_o) h_W(a) / (1 - alpha')`` with
  ``alpha_o <= mu (a_s + eps_P)``; the float set moves by at most ``eps_P / (1 - alpha') P``,
  and its image under ``A`` by ``mu a_1`` times that, so
  ``alpha' = mu (a_s + eps_P) + mu eps_P (1 + mu (a_1 + eps_P))`` (plus the centre's residual)
  leaves the float set RPI;
* ``M`` and ``eps`` grow by the same displacement in the infinity norm (``P subset mu r_W B_inf``).

Each bound computed in floats is itself raised by the relative error of its evaluation (the
``1 + gamma`` factors), and the final formulas by ``1 + 8 u``.

Written by hand: no library bounds the rounding of a support-function recursion. The bounds are
a priori in their constants and a posteriori in the data (the residuals are measured);
``ftcbook.rigor.invariance.prove_rpi`` proves the result exactly for the book's sets.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

U = np.finfo(float).eps / 2
"""Unit roundoff of float64."""


def gamma(k: int | NDArray) -> float | NDArray:
    """``gamma_k = k u / (1 - k u)`` (Higham 2002, Lemma 3.1)."""
    return k * U / (1 - k * U)


class OutwardBounds:
    """Running rounding bounds for the search of Algorithm 1 on a parallelotope ``W = G B_inf``.

    Parameters
    ----------
    A : ndarray, shape (n, n)
    G : ndarray, shape (n, n)
        Generators of the centred disturbance set (square and invertible).
    D : ndarray, shape (n, n)
        Its float facet rows (``G^{-1}`` as computed).
    centre_residual : ndarray, shape (n,), optional
        A bound of ``|(I - A) c* - c|`` for the float centre ``c*`` (none for a centred ``W``).

    Raises
    ------
    ValueError
        If ``D G`` is too far from ``I`` (``||D G - I||_inf >= 1/2``) to bound ``mu``.
    """

    def __init__(self, A: NDArray, G: NDArray, D: NDArray,
                 centre_residual: NDArray | None = None) -> None:
        n, m = G.shape
        absD, absG = np.abs(D), np.abs(G)
        off = np.abs(D @ G - np.eye(n)) + gamma(n) * (absD @ absG)
        delta = float(off.sum(axis=1).max()) * (1 + gamma(n + 1))
        if not delta < 0.5:
            raise ValueError(f"outward rounding needs D G close to I; ||D G - I|| = {delta:.3g}")
        self.mu = 1 / (1 - delta) * (1 + 4 * U)
        self.rW = float(absG.sum(axis=1).max()) * (1 + gamma(m))
        self.A, self.absA, self.absD, self.m = A, np.abs(A), absD, m
        self.c_res = 0.0 if centre_residual is None else float(
            (absD @ centre_residual).max()) * (1 + gamma(n + 1))
        self.prev = np.zeros((n, m))
        self.sums = np.zeros(3)             # sum of a_j, of ||R_j||_P, of sum_c ||B_j c||_P
        self.a1 = np.inf

    def adjust(self, new: NDArray, first: int, alpha: NDArray,
               M: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        """Raise the search's ``alpha`` and ``M`` for the blocks ``new`` (shape ``(n, k, m)``,
        blocks ``first ... first + k - 1``; consecutive calls see consecutive blocks).

        Returns ``(alpha', M', e)`` per block: the stopping test then reads
        ``alpha' M' + e <= eps (1 - alpha')`` and the certified ``eps`` is
        ``(alpha' M' + e) / (1 - alpha')``.
        """
        n, k, m = new.shape
        flat = new.reshape(n, -1)
        prevs = np.concatenate([self.prev, flat[:, :-m]], axis=1)
        R = (np.abs(flat - self.A @ prevs) * (1 + 2 * U)
             + gamma(n) * (self.absA @ np.abs(prevs)))
        rho = (self.absD @ R).reshape(n, k, m).max(axis=0).sum(axis=1) * (1 + gamma(2 * n + m + 2))
        if first == 0:
            rho[0] = 0.0                     # block 0 is G itself, exactly
        P1 = (self.absD @ np.abs(flat)).reshape(n, k, m)
        a_up = ((alpha + gamma(n) * P1.sum(axis=2).max(axis=0) * (1 + gamma(n + m)))
                * (1 + gamma(m + 1)))
        cols = P1.max(axis=0).sum(axis=1) * (1 + gamma(n + m))
        cum = self.sums[:, None] + np.cumsum(np.vstack([a_up, rho, cols]), axis=1)
        if first == 0:
            self.a1 = float(a_up[1])
        j = first + np.arange(k)
        mu = self.mu
        den = 1 - mu * (j + 1) * cum[1]
        eps_P = np.where(den > 0.5, (mu * cum[0] * cum[1] / np.where(den > 0.5, den, 1.0)
                                     + (3 * n + 3) * U * cum[2]) * (1 + 8 * U), np.inf)
        raised = (mu * (a_up + eps_P) + mu * eps_P * (1 + mu * (self.a1 + eps_P))
                  + mu * self.c_res) * (1 + 8 * U)
        shift = eps_P * mu * self.rW
        if self.c_res:   # the float centre is off the exact one by (I - A)^{-1} residual
            tail = 1 - mu * a_up
            shift = shift + np.where(tail > 0, mu * self.rW * mu * cum[0] * self.c_res
                                     / np.where(tail > 0, tail, 1.0), np.inf)
        M_up = M * (1 + gamma((j + 1) * m + n)) + eps_P * mu * self.rW
        self.sums = cum[:, -1].copy()
        self.prev = flat[:, -m:]
        return raised, M_up, shift * (1 + 4 * U)


def centre_residual(A: NDArray, offset: NDArray, c: NDArray) -> NDArray | None:
    """A bound of ``|(I - A) offset - c|`` (the float centre's residual, its own evaluation's
    rounding included), or ``None`` for a centred disturbance (then ``offset`` is exactly 0)."""
    if not c.any():
        return None
    IA = np.eye(A.shape[0]) - A
    return (np.abs(IA @ offset - c) * (1 + 2 * U)
            + 2 * gamma(A.shape[0] + 2) * (np.abs(IA) @ np.abs(offset) + np.abs(c)))
