"""The re-planning problem: the set-point-offset closed loop, its cost and costates (eqs 5.24–5.37).

The inner loop (:mod:`ftcbook.replanning.discrete_tsm`) is left untouched; the outer loop only
moves its set-point, ``r_k = r*_k + Δr_ζ`` (eq. 5.25), ``Δr_ζ`` held over each slow period of
``period`` inner samples (Remark 4). The controller tracks ``ε1 = x1 - r``,
``ε2 = x2 - (r_{k+1} - r_k)/h`` (eq. 5.26). In the original errors ``e = x - r*`` the disturbed
closed loop (5.29) reads

    e1_{k+1} = e1_k + h e2_k + d1,      e2_{k+1} = e2_k + φ(ε1_k, ε2_k) + d2,
    ε1_k = e1_k - Δr(k),                ε2_k = e2_k - (Δr(k+1) - Δr(k))/h,

with φ the increment of eq. (5.18): r* drops out, so a problem is fixed by the controller, the
initial error and the disturbance. The performance index is ``J = Σ_{k=0}^{N} e1_kᵀ e1_k`` over
the robot's samples (eq. 5.47, the case-study form of eq. 5.30).

Costates (eq. 5.35) run backwards, ``λ1_k = 2e1_k + λ1_{k+1} + P_k λ2_{k+1}``,
``λ2_k = h λ1_{k+1} + (1 - Q_k) λ2_{k+1}``, from ``λ_N = (2 e1_N, 0)``, with P, Q of
:meth:`ftcbook.replanning.discrete_tsm.DiscreteTSM.jacobian` (guard μ of eq. 5.34 optional).
Without the guard they are the exact adjoint, and :meth:`ReplanningProblem.gradient` is exactly
∂J/∂Δr. The solvers are in :mod:`~ftcbook.replanning.sweeps`,
:mod:`~ftcbook.replanning.receding_horizon` and :mod:`~ftcbook.replanning.nlp`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_matrix, instance
from ftcbook.replanning.discrete_tsm import DiscreteTSM
from ftcbook.replanning.holonomic_robot import HolonomicRobot, input_uncertainty


@dataclass(frozen=True)
class Rollout:
    """Original errors ``e1, e2`` ``(N+1, axes)`` and the controller's ``ε1, ε2`` ``(N, axes)``."""

    e1: NDArray[np.float64]
    e2: NDArray[np.float64]
    eps1: NDArray[np.float64]
    eps2: NDArray[np.float64]
    dr: NDArray[np.float64]
    """Set-point offset at every inner sample, ``(N+1, axes)``."""


