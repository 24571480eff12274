"""Disturbance decoupling of the delay-compensated observer by eigenstructure assignment.

The observer of a sampled plant whose output arrives ``tau`` periods late has the error matrix
``L = Phi - F C Phi^{-tau}`` (eq. (7) of Zheng, Fang, Wang & Li). Lemma 2 of the paper gives two
sufficient conditions for the residual ``r = Q C e + Q D f`` (eq. (9)) to be blind to the
disturbance, with ``H = Q C``:

1. ``H Gamma_d = 0``, ``H F C sum_{i=1}^{tau} Phi^{i-tau-1} Gamma_d = 0`` and ``H L = 0``
   (the rows of ``H`` are left eigenvectors of ``L`` for the eigenvalue 0);
2. the same first two conditions and ``L Gamma_d = 0`` (``Gamma_d`` is a right eigenvector).

Writing ``G = C Phi^{-tau}`` for the effective output matrix, ``L = Phi - F G`` is an ordinary
observer matrix, and both assignments reduce to linear algebra:

* ``H L = 0`` fixes ``H F`` through the linear system ``(H F) C = H Phi^{tau+1}``; with it the
  second condition of case 1 becomes ``H Phi^i Gamma_d = 0``, a condition on ``Q`` alone.
  :func:`admissible_q` returns the null space of these linear conditions on ``Q``.

For ``tau >= 2`` the second condition must hold term by term, ``H F C Phi^{i-tau-1} Gamma_d = 0``
for each ``i = 1..tau``: in eq. (11) each term carries its own ``z^{-i}``, so a vanishing *sum*
(as Lemma 2 is printed) does not make ``G_rd`` vanish. For ``tau = 1`` the two readings agree.
* In coordinates that split off ``H`` (or ``Gamma_d``), ``L`` is block triangular; its free block
  is the observer matrix of a smaller pair, whose gain :func:`scipy.signal.place_poles` computes.

Case 2 as printed is *not* sufficient in general (the disturbance re-enters through the delayed
terms ``F C Phi^{i-tau-1} Gamma_d`` unless these lie in a subspace of ``ker H`` that ``L`` leaves
invariant); :func:`assign_right_eigenvectors` implements the assignment, and the caller must check
``G_rd`` (:func:`ftcbook.ncs.observer.markov_parameters`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray
from scipy.signal import place_poles

from ftcbook.book.checks import finite_array, finite_matrix, integer, nonnegative

TOL = 1e-9


class DecouplingInfeasible(ValueError):
    """The conditions of Lemma 2 cannot be met for this system (no Q, or no F)."""


def _matrix(x: ArrayLike, name: str, ndim: int = 2) -> NDArray[np.float64]:
    a = np.asarray(x, dtype=float)
    if a.ndim == 1 and ndim == 2:
        a = a[:, None]
    if a.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-d array; got shape {np.shape(x)}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite; it holds NaN or infinity")
    return a


def check_system(Phi: ArrayLike, C: ArrayLike, Gamma_d: ArrayLike | None = None,
                 tau: int = 0) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                        NDArray[np.float64] | None]:
    """Validate ``(Phi, C, Gamma_d, tau)``: shapes, finiteness, Phi invertible, (Phi, C) observable.

    Raises
    ------
    ValueError
        On inconsistent shapes, a negative or non-integer ``tau``, a singular ``Phi`` (the backward
        prediction of eq. (4) needs ``Phi^{-1}``) or an unobservable pair (Lemma 1 needs it).
    """
    Phi = _matrix(Phi, "Phi")
    C = _matrix(C, "C")
    n = Phi.shape[0]
    if Phi.shape != (n, n):
        raise ValueError(f"Phi must be square; got shape {Phi.shape}")
    if C.shape[1] != n:
        raise ValueError(f"C must have {n} columns (the state dimension); got shape {C.shape}")
    if isinstance(tau, bool) or int(tau) != tau or tau < 0:
        raise ValueError(f"tau must be a non-negative integer number of periods; got {tau!r}")
    if Gamma_d is not None:
        Gamma_d = _matrix(Gamma_d, "Gamma_d")
        if Gamma_d.shape[0] != n:
            raise ValueError(f"Gamma_d must have {n} rows; got shape {Gamma_d.shape}")
    if np.linalg.cond(Phi) > 1e12:
        raise ValueError("Phi is singular (condition number > 1e12): the delayed output cannot be "
                         "predicted backwards (eq. (4) needs Phi^{-1}); a sampled plant "
                         "Phi = e^{AT} is always invertible")
    require_observable(Phi, C)
    return Phi, C, Gamma_d


def require_observable(Phi: NDArray[np.float64], C: NDArray[np.float64], name: str = "(Phi, C)",
                       tol: float = 1e-9) -> None:
    """Raise ``ValueError`` unless the pair is observable (PBH rank test at every eigenvalue)."""
    Phi = finite_matrix(Phi, None, "Phi")
    n = Phi.shape[0]
    if Phi.shape != (n, n):
        raise ValueError(f"Phi must be square; got shape {Phi.shape}")
    C = finite_array(C, "C", (None, n), nonempty=False)
    nonnegative(tol, "tol")
    for lam in np.linalg.eigvals(Phi):
        M = np.vstack([Phi - lam * np.eye(n), C.astype(complex)])
        s = np.linalg.svd(M, compute_uv=False)
        if s[-1] <= tol * max(1.0, s[0]):
            raise ValueError(f"{name} is unobservable: the mode {lam:.4g} does not reach the "
                             "output, so its observer eigenvalue cannot be placed (Lemma 1)")


def effective_output(Phi: NDArray[np.float64], C: NDArray[np.float64], tau: int
                     ) -> NDArray[np.float64]:
    """``G = C Phi^{-tau}``, the output matrix seen by the delay-compensated observer (eq. (6))."""
    Phi = finite_matrix(Phi, None, "Phi")
    if Phi.shape[0] != Phi.shape[1]:
        raise ValueError(f"Phi must be square; got shape {Phi.shape}")
    C = finite_matrix(C, (None, Phi.shape[0]), "C")
    tau = integer(tau, "tau", 0)
    return C @ np.linalg.matrix_power(np.linalg.inv(Phi), tau)


def _null_rows(M: NDArray[np.float64], tol: float = TOL) -> NDArray[np.float64]:
    """Orthonormal rows spanning the left null space of ``M`` (``x M = 0``)."""
    if M.size == 0:
        return np.eye(M.shape[0])
    return sla.null_space(M.T, rcond=tol).T


def admissible_q(Phi: ArrayLike, C: ArrayLike, Gamma_d: ArrayLike, tau: int) -> NDArray[np.float64]:
    """Rows spanning every ``Q`` that meets case 1 of Lemma 2 (left-eigenvector assignment).

    The conditions are linear in ``(Q, X)`` with ``X = H F``:
    ``Q C Phi^i Gamma_d = 0`` for ``i = 0..tau`` and ``Q C Phi^{tau+1} = X C``.
    The answer is their null space projected on ``Q``, with the directions ``Q C = 0`` removed
    (they give no residual). Rows are orthonormal in the quotient by ``ker C^T``.

    Raises
    ------
    DecouplingInfeasible
        If no ``Q`` with ``Q C != 0`` meets the conditions.
    """
    Phi, C, Gd = check_system(Phi, C, Gamma_d, tau)
    m = C.shape[0]
    P = np.linalg.matrix_power(Phi, tau + 1)
    # Unknown row vector z = [Q (1 x m), X (1 x m)]; z M = 0 with M stacking the conditions.
    dist = [C @ np.linalg.matrix_power(Phi, i) @ Gd for i in range(tau + 1)]
    top = np.hstack([*dist, C @ P])
    bottom = np.hstack([*(np.zeros((m, Gd.shape[1])) for _ in dist), -C])
    Z = _null_rows(np.vstack([top, bottom]))
    Qs = Z[:, :m] if Z.size else np.zeros((0, m))
    # Keep only directions with Q C != 0: orthonormal basis of the image of Qs under C^T.
    if Qs.shape[0]:
        U, s, Vt = np.linalg.svd(Qs @ C, full_matrices=False)
        keep = s > TOL * max(1.0, s[0] if s.size else 1.0)
        if np.any(keep):
            # rows of Q whose H = Q C are orthonormal
            coeff = (U[:, keep] / s[keep]).T
            return coeff @ Qs
    raise DecouplingInfeasible(
        "no Q with QC != 0 satisfies case 1 of Lemma 2: QC Phi^i Gamma_d = 0 (i = 0..tau) "
        "and QC Phi^(tau+1) in the row space of C have only the trivial "
        f"solution (m = {m} outputs, {Gd.shape[1]} disturbances, tau = {tau}); use more outputs "
        "or fewer disturbance directions")


def _check_poles(poles: ArrayLike, count: int, require_stable: bool) -> NDArray[np.complex128]:
    p = np.atleast_1d(np.asarray(poles, dtype=complex))
    if p.ndim != 1 or p.size != count:
        raise ValueError(f"expected {count} free eigenvalues (n minus the assigned ones); "
                         f"got {p.size}")
    if not np.all(np.isfinite(p)):
        raise ValueError("the requested eigenvalues must be finite")
    for z in p[np.abs(p.imag) > 0]:
        if not np.any(np.isclose(p, np.conj(z))):
            raise ValueError(f"complex eigenvalue {z} needs its conjugate in the list")
    if require_stable and np.any(np.abs(p) >= 1):
        raise ValueError(f"requested eigenvalues {p[np.abs(p) >= 1]} are not inside the unit "
                         "circle; pass require_stable=False to place them anyway")
    return p


def _observer_gain(A: NDArray[np.float64], Cr: NDArray[np.float64], poles: NDArray[np.complex128]
                   ) -> NDArray[np.float64]:
    """Gain K with eig(A - K Cr) = poles, by scipy's place_poles on the dual pair."""
    if A.shape[0] == 0:
        return np.zeros((0, Cr.shape[0]))
    require_observable(A, Cr, name="the reduced pair of the free eigenvalues")
    if Cr.shape[0] == 1 or np.linalg.matrix_rank(Cr) == 1:
        # place_poles needs rank(B) >= multiplicity; a single output allows simple poles only
        _, counts = np.unique(np.round(poles, 9), return_counts=True)
        if counts.max() > np.linalg.matrix_rank(Cr):
            raise ValueError("a pole repeated more often than the number of independent outputs "
                             "cannot be placed; spread the requested eigenvalues")
    U, sv, _ = np.linalg.svd(Cr)
    rank = int((sv > 1e-9 * sv[0]).sum())
    if rank < Cr.shape[0]:
        # place_poles needs a full-rank output matrix: place with the rank-many independent
        # combinations Ur' Cr of the outputs and map the gain back (K = Kr Ur')
        Ur = U[:, :rank]
        res = place_poles(A.T, (Ur.T @ Cr).T, poles)
        return np.real_if_close(res.gain_matrix.T @ Ur.T).astype(float)
    res = place_poles(A.T, Cr.T, poles)
    return np.real_if_close(res.gain_matrix.T).astype(float)


