"""The multiplier problems behind the MPCC stationarity concepts: a sign-constrained least-squares
fit of the Lagrangian gradient, a search over the sign pieces of the biactive pairs, and the
branch LPs of B-stationarity.

:class:`Residual` holds the columns of the Lagrangian gradient of the tightened NLP (TNLP,
Scheel & Scholtes 2000, Sec. 2): ``r(y) = grad f + sum_j y_j a_j``, one column ``a_j`` per active
smooth row (``+grad c_j``), per ``gamma_i`` (``-grad G_i``) and per ``nu_i`` (``-grad H_i``).
Each column has a sign code: ``FREE``, ``POS`` (``y_j >= 0``), ``NEG`` (``y_j <= 0``) or
``ZERO`` (column dropped). :meth:`Residual.solve` minimises ``||r||_2`` (plus a 1e-12
Tikhonov term) as a second-order cone program solved by Clarabel (Goulart & Chen 2024), takes
the least-norm multiplier ``y`` with the same Lagrangian gradient (a QP), and reports the
scale-invariant residual

    rho(y) = ||r(y)||_inf / max(1, ||grad f||_inf, max_j |y_j| ||a_j||_inf),

the Lagrangian gradient measured against the largest term of the sum, like the scaled dual
infeasibility at which IPOPT and SNOPT stop: scaling the cost or any constraint leaves it
unchanged (beyond unit size). Only the least-norm multiplier enters the denominator: with
dependent columns multipliers can grow without bound along a null direction, and a rule
dividing by an arbitrary fit could be driven to zero at a point that is not stationary.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import clarabel
import numpy as np
from numpy.typing import NDArray
from scipy import sparse
from scipy.optimize import linprog

__all__ = ["FREE", "NEG", "POS", "ZERO", "Residual", "branch_lp_value", "search_pieces"]

FREE, POS, NEG, ZERO = 0, 1, 2, 3
_REG = 1e-12
_OK = {clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved}


@dataclass(frozen=True)
class Residual:
    """Columns of the TNLP Lagrangian gradient, scaled: ``g = grad f / s``, ``A[:, j] = a_j /
    ||a_j||_inf`` with ``s = max(1, ||grad f||_inf)``, so that ``rho = ||g + A y'||_inf /
    max(1, ||y'||_inf)`` in the scaled multipliers ``y' = y ||a_j||_inf / s``."""

    g: NDArray[np.float64]
    A: NDArray[np.float64]
    norms: NDArray[np.float64]
    scale: float
    codes: NDArray[np.int_]

    @classmethod
    def build(cls, grad_f: NDArray[np.float64], columns: NDArray[np.float64],
              codes: NDArray[np.int_]) -> Residual:
        """From the unscaled ``grad f`` (n,), columns ``a_j`` (n, k) and their sign codes."""
        norms = np.max(np.abs(columns), axis=0) if columns.size else np.zeros(columns.shape[1])
        codes = np.where(norms > 0, codes, ZERO)           # a zero gradient carries nothing
        safe = np.where(norms > 0, norms, 1.0)
        scale = max(1.0, float(np.max(np.abs(grad_f), initial=0.0)))
        return cls(grad_f / scale, columns / safe, safe, scale, np.asarray(codes, dtype=int))

    def _codes(self, override: dict[int, int] | None) -> NDArray[np.int_]:
        codes = self.codes.copy()
        for j, c in (override or {}).items():
            codes[j] = c
        return codes

    def solve(self, override: dict[int, int] | None = None
              ) -> tuple[float, NDArray[np.float64] | None]:
        """Least-squares multipliers under the sign codes (``override``: column -> code).

        The fit's multiplier is replaced by the one of least scaled 2-norm with the same
        Lagrangian gradient (multipliers are not unique when constraint gradients are
        dependent: a bound ``z >= 0`` on a pair member ``G = z`` splits one multiplier between
        two columns, and the least-norm rule puts it where the hand computation does), and
        ``rho`` is measured against that multiplier's largest term, so that growing
        multipliers along a null direction cannot shrink it. Returns ``(rho, y)`` with ``y``
        unscaled, or ``(nan, None)`` if Clarabel does not report ``Solved``/``AlmostSolved``.
        """
        codes = self.codes.copy()
        for j, c in (override or {}).items():
            codes[j] = c
        keep = np.flatnonzero(codes != ZERO)
        y = np.zeros(codes.size)
        if not keep.size:
            return self._error(y), y
        A = self.A[:, keep]
        fit = self._qp(A, codes[keep], self.g, fit=True)
        if fit is None:
            return math.nan, None
        y[keep] = fit
        error = self._error(y)
        least = self._qp(A, codes[keep], A @ fit, fit=False)
        rho = error                       # no credit for the multiplier size without it
        if least is not None:
            y2 = np.zeros_like(y)
            y2[keep] = least
            size = max(1.0, float(np.max(np.abs(least))))
            if self._error(y2) <= max(1.5 * error, error + 1e-10 * size):
                y, rho = y2, self._error(y2) / size
        return rho, y * self.scale / self.norms

    def _error(self, y_scaled: NDArray[np.float64]) -> float:
        """``||g + A y'||_inf``, the scaled Lagrangian gradient."""
        return float(np.max(np.abs(self.g + self.A @ y_scaled), initial=0.0))

    def _qp(self, A: NDArray[np.float64], codes: NDArray[np.int_], b0: NDArray[np.float64],
            fit: bool) -> NDArray[np.float64] | None:
        """Clarabel over ``(y, t)``. ``fit``: ``min t + reg/2 ||y||^2`` s.t. ``||b0 + A y||_2 <=
        t`` (a second-order cone, so that the gap tolerance bounds the residual itself, not its
        square); else ``min 1/2 ||y||^2`` s.t. ``A y = b0``. Both under the signs of ``codes``.
        """
        n, k = A.shape
        signed = np.flatnonzero(codes != FREE)
        width = k + 1 if fit else k
        sign = np.where(codes[signed] == POS, -1.0, 1.0)   # s = -(+-y) >= 0
        ineq = sparse.csc_matrix((sign, (np.arange(signed.size), signed)),
                                 shape=(signed.size, width))
        if fit:
            P = sparse.diags(np.concatenate([np.full(k, _REG), [0.0]]), format="csc")
            q = np.zeros(width)
            q[k] = 1.0
            top = sparse.csc_matrix(([-1.0], ([0], [k])), shape=(1, width))
            body = sparse.hstack([sparse.csc_matrix(-A), sparse.csc_matrix((n, 1))])
            rows = [top, body, ineq]
            b = np.concatenate([[0.0], b0, np.zeros(signed.size)])
            cones = [clarabel.SecondOrderConeT(n + 1)]
        else:
            P, q = sparse.eye(k, format="csc"), np.zeros(width)
            rows = [sparse.csc_matrix(A), ineq]
            b = np.concatenate([b0, np.zeros(signed.size)])
            cones = [clarabel.ZeroConeT(n)]
        if signed.size:
            cones.append(clarabel.NonnegativeConeT(signed.size))
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.tol_gap_abs = settings.tol_gap_rel = 1e-10
        solution = clarabel.DefaultSolver(P, q, sparse.vstack(rows, format="csc"), b, cones,
                                          settings).solve()
        if solution.status not in _OK:
            return None
        return np.asarray(solution.x, dtype=float)[:k]


def search_pieces(residual: Residual, pairs: Sequence[tuple[int, int]],
                  pieces: Sequence[tuple[int, int]], tol: float
                  ) -> tuple[bool | None, float, NDArray[np.float64] | None]:
    """Is there a multiplier with every biactive pair in one of ``pieces``?

    ``pairs`` are the columns ``(gamma_i, nu_i)`` of the biactive pairs, ``pieces`` the sign
    codes a pair may take (C-stationarity: both POS or both NEG; M-stationarity: both POS, or
    one ZERO and the other NEG, which with the first covers ``gamma nu = 0``). Depth-first
    branch and bound: a node fixes the first pairs to pieces and leaves the rest free, a
    relaxation, so a node whose residual exceeds ``tol`` is pruned. Returns ``(holds, rho,
    y)``: True with the first leaf that meets ``tol``; False with the smallest residual over
    the pruned nodes (a lower bound for the level); None if a QP failed on the way.
    """
    bound, failed = math.inf, False
    stack: list[dict[int, int]] = [{}]
    while stack:
        fixed = stack.pop()
        rho, y = residual.solve(fixed)
        if y is None:
            failed = True
            continue
        if rho > tol:
            bound = min(bound, rho)
            continue
        depth = len(fixed) // 2
        if depth == len(pairs):
            return True, rho, y
        jg, jh = pairs[depth]
        for cg, ch in reversed(pieces):
            stack.append({**fixed, jg: cg, jh: ch})
    return (None if failed else False), bound, None


def branch_lp_value(grad_f: NDArray[np.float64], eq: NDArray[np.float64],
                    ge: NDArray[np.float64]) -> float | None:
    """``min grad_f . d`` s.t. ``eq d = 0``, ``ge d >= 0``, ``||d||_inf <= 1`` (HiGHS).

    The rows are normalised; returns the optimum, or None if HiGHS does not report success.
    """
    def unit(M: NDArray[np.float64]) -> NDArray[np.float64]:
        norms = np.max(np.abs(M), axis=1, keepdims=True) if M.size else np.ones((0, 1))
        return M[norms[:, 0] > 0] / norms[norms[:, 0] > 0]

    n = grad_f.size
    E, U = unit(eq), unit(ge)
    res = linprog(grad_f, A_ub=-U if U.size else None, b_ub=np.zeros(U.shape[0]) if U.size
                  else None, A_eq=E if E.size else None,
                  b_eq=np.zeros(E.shape[0]) if E.size else None,
                  bounds=[(-1.0, 1.0)] * n, method="highs")
    return float(res.fun) if res.status == 0 else None
