"""The slow-rate model (18)-(19) of the governor, its mapped points (20)-(21) and the ideal slow
reference (Stoican, Petzke, Prodan & Streif, IFAC SAFEPROCESS 2018, Sec. 3.1 and 4).

The governor runs at the slow period ``N Delta`` on ``x_{k+1} = A^N x_k + sum_{s<N} A^s B u_k``
(18), holds its input over the ``N`` fast samples (19), and constrains the mapped point

    xi^i = Theta^tau_{C^i,A} x + Phi^tau_{C^i,A,B} [I; ...; I] u      (20)-(21).

**Held window, N >= tau.** The paper assumes ``N > tau``; the example has ``N = tau = 2``. The
residual window of fast time ``k`` holds the inputs ``u_{[k-tau,k-1]}``. For ``k - tau = l N``
these are the fast inputs ``lN .. lN + tau - 1``, all inside the hold interval
``[lN, lN + N - 1]`` iff ``tau <= N``: so (21b) is exact at the slow samples already for
``N = tau`` (checked numerically by :func:`held_window_error`, ~1e-14). With ``N = tau`` it is
exact *only* there: the window of fast time ``lN + tau + j`` (``0 < j < N``) sees ``u_l`` and
``u_{l+1}``, which is why the inter-sample points leave the segments (Remark 6). ``N < tau`` is
refused (:class:`HeldWindowError`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite, finite_array, integer, positive
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.separation import reference_outputs


class HeldWindowError(ValueError):
    """``N < tau``: the residual window at a slow sample spans several held inputs, (21b) fails."""


@dataclass(frozen=True)
class SlowModel:
    """The slow-rate reference model (18)-(19) of a fast model ``x+ = A x + B u``.

    Attributes
    ----------
    A, B : ndarray
        Fast model.
    N : int
        Sample multiplier, ``Delta_slow = N Delta``.
    A_slow, B_slow : ndarray
        ``A^N`` and ``sum_{s=0}^{N-1} A^s B`` (eq. (18)).
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    N: int
    A_slow: NDArray[np.float64]
    B_slow: NDArray[np.float64]

    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[0]

    @property
    def m(self) -> int:
        """Input dimension."""
        return self.B.shape[1]

    def step(self, x: ArrayLike, u: ArrayLike) -> NDArray[np.float64]:
        """``x_{k+1} = A^N x_k + B_slow u_k`` (18); broadcasts over leading axes."""
        return (np.asarray(x, dtype=float) @ self.A_slow.T
                + np.asarray(u, dtype=float) @ self.B_slow.T)

    def fast_samples(self, x: ArrayLike, u: ArrayLike) -> NDArray[np.float64]:
        """The fast states ``x_{kN + s} = A^s x + sum_{r<s} A^r B u``, ``s = 0..N`` (19a).

        ``x`` has shape (n,), ``u`` (m,) (held over the N fast steps, (19b)); the result has shape
        (N + 1, n), the last row equal to :meth:`step`.
        """
        x = finite_array(x, "x")
        u = finite_array(u, "u")
        if x.shape != (self.n,) or u.shape != (self.m,):
            raise ValueError(f"x and u must have shapes ({self.n},) and ({self.m},); got "
                             f"{x.shape} and {u.shape}")
        out = [x]
        for _ in range(self.N):
            out.append(self.A @ out[-1] + self.B @ u)
        return np.array(out)

    def simulate(self, x0: ArrayLike, U: ArrayLike) -> NDArray[np.float64]:
        """Slow states ``x_0..x_T`` of (18) from ``x_0`` and inputs ``U`` (T, m); (T + 1, n)."""
        U = finite_array(U, "U", nonempty=False).reshape(-1, self.m)
        X = [finite_array(x0, "x0", (self.n,))]
        for u in U:
            X.append(self.step(X[-1], u))
        return np.array(X)

    def fast_reference(self, x0: ArrayLike,
                       U: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The fast-rate reference ``(x_bar, u_bar)`` of (19): shapes (T N + 1, n), (T N, m).

        Each slow input is held for ``N`` fast samples; ``x_bar`` obeys (2) exactly.
        """
        U = finite_array(U, "U", nonempty=False).reshape(-1, self.m)
        ubar = np.repeat(U, self.N, axis=0)
        xbar = [finite_array(x0, "x0", (self.n,))]
        for u in ubar:
            xbar.append(self.A @ xbar[-1] + self.B @ u)
        return np.array(xbar), ubar


def slow_model(A: ArrayLike = ex.A, B: ArrayLike = ex.B, N: int = ex.N_SLOW) -> SlowModel:
    """Build :class:`SlowModel` (eq. (18)): ``A_slow = A^N``, ``B_slow = sum_{s<N} A^s B``.

    Raises
    ------
    ValueError
        If ``A`` is not square, ``B`` has the wrong number of rows, or ``N < 1``.
    """
    A = np.atleast_2d(finite_array(A, "A"))
    B = finite_array(B, "B")
    B = B[:, None] if B.ndim == 1 else B
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be square; got shape {A.shape}")
    if B.ndim != 2 or B.shape[0] != A.shape[0]:
        raise ValueError(f"B must have {A.shape[0]} rows; got shape {B.shape}")
    N = integer(N, "N", 1)
    powers = [np.linalg.matrix_power(A, s) for s in range(N + 1)]
    return SlowModel(A=A, B=B, N=N, A_slow=powers[N], B_slow=sum(powers[s] @ B for s in range(N)))


def mapped_point_matrices(design: FDIDesign, N: int) -> tuple[tuple[NDArray, ...],
                                                               tuple[NDArray, ...]]:
    """``(Theta_slow^i, Phi_slow^i)`` of eq. (21) for every sensor.

    ``Theta_slow = Theta^tau_{C^i,A}``, ``Phi_slow = Phi^tau_{C^i,A,B} [I; ...; I]`` (tau blocks).

    Raises
    ------
    HeldWindowError
        If ``N < tau`` (module docstring: (21b) needs the window ``[k - tau, k - 1]`` to lie in
        one hold interval, i.e. ``tau <= N``).
    """
    if integer(N, "N", 1) < design.tau:
        raise HeldWindowError(f"N = {N} < tau = {design.tau}: the residual window spans several "
                              "held inputs and (21b) does not hold; use N >= tau")
    m = design.B.shape[1]
    stack = np.vstack([np.eye(m)] * design.tau)
    return design.theta, tuple(P @ stack for P in design.phi_B)


def points_of(theta: Sequence[NDArray], phi: Sequence[NDArray], X: ArrayLike,
              U: ArrayLike) -> NDArray[np.float64]:
    """``xi^i = Theta^i x + Phi^i u`` (20) for every sensor ``i``: ``X`` (..., n), ``U`` (..., m);
    the result has shape (..., S, p tau)."""
    X = np.asarray(X, dtype=float)
    U = np.asarray(U, dtype=float)
    return np.stack([X @ T.T + U @ P.T for T, P in zip(theta, phi, strict=True)], axis=-2)


def mapped_points(design: FDIDesign, model: SlowModel, X: ArrayLike,
                  U: ArrayLike) -> NDArray[np.float64]:
    """``xi^i_l = Theta_slow^i x_l + Phi_slow^i u_l`` (20).

    ``X`` (..., n), ``U`` (..., m); the result has shape (..., S, p tau).
    """
    return points_of(*mapped_point_matrices(design, model.N), X, U)


def held_window_error(design: FDIDesign, model: SlowModel, x0: ArrayLike,
                      U: ArrayLike) -> float:
    """Largest ``|xi_l - y_bar_{lN + tau}|`` over slow samples and sensors: checks (21b).

    ``y_bar`` is :func:`ftcbook.fdi.separation.reference_outputs` of the fast-sampled
    reference (19); zero up to rounding when ``N >= tau``.
    """
    finite_array(U, "U")
    X = model.simulate(x0, U)[:-1]
    U = np.asarray(U, dtype=float).reshape(-1, model.m)
    xbar, ubar = model.fast_reference(x0, U)
    Y = reference_outputs(design, xbar, ubar)
    idx = np.arange(U.shape[0]) * model.N + design.tau
    return float(np.abs(mapped_points(design, model, X, U) - Y[idx]).max())


def circle_slow_reference(model: SlowModel, radius: float = ex.REFERENCE_RADIUS,
                          steps_per_turn: int = 200, T: int = 200,
                          phase: float = 0.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Ideal reference: ``r_k = radius (cos, sin)(phase + 2 pi k / steps_per_turn)``, k = 0..T,
    and the slow inputs ``u^r_k = B_slow^{-1} (r_{k+1} - A_slow r_k)`` that follow it under (18).

    Raises
    ------
    ValueError
        If ``B_slow`` is not square and invertible, or on non-positive sizes.
    """
    positive(radius, "radius")
    positive(steps_per_turn, "steps_per_turn")
    integer(T, "T", 1)
    finite(phase, "phase")
    Bs = model.B_slow
    if Bs.shape[0] != Bs.shape[1] or abs(np.linalg.det(Bs)) < 1e-12:
        raise ValueError("the circle feed-forward needs a square invertible B_slow")
    k = np.arange(T + 1)
    ang = phase + 2 * np.pi * k / steps_per_turn
    R = radius * np.column_stack([np.cos(ang), np.sin(ang)])
    Ur = np.linalg.solve(Bs, (R[1:] - R[:-1] @ model.A_slow.T).T).T
    return R, Ur