@dataclass(frozen=True)
class Assignment:
    """Gain ``F`` and the resulting ``L = Phi - F G``; ``fixed`` = residual of the linear system."""

    F: NDArray[np.float64]
    L: NDArray[np.float64]
    fixed_residual: float


def assign_left_eigenvectors(Phi: ArrayLike, G: ArrayLike, H: ArrayLike, poles: ArrayLike,
                             require_stable: bool = True) -> Assignment:
    """``F`` with ``H (Phi - F G) = 0`` and the other eigenvalues of ``Phi - F G`` at ``poles``.

    The rows of ``H`` (full row rank ``p``) become left eigenvectors for the eigenvalue 0
    (case 1 of Lemma 2). Write ``F = H^+ X + N K`` with ``N`` an orthonormal basis of ``ker H``:
    ``X`` solves the linear system ``X G = H Phi`` (least squares, residual checked), and with
    ``T = [H; N^T]`` the matrix ``T L T^{-1}`` is block lower triangular with free block
    ``N^T (Phi - H^+ X G) R_2 - K G R_2`` (``R_2`` = last columns of ``T^{-1}``), placed by
    :func:`scipy.signal.place_poles`.

    Raises
    ------
    DecouplingInfeasible
        If ``H Phi`` is not in the row space of ``G`` (no ``F`` gives ``H L = 0``).
    ValueError
        On bad shapes, a rank-deficient ``H``, a wrong number of poles, poles outside the unit
        circle (unless ``require_stable=False``) or an unobservable reduced pair.
    """
    Phi, G, H = _matrix(Phi, "Phi"), _matrix(G, "G"), _matrix(H, "H")
    n = Phi.shape[0]
    if Phi.shape != (n, n) or G.shape[1] != n or H.shape[1] != n:
        raise ValueError(f"inconsistent shapes Phi {Phi.shape}, G {G.shape}, H {H.shape}; "
                         "expected (n, n), (m, n), (p, n)")
    p = H.shape[0]
    if np.linalg.matrix_rank(H) < p or p >= n + 1:
        raise ValueError(f"H must have full row rank; rank {np.linalg.matrix_rank(H)} < {p}")
    poles = _check_poles(poles, n - p, require_stable)
    # linear system X G = H Phi, solved by least squares and checked
    X = np.linalg.lstsq(G.T, (H @ Phi).T, rcond=None)[0].T
    resid = float(np.linalg.norm(X @ G - H @ Phi))
    if resid > 1e-8 * max(1.0, float(np.linalg.norm(H @ Phi))):
        raise DecouplingInfeasible(
            f"H Phi is not in the row space of G = C Phi^-tau (residual {resid:.2e}): no gain F "
            "makes H a left eigenvector of L (case 1 of Lemma 2 fails)")
    N = sla.null_space(H)
    F0 = np.linalg.pinv(H) @ X
    T = np.vstack([H, N.T])
    R2 = np.linalg.inv(T)[:, p:]
    A0 = Phi - F0 @ G
    K = _observer_gain(N.T @ A0 @ R2, G @ R2, poles)
    F = F0 + N @ K
    return Assignment(F, Phi - F @ G, resid)


