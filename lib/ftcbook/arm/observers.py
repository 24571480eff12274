"""Full-order and reduced-order (Luenberger) state observers (Sec. 3.4.3 of the thesis).

An observer is held in one form, ``z' = F z + G y + H u`` with estimate ``x_hat = P z + Q y``, so
the closed loop can run either kind. The full-order observer is eq. (3.45): ``F = A - L C``,
``G = L``, ``H = B``, ``x_hat = z``. The reduced-order observer estimates only the states that are
not measured, for outputs of the form ``y = [I 0] x``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import choice, finite_array, finite_matrix
from ftcbook.control.linear_design import observer_gain

OBSERVER_KINDS = ("full-order", "reduced-order")
"""The kinds of :class:`LinearObserver` built here."""


@dataclass(frozen=True)
class LinearObserver:
    """``z' = F z + G y + H u``, ``x_hat = P z + Q y``.

    Shapes: ``F`` ``(k, k)``, ``G`` ``(k, p)``, ``H`` ``(k, m)``, ``P`` ``(n, k)``, ``Q``
    ``(n, p)``, all finite; ``kind`` one of :data:`OBSERVER_KINDS`. ``ValueError`` or
    ``TypeError`` otherwise.
    """

    F: NDArray[np.float64]
    G: NDArray[np.float64]
    H: NDArray[np.float64]
    P: NDArray[np.float64]
    Q: NDArray[np.float64]
    kind: str

    def __post_init__(self) -> None:
        F = finite_matrix(self.F, None, "F")
        k = F.shape[0]
        if F.shape != (k, k):
            raise ValueError(f"F must be square; got shape {F.shape}")
        G = finite_matrix(self.G, (k, None), "G")
        H = finite_matrix(self.H, (k, None), "H")
        P = finite_matrix(self.P, (None, k), "P")
        Q = finite_matrix(self.Q, (P.shape[0], G.shape[1]), "Q")
        choice(self.kind, OBSERVER_KINDS, "kind")
        for name, value in (("F", F), ("G", G), ("H", H), ("P", P), ("Q", Q)):
            object.__setattr__(self, name, value)

    @property
    def order(self) -> int:
        """Number of observer states."""
        return self.F.shape[0]

    def estimate(self, z: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """State estimate ``P z + Q y``."""
        z, y = finite_array(z, "z"), finite_array(y, "y")
        return self.P @ z + self.Q @ y

    def derivative(self, z: ArrayLike, y: ArrayLike, u: ArrayLike) -> NDArray[np.float64]:
        """Observer dynamics ``F z + G y + H u``."""
        z, y, u = finite_array(z, "z"), finite_array(y, "y"), finite_array(u, "u")
        return self.F @ z + self.G @ y + self.H @ u

    def initial_state(self, x_hat0: ArrayLike, y0: ArrayLike) -> NDArray[np.float64]:
        """Observer state ``z`` whose estimate is ``x_hat0`` when the output is ``y0``.

        Raises ``ValueError`` if no ``z`` gives that estimate (a reduced-order observer cannot
        disagree with the measured output).
        """
        x_hat0, y0 = finite_array(x_hat0, "x_hat0"), finite_array(y0, "y0")
        rhs = x_hat0 - self.Q @ y0
        z, *_ = np.linalg.lstsq(self.P, rhs, rcond=None)
        if not np.allclose(self.P @ z, rhs, atol=1e-12):
            raise ValueError(f"no {self.kind} observer state gives the estimate {x_hat0!r} "
                             f"with output {y0!r}")
        return z

    def error_poles(self) -> NDArray[np.complex128]:
        """Eigenvalues of ``F``: the poles of the estimation error."""
        return np.linalg.eigvals(self.F)


def _arrays(A: ArrayLike, B: ArrayLike, C: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
    A, B, C = (np.atleast_2d(finite_array(M, name)) for M, name in ((A, "A"), (B, "B"), (C, "C")))
    n = A.shape[0]
    if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n:
        raise ValueError(f"shapes do not fit: A {A.shape}, B {B.shape}, C {C.shape}")
    return A, B, C


def full_order_observer(A: ArrayLike, B: ArrayLike, C: ArrayLike,
                        poles: ArrayLike) -> LinearObserver:
    """Full-order observer of eq. (3.45) with error poles ``poles`` (eqs. (3.47)-(3.51))."""
    A, B, C = _arrays(A, B, C)
    L = observer_gain(A, C, poles)
    return LinearObserver(F=A - L @ C, G=L, H=B, P=np.eye(A.shape[0]),
                          Q=np.zeros((A.shape[0], C.shape[0])), kind="full-order")


def reduced_order_observer(A: ArrayLike, B: ArrayLike, C: ArrayLike,
                           poles: ArrayLike) -> LinearObserver:
    """Reduced-order observer for ``y = [I 0] x``, error poles ``poles`` (one per unmeasured state).

    With ``x = (y, w)`` partitioned so, ``w`` is estimated as ``z + L y`` with
    ``z' = (A22 - L A12) z + ((A22 - L A12) L + A21 - L A11) y + (B2 - L B1) u``.

    Raises ``ValueError`` if ``C`` is not ``[I 0]`` or ``(A22, A12)`` is not observable.
    """
    A, B, C = _arrays(A, B, C)
    p, n = C.shape
    if not np.array_equal(C, np.hstack([np.eye(p), np.zeros((p, n - p))])):
        raise ValueError(f"the reduced-order observer needs C = [I 0]; got {C.tolist()}")
    A11, A12, A21, A22 = A[:p, :p], A[:p, p:], A[p:, :p], A[p:, p:]
    L = observer_gain(A22, A12, poles)
    F = A22 - L @ A12
    return LinearObserver(F=F, G=F @ L + A21 - L @ A11, H=B[p:] - L @ B[:p],
                          P=np.vstack([np.zeros((p, n - p)), np.eye(n - p)]),
                          Q=np.vstack([np.eye(p), L]), kind="reduced-order")
