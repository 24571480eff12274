"""Which MPCC stationarity concept a point satisfies: S, M, C, weak, B, or none.

At a feasible ``x`` the pairs split into ``I_G`` (``G_i = 0 < H_i``), ``I_H`` (``H_i = 0 <
G_i``) and the biactive ``I_0`` (``G_i = H_i = 0``). The concepts (Scheel & Scholtes 2000,
Sec. 2; Ye 2005, Def. 2.3) all ask for multipliers of the tightened NLP (TNLP: ``G_i = 0`` on
``I_G u I_0``, ``H_i = 0`` on ``I_H u I_0``) with

    grad f + sum_j lambda_j grad c_j - sum_i gamma_i grad G_i - sum_i nu_i grad H_i = 0,

``lambda_j`` of the sign its active bound asks for (``<= 0`` at an active lower bound, ``>= 0``
at an active upper bound, free for an equality or a row at both bounds, 0 when inactive),
``gamma_i`` free on ``I_G``, ``nu_i`` free on ``I_H``, ``gamma = 0`` on ``I_H``, ``nu = 0`` on
``I_G``, and on ``I_0``: weak (W) nothing more; C ``gamma_i nu_i >= 0``; M ``gamma_i nu_i = 0``
or both positive; S ``gamma_i, nu_i >= 0``. S => M => C => W. B-stationarity (no first-order
descent direction in the linearised MPCC cone, one LP per branch of ``I_0``; Luo, Pang & Ralph
1996) follows from S without any constraint qualification and implies S under MPCC-LICQ.

:func:`classify` decides each level by a sign-constrained least-squares fit of the Lagrangian
gradient (:class:`~ftcbook.mpcc.multipliers.Residual`) and accepts it when the scale-invariant
residual ``||grad L||_inf / max(1, ||grad f||_inf, max_j |y_j| ||a_j||_inf)`` (the Lagrangian
gradient against the largest term of its sum, with the least-norm multiplier) is at most
``tol``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import integer, positive
from ftcbook.mpcc.linearise import Linearisation, linearise
from ftcbook.mpcc.multipliers import (
    FREE,
    NEG,
    POS,
    ZERO,
    Residual,
    branch_lp_value,
    search_pieces,
)
from ftcbook.mpcc.program import MPCC

__all__ = ["LEVELS", "Stationarity", "classify"]

LEVELS = ("S", "M", "C", "W", "none")
"""Stationarity kinds, strongest first."""
_RANK = {k: len(LEVELS) - 1 - i for i, k in enumerate(LEVELS)}
_C_PIECES = ((POS, POS), (NEG, NEG))
_M_PIECES = ((POS, POS), (ZERO, NEG), (NEG, ZERO))


@dataclass(frozen=True)
class Stationarity:
    """The stationarity certificate of a point (see :func:`classify`).

    Attributes
    ----------
    kind : str
        Strongest level that holds: ``"S"``, ``"M"``, ``"C"``, ``"W"`` or ``"none"``.
    b_stationary : bool or None
        B-stationarity by the branch LPs (True whenever S holds); None when not decided
        (more than ``max_biactive_enumeration`` biactive pairs, or an LP failed).
    n_IG, n_IH, n_I0, n_active : int
        Sizes of ``I_G``, ``I_H``, ``I_0`` and the number of active smooth constraint rows.
    lam, gamma, nu : ndarray
        Multipliers of the strongest level that holds (of W's fit if none holds): ``lam`` per
        constraint row of ``problem.prog`` (``GetAllConstraints`` order), ``gamma``, ``nu`` per
        pair.
    residuals : dict
        Scale-invariant residual per level ``"S"``, ``"M"``, ``"C"``, ``"W"``: the fit found for
        a level that holds (a stronger level's when that one holds), a lower bound for a level
        that fails, NaN when undetermined.
    branch_value : float
        Smallest branch-LP optimum ``min grad f . d`` (NaN when not computed).
    tol : float
        The tolerance used.
    """

    kind: str
    b_stationary: bool | None
    n_IG: int
    n_IH: int
    n_I0: int
    n_active: int
    lam: NDArray[np.float64]
    gamma: NDArray[np.float64]
    nu: NDArray[np.float64]
    residuals: dict[str, float]
    branch_value: float
    tol: float

    def at_least(self, level: str) -> bool:
        """Whether :attr:`kind` is ``level`` or stronger (``"S" > "M" > "C" > "W" > "none"``)."""
        if level not in _RANK:
            raise ValueError(f"level must be one of {LEVELS}; got {level!r}")
        return _RANK[self.kind] >= _RANK[level]

    def describe(self) -> str:
        """One line: the kind, B-stationarity, index-set sizes and residuals."""
        kind = "not stationary" if self.kind == "none" else f"{self.kind}-stationary"
        b = {True: "B-stationary", False: "not B-stationary", None: "B undetermined"}
        res = ", ".join(f"{k} {v:.1e}" for k, v in self.residuals.items())
        return (f"{kind}, {b[self.b_stationary]}; |I_G| {self.n_IG}, |I_H| {self.n_IH}, "
                f"|I_0| {self.n_I0}, {self.n_active} active rows; residuals {res}")


@dataclass(frozen=True)
class _Columns:
    """The TNLP's multiplier columns at x: the residual system, where each multiplier sits,
    and the rows of the linearised cone."""

    residual: Residual
    rows: NDArray[np.int_]          # constraint row of each smooth column
    pair_g: NDArray[np.int_]        # pair of each gamma column
    pair_h: NDArray[np.int_]        # pair of each nu column
    biactive: list[tuple[int, int]]  # (gamma column, nu column) per biactive pair
    sizes: tuple[int, int, int, int]


def _columns(lin: Linearisation, active_tol: float) -> _Columns:
    """Active rows with their sign codes and the pair columns, from the index sets."""
    slack_lo = lin.values - lin.lower
    slack_up = lin.upper - lin.values
    with np.errstate(invalid="ignore"):
        lo = np.isfinite(lin.lower) & (slack_lo <= active_tol * np.maximum(1.0, np.abs(lin.lower)))
        up = np.isfinite(lin.upper) & (slack_up <= active_tol * np.maximum(1.0, np.abs(lin.upper)))
    rows = np.flatnonzero(lo | up)
    codes = np.where(lo[rows] & up[rows], FREE, np.where(lo[rows], NEG, POS))
    g_zero = (lin.G <= lin.H) | (lin.G <= active_tol)      # the smaller member is taken as 0
    h_zero = (lin.H < lin.G) | (lin.H <= active_tol)
    pair_g, pair_h = np.flatnonzero(g_zero), np.flatnonzero(h_zero)
    cols = np.vstack([lin.jacobian[rows], -lin.JG[pair_g], -lin.JH[pair_h]]).T
    all_codes = np.concatenate([codes, np.full(pair_g.size + pair_h.size, FREE)])
    residual = Residual.build(lin.grad_f, cols.reshape(lin.x.size, -1), all_codes)
    col_g = {p: rows.size + k for k, p in enumerate(pair_g)}
    col_h = {p: rows.size + pair_g.size + k for k, p in enumerate(pair_h)}
    both = np.flatnonzero(g_zero & h_zero)
    biactive = [(col_g[p], col_h[p]) for p in both]
    sizes = (int(np.sum(g_zero & ~h_zero)), int(np.sum(h_zero & ~g_zero)), int(both.size),
             int(rows.size))
    return _Columns(residual, rows, pair_g, pair_h, biactive, sizes)


def _multipliers(cols: _Columns, lin: Linearisation, y: NDArray[np.float64] | None
                 ) -> tuple[NDArray, NDArray, NDArray]:
    """``(lam, gamma, nu)`` in the problem's layout from the column multipliers ``y``."""
    lam, gamma, nu = np.zeros(lin.values.size), np.zeros(lin.G.size), np.zeros(lin.G.size)
    if y is not None:
        k, ng = cols.rows.size, cols.pair_g.size
        lam[cols.rows] = y[:k]
        gamma[cols.pair_g] = y[k:k + ng]
        nu[cols.pair_h] = y[k + ng:]
    return lam, gamma, nu


def _branch_value(cols: _Columns, lin: Linearisation) -> float | None:
    """Smallest optimum of the branch LPs over the linearised MPCC cone (None if one fails)."""
    A = cols.residual.A * cols.residual.norms                      # unscaled columns a_j
    codes = cols.residual.codes
    k = cols.rows.size
    eq = [A[:, j] for j in range(k) if codes[j] == FREE]
    # c >= lb active (NEG): grad c . d >= 0; c <= ub active (POS): -grad c . d >= 0
    ge = [A[:, j] if codes[j] == NEG else -A[:, j] for j in range(k) if codes[j] in (POS, NEG)]
    bi = {j for pair in cols.biactive for j in pair}
    eq += [A[:, j] for j in range(k, A.shape[1]) if j not in bi]
    best = math.inf
    for branch in itertools.product((0, 1), repeat=len(cols.biactive)):
        e, g = list(eq), list(ge)
        for (jg, jh), b in zip(cols.biactive, branch, strict=True):
            zero, free = (jg, jh) if b == 0 else (jh, jg)
            e.append(A[:, zero])
            g.append(-A[:, free])       # columns are -grad G, -grad H; the member grows: >= 0
        value = branch_lp_value(lin.grad_f, np.array(e).reshape(-1, lin.x.size),
                                np.array(g).reshape(-1, lin.x.size))
        if value is None:
            return None
        best = min(best, value)
    return best


def _search_c_m(res: Residual, cols: _Columns, tol: float, residuals: dict[str, float],
                y_w: NDArray[np.float64]) -> tuple[str, NDArray[np.float64]]:
    """C, then M (which implies C) by :func:`search_pieces`; fills ``residuals``."""
    holds, residuals["C"], y_c = search_pieces(res, cols.biactive, _C_PIECES, tol)
    if not holds:
        if holds is False:
            residuals["M"] = residuals["C"]
        return "W", y_w
    holds, residuals["M"], y_m = search_pieces(res, cols.biactive, _M_PIECES, tol)
    return ("M", y_m) if holds else ("C", y_c)


def _signs_of(y: NDArray[np.float64], biactive: list[tuple[int, int]], tol: float) -> str:
    """``'M'``, ``'C'`` or ``'W'``: what the W multipliers ``y`` found already show on the
    biactive pairs (no search: a sufficient test, used beyond the enumeration limit).

    C needs ``gamma_i nu_i >= 0`` on every biactive pair, M in addition ``gamma_i nu_i = 0`` or
    both positive; entries within ``tol max(1, |y|_inf)`` of zero count as zero.
    """
    eps = tol * max(1.0, float(np.max(np.abs(y))) if y.size else 1.0)
    g = np.array([y[jg] for jg, _ in biactive])
    h = np.array([y[jh] for _, jh in biactive])
    zero = (np.abs(g) <= eps) | (np.abs(h) <= eps)
    if not np.all(zero | (g * h > 0)):
        return "W"
    return "M" if np.all(zero | ((g > 0) & (h > 0))) else "C"


def classify(problem: MPCC, x: ArrayLike, tol: float = 1e-6, *,
             max_biactive_enumeration: int = 8,
             active_tol: float | None = None) -> Stationarity:
    """The strongest MPCC stationarity concept that holds at ``x``, with its multipliers.

    S is one QP; when it fails, W (no sign condition on ``I_0``) is one more, and C and M are a
    branch and bound over the sign pieces of the biactive pairs
    (:func:`~ftcbook.mpcc.multipliers.search_pieces`); B-stationarity is one LP per branch of
    ``I_0`` (``2^|I_0|`` LPs). With more than ``max_biactive_enumeration`` biactive pairs B is
    left undetermined (``b_stationary`` None) and M and C are read off the signs of the W
    multipliers found (:func:`_signs_of`: sufficient, so a point reported W there may still be
    C or M). The point should be feasible and complementary (that is not checked here): in
    each pair the smaller member counts as zero, the other too when it is at most
    ``active_tol``.

    Parameters
    ----------
    problem : MPCC
    x : array_like
        The point, one value per decision variable of ``problem.prog``.
    tol : float
        Residual tolerance of the stationarity fits; the branch LPs accept ``min grad f . d >=
        -tol max(1, ||grad f||_1)``.
    max_biactive_enumeration : int
        Largest ``|I_0|`` for which M, C and B are decided.
    active_tol : float, optional
        Activity tolerance of the constraints (relative to ``max(1, |bound|)``) and of the pair
        members; ``tol`` if omitted.

    Returns
    -------
    Stationarity

    Raises
    ------
    ValueError
        On a non-positive or non-finite tolerance, a negative enumeration limit, or a bad ``x``.
    """
    tol = positive(tol, "tol")
    cap = integer(max_biactive_enumeration, "max_biactive_enumeration", low=0)
    active_tol = tol if active_tol is None else positive(active_tol, "active_tol")
    if not isinstance(problem, MPCC):
        raise ValueError(f"problem must be an MPCC; got {type(problem).__name__}")
    lin = linearise(problem, x)
    cols = _columns(lin, active_tol)
    res = cols.residual
    strong = {j: POS for pair in cols.biactive for j in pair}
    rho_s, y_s = res.solve(strong)
    residuals = dict.fromkeys(("S", "M", "C", "W"), math.nan)
    if rho_s <= tol or not cols.biactive:          # without I_0, S, M, C and W coincide
        lam, gamma, nu = _multipliers(cols, lin, y_s)
        holds = None if math.isnan(rho_s) else bool(rho_s <= tol)
        return Stationarity("S" if holds else "none", holds, *cols.sizes, lam, gamma, nu,
                            dict.fromkeys(residuals, rho_s), math.nan, tol)
    residuals["S"] = rho_s
    kind, y_best = "none", None
    rho_w, y_w = res.solve()
    residuals["W"] = rho_w
    if rho_w <= tol:
        kind, y_best = "W", y_w
        if len(cols.biactive) <= cap:
            kind, y_best = _search_c_m(res, cols, tol, residuals, y_w)
        else:
            kind = _signs_of(y_w, cols.biactive, tol)
            for level in ("C", "M")[:("W", "C", "M").index(kind)]:
                residuals[level] = rho_w
    elif not math.isnan(rho_w):                   # W fails: so do C and M
        residuals["C"] = residuals["M"] = rho_w
    value = _branch_value(cols, lin) if len(cols.biactive) <= cap else None
    scale = max(1.0, float(np.sum(np.abs(lin.grad_f))))
    b = None if value is None else bool(value >= -tol * scale)
    lam, gamma, nu = _multipliers(cols, lin, y_best)
    return Stationarity(kind, b, *cols.sizes, lam, gamma, nu, residuals,
                        math.nan if value is None else value, tol)