def assign_right_eigenvectors(Phi: ArrayLike, G: ArrayLike, V: ArrayLike, poles: ArrayLike,
                              require_stable: bool = True) -> Assignment:
    """``F`` with ``(Phi - F G) V = 0`` and the other eigenvalues of ``Phi - F G`` at ``poles``.

    The columns of ``V`` (full column rank ``q``) become right eigenvectors for the eigenvalue 0
    (case 2 of Lemma 2). ``F G V = Phi V`` fixes ``F`` on the range of ``s = G V`` (which must
    have full column rank): ``F = Phi V s^+ + K M^T`` with ``M`` an orthonormal basis of
    ``ker s^T``; in coordinates ``[V, W]`` the free block is placed by place_poles.

    Raises
    ------
    DecouplingInfeasible
        If ``G V`` is rank deficient (a disturbance direction invisible at the output cannot be
        pinned to the eigenvalue 0).
    """
    Phi, G, V = _matrix(Phi, "Phi"), _matrix(G, "G"), _matrix(V, "V")
    n = Phi.shape[0]
    if Phi.shape != (n, n) or G.shape[1] != n or V.shape[0] != n:
        raise ValueError(f"inconsistent shapes Phi {Phi.shape}, G {G.shape}, V {V.shape}; "
                         "expected (n, n), (m, n), (n, q)")
    q = V.shape[1]
    if np.linalg.matrix_rank(V) < q:
        raise ValueError("V must have full column rank")
    s = G @ V
    if np.linalg.matrix_rank(s) < q:
        raise DecouplingInfeasible(
            "G V = C Phi^-tau Gamma_d is rank deficient: F G V = Phi V has no solution, so "
            "Gamma_d cannot be a right eigenvector of L for 0 (case 2 of Lemma 2 fails)")
    poles = _check_poles(poles, n - q, require_stable)
    F0 = Phi @ V @ np.linalg.pinv(s)
    M = sla.null_space(s.T)
    A0, C0 = Phi - F0 @ G, M.T @ G
    W = sla.null_space(V.T)
    Tinv = np.hstack([V, W])
    T2 = np.linalg.inv(Tinv)[q:, :]
    K2 = _observer_gain(T2 @ A0 @ W, C0 @ W, poles)
    F = F0 + W @ K2 @ M.T
    resid = float(np.linalg.norm(F @ s - Phi @ V))
    return Assignment(F, Phi - F @ G, resid)


