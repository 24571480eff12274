"""The Lyapunov conditions of the fault-matrix observer as semidefinite programs (Sec. 4.3.2).

Assumption 1 of the thesis asks for ``P > 0`` with ``P E = C^T`` (4.17). The proof (4.19)
bounds ``dV/dt <= -e^T M e`` with

    M = P L C - P A - 1/2 P^T P - 1/2 delta_f^2 I - 1/2 P E E^T P - 1/2 delta_u^2 delta_g^2 I,

so the estimate converges when the symmetric part of ``M`` is positive definite (the thesis
writes ``M < 0``: a sign slip, see the chapter). With ``c = (delta_f^2 + delta_u^2 delta_g^2)/2``
and ``Y = P L`` the condition ``sym(M) >= t I`` is, by a Schur complement, the linear matrix
inequality ``[[sym(Y C - P A) - (c + t) I, P], [P, 2 (I + E E^T)^{-1}]] >= 0``. Programs are
solved with cvxpy (Clarabel); every result's status is checked and its certificate re-verified
with numpy eigenvalues before it is returned.
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite, finite_array, finite_matrix, positive


class InfeasibleProgramError(RuntimeError):
    """A semidefinite program had no (certified) solution; ``status`` is the solver's."""

    def __init__(self, message: str, status: str) -> None:
        super().__init__(f"{message} (solver status: {status})")
        self.status = status


def _data(A: ArrayLike, E: ArrayLike, C: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
    A = finite_array(A, "A")
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be square; got shape {A.shape}")
    n = A.shape[0]
    E = finite_array(E, "E")
    if E.size % n:
        raise ValueError(f"E must have {n} rows (C must have shape (m, {n})); got E {E.shape}")
    E = E.reshape(n, -1)
    m = E.shape[1]
    C = finite_array(C, "C")
    if C.shape != (m, n):
        raise ValueError(f"C must have shape ({m}, {n}) to match E; got {C.shape}")
    for name, v in (("A", A), ("E", E), ("C", C)):
        if not np.all(np.isfinite(v)):
            raise ValueError(f"{name} must be finite")
    return A, E, C


def _design_options(L: ArrayLike | None, eps: float, bound: float) -> None:
    """Check a given gain ``L`` (finite) and the program's ``eps``, ``bound`` (positive)."""
    if L is not None:
        finite_array(L, "L")
    positive(eps, "eps")
    positive(bound, "bound")


def observer_matrix(P: ArrayLike, L: ArrayLike, A: ArrayLike, E: ArrayLike, C: ArrayLike,
                    c: float) -> NDArray[np.float64]:
    """The matrix ``M`` of eq. (4.22) (not symmetrised) with ``c = (d_f^2 + d_u^2 d_g^2)/2``."""
    A, E, C = _data(A, E, C)
    P = finite_matrix(P, (A.shape[0], A.shape[0]), "P")
    L = finite_array(L, "L").reshape(A.shape[0], -1)
    c = finite(c, "c")
    n = A.shape[0]
    return P @ L @ C - P @ A - 0.5 * P.T @ P - c * np.eye(n) - 0.5 * P @ E @ E.T @ P


@dataclass(frozen=True)
class Certificate:
    """A verified solution: ``P``, the gain ``L`` (if designed), the margin and the check."""

    P: NDArray[np.float64]
    L: NDArray[np.float64] | None
    margin: float
    c: float
    status: str
    min_eig_P: float
    min_eig_M: float | None
    residual_PE_C: float


def verify(P: ArrayLike, E: ArrayLike, C: ArrayLike, *, L: ArrayLike | None = None,
           A: ArrayLike | None = None, c: float = 0.0) -> dict[str, float]:
    """Numpy eigenvalue check of a certificate: ``min eig P``, ``|P E - C^T|`` and, with ``L``
    and ``A``, ``min eig sym(M)`` of eq. (4.22)."""
    P = finite_array(P, "P")
    n = P.shape[0]
    if P.shape != (n, n):
        raise ValueError(f"P must be square; got shape {P.shape}")
    _data(P, E, C)
    if L is not None:
        finite_array(L, "L")
    finite(c, "c")
    E = np.asarray(E, dtype=float).reshape(n, -1)
    C = np.asarray(C, dtype=float)
    out = {"min_eig_P": float(np.linalg.eigvalsh(0.5 * (P + P.T)).min()),
           "residual_PE_C": float(np.abs(P @ E - C.T).max())}
    if L is not None and A is not None:
        M = observer_matrix(P, L, A, E, C, c)
        out["min_eig_M"] = float(np.linalg.eigvalsh(0.5 * (M + M.T)).min())
    return out


def _solve(prob: cp.Problem, what: str) -> str:
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.SolverError as err:  # pragma: no cover - solver crash
        raise InfeasibleProgramError(f"{what}: solver failed ({err})", "solver_error") from err
    status = str(prob.status)
    if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise InfeasibleProgramError(f"{what} has no solution", status)
    return status


def assumption1(E: ArrayLike, C: ArrayLike, *, p_max: float = 1e3,
                tol: float = 1e-7) -> Certificate:
    """Find ``P`` with ``P E = C^T`` maximising ``min eig P`` (Assumption 1, eq. (4.17)).

    ``P <= p_max I`` keeps the program bounded. Raises :class:`InfeasibleProgramError` if no
    ``P > 0`` exists (status reported), e.g. a position-only output ``C = [1, 0]``.
    """
    C = finite_array(C, "C", (None, None))
    positive(p_max, "p_max")
    positive(tol, "tol")
    n = C.shape[1]
    A0 = np.zeros((n, n))
    _, E, C = _data(A0, E, C)
    P = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    prob = cp.Problem(cp.Maximize(t), [P >> t * np.eye(n), P << p_max * np.eye(n),
                                       P @ E == C.T, t >= tol])
    status = _solve(prob, "Assumption 1 (P > 0, P E = C^T)")
    Pv = 0.5 * (P.value + P.value.T)
    chk = verify(Pv, E, C)
    if chk["min_eig_P"] <= tol or chk["residual_PE_C"] > 1e-6:
        raise InfeasibleProgramError(
            f"Assumption 1: no P > 0 with P E = C^T (best min eig P = {chk['min_eig_P']:.3g})",
            f"{status}, not re-verified")
    return Certificate(Pv, None, chk["min_eig_P"], 0.0, status, chk["min_eig_P"], None,
                       chk["residual_PE_C"])


def _observer_lmi(A: NDArray, E: NDArray, C: NDArray, c: cp.Expression | float,
                  t: cp.Expression | float, L: NDArray | None, eps: float, bound: float):
    n, m = E.shape
    P = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, m)) if L is None else P @ L
    S = Y @ C - P @ A
    W = 2.0 * np.linalg.inv(np.eye(n) + E @ E.T)
    lmi = cp.bmat([[0.5 * (S + S.T) - (c + t) * np.eye(n), P], [P, W]])
    cons = [0.5 * (lmi + lmi.T) >> 0, P >> eps * np.eye(n), P @ E == C.T,
            P << bound * np.eye(n)]
    if L is None:
        cons.append(cp.abs(Y) <= bound)
    return P, Y, cons


