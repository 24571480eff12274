"""A simulated two-axis holonomic robot standing for the Festo Robotino of thesis Sec. 5.3.

The model, and what is assumed
------------------------------
* The robot drives on three omni wheels and can translate in any direction without turning; we
  keep its heading fixed, so the world axes x and y are independent and each is a sampled double
  integrator in the form of eq. (5.1): ``x1`` the position (m), ``x2`` the velocity (m/s).
* The command sent over WLAN is a velocity set-point ``u`` (m/s). The robot's embedded PI loop
  turns it into motor torques. A PI loop whose zero cancels the motor's mechanical pole closes to
  a first-order lag ``v' = (u - v)/T_v``; we take that as the embedded loop, so in (5.1)
  ``f(x) = -x2/T_v`` and ``g = 1/T_v`` (invertible). ``T_v`` is not in the thesis: we assume
  0.1 s. Discretised like (5.1) with ``h = 0.03 s`` (Sec. 5.3), 300 samples.
* Uncertainty enters additively as ``d1, d2`` of eq. (5.24): ``x1_{k+1} = x1 + h x2 + d1``,
  ``x2_{k+1} = x2 + h (f + g u) + d2``. The thesis does not give its size or shape; we use a bias
  plus a slow sinusoid per axis (wheel slip and a drifting velocity offset), fixed by a seed.
* For scale: Table 5.1's motors run at up to 3600 rpm; through the Robotino's 16:1 gear and
  40 mm wheel radius (both assumed from the maker's data, not in the thesis) that is about
  0.94 m/s at the wheel rim — the commanded velocities are checked against it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite, finite_array, integer, nonnegative
from ftcbook.replanning.discrete_tsm import DiscreteTSM

MOTOR_RATED_RPM = 3600.0
"""Rated speed of the GR 42x25 drive motor (thesis Table 5.1)."""
GEAR_RATIO = 16.0
"""Robotino's wheel gear (assumed; not in the thesis)."""
WHEEL_RADIUS = 0.04
"""Robotino's omni-wheel radius in m (assumed; not in the thesis)."""
RIM_SPEED_LIMIT = MOTOR_RATED_RPM / GEAR_RATIO * 2 * np.pi / 60 * WHEEL_RADIUS
"""Wheel rim speed at the motors' rated speed (m/s)."""


@dataclass(frozen=True)
class HolonomicRobot:
    """Two decoupled axes of eq. (5.1)/(5.24) with a first-order embedded velocity loop.

    Parameters
    ----------
    h : sampling time (s), 0.03 in Sec. 5.3.
    n_samples : horizon (samples), 300 in Sec. 5.3.
    velocity_time_constant : T_v of the embedded PI velocity loop (s), assumed 0.1.
    """

    h: float = 0.03
    n_samples: int = 300
    velocity_time_constant: float = 0.1

    def __post_init__(self) -> None:
        for name in ("h", "velocity_time_constant"):
            v = finite(getattr(self, name), name)
            if v <= 0:
                raise ValueError(f"{name} must be positive and finite; got {v!r}")
        integer(self.n_samples, "n_samples", 2)

    def f(self, x2: ArrayLike) -> NDArray[np.float64]:
        """Drift of eq. (5.1): the velocity loop's pull towards zero, -x2/T_v."""
        return -np.asarray(x2, dtype=float) / self.velocity_time_constant

    @property
    def g(self) -> float:
        """Input gain of eq. (5.1), 1/T_v (the same on both axes)."""
        return 1.0 / self.velocity_time_constant

    def step(self, x1: NDArray[np.float64], x2: NDArray[np.float64], u: NDArray[np.float64],
             d1: ArrayLike = 0.0, d2: ArrayLike = 0.0) -> tuple[NDArray, NDArray]:
        """One sample of eq. (5.24)."""
        return (x1 + self.h * x2 + d1,
                x2 + self.h * (self.f(x2) + self.g * u) + d2)


