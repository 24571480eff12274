"""Lifted (stacked-window) matrices of the governor paper and its delayed-feedback loop.

Notation of Sec. 1 of the governor paper (Stoican, Petzke, Prodan, Streif, IFAC SAFEPROCESS 2018):
for matrices ``X`` (p x n), ``Y`` (n x n), ``Z`` (n x m),

* ``Theta^N_{X,Y} = [X Y; X Y^2; ...; X Y^N]`` (``pN x n``), :func:`theta`;
* ``Phi^N_{X,Y,Z}`` the block lower-triangular Toeplitz matrix whose block row ``j = 1..N`` is
  ``[X Y^{j-1} Z, X Y^{j-2} Z, ..., X Z, 0, ..., 0]`` (``pN x mN``), :func:`phi`;
* ``diag(X)^N`` the block-diagonal N-fold copy, :func:`block_power` (the matrix counterpart of the
  N-fold Cartesian product ``P^{[N]}``).

With these, a window of outputs of ``x_{k+1} = A x_k + B u_k`` starting from ``x_{k-N}`` reads
``y_{[k-N+1,k]} = Theta^N_{C,A} x_{k-N} + Phi^N_{C,A,B} u_{[k-N,k-1]}``, windows stacked oldest
first as in the paper's notation ``x_{[k-N1,k-N2]} = [x_{k-N1}; ...; x_{k-N2}]`` -- the prediction
used by the residual (9).

The delayed feedback (6) turns the tracking error into the fixed-delay system (7),
``z_{k+1} = A z_k + B K (x~_{k-tau+1} - z_{k-tau+1}) + E w_k``, which :func:`delayed_loop_matrices`
lifts to eq. (12), ``zeta_{k+1} = Gamma zeta_k + Psi (x~_{k-tau+1}, w_k)``. The matrix ``Gamma``
printed in (12) (``A`` top left, ``-BK`` top right, identities below the diagonal) orders the lifted
state newest first, ``zeta_k = [z_k; z_{k-1}; ...; z_{k-tau+1}]``; :func:`reverse_blocks` converts
to and from the paper's oldest-first window ``z_{[k-tau+1,k]}``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, positive
from ftcbook.control.linear_design import observability_matrix


class UnstableDelayedLoop(ValueError):
    """The delayed feedback ``K`` does not stabilise the lifted loop ``Gamma`` of eq. (12)."""


class ThetaNotInvertible(ValueError):
    """``Theta^tau_{C,A}`` is not square and invertible (window ``tau`` too short, Remark 4)."""


class UnobservablePair(ValueError):
    """``(A, C)`` is not observable, so no observer gain can stabilise eq. (5) (footnote 2)."""


def _matrix(M: ArrayLike, name: str) -> NDArray[np.float64]:
    a = finite_array(M, name, nonempty=False)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2:
        raise ValueError(f"{name} must be a matrix (2-D array); got shape {np.shape(M)}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite; it holds NaN or infinity")
    return a


def _square(M: ArrayLike, name: str) -> NDArray[np.float64]:
    a = _matrix(M, name)
    if a.shape[0] != a.shape[1]:
        raise ValueError(f"{name} must be square; got shape {a.shape}")
    return a


def _positive(N: int, name: str) -> int:
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N < 1:
        raise ValueError(f"{name} must be a positive integer; got {N!r}")
    return int(N)


def theta(X: ArrayLike, Y: ArrayLike, N: int) -> NDArray[np.float64]:
    """Stacked powers ``Theta^N_{X,Y} = [X Y; X Y^2; ...; X Y^N]`` (notation of the governor paper).

    Parameters
    ----------
    X : (p, n) array_like
    Y : (n, n) array_like
    N : int
        Number of block rows, ``N >= 1``.

    Returns
    -------
    (p N, n) ndarray
        Block row ``j`` (1-based) is ``X Y^j``: ``Theta^N_{C,A} x_{k-N}`` is the free response
        ``y_{[k-N+1,k]}`` of eq. (9).

    Raises
    ------
    ValueError
        If ``Y`` is not square, ``X`` has not ``n`` columns, or ``N < 1``.
    """
    X = _matrix(X, "X")
    Y = _square(Y, "Y")
    N = _positive(N, "N")
    if X.shape[1] != Y.shape[0]:
        raise ValueError(f"X must have {Y.shape[0]} columns to match Y; got shape {X.shape}")
    rows, P = [], np.eye(Y.shape[0])
    for _ in range(N):
        P = P @ Y
        rows.append(X @ P)
    return np.vstack(rows)


def phi(X: ArrayLike, Y: ArrayLike, Z: ArrayLike, N: int) -> NDArray[np.float64]:
    """Block lower-triangular Toeplitz ``Phi^N_{X,Y,Z}`` (notation of the governor paper).

    Block ``(j, l)`` (1-based) is ``X Y^{j-l} Z`` for ``l <= j`` and zero above the diagonal, so
    row ``j`` is ``[X Y^{j-1} Z, ..., X Z, 0, ..., 0]``. ``Phi^N_{C,A,B} u_{[k-N,k-1]}`` is the
    forced response ``y_{[k-N+1,k]}`` to the inputs stacked oldest first (eqs. (9)-(11)).

    Parameters
    ----------
    X : (p, n) array_like
    Y : (n, n) array_like
    Z : (n, m) array_like
    N : int
        Number of block rows and columns, ``N >= 1``.

    Returns
    -------
    (p N, m N) ndarray

    Raises
    ------
    ValueError
        On mismatched shapes or ``N < 1``.
    """
    X = _matrix(X, "X")
    Y = _square(Y, "Y")
    Z = _matrix(Z, "Z")
    N = _positive(N, "N")
    n = Y.shape[0]
    if X.shape[1] != n:
        raise ValueError(f"X must have {n} columns to match Y; got shape {X.shape}")
    if Z.shape[0] != n:
        raise ValueError(f"Z must have {n} rows to match Y; got shape {Z.shape}")
    p, m = X.shape[0], Z.shape[1]
    blocks, P = [], np.eye(n)
    for _ in range(N):
        blocks.append(X @ P @ Z)
        P = P @ Y
    out = np.zeros((p * N, m * N))
    for j in range(N):
        for col in range(j + 1):
            out[j * p:(j + 1) * p, col * m:(col + 1) * m] = blocks[j - col]
    return out


def block_power(M: ArrayLike, k: int) -> NDArray[np.float64]:
    """Block-diagonal ``diag(M)^k = diag(M, ..., M)`` (k copies).

    It maps the k-fold Cartesian product ``P^{[k]}`` of a set ``P`` to ``(M P)^{[k]}``; e.g.
    ``u_{[k-tau,k-1]} - u_bar_{[k-tau,k-1]} = diag(K)^tau (...)`` in the proof of Lemma 2.

    Raises
    ------
    ValueError
        If ``M`` is not a matrix or ``k < 1``.
    """
    M = _matrix(M, "M")
    k = _positive(k, "k")
    return np.kron(np.eye(k), M)


def reverse_blocks(n: int, tau: int) -> NDArray[np.float64]:
    """Permutation that reverses the order of ``tau`` blocks of size ``n`` (its own inverse).

    ``reverse_blocks(n, tau) @ zeta_k`` turns the newest-first lifted state of eq. (12),
    ``[z_k; ...; z_{k-tau+1}]``, into the paper's oldest-first window ``z_{[k-tau+1,k]}``.
    """
    n = _positive(n, "n")
    tau = _positive(tau, "tau")
    return np.kron(np.fliplr(np.eye(tau)), np.eye(n))


def delayed_loop_matrices(A: ArrayLike, B: ArrayLike, K: ArrayLike, E: ArrayLike,
                          tau: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``Gamma`` and ``Psi`` of eq. (12): the lifted delayed tracking-error loop (7).

    With the lifted state ordered newest first, ``zeta_k = [z_k; z_{k-1}; ...; z_{k-tau+1}]``
    (the order ``Gamma`` of (12) implies), eq. (7) reads
    ``zeta_{k+1} = Gamma zeta_k + Psi [x~_{k-tau+1}; w_k]`` with

    ``Gamma = [[A, 0, ..., 0, -BK], [I, 0, ..., 0, 0], ..., [0, ..., I, 0]]`` and
    ``Psi = [[BK, E], [0, 0], ..., [0, 0]]``.

    For ``tau = 1`` the first and last blocks coincide and ``Gamma = A - B K``.

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like
    K : (m, n) array_like
        Feedback gain of the control law (6).
    E : (n, r) array_like
        Disturbance input matrix.
    tau : int
        Feedback delay ``tau >= 1``.

    Returns
    -------
    Gamma : (n tau, n tau) ndarray
    Psi : (n tau, n + r) ndarray
        Acting on ``[x~_{k-tau+1}; w_k]``.

    Raises
    ------
    ValueError
        On mismatched shapes or ``tau < 1``.
    """
    A, B, K, E = _loop_shapes(A, B, K, E)
    tau = _positive(tau, "tau")
    n, r = A.shape[0], E.shape[1]
    BK = B @ K
    Gamma = np.zeros((n * tau, n * tau))
    Gamma[:n, :n] += A
    Gamma[:n, (tau - 1) * n:] -= BK
    if tau > 1:
        Gamma[n:, :-n] = np.eye(n * (tau - 1))
    Psi = np.zeros((n * tau, n + r))
    Psi[:n, :n] = BK
    Psi[:n, n:] = E
    return Gamma, Psi