@dataclass(frozen=True)
class ReplanningProblem:
    """Minimise J (eq. 5.47) over the held offsets Δr_ζ for a known plant, controller, disturbance.

    Parameters
    ----------
    tsm : the inner-loop controller.
    e0 : initial errors ``(e1_0, e2_0)``, shape ``(2, axes)``.
    d1, d2 : disturbance sequences of eq. (5.24), shape ``(N, axes)``.
    period : inner samples per outer (slow) sample, 10 in Sec. 5.3.
    """

    tsm: DiscreteTSM
    e0: NDArray[np.float64]
    d1: NDArray[np.float64]
    d2: NDArray[np.float64]
    period: int = 10

    def __post_init__(self) -> None:
        e0 = np.asarray(self.e0, dtype=float)
        d1 = np.asarray(self.d1, dtype=float)
        d2 = np.asarray(self.d2, dtype=float)
        if e0.ndim != 2 or e0.shape[0] != 2:
            raise ValueError(f"e0 must have shape (2, axes); got {e0.shape}")
        if d1.shape != d2.shape or d1.ndim != 2 or d1.shape[1] != e0.shape[1]:
            raise ValueError(f"d1, d2 must both have shape (N, {e0.shape[1]}); got "
                             f"{d1.shape}, {d2.shape}")
        if d1.shape[0] < 1:
            raise ValueError("the horizon must have at least one sample")
        for name, v in (("e0", e0), ("d1", d1), ("d2", d2)):
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{name} must be finite")
        if isinstance(self.period, bool) or int(self.period) != self.period or self.period < 1:
            raise ValueError(f"period must be a positive integer; got {self.period!r}")
        object.__setattr__(self, "e0", e0)
        object.__setattr__(self, "d1", d1)
        object.__setattr__(self, "d2", d2)

    @property
    def n(self) -> int:
        """Number of inner samples N."""
        return self.d1.shape[0]

    @property
    def axes(self) -> int:
        return self.e0.shape[1]

    @property
    def n_slow(self) -> int:
        """Number of outer samples (held offsets) covering the horizon."""
        return -(-self.n // self.period)

    def slow_index(self) -> NDArray[np.int64]:
        """Outer sample ζ(k) of each inner sample k = 0..N (the last period is held to N)."""
        return np.minimum(np.arange(self.n + 1) // self.period, self.n_slow - 1)

    def _check_dr(self, dr: ArrayLike) -> NDArray[np.float64]:
        dr = np.asarray(dr, dtype=float)
        if dr.shape != (self.n_slow, self.axes):
            raise ValueError(f"Δr must have shape {(self.n_slow, self.axes)}; got {dr.shape}")
        if not np.all(np.isfinite(dr)):
            raise ValueError("Δr must be finite")
        return dr

    def rollout(self, dr: ArrayLike) -> Rollout:
        """Closed loop (5.29) under the held offsets ``dr`` ``(n_slow, axes)``."""
        dr = self._check_dr(dr)
        tsm, h, n = self.tsm, self.tsm.h, self.n
        drk = dr[self.slow_index()]
        e1 = np.empty((n + 1, self.axes))
        e2 = np.empty_like(e1)
        eps1 = np.empty((n, self.axes))
        eps2 = np.empty_like(eps1)
        e1[0], e2[0] = self.e0
        for k in range(n):
            eps1[k] = e1[k] - drk[k]
            eps2[k] = e2[k] - (drk[k + 1] - drk[k]) / h
            e1[k + 1] = e1[k] + h * e2[k] + self.d1[k]
            e2[k + 1] = e2[k] + tsm.increment(eps1[k], eps2[k]) + self.d2[k]
        return Rollout(e1, e2, eps1, eps2, drk)

    def cost(self, dr: ArrayLike, per_axis: bool = False) -> float | NDArray[np.float64]:
        """J of eq. (5.47): the sum of e1² over samples 0..N (and over axes unless per_axis)."""
        j = (self.rollout(dr).e1 ** 2).sum(axis=0)
        return j if per_axis else float(j.sum())

    def costates(self, ro: Rollout,
                 tau: float | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                    NDArray[np.float64], NDArray[np.float64]]:
        """Backward recursion (5.35) along a rollout: ``λ1, λ2`` ``(N+1, axes)``, and P, Q."""
        instance(ro, Rollout, "ro")
        h, n = self.tsm.h, self.n
        P, Q = self.tsm.jacobian(ro.eps1, ro.eps2, tau)
        # A linear two-state recursion, run on Python floats: numpy's per-call overhead on
        # arrays of two elements would dominate (no library routine runs such a recursion).
        lam1 = np.empty((n + 1, self.axes))
        lam2 = np.empty_like(lam1)
        e1 = ro.e1
        for i in range(self.axes):
            pk, qk, ek = P[:, i].tolist(), Q[:, i].tolist(), e1[:, i].tolist()
            l1, l2 = [0.0] * (n + 1), [0.0] * (n + 1)
            l1[n] = 2 * ek[n]
            for k in range(n - 1, -1, -1):
                l1[k] = 2 * ek[k] + l1[k + 1] + pk[k] * l2[k + 1]
                l2[k] = h * l1[k + 1] + (1 - qk[k]) * l2[k + 1]
            lam1[:, i], lam2[:, i] = l1, l2
        return lam1, lam2, P, Q

    def cost_and_gradient(self, dr: ArrayLike,
                          tau: float | None = None) -> tuple[float, NDArray[np.float64]]:
        """J and ∂J/∂Δr_ζ from one forward rollout and one backward costate pass.

        The gradient is exact when ``tau is None`` (shape ``(n_slow, axes)``): transition k
        depends on Δr(k) through ε1 and ε2 and on Δr(k+1) through ε2, so
        ``∂J/∂Δr(k) += λ2_{k+1}(-P_k - Q_k/h)`` and ``∂J/∂Δr(k+1) += λ2_{k+1} Q_k/h``, summed
        over the inner samples each held offset covers.
        """
        ro = self.rollout(dr)
        _, lam2, P, Q = self.costates(ro, tau)
        h = self.tsm.h
        idx = self.slow_index()
        g = np.zeros((self.n_slow, self.axes))
        np.add.at(g, idx[:-1], lam2[1:] * (-P - Q / h))
        np.add.at(g, idx[1:], lam2[1:] * (Q / h))
        return float((ro.e1 ** 2).sum()), g

    def gradient(self, dr: ArrayLike, tau: float | None = None) -> NDArray[np.float64]:
        """∂J/∂Δr_ζ by the costates (see :meth:`cost_and_gradient`)."""
        return self.cost_and_gradient(dr, tau)[1]

    def thesis_stationarity(self, ro: Rollout, lam2: NDArray[np.float64]) -> NDArray[np.float64]:
        """∂H_ζ/∂Δr_ζ = 2ε1 + 2Δr - λ2_{ζ+1}/h = 2e1 - λ2/h at each outer sample (eq. 5.36).

        The thesis's transition is one inner step, so λ2_{ζ+1} is read one inner sample after
        the outer sample k_ζ = ζ·period.
        """
        instance(ro, Rollout, "ro")
        return self._stationarity(ro, finite_matrix(lam2, (self.n + 1, self.axes), "lam2"))

    def _stationarity(self, ro: Rollout, lam2: NDArray[np.float64]) -> NDArray[np.float64]:
        """:meth:`thesis_stationarity` unchecked, for :func:`ftcbook.replanning.sweeps.sweep`,
        whose diverging iterates are non-finite and which reports that itself."""
        k = np.arange(self.n_slow) * self.period
        return 2 * ro.e1[k] - lam2[k + 1] / self.tsm.h


R_STAR = (1.0, 0.6)
"""Target of the case study (m): from rest at the origin, errors start at (-1, -0.6) as in figs
5.4–5.5 of the thesis."""


def case_study(size: float = 1.0, period: int = 10, seed: int = 0,
               tsm: DiscreteTSM | None = None) -> ReplanningProblem:
    """The robot case of Sec. 5.3: two axes, h = 0.03 s, 300 samples, set-point ``R_STAR``.

    The disturbance is :func:`ftcbook.replanning.holonomic_robot.input_uncertainty` scaled by
    ``size``.
    """
    robot = HolonomicRobot()
    tsm = DiscreteTSM(h=robot.h) if tsm is None else tsm
    d1, d2 = input_uncertainty(robot.n_samples, size, seed)
    e0 = np.array([[-R_STAR[0], -R_STAR[1]], [0.0, 0.0]])
    return ReplanningProblem(tsm, e0, d1, d2, period)