@dataclass(frozen=True)
class Trajectory:
    """A closed-loop run: states ``(n+1, …)``, and per step the controller's view ``(n, …)``."""

    x1: NDArray[np.float64]
    x2: NDArray[np.float64]
    u: NDArray[np.float64]
    eps1: NDArray[np.float64]
    eps2: NDArray[np.float64]
    s: NDArray[np.float64]
    e1: NDArray[np.float64]
    """Position error against the original set-point r*, ``(n+1, …)``."""


def input_uncertainty(n: int, size: float = 1.0, seed: int = 0,
                      axes: int = 2) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Disturbance sequences ``d1, d2`` of eq. (5.24), shape ``(n, axes)``, scaled by ``size``.

    Per axis a bias plus a sinusoid of period 1.5–3 s, biases of 1–2 mm per sample in position
    and 1.5–3 mm/s per sample in velocity at ``size = 1``, signs and phases drawn from ``seed``.
    """
    nonnegative(size, "size")
    integer(n, "n", 0)
    integer(axes, "axes", 1)
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
        raise TypeError(f"seed must be an integer; got {seed!r}")
    integer(seed, "seed", 0)
    rng = np.random.default_rng(seed)
    k = np.arange(n)[:, None]
    out = []
    for scale in (1e-3, 1.5e-3):
        bias = scale * rng.uniform(1.0, 2.0, axes) * rng.choice([-1.0, 1.0], axes)
        period = rng.uniform(50, 100, axes)
        phase = rng.uniform(0, 2 * np.pi, axes)
        out.append(size * (bias + 0.5 * np.abs(bias) * np.sin(2 * np.pi * k / period + phase)))
    return out[0], out[1]


def simulate(robot: HolonomicRobot, tsm: DiscreteTSM, r_star: ArrayLike, r: ArrayLike,
             x0: ArrayLike, d1: ArrayLike = 0.0, d2: ArrayLike = 0.0) -> Trajectory:
    """Run the TSM controller (5.28) on the robot (5.24) for ``n`` samples.

    ``r_star`` is the original set-point, shape ``(n+2, …)`` (the controller's feed-forward uses
    r*_{k+2}); ``r`` the set-point the controller tracks, ``(n+1, …)``; ``x0 = (x1_0, x2_0)``
    with shape ``(2, …)``; ``d1, d2`` broadcast to ``(n, …)``.
    """
    if robot.h != tsm.h:
        raise ValueError(f"robot samples at h = {robot.h}, the controller assumes {tsm.h}")
    r_star = finite_array(r_star, "r_star")
    r = finite_array(r, "r")
    n = r.shape[0] - 1
    if r_star.shape[0] != n + 2 or r_star.shape[1:] != r.shape[1:]:
        raise ValueError(f"r_star must have shape {(n + 2, *r.shape[1:])}; got {r_star.shape}")
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (2, *r.shape[1:]):
        raise ValueError(f"x0 must have shape {(2, *r.shape[1:])}; got {x0.shape}")
    for name, v in (("r_star", r_star), ("r", r), ("x0", x0)):
        if not np.all(np.isfinite(v)):
            raise ValueError(f"{name} must be finite")
    shape = (n, *r.shape[1:])
    if n < 1:
        raise ValueError(f"r must hold at least 2 samples; got shape {r.shape}")
    d1 = np.broadcast_to(finite_array(d1, "d1"), shape)
    d2 = np.broadcast_to(finite_array(d2, "d2"), shape)
    h = robot.h
    x1 = np.empty((n + 1, *r.shape[1:]))
    x2 = np.empty_like(x1)
    u = np.empty(shape)
    eps1, eps2, s = np.empty(shape), np.empty(shape), np.empty(shape)
    x1[0], x2[0] = x0
    dd = r_star[2:] - 2 * r_star[1:-1] + r_star[:-2]
    for k in range(n):
        eps1[k] = x1[k] - r[k]
        eps2[k] = x2[k] - (r[k + 1] - r[k]) / h
        s[k] = tsm.manifold(eps1[k], eps2[k])
        u[k] = tsm.control(eps1[k], eps2[k], robot.f(x2[k]), robot.g, dd[k])
        x1[k + 1], x2[k + 1] = robot.step(x1[k], x2[k], u[k], d1[k], d2[k])
    return Trajectory(x1, x2, u, eps1, eps2, s, x1 - r_star[: n + 1])