def _loop_shapes(A: ArrayLike, B: ArrayLike, K: ArrayLike,
                 E: ArrayLike | None) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    A = _square(A, "A")
    n = A.shape[0]
    B = np.asarray(B, dtype=float)
    if B.ndim == 1:
        B = B[:, None]
    B = _matrix(B, "B")
    if B.shape[0] != n:
        raise ValueError(f"B must have {n} rows to match A; got shape {B.shape}")
    K = _matrix(K, "K")
    if K.shape != (B.shape[1], n):
        raise ValueError(f"K must have shape ({B.shape[1]}, {n}) to match B and A; "
                         f"got {K.shape}")
    E = np.zeros((n, 0)) if E is None else np.asarray(E, dtype=float)
    E = _matrix(E[:, None] if E.ndim == 1 else E, "E")
    if E.shape[0] != n:
        raise ValueError(f"E must have {n} rows to match A; got shape {E.shape}")
    return A, B, K, E


def delayed_loop_spectral_radius(A: ArrayLike, B: ArrayLike, K: ArrayLike, tau: int) -> float:
    """Spectral radius of ``Gamma`` in eq. (12), the lifted loop ``z+ = A z - BK z_{-tau+1}``.

    Below one iff the delayed feedback ``K`` stabilises (7) (Remark 1: a stabilising static gain
    need not exist even when ``(A, B)`` is controllable).
    """
    A, B, K, E = _loop_shapes(A, B, K, None)
    Gamma, _ = delayed_loop_matrices(A, B, K, E, tau)
    return float(np.max(np.abs(np.linalg.eigvals(Gamma))))