def observer_design(A: ArrayLike, E: ArrayLike, C: ArrayLike, c: float, *,
                    L: ArrayLike | None = None, eps: float = 1e-6, bound: float = 1e3,
                    tol: float = 1e-7, require_positive: bool = True) -> Certificate:
    """Maximise the margin ``t`` with ``sym(M) >= t I`` (eq. (4.22)) under Assumption 1.

    With ``L=None`` the gain is designed too (``Y = P L``, ``L = P^{-1} Y``); with a given ``L``
    only ``P`` is sought. ``c = (delta_f^2 + delta_u^2 delta_g^2)/2 >= 0``. Raises
    :class:`InfeasibleProgramError` unless a positive margin is found and re-verified; with
    ``require_positive=False`` the best (possibly negative) margin is returned instead.
    """
    A, E, C = _data(A, E, C)
    _design_options(L, eps, bound)
    positive(tol, "tol")
    if not np.isfinite(c) or c < 0:
        raise ValueError(f"c = (delta_f^2 + delta_u^2 delta_g^2)/2 must be >= 0; got {c!r}")
    Lg = None if L is None else np.asarray(L, dtype=float).reshape(E.shape)
    t = cp.Variable()
    P, Y, cons = _observer_lmi(A, E, C, c, t, Lg, eps, bound)
    extra = [t >= tol] if require_positive else [t >= -bound]
    prob = cp.Problem(cp.Maximize(t), [*cons, t <= bound, *extra])
    status = _solve(prob, f"the observer inequality (4.22) at c = {c}")
    Pv = 0.5 * (P.value + P.value.T)
    Lv = np.linalg.solve(Pv, Y.value) if Lg is None else Lg
    chk = verify(Pv, E, C, L=Lv, A=A, c=c)
    if chk["min_eig_P"] <= 0 or chk["residual_PE_C"] > 1e-6 or (
            require_positive and chk["min_eig_M"] <= 0):
        raise InfeasibleProgramError(
            f"(4.22) is not certified at c = {c}: min eig P = {chk['min_eig_P']:.3g}, "
            f"min eig sym(M) = {chk['min_eig_M']:.3g}", f"{status}, not re-verified")
    return Certificate(Pv, Lv, chk["min_eig_M"], float(c), status, chk["min_eig_P"],
                       chk["min_eig_M"], chk["residual_PE_C"])


def max_certified_c(A: ArrayLike, E: ArrayLike, C: ArrayLike, *, L: ArrayLike | None = None,
                    margin: float = 1e-4, eps: float = 1e-6, bound: float = 1e3) -> Certificate:
    """The largest ``c = (delta_f^2 + delta_u^2 delta_g^2)/2`` for which (4.22) can be certified
    (with margin ``margin``); returns the certificate at that ``c``."""
    A, E, C = _data(A, E, C)
    _design_options(L, eps, bound)
    positive(margin, "margin")
    Lg = None if L is None else np.asarray(L, dtype=float).reshape(E.shape)
    c = cp.Variable()
    P, Y, cons = _observer_lmi(A, E, C, c, margin, Lg, eps, bound)
    prob = cp.Problem(cp.Maximize(c), [*cons, c >= 0, c <= bound])
    status = _solve(prob, "the largest certified c in (4.22)")
    Pv = 0.5 * (P.value + P.value.T)
    Lv = np.linalg.solve(Pv, Y.value) if Lg is None else Lg
    cv = float(c.value)
    chk = verify(Pv, E, C, L=Lv, A=A, c=cv)
    if chk["min_eig_P"] <= 0 or chk["min_eig_M"] <= 0:
        raise InfeasibleProgramError(
            f"no certified c: min eig P = {chk['min_eig_P']:.3g}, min eig sym(M) = "
            f"{chk['min_eig_M']:.3g}", f"{status}, not re-verified")
    return Certificate(Pv, Lv, chk["min_eig_M"], cv, status, chk["min_eig_P"],
                       chk["min_eig_M"], chk["residual_PE_C"])
