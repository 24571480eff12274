"""Fault isolation filters for a residual ``r = G_rf(z) f`` (Sec. 4 of Zheng, Fang, Wang & Li).

* :func:`exact_inverse` — eq. (13): when ``G_rf`` (``p x m``) has full column rank ``m``, the
  filter ``P = Lambda (P_0 G_rf)^{-1} P_0`` makes ``P G_rf = Lambda`` diagonal. We take
  ``Lambda = diag(z^{-r_j})`` with ``r_j`` the delay of fault ``j``, which keeps ``P`` proper;
  ``P`` is stable only if ``P_0 G_rf`` has no zeros outside the unit circle (checked).
* :func:`fir_model_matching` — eq. (14): minimise ``||Lambda - P G_rf||_inf`` over FIR filters
  ``P(z) = sum_{j=0}^N P_j z^{-j}``. The error system has fixed ``A, B`` and ``C, D`` affine in
  the taps, so the discrete bounded-real lemma turns (14) into one SDP (solved by cvxpy).
* :func:`hinf_norm_sdp` and :func:`ftcbook.ncs.observer.frequency_gain`: the H-infinity norm by
  the same lemma and by a dense frequency sweep, to check each other.

The paper's text asks for full *row* rank in one place and full *column* rank in another; only
column rank makes a diagonal ``P G_rf`` possible, and that is what is checked here.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import control as ct
import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, integer, nonnegative, positive


class ModelMatchingError(RuntimeError):
    """The SDP of the model-matching / norm problem did not solve to optimality."""


def _statespace(G: object, name: str) -> None:
    """``TypeError`` unless ``G`` is a ``control.StateSpace``."""
    if not isinstance(G, ct.StateSpace):
        raise TypeError(f"{name} must be a control.StateSpace; got {type(G).__name__}")


def minimal(G: ct.StateSpace, tol: float = 1e-9) -> ct.StateSpace:
    """Minimal realisation: keep the controllable, then the observable subspace (SVD bases).

    Hand-written because python-control's ``minreal`` needs slycot, which is not installed.
    """
    _statespace(G, "G")
    nonnegative(tol, "tol")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (G.A, G.B, G.C, G.D))
    n = A.shape[0]
    if n == 0:
        return G
    blocks, M = [], B
    for _ in range(n):
        blocks.append(M)
        M = A @ M
    U, s, _ = np.linalg.svd(np.hstack(blocks), full_matrices=False)
    U = U[:, s > tol * max(1.0, s[0])] if s.size and s[0] > 0 else U[:, :0]
    A, B, C = U.T @ A @ U, U.T @ B, C @ U
    n = A.shape[0]
    if n:
        rows, M = [], C
        for _ in range(n):
            rows.append(M)
            M = M @ A
        _, s, Vt = np.linalg.svd(np.vstack(rows), full_matrices=False)
        V = Vt[s > tol * max(1.0, s[0])] if s.size and s[0] > 0 else Vt[:0]
        A, B, C = V @ A @ V.T, V @ B, C @ V.T
    return ct.ss(A, B, C, D, dt=G.dt)


def _stable_minimal(G: ct.StateSpace, name: str) -> ct.StateSpace:
    if not isinstance(G, ct.StateSpace) or not G.isdtime(strict=True):
        raise ValueError(f"{name} must be a discrete-time control.StateSpace")
    Gm = minimal(G)
    if Gm.nstates and np.max(np.abs(np.linalg.eigvals(Gm.A))) >= 1 - 1e-9:
        raise ValueError(f"{name} has poles on or outside the unit circle after removing "
                         "unobservable/uncontrollable modes; its H-infinity norm is infinite")
    return Gm


def _brl_matrix(A, B, C, D, gamma, X):
    n, m = B.shape
    p = C.shape[0]
    return cp.bmat([[A.T @ X @ A - X, A.T @ X @ B, C.T],
                    [B.T @ X @ A, B.T @ X @ B - gamma * np.eye(m), D.T],
                    [C, D, -gamma * np.eye(p)]])


def _brl_constraints(A, B, C, D, gamma, X, margin: float = 1e-7):
    """Discrete bounded-real lemma: ||C (zI-A)^{-1} B + D||_inf < gamma (LMI, linear in C, D)."""
    n, m = B.shape
    p = C.shape[0]
    M = _brl_matrix(A, B, C, D, gamma, X)
    size = n + m + p
    Ms = (M + M.T) / 2
    return [X >> margin * np.eye(n), Ms << -margin * np.eye(size)]


def _solve(prob: cp.Problem, solver: str, what: str, lmi: tuple | None = None) -> None:
    """Solve and check the status. ``optimal_inaccurate`` is accepted only if the returned point
    satisfies the bounded-real LMI ``lmi = (X, M-expression)`` to 1e-7 (an a-posteriori check)."""
    try:
        with warnings.catch_warnings():   # the status is checked below
            warnings.filterwarnings("ignore", "Solution may be inaccurate", UserWarning)
            prob.solve(solver=solver)
    except cp.error.SolverError as err:
        raise ModelMatchingError(f"{what}: solver {solver} failed ({err})") from err
    if prob.status == cp.OPTIMAL:
        return
    if prob.status == cp.OPTIMAL_INACCURATE and lmi is not None:
        X, M = lmi
        worst_M = float(np.max(np.linalg.eigvalsh((M.value + M.value.T) / 2)))
        worst_X = float(np.min(np.linalg.eigvalsh(X.value)))
        if worst_M <= 1e-7 and worst_X > 0:
            return
    raise ModelMatchingError(f"{what}: solver {solver} returned status {prob.status!r}")


def hinf_norm_sdp(G: ct.StateSpace, solver: str = "CLARABEL") -> float:
    """``||G||_inf`` of a stable discrete system by the bounded-real lemma (an SDP)."""
    G = _stable_minimal(G, "G")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (G.A, G.B, G.C, G.D))
    if A.shape[0] == 0:
        return float(np.linalg.norm(D, 2))
    gamma = cp.Variable(nonneg=True)
    X = cp.Variable((A.shape[0], A.shape[0]), symmetric=True)
    prob = cp.Problem(cp.Minimize(gamma), _brl_constraints(A, B, C, D, gamma, X))
    _solve(prob, solver, "H-infinity norm SDP", (X, _brl_matrix(A, B, C, D, gamma, X)))
    return float(gamma.value)


@dataclass(frozen=True)
class MatchingResult:
    """FIR filter ``P(z) = sum_j taps[j] z^{-j}`` minimising (14) and the achieved norm."""

    taps: NDArray[np.float64]
    gamma: float
    error_system: ct.StateSpace
    filter: ct.StateSpace
    status: str


def fir_filter(taps: ArrayLike, dt: float) -> ct.StateSpace:
    """State space of ``P(z) = sum_{j=0}^N P_j z^{-j}`` for taps of shape ``(N+1, m, p)``."""
    taps = finite_array(taps, "taps")
    if dt is not True:
        positive(dt, "dt")
    if taps.ndim != 3:
        raise ValueError(f"taps must have shape (N+1, m, p); got {taps.shape}")
    N, m, p = taps.shape[0] - 1, taps.shape[1], taps.shape[2]
    if N == 0:
        return ct.ss(np.zeros((0, 0)), np.zeros((0, p)), np.zeros((m, 0)), taps[0], dt=dt)
    A = np.zeros((N * p, N * p))
    A[p:, :-p] = np.eye((N - 1) * p)
    B = np.zeros((N * p, p))
    B[:p] = np.eye(p)
    C = np.hstack(list(taps[1:]))
    return ct.ss(A, B, C, taps[0], dt=dt)


def fir_model_matching(G: ct.StateSpace, Lambda: ArrayLike | ct.StateSpace, order: int,
                       solver: str = "CLARABEL") -> MatchingResult:
    """Solve (14), ``min ||Lambda(z) - P(z) G(z)||_inf``, over FIR ``P`` of the given order.

    ``G`` is ``p x m`` (residuals x faults), ``Lambda`` an ``m x m`` constant or stable system.
    The error system is realised on ``[x_Lambda; x_G; y_G(k-1..k-N)]``; its ``C, D`` are affine
    in the taps, and the bounded-real LMI is minimised in ``gamma`` with cvxpy.

    Raises
    ------
    ValueError
        On an unstable ``G``/``Lambda``, mismatched sizes or a negative order.
    ModelMatchingError
        If the SDP does not solve to optimality.
    """
    order = integer(order, "order", 0)
    G = _stable_minimal(G, "G_rf")
    p, m = G.noutputs, G.ninputs
    if not isinstance(Lambda, ct.StateSpace):
        Lam = np.atleast_2d(finite_array(Lambda, "Lambda"))
        Lambda = ct.ss(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((Lam.shape[0], 0)), Lam,
                       dt=G.dt)
    Lambda = _stable_minimal(Lambda, "Lambda")
    if (Lambda.noutputs, Lambda.ninputs) != (m, m):
        raise ValueError(f"Lambda must be {m} x {m} (faults x faults); got "
                         f"{Lambda.noutputs} x {Lambda.ninputs}")
    Al, Bl, Cl, Dl = (np.asarray(M, dtype=float) for M in (Lambda.A, Lambda.B, Lambda.C,
                                                           Lambda.D))
    Ag, Bg, Cg, Dg = (np.asarray(M, dtype=float) for M in (G.A, G.B, G.C, G.D))
    nl, ng, nd = Al.shape[0], Ag.shape[0], order * p
    n = nl + ng + nd
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    A[:nl, :nl], B[:nl] = Al, Bl
    A[nl:nl + ng, nl:nl + ng], B[nl:nl + ng] = Ag, Bg
    if order:
        # y_G(k) enters the delay line; the line shifts down by one block each step
        A[nl + ng:nl + ng + p, nl:nl + ng] = Cg
        B[nl + ng:nl + ng + p] = Dg
        A[nl + ng + p:, nl + ng:n - p] = np.eye(nd - p)
    taps = [cp.Variable((m, p)) for _ in range(order + 1)]
    Cpart = [np.asarray(Cl)] if nl else []
    Cexpr = cp.hstack([*(cp.Constant(c) for c in Cpart), -taps[0] @ Cg,
                       *(-taps[j] for j in range(1, order + 1))]) if n else None
    Dexpr = Dl - taps[0] @ Dg
    gamma = cp.Variable(nonneg=True)
    if n == 0:
        prob = cp.Problem(cp.Minimize(gamma), [cp.sigma_max(Dexpr) <= gamma])
        lmi = None
    else:
        X = cp.Variable((n, n), symmetric=True)
        prob = cp.Problem(cp.Minimize(gamma), _brl_constraints(A, B, Cexpr, Dexpr, gamma, X))
        lmi = (X, _brl_matrix(A, B, Cexpr, Dexpr, gamma, X))
    _solve(prob, solver, "model matching (14)", lmi)
    T = np.array([t.value for t in taps])
    Cnum = np.hstack([*Cpart, -T[0] @ Cg, *(-T[j] for j in range(1, order + 1))]) \
        if n else np.zeros((m, 0))
    err = ct.ss(A, B, Cnum, Dl - T[0] @ Dg, dt=G.dt)
    return MatchingResult(T, float(gamma.value), err, fir_filter(T, G.dt), prob.status)


def column_delays(G: ct.StateSpace, max_steps: int = 50) -> tuple[list[int], NDArray[np.float64]]:
    """Per fault column ``j``: the first ``r_j`` with a non-zero Markov parameter column, and the
    matrix ``M`` of these leading columns (``G(z) diag(z^{r_j}) -> M`` as ``z -> infinity``)."""
    _statespace(G, "G")
    integer(max_steps, "max_steps", 1)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (G.A, G.B, G.C, G.D))
    delays, cols = [], []
    for j in range(B.shape[1]):
        col, Ak = D[:, j], B[:, j]
        for r in range(max_steps):
            if r:
                col, Ak = C @ Ak, A @ Ak
            if np.abs(col).max() > 1e-10:
                delays.append(r)
                cols.append(col)
                break
        else:
            raise ValueError(f"fault {j} does not reach the residual (column {j} of G_rf is "
                             "zero): it cannot be isolated")
    return delays, np.column_stack(cols)


def exact_inverse(G: ct.StateSpace, P0: ArrayLike | None = None
                  ) -> tuple[ct.StateSpace, list[int]]:
    """Filter ``P`` of eq. (13) with ``Lambda = diag(z^{-r_j})``; returns ``(P, [r_j])``.

    ``G`` is ``p x m`` with full column rank ``m``. With ``r_j`` the delay of fault ``j``
    (:func:`column_delays`), ``S(z) = P0 G(z) diag(z^{r_j})`` is proper with the invertible limit
    ``P0 M``, and ``P = S^{-1} P0`` gives ``P G = diag(z^{-r_j})`` — (13) with the least delays
    that keep ``P`` proper. ``P0`` (``m x p``) defaults to ``M^T``.

    Raises
    ------
    ValueError
        If ``G`` has more columns than rows, ``P0 M`` is singular, or the inverse is unstable
        (``P0 G`` has zeros outside the unit circle).
    """
    if not isinstance(G, ct.StateSpace) or not G.isdtime(strict=True):
        raise ValueError("G must be a discrete-time control.StateSpace")
    p, m = G.noutputs, G.ninputs
    if m > p:
        raise ValueError(f"G_rf is {p} x {m}: full column rank is impossible with fewer "
                         "residuals than faults, so (13) does not apply; use model matching (14)")
    G = minimal(G)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (G.A, G.B, G.C, G.D))
    delays, M = column_delays(G)
    P0 = M.T if P0 is None else np.atleast_2d(finite_array(P0, "P0"))
    if P0.shape != (m, p):
        raise ValueError(f"P0 must be {m} x {p}; got {P0.shape}")
    Dt = P0 @ M
    if np.linalg.cond(Dt) > 1e10:
        raise ValueError("P0 G_rf diag(z^r_j) has a singular limit: G_rf lacks full column rank "
                         "(or P0 is a poor choice), so (13) does not apply; use (14)")
    # S = P0 G diag(z^{r_j}) realised column by column (one copy of (A, B_j) per fault)
    n = A.shape[0]
    As = np.kron(np.eye(m), A)
    Bs = np.zeros((n * m, m))
    Cs = np.zeros((m, n * m))
    for j, r in enumerate(delays):
        Bs[j * n:(j + 1) * n, j] = B[:, j]
        Cs[:, j * n:(j + 1) * n] = P0 @ C @ np.linalg.matrix_power(A, r)
    Di = np.linalg.inv(Dt)
    inv = minimal(ct.ss(As - Bs @ Di @ Cs, Bs @ Di, -Di @ Cs, Di, dt=G.dt))
    if inv.nstates and np.max(np.abs(np.linalg.eigvals(inv.A))) >= 1 - 1e-9:
        raise ValueError("P0 G_rf has zeros on or outside the unit circle: the exact inverse (13) "
                         "is unstable; use model matching (14)")
    P = ct.series(ct.ss(np.zeros((0, 0)), np.zeros((0, p)), np.zeros((m, 0)), P0, dt=G.dt), inv)
    return P, delays
