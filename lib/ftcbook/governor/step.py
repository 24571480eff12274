"""One step of the reference governor (22): its data, its segments, and a plan's states, mapped
points and cost (22a) (governor paper, Sec. 3.2).

Every program of the governor (:mod:`ftcbook.governor.pointwise`, :mod:`ftcbook.governor.dual`,
:mod:`ftcbook.governor.mpcc_route`) and every baseline (:mod:`ftcbook.governor.milp`,
:mod:`ftcbook.governor.scip`) solves the same :class:`StepProblem`:

* **Cost (22a).** ``sum_{l=1}^{Np} Q |x_l - r_l|^2 + R |u_{l-1} - u^r_{l-1}|^2`` with ``r`` the
  ideal circle points and ``u^r`` the slow input that makes (18) pass through them exactly
  (:func:`ftcbook.governor.slow_model.circle_slow_reference`); ``Q = R = I``. Bounds
  ``|u|_inf <= 10``, ``|x|_inf <= 50`` (22b).
* **Which points / segments.** A plan holds ``xi_0 .. xi_{Np-1}`` (``xi_l`` needs ``u_l``). The
  segments constrained are ``[xi_{-1}, xi_0]`` (the previous applied point, a constant) and
  ``[xi_l, xi_{l+1}]``, ``l = 0 .. Np-2`` -- ``Np`` segments, as in (23) for ``l = 1..Np``
  (:func:`constrained_segments`).
* **Fast inter-samples.** With ``fast`` (:func:`ftcbook.governor.fast_samples.inter_sample_maps`)
  the programs also keep the ``N - 1`` fast reference outputs strictly inside every constrained
  segment out of the obstacles (:meth:`StepProblem.inter_samples`); the segment ``[xi_{-1},
  xi_0]`` then needs the previous applied state and input (``x_prev``, ``u_prev``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, integer, nonnegative, positive
from ftcbook.fdi import example as ex
from ftcbook.governor.obstacles import Polytope, require_origin_inside
from ftcbook.governor.segment_lp import min_gauge_on_segment
from ftcbook.governor.slow_model import SlowModel, points_of

if TYPE_CHECKING:
    from ftcbook.governor.reference_governor import Governor


def constrained_segments(Np: int, has_prev: bool) -> list[tuple[int, int]]:
    """Index pairs of the constrained segments (``-1`` = the previous applied point):
    ``[xi_{-1}, xi_0]`` (with a previous point) and ``[xi_l, xi_{l+1}]``, ``l = 0..Np-2``; for
    ``Np = 1`` without a previous point the point ``xi_0`` itself (``(0, 0)``)."""
    integer(Np, "Np", low=1)
    segs = [(-1, 0)] if has_prev else []
    segs += [(ell, ell + 1) for ell in range(Np - 1)]
    return segs or [(0, 0)]


def tracking_cost(model: SlowModel, x0: ArrayLike, U: ArrayLike, r_x: ArrayLike, r_u: ArrayLike,
                  Q: float, R: float) -> float:
    """Cost (22a): ``sum_l Q |x_l - r_l|^2 + R |u_{l-1} - u^r_{l-1}|^2``, ``l = 1..Np``."""
    X = model.simulate(x0, U)[1:]
    finite_array(r_x, "r_x", X.shape)
    finite_array(r_u, "r_u", np.shape(U))
    positive(Q, "Q")
    nonnegative(R, "R")
    return float(Q * np.sum((X - r_x) ** 2) + R * np.sum((np.asarray(U) - r_u) ** 2))


@dataclass(frozen=True)
class StepProblem:
    """Data of one governor step (22) with segment exclusion (23).

    Attributes
    ----------
    model : SlowModel
        Slow model (18).
    theta, phi : tuple of ndarray
        ``Theta_slow^i``, ``Phi_slow^i`` of (21), one per obstacle.
    obstacles : tuple of Polytope
        ``{H^i zeta <= h^i}``, ``h^i > 0``.
    x0 : ndarray, shape (n,)
    r_x : ndarray, shape (Np, n)
        State targets ``r_1..r_Np``.
    r_u : ndarray, shape (Np, m)
        Input targets ``u^r_0..u^r_{Np-1}``.
    xi_prev : ndarray, shape (S, d), or None
        Previous applied mapped point ``xi_{-1}`` per obstacle (constrains ``[xi_{-1}, xi_0]``).
    u_prev : ndarray, shape (m,), or None
        Previous applied input (only used with ``du_bound``).
    u_bound, x_bound, Q, R, margin : float
        (22b), the weights of (22a) and the gauge margin (level ``1 + margin``).
    du_bound : float or None
        Optional rate bound ``|u_{l+1} - u_l|_inf <= du_bound`` (as in ``GovernorConfig``).
    fast : tuple
        Inter-sample maps ``fast[j - 1][i]`` (:mod:`ftcbook.governor.fast_samples`); empty: the
        slow points and segments only.
    x_prev : ndarray, shape (n,), or None
        Previous applied slow state (with ``fast`` and ``xi_prev``, for ``[xi_{-1}, xi_0]``).
    """

    model: SlowModel
    theta: tuple[NDArray[np.float64], ...]
    phi: tuple[NDArray[np.float64], ...]
    obstacles: tuple[Polytope, ...]
    x0: NDArray[np.float64]
    r_x: NDArray[np.float64]
    r_u: NDArray[np.float64]
    xi_prev: NDArray[np.float64] | None = None
    u_prev: NDArray[np.float64] | None = None
    u_bound: float = ex.U_BOUND
    x_bound: float = ex.X_BOUND
    Q: float = 1.0
    R: float = 1.0
    margin: float = 1e-2
    du_bound: float | None = None
    fast: tuple = ()
    x_prev: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        for name in ("x0", "r_x", "r_u", "xi_prev", "u_prev", "x_prev"):
            if getattr(self, name) is not None:
                finite_array(getattr(self, name), name)
        n, m = self.n, self.m
        S = len(self.obstacles)
        if S < 1 or len(self.theta) != S or len(self.phi) != S:
            raise ValueError(f"need as many theta/phi as obstacles (>= 1); got {len(self.theta)}, "
                             f"{len(self.phi)}, {S}")
        d = self.obstacles[0].H.shape[1]
        for i, (T, P, ob) in enumerate(zip(self.theta, self.phi, self.obstacles, strict=True)):
            if T.shape != (d, n) or P.shape != (d, m) or ob.H.shape[1] != d:
                raise ValueError(f"obstacle {i}: theta {T.shape}, phi {P.shape}, H {ob.H.shape} "
                                 f"do not fit n = {n}, m = {m}, d = {d}")
            require_origin_inside(ob.H, ob.h, f"obstacle {i}")
        if self.r_x.ndim != 2 or self.r_x.shape[1] != n or self.r_x.shape[0] < 1:
            raise ValueError(f"r_x must be (Np, {n}); got {self.r_x.shape}")
        if self.x0.shape != (n,) or self.r_u.shape != (self.r_x.shape[0], m):
            raise ValueError(f"x0 must be ({n},) and r_u ({self.r_x.shape[0]}, {m}); got "
                             f"{self.x0.shape}, {self.r_u.shape}")
        if self.xi_prev is not None and self.xi_prev.shape != (S, d):
            raise ValueError(f"xi_prev must be ({S}, {d}); got {self.xi_prev.shape}")
        if self.u_prev is not None and self.u_prev.shape != (m,):
            raise ValueError(f"u_prev must be ({m},); got {self.u_prev.shape}")
        if self.x_prev is not None and self.x_prev.shape != (n,):
            raise ValueError(f"x_prev must be ({n},); got {self.x_prev.shape}")
        if self.fast and self.xi_prev is not None and (self.x_prev is None or self.u_prev is None):
            raise ValueError("with fast inter-samples and xi_prev, x_prev and u_prev are needed "
                             "for the segment [xi_-1, xi_0]")
        if any(len(row) != S for row in self.fast):
            raise ValueError(f"fast must hold one map per obstacle ({S}) for every offset")
        for name in ("u_bound", "x_bound", "Q"):
            positive(getattr(self, name), name)
        nonnegative(self.R, "R")
        nonnegative(self.margin, "margin")
        if self.du_bound is not None:
            positive(self.du_bound, "du_bound")

    @property
    def Np(self) -> int:
        """Prediction horizon."""
        return self.r_x.shape[0]

    @property
    def n(self) -> int:
        """State dimension."""
        return self.model.n

    @property
    def m(self) -> int:
        """Input dimension."""
        return self.model.m

    @property
    def S(self) -> int:
        """Number of obstacles."""
        return len(self.obstacles)

    @property
    def level(self) -> float:
        """Gauge level ``1 + margin`` a segment must reach (26)."""
        return 1.0 + self.margin

    def segments(self) -> list[tuple[int, int]]:
        """The constrained segments (:func:`constrained_segments`)."""
        return constrained_segments(self.Np, self.xi_prev is not None)

    def states(self, U: ArrayLike) -> NDArray[np.float64]:
        """``x_0..x_Np`` of (18) under the inputs ``U`` (Np, m); shape (Np + 1, n)."""
        return self.model.simulate(self.x0, np.asarray(U, dtype=float).reshape(self.Np, self.m))

    def mapped(self, U: ArrayLike) -> NDArray[np.float64]:
        """Mapped points ``xi_l^i = Theta^i x_l + Phi^i u_l`` (20), shape (Np, S, d)."""
        U = np.asarray(U, dtype=float).reshape(self.Np, self.m)
        return points_of(self.theta, self.phi, self.states(U)[:-1], U)

    def cost(self, U: ArrayLike) -> float:
        """The true cost (22a) (:func:`tracking_cost`)."""
        U = np.asarray(U, dtype=float).reshape(self.Np, self.m)
        return tracking_cost(self.model, self.x0, U, self.r_x, self.r_u, self.Q, self.R)

    def point(self, k: int, i: int, xi: NDArray) -> NDArray:
        """End point ``k`` of a segment for obstacle ``i``: ``xi_prev`` for ``k = -1``, else
        ``xi[k, i]`` (``xi`` the plan's mapped points, or their program variables)."""
        integer(k, "k", low=-1)
        integer(i, "i", low=0, high=self.S - 1)
        return self.xi_prev[i] if k < 0 else xi[k, i]

    def inter_samples(self, seg: tuple[int, int], states: Sequence,
                      U: Sequence) -> list[tuple[int, object]]:
        """``(i, f)`` for every fast inter-sample ``f`` strictly inside segment ``seg = (a, a + 1)``
        and obstacle ``i`` (none without ``fast``, or for a point ``(0, 0)``). ``states`` are
        ``x_0..x_{Np-1}`` and ``U`` the inputs of the plan: numbers, or program variables."""
        a, b = seg
        if not self.fast or b != a + 1:
            return []
        x_a, u_a = (self.x_prev, self.u_prev) if a < 0 else (states[a], U[a])
        return [(i, f(x_a, u_a, U[b])) for row in self.fast for i, f in enumerate(row)]

    def inter_sample_values(self, seg: tuple[int, int], U: ArrayLike) -> list[tuple[int, NDArray]]:
        """:meth:`inter_samples` of the plan ``U`` as numbers."""
        U = np.asarray(U, dtype=float).reshape(self.Np, self.m)
        return self.inter_samples(seg, self.states(U), U)

    def segment_gauges(self, U: ArrayLike) -> NDArray[np.float64]:
        """``lambda*`` of the LP (25) of every constrained segment and obstacle, in closed form
        (:func:`ftcbook.governor.segment_lp.min_gauge_on_segment`); shape (n_segments, S)."""
        xi = self.mapped(U)
        out = np.empty((len(self.segments()), self.S))
        for s, (a, b) in enumerate(self.segments()):
            for i, P in enumerate(self.obstacles):
                out[s, i] = min_gauge_on_segment(P, self.point(a, i, xi), xi[b, i])
        return out

    def bounds_violation(self, U: ArrayLike) -> float:
        """Largest violation of (22b) (and of ``du_bound``) by the plan ``U``; 0 if admissible."""
        U = np.asarray(U, dtype=float).reshape(self.Np, self.m)
        X = self.states(U)[1:]
        v = max(float(np.abs(U).max()) - self.u_bound, float(np.abs(X).max()) - self.x_bound)
        if self.du_bound is not None:
            seq = ([self.u_prev] if self.u_prev is not None else []) + list(U)
            if len(seq) > 1:
                v = max(v, float(np.abs(np.diff(np.array(seq), axis=0)).max()) - self.du_bound)
        return max(v, 0.0)


def step_problem(governor: Governor, x0: ArrayLike, r_x: ArrayLike, r_u: ArrayLike,
                 xi_prev: ArrayLike | None = None, u_prev: ArrayLike | None = None,
                 obstacles: Sequence[Polytope] | None = None,
                 x_prev: ArrayLike | None = None) -> StepProblem:
    """The :class:`StepProblem` of one step of ``governor`` (its model, maps, polygons, bounds,
    weights, margin, rate bound and, with ``config.fast_samples``, inter-sample maps).
    ``obstacles`` overrides the governor's polygons.

    Raises
    ------
    ValueError
        If ``x0``, ``r_x``, ``r_u`` do not have shapes ``(n,)``, ``(Np, n)``, ``(Np, m)`` for the
        governor's horizon, or on the checks of :class:`StepProblem`.
    """
    c, model = governor.config, governor.model
    n, m, Np = model.n, model.m, c.Np
    x0 = np.asarray(x0, dtype=float)
    r_x = np.asarray(r_x, dtype=float)
    r_u = np.asarray(r_u, dtype=float)
    if x0.shape != (n,) or r_x.shape != (Np, n) or r_u.shape != (Np, m):
        raise ValueError(f"expected x0 ({n},), r_x ({Np}, {n}), r_u ({Np}, {m}); got "
                         f"{x0.shape}, {r_x.shape}, {r_u.shape}")
    return StepProblem(
        model=model, theta=tuple(governor.theta), phi=tuple(governor.phi),
        obstacles=tuple(governor.obstacles if obstacles is None else obstacles),
        x0=x0, r_x=r_x, r_u=r_u,
        xi_prev=None if xi_prev is None else np.asarray(xi_prev, dtype=float),
        u_prev=None if u_prev is None else np.asarray(u_prev, dtype=float),
        u_bound=c.u_bound, x_bound=c.x_bound, Q=c.Q, R=c.R, margin=c.margin,
        du_bound=c.du_bound, fast=governor.fast,
        x_prev=None if x_prev is None else np.asarray(x_prev, dtype=float))