def require_stable_delayed_loop(A: ArrayLike, B: ArrayLike, K: ArrayLike, tau: int,
                                margin: float = 0.0) -> float:
    """Spectral radius of the lifted loop (12); raise if it is not below ``1 - margin``.

    Raises
    ------
    UnstableDelayedLoop
        (a ``ValueError``) if ``rho(Gamma) >= 1 - margin``: then no bounded RPI set ``S^tau_z``
        exists and the residual sets (14) are undefined.
    """
    rho = delayed_loop_spectral_radius(A, B, K, tau)
    if not 0.0 <= margin < 1.0:
        raise ValueError(f"margin must lie in [0, 1); got {margin}")
    if rho >= 1.0 - margin:
        raise UnstableDelayedLoop(
            f"the delayed feedback K does not stabilise the lifted loop (12) with tau = {tau}: "
            f"spectral radius of Gamma is {rho:.6g}, expected < {1.0 - margin:.6g}")
    return rho


def require_observable(A: ArrayLike, C: ArrayLike) -> None:
    """Raise :class:`UnobservablePair` (a ``ValueError``) unless ``(A, C)`` is observable.

    Footnote 2 of the governor paper assumes every ``(A, C^i)`` observable, so that a gain
    ``L^i`` stabilising the estimation error (5) exists.
    """
    A = _square(A, "A")
    C = _matrix(C, "C")
    if C.shape[1] != A.shape[0]:
        raise ValueError(f"C must have {A.shape[0]} columns to match A; got shape {C.shape}")
    rank = np.linalg.matrix_rank(observability_matrix(A, C))
    if rank < A.shape[0]:
        raise UnobservablePair(f"(A, C) is not observable: the observability matrix has rank "
                               f"{rank}, expected {A.shape[0]}")


def require_invertible_theta(C: ArrayLike, A: ArrayLike, tau: int,
                             max_condition: float = 1e10) -> NDArray[np.float64]:
    """``Theta^tau_{C,A}``, checked square and invertible (Remark 4 of the governor paper).

    Fig. 3 of the paper draws the obstacles of (17) in the state plane through
    ``(Theta^tau_{C^i,A})^{-1}``, which needs ``p tau = n`` and full rank.

    Raises
    ------
    ThetaNotInvertible
        (a ``ValueError``) if ``p tau != n`` (window too short or too long) or the condition
        number exceeds ``max_condition``.
    """
    T = theta(C, A, tau)
    if T.shape[0] != T.shape[1]:
        raise ThetaNotInvertible(
            f"Theta^tau_(C,A) is {T.shape[0]} x {T.shape[1]} for tau = {tau}: expected square "
            f"(p tau = n = {T.shape[1]}); choose tau = n / p")
    positive(max_condition, "max_condition")
    cond = np.linalg.cond(T)
    if not np.isfinite(cond) or cond > max_condition:
        raise ThetaNotInvertible(f"Theta^tau_(C,A) is singular for tau = {tau} (condition number "
                                 f"{cond:.3g} > {max_condition:.3g}); is (A, C) observable?")
    return T