def lemma2_residuals(Phi: ArrayLike, C: ArrayLike, Gamma_d: ArrayLike, tau: int, F: ArrayLike,
                     Q: ArrayLike) -> dict[str, float]:
    """Norms of the quantities Lemma 2 requires to vanish (both cases).

    ``"H F C Phi^(i-tau-1) Gamma_d"`` is the largest of the ``tau`` terms (each must vanish, see
    the module docstring); ``"... (sum, as printed)"`` is the printed sum.
    """
    Phi, C, Gd = check_system(Phi, C, Gamma_d, tau)
    F, Q = _matrix(F, "F"), np.atleast_2d(finite_array(Q, "Q"))
    n = Phi.shape[0]
    if F.shape != (n, C.shape[0]) or Q.shape[1] != C.shape[0]:
        raise ValueError(f"F must be ({n}, {C.shape[0]}) and Q must have {C.shape[0]} columns; "
                         f"got F {F.shape}, Q {Q.shape}")
    Pinv = np.linalg.inv(Phi)
    H = Q @ C
    L = Phi - F @ C @ np.linalg.matrix_power(Pinv, tau)
    terms = [H @ F @ C @ np.linalg.matrix_power(Pinv, tau + 1 - i) @ Gd
             for i in range(1, tau + 1)]
    return {"H Gamma_d": float(np.linalg.norm(H @ Gd)),
            "H F C Phi^(i-tau-1) Gamma_d": max((float(np.linalg.norm(t)) for t in terms),
                                               default=0.0),
            "H F C sum Phi^(i-tau-1) Gamma_d (sum, as printed)":
                float(np.linalg.norm(sum(terms, np.zeros_like(H @ Gd)))),
            "H L": float(np.linalg.norm(H @ L)),
            "L Gamma_d": float(np.linalg.norm(L @ Gd))}


