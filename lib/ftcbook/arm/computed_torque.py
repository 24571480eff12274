"""Feedback linearisation of the manipulator with observed states (Sec. 3.4 and 3.6 of the thesis).

The torque ``tau = M(x_hat) v + V(x_hat) + G(x_hat)`` (eqs. (3.28)-(3.31)) makes each joint a
double integrator ``theta_i'' = v_i`` when the estimate is exact; ``v_i = -K (x_hat_i - x_ref_i)``
is the Ackermann loop of eq. (3.39), and each joint has its own observer fed by ``y_i = theta_i``
and ``v_i`` (eq. (3.52)). The model in the controller may differ from the plant's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from ftcbook.arm.compiled_dynamics import dynamics
from ftcbook.arm.newton_euler import gravity_stiffness, mass_matrix
from ftcbook.arm.observers import LinearObserver
from ftcbook.arm.parameters import ArmParameters
from ftcbook.book.checks import (
    as_batch,
    finite_array,
    finite_matrix,
    finite_vector,
    instance,
    integer,
    nonnegative,
    positive,
)

DOUBLE_INTEGRATOR = (np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]),
                     np.array([[1.0, 0.0]]))
"""``(A, B, C)`` of one joint after linearisation, eqs. (3.43) and (3.46)."""


@dataclass(frozen=True)
class ClosedLoopRun:
    """Time histories of one closed-loop simulation (angles in rad)."""

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    q_hat: NDArray[np.float64]
    qd_hat: NDArray[np.float64]
    tau: NDArray[np.float64]

    def estimation_error(self) -> NDArray[np.float64]:
        """Largest absolute estimation error over joints at each time, ``(T, 2)``: angle, rate."""
        return np.stack([np.abs(self.q - self.q_hat).max(axis=1),
                         np.abs(self.qd - self.qd_hat).max(axis=1)], axis=1)

    def settling_time(self, tol: float = 1e-3) -> float:
        """First sample time after which every estimation error stays below ``tol`` (rad,
        rad/s); 0 if it never exceeds it, and ``inf`` if it is still above at the end."""
        tol = nonnegative(tol, "tol")
        above = np.nonzero(self.estimation_error().max(axis=1) > tol)[0]
        if not len(above):
            return 0.0
        return float(self.t[above[-1] + 1]) if above[-1] + 1 < len(self.t) else float("inf")


class ClosedLoop:
    """Arm + feedback linearisation on estimated states + one observer per joint.

    The state is ``s = (q, qd, z)`` with ``z`` the ``(3, observer.order)`` observer states,
    flattened. ``model`` is the arm the controller believes; ``plant`` the arm that moves.
    """

    def __init__(self, plant: ArmParameters, model: ArmParameters, K: ArrayLike,
                 observer: LinearObserver, q_ref: ArrayLike) -> None:
        instance(plant, ArmParameters, "plant")
        instance(model, ArmParameters, "model")
        self.plant, self.model, self.observer = plant, model, observer
        self.K = finite_array(K, "K").reshape(1, 2) if np.size(K) == 2 else \
            finite_array(K, "K", (1, 2))
        if not isinstance(observer, LinearObserver):
            raise TypeError(f"observer must be a LinearObserver; got {type(observer).__name__}")
        self.q_ref = as_batch(q_ref, 3, "q_ref")[0][0]
        # the compiled Newton-Euler route (numpy without a C compiler): one state per call
        self._plant_dyn, self._model_dyn = dynamics(plant), dynamics(model)

    def control(self, q: NDArray, z: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        """Estimate ``(3, 2)``, linear input ``v`` and torque ``tau`` for angles ``q``."""
        obs = self.observer
        x_hat = np.einsum("ij,kj->ki", obs.P, z) + q[:, None] * obs.Q[:, 0]
        v = -(x_hat - np.column_stack([self.q_ref, np.zeros(3)])) @ self.K[0]
        tau = self._model_dyn.inverse_dynamics(x_hat[:, 0], x_hat[:, 1], v)   # M v + V + G
        return x_hat, v, tau

    def rhs(self, _t: float, s: NDArray) -> NDArray:
        """Time derivative of the closed-loop state."""
        obs = self.observer
        q, qd, z = s[:3], s[3:6], s[6:].reshape(3, obs.order)
        _, v, tau = self.control(q, z)
        qdd = self._plant_dyn.forward_dynamics(q, qd, tau)
        zd = z @ obs.F.T + q[:, None] * obs.G[:, 0] + v[:, None] * obs.H[:, 0]
        return np.concatenate([qd, qdd, zd.ravel()])

    def state(self, q: ArrayLike, qd: ArrayLike, x_hat: ArrayLike) -> NDArray:
        """Closed-loop state with the observer set to give the estimate ``x_hat`` (3, 2)."""
        q, qd = finite_vector(q, "q", 3), finite_vector(qd, "qd", 3)
        x_hat = finite_matrix(x_hat, (3, self.observer.P.shape[0]), "x_hat")
        z = np.array([self.observer.initial_state(x_hat[j], [q[j]]) for j in range(3)])
        return np.concatenate([q, qd, z.ravel()])

    def jacobian(self, s: ArrayLike, h: float = 1e-6) -> NDArray[np.float64]:
        """Central-difference Jacobian of :meth:`rhs` at ``s`` (for local stability)."""
        s = finite_array(s, "s", (None,))
        positive(h, "h")
        cols = [(self.rhs(0.0, s + h * e) - self.rhs(0.0, s - h * e)) / (2 * h)
                for e in np.eye(len(s))]
        return np.array(cols).T

    def equilibrium_eigenvalues(self) -> NDArray[np.complex128]:
        """Eigenvalues of the loop linearised at rest on the set-point with an exact estimate.

        Meaningful when ``model == plant`` (then that state is an equilibrium).
        """
        s = self.state(self.q_ref, np.zeros(3), np.column_stack([self.q_ref, np.zeros(3)]))
        return np.linalg.eigvals(self.jacobian(s))


def simulate(plant: ArmParameters, model: ArmParameters, K: ArrayLike,
             observer: LinearObserver, q0: ArrayLike, z0: ArrayLike, q_ref: ArrayLike,
             t_final: float, n_samples: int = 2001, rtol: float = 1e-9) -> ClosedLoopRun:
    """Simulate the observer-based feedback-linearised arm from rest at ``q0``.

    ``z0`` is the observer state of every joint, shape ``(3, observer.order)``; ``K`` the ``(1, 2)``
    gain of each joint's loop; ``model`` the arm parameters the controller believes.

    Raises ``RuntimeError`` if the integrator fails.
    """
    loop = ClosedLoop(plant, model, K, observer, q_ref)
    q0b, _ = as_batch(q0, 3, "q0")
    z0 = finite_array(z0, "z0", (3, observer.order))
    positive(t_final, "t_final")
    integer(n_samples, "n_samples", 2)
    positive(rtol, "rtol")
    s0 = np.concatenate([q0b[0], np.zeros(3), z0.ravel()])
    t_eval = np.linspace(0.0, t_final, n_samples)
    sol = solve_ivp(loop.rhs, (0.0, t_final), s0, t_eval=t_eval, rtol=rtol, atol=rtol * 1e-2,
                    method="DOP853")
    if not sol.success:
        raise RuntimeError(f"closed-loop integration failed: {sol.message}")
    S = sol.y.T
    q, qd, z = S[:, :3], S[:, 3:6], S[:, 6:].reshape(-1, 3, observer.order)
    x_hat = np.empty((len(S), 3, 2))
    tau = np.empty((len(S), 3))
    for k in range(len(S)):
        x_hat[k], _, tau[k] = loop.control(q[k], z[k])
    return ClosedLoopRun(sol.t, q, qd, x_hat[:, :, 0], x_hat[:, :, 1], tau)


def observer_stability_margin(arm: ArmParameters, q: ArrayLike,
                              L: ArrayLike) -> NDArray[np.float64]:
    """How far the observer-based loop is from losing local stability at rest at poses ``q``.

    Linearised at rest on a set-point with an exact model, the torque computed from the estimate
    feeds the estimation error ``e`` back through gravity: ``theta'' = v - M^{-1} (dG/dq) e``,
    which the observer of eq. (3.52) does not model. The error then obeys
    ``e'' + l1 e' + (l2 I + M^{-1} dG/dq) e = 0``, stable iff ``l2 + s > 0`` for every eigenvalue
    ``s`` of ``M^{-1} dG/dq`` (real: ``dG/dq`` is symmetric and ``M`` positive definite).
    Returns ``l2 + min s`` per pose; negative means unstable.
    """
    L = finite_array(L, "L").ravel()
    if L.shape != (2,) or L[0] <= 0 or L[1] <= 0:
        raise ValueError(f"L must be the two positive gains [l1, l2] of eq. (3.49); got {L}")
    qb, single = as_batch(q, 3, "q")
    S = np.linalg.solve(mass_matrix(arm, qb), gravity_stiffness(arm, qb))
    margin = L[1] + np.linalg.eigvals(S).real.min(axis=-1)
    return margin[0] if single else margin