@dataclass(frozen=True)
class DecoupledDesign:
    """Result of :func:`decoupled_observer`: ``Q``, ``F``, ``L`` and the spectrum of ``L``."""

    Q: NDArray[np.float64]
    F: NDArray[np.float64]
    L: NDArray[np.float64]
    tau: int
    mode: str
    eigenvalues: NDArray[np.complex128]


def decoupled_observer(Phi: ArrayLike, C: ArrayLike, Gamma_d: ArrayLike, tau: int,
                       poles: ArrayLike, Q: ArrayLike | None = None, mode: str = "left",
                       require_stable: bool = True) -> DecoupledDesign:
    """Steps 1–2 of the paper's design algorithm (Sec. 4) for a constant delay ``tau``.

    ``mode="left"``: ``Q`` from :func:`admissible_q` (or checked if given), ``F`` from
    :func:`assign_left_eigenvectors` with ``H = Q C``; then ``G_rd = 0`` exactly.
    ``mode="right"``: ``Q`` must satisfy ``Q C Gamma_d = 0``; ``F`` from
    :func:`assign_right_eigenvectors` with ``V = Gamma_d``; the second condition of Lemma 2 is
    checked afterwards. ``poles`` are the eigenvalues of ``L`` other than the assigned zeros.

    Raises
    ------
    DecouplingInfeasible
        When a condition of Lemma 2 cannot be met.
    """
    Phi, C, Gd = check_system(Phi, C, Gamma_d, tau)
    G = effective_output(Phi, C, tau)
    if mode not in ("left", "right"):
        raise ValueError(f"mode must be 'left' or 'right'; got {mode!r}")
    if Q is None:
        if mode == "right":
            Qs = _null_rows(C @ Gd)
            Qs = Qs[np.linalg.norm(Qs @ C, axis=1) > TOL]
            if Qs.shape[0] == 0:
                raise DecouplingInfeasible("no Q with Q C Gamma_d = 0 and Q C != 0")
            Q = Qs
        else:
            Q = admissible_q(Phi, C, Gd, tau)
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    if Q.shape[1] != C.shape[0]:
        raise ValueError(f"Q must have {C.shape[0]} columns (one per output); got {Q.shape}")
    H = Q @ C
    scale = max(1.0, float(np.linalg.norm(H)) * float(np.linalg.norm(Gd)))
    if np.linalg.norm(H @ Gd) > 1e-9 * scale:
        raise DecouplingInfeasible(f"Q C Gamma_d = {np.round(H @ Gd, 6).tolist()} is not zero "
                                   "(step 1 of the algorithm fails for this Q)")
    if mode == "left":
        # H L = 0 with L = Phi - F C Phi^-tau: left eigenvectors of L are the rows of H.
        a = assign_left_eigenvectors(Phi, G, H, poles, require_stable)
    else:
        a = assign_right_eigenvectors(Phi, G, Gd, poles, require_stable)
    res = lemma2_residuals(Phi, C, Gd, tau, a.F, Q)
    key = "H L" if mode == "left" else "L Gamma_d"
    for name in ("H F C Phi^(i-tau-1) Gamma_d", key):
        if res[name] > 1e-7 * max(1.0, float(np.linalg.norm(a.F))):
            raise DecouplingInfeasible(f"Lemma 2 ({mode} eigenvectors): {name} = {res[name]:.2e} "
                                       "is not zero for this Q; no decoupling design")
    return DecoupledDesign(Q, a.F, a.L, int(tau), mode, np.linalg.eigvals(a.L))
