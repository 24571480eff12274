"""Hierarchical reference governor of the governor paper (Sec. 3, eqs. (18)-(27); Remark 6).

Stoican, Petzke, Prodan & Streif (IFAC SAFEPROCESS 2018). The governor runs at the slow period
``N Delta`` on the slow model (18), ``x_{k+1} = A^N x_k + sum_{s<N} A^s B u_k``, holds its input
over the ``N`` fast samples (19), and keeps the mapped point (20)-(21)

    xi^i = Theta^tau_{C^i,A} x + Phi^tau_{C^i,A,B} [I; ...; I] u

outside each FDI obstacle ``O^i = -V^{i,F,[tau]} (+) R^{i,H} = {zeta : H^i zeta <= h^i}`` of (17).

What this module implements, and the decisions taken where the paper leaves room:

* **Held window, N >= tau.** The paper assumes ``N > tau``; the example has ``N = tau = 2``. The
  residual window of fast time ``k`` holds the inputs ``u_{[k-tau,k-1]}``. For
  ``k - tau = l N`` these are the fast inputs ``lN .. lN + tau - 1``, all inside the hold
  interval ``[lN, lN + N - 1]`` iff ``tau <= N``: so (21b) is exact at the slow samples already
  for ``N = tau`` (checked numerically by :func:`held_window_error`, ~1e-14). With ``N = tau``
  it is exact *only* there: the window of fast time ``lN + tau + j`` (``0 < j < N``) sees
  ``u_l`` and ``u_{l+1}``, which is why the inter-sample points leave the segments (Remark 6).
  ``N < tau`` is refused (:class:`HeldWindowError`).
* **Cost (22a).** ``sum_{l=1}^{Np} |x_l - r_l|_Q^2 + |u_{l-1} - u^r_{l-1}|_R^2`` with ``r`` the
  ideal circle points and ``u^r`` the slow input that makes (18) pass through them exactly
  (:func:`circle_slow_reference`); ``Q = R = I``. Bounds ``|u|_inf <= 10``, ``|x|_inf <= 50``.
* **Which points / segments.** A plan holds ``xi_0 .. xi_{Np-1}`` (``xi_l`` needs ``u_l``). The
  segments constrained are ``[xi_{-1}, xi_0]`` (the previous applied point, a constant) and
  ``[xi_l, xi_{l+1}]``, ``l = 0 .. Np-2`` -- ``Np`` segments, as in (23) for ``l = 1..Np``.
* **Method "pointwise"** (22c with (20)): "outside a polygon" means "some facet violated". We
  use sequential convexification: for every point and obstacle pick the facet of the 32-facet
  circumscribed polygon (:func:`ftcbook.fdi.set_membership_fdi.obstacle_halfspaces`) with the
  largest gauge ``H_j xi / h_j`` at the warm start, impose ``H_j xi >= (1 + margin) h_j``
  (linear), solve the convex QP (Clarabel), re-pick the facets at the solution and repeat until
  the facet choice repeats (at most ``facet_iterations``); keep the cheapest solved QP. Every
  solved QP is feasible for the non-convex constraint, so the result is sound but local.
  Only the slow samples are constrained: corners may be cut.
* **Method "dual"** (23)-(26) without the complementarity of (27): the LP (25) of a segment
  ``[a, b]``, ``lambda* = min {lambda : H (alpha a + (1 - alpha) b) <= lambda h, 0 <= alpha <= 1}``
  is the smallest gauge of the obstacle along the segment (``h > 0``: the obstacle contains the
  origin in its interior, checked by :func:`require_origin_inside`), and the segment misses the
  closed obstacle iff ``lambda* > 1``. We drop the paper's (25b) ``1 <= lambda`` (with it the LP
  is a feasibility test whose value is ``max(1, lambda*)``, which cannot tell "touches" from
  "misses"). Its LP dual, with ``mu >= 0`` for the ``N_i`` facet rows and ``nu >= 0`` for
  ``alpha <= 1`` (``alpha >= 0`` kept as a sign constraint), is (:func:`segment_dual_lp`)

      max_{mu, nu}  mu' H b - nu   s.t.  h' mu = 1,  mu' H (a - b) + nu >= 0,  mu, nu >= 0.

  The LP is feasible and bounded (gauge >= 0 on a bounded polytope), so strong duality holds and
  ``lambda* >= 1 + margin`` iff some dual-feasible ``(mu, nu)`` has value ``>= 1 + margin``
  (weak duality gives "if", strong duality "only if"). These constraints are added to the
  governor for every segment and obstacle: bilinear in ``(mu, xi)``, no complementarity. Solved
  with IPOPT (or SNOPT), warm-started from the facet-fixed *segment* QP (the same constraints
  with ``mu`` fixed to one facet, ``mu = e_j / h_j``: a convex QP whose solution is feasible for
  the NLP) and the LP (25) multipliers of that warm start. If the NLP solver fails but the
  segment QP solved, its plan is used (status ``'segment_qp'``; still segment-exclusive).
* **Methods "mpcc_scholtes", "mpcc_snopt"** (23)-(27), the paper's own route: every LP (25)
  replaced by its KKT conditions (27) (:meth:`Governor._kkt_program`): per segment and
  obstacle ``alpha, lambda``, multipliers ``mu >= 0`` of the facet rows
  ``g = lambda h - H (alpha a + (1 - alpha) b) >= 0`` and ``nu_0, nu_1 >= 0`` of
  ``0 <= alpha <= 1``, stationarity ``h' mu = 1``, ``mu' H (a - b) = nu_0 - nu_1``, the pairs
  ``mu _|_ g``, ``nu_0 _|_ alpha``, ``nu_1 _|_ 1 - alpha`` and the outer ``lambda >= 1 + margin``
  (the same 32-gons and margin as "dual", so the two programs have the same feasible set in
  ``u``). An MPCC (:mod:`ftcbook.mpcc.mpcc`), solved by Scholtes' relaxation with sigma-continuation
  under IPOPT or by SNOPT with Drake's exact complementarity; same warm start as "dual" (the
  segment QP and the LP (25) solutions and multipliers at it), a second attempt from the shifted
  previous plan. An answer is used only after :mod:`ftcbook.mpcc.mpcc` accepts it *and* the LP (25)
  of every segment on the polygons confirms ``lambda* >= 1 + margin - mpcc_tol``; otherwise the
  fallback of "dual" (``'segment_qp'``, else ``'infeasible'``).
* **Certificate** (:func:`certify_run`), independent of the solvers and of the 32-facet
  polygons: for every governed step (a) the fast-rate reference outputs (19) of the step checked
  against the *exact* obstacles (``Membership.margin > 0``), (b) 200 points of the slow segment
  checked the same way, (c) the exact LP (25) against the exact H-representation (~1400 facets)
  solved by HiGHS (``lambda* > 1``). A *corner cut* is a step whose slow endpoints are outside but
  (a) or (c) fails.
* **Remark 6** (curvature). :func:`curvature_bound` bounds a priori the distance of the
  inter-sample points from the segment over the bounds (and an optional input-rate bound
  ``du_bound``, without which the bound is too large to be useful for the example);
  ``GovernorConfig.inflate`` enlarges the polygons by it (``h_j + delta |H_j|``, a superset of
  ``O (+) delta B_2``). :func:`certify_run` also measures the deviation of every step and checks
  the segment against the exact obstacle enlarged by it (``remark6_lambda``).
* **Failures.** A step whose solver fails applies the next input of the last solved plan
  (status ``'fallback_shifted'``; that input was constrained by the same exclusion when the plan
  was made, and the slow model is deterministic, so the applied point is the planned one). If
  no planned input is left the run stops with status ``'infeasible'`` and no reference is
  produced for that step -- never a silent bad reference.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.solvers import (
    ClarabelSolver,
    IpoptSolver,
    MathematicalProgram,
    SnoptSolver,
    SolverOptions,
)
from scipy.optimize import linprog

from ftcbook.fdi import example as ex
from ftcbook.fdi.set_membership_fdi import (
    FDIDesign,
    obstacle_halfspaces,
    paper_design,
    reference_outputs,
)
from ftcbook.mpcc.mpcc import MPCC, MPCCResult, MPCCSolveError, solve_scholtes, solve_snopt_lcc

METHODS = ("pointwise", "dual", "mpcc_scholtes", "mpcc_snopt")
"""Exclusion constraints of :class:`Governor`: at slow samples only (22c)-(20), segments (23)
via the dual of the LP (25), or segments via the KKT conditions (27) of (25) (an MPCC, solved by
Scholtes' relaxation under IPOPT or by SNOPT with exact complementarity)."""
STATUSES = ("optimal", "segment_qp", "fallback_shifted", "infeasible")
"""Step statuses of :func:`run_governor` (module docstring)."""
N_DENSE = 200
"""Points per segment in the dense check (b) of :func:`certify_run`."""


class HeldWindowError(ValueError):
    """``N < tau``: the residual window at a slow sample spans several held inputs, (21b) fails."""


class ObstacleOriginError(ValueError):
    """An obstacle ``{H zeta <= h}`` does not contain the origin strictly (some ``h_j <= 0``)."""


class LPFailure(RuntimeError):
    """The LP (25) or its dual did not solve to optimality (HiGHS status attached)."""


# ----------------------------------------------------------------------------- slow model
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
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        if x.shape != (self.n,) or u.shape != (self.m,):
            raise ValueError(f"x and u must have shapes ({self.n},) and ({self.m},); got "
                             f"{x.shape} and {u.shape}")
        out = [x]
        for _ in range(self.N):
            out.append(self.A @ out[-1] + self.B @ u)
        return np.array(out)

    def simulate(self, x0: ArrayLike, U: ArrayLike) -> NDArray[np.float64]:
        """Slow states ``x_0..x_T`` of (18) from ``x_0`` and inputs ``U`` (T, m); (T + 1, n)."""
        U = np.asarray(U, dtype=float).reshape(-1, self.m)
        X = [np.asarray(x0, dtype=float)]
        for u in U:
            X.append(self.step(X[-1], u))
        return np.array(X)

    def fast_reference(self, x0: ArrayLike,
                       U: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The fast-rate reference ``(x_bar, u_bar)`` of (19): shapes (T N + 1, n), (T N, m).

        Each slow input is held for ``N`` fast samples; ``x_bar`` obeys (2) exactly.
        """
        U = np.asarray(U, dtype=float).reshape(-1, self.m)
        ubar = np.repeat(U, self.N, axis=0)
        xbar = [np.asarray(x0, dtype=float)]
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
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float)
    B = B[:, None] if B.ndim == 1 else B
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be square; got shape {A.shape}")
    if B.ndim != 2 or B.shape[0] != A.shape[0]:
        raise ValueError(f"B must have {A.shape[0]} rows; got shape {B.shape}")
    if not isinstance(N, (int, np.integer)) or N < 1:
        raise ValueError(f"N must be an integer >= 1; got {N!r}")
    N = int(N)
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
    if N < design.tau:
        raise HeldWindowError(f"N = {N} < tau = {design.tau}: the residual window spans several "
                              "held inputs and (21b) does not hold; use N >= tau")
    m = design.B.shape[1]
    stack = np.vstack([np.eye(m)] * design.tau)
    return design.theta, tuple(P @ stack for P in design.phi_B)


def mapped_points(design: FDIDesign, model: SlowModel, X: ArrayLike,
                  U: ArrayLike) -> NDArray[np.float64]:
    """``xi^i_l = Theta_slow^i x_l + Phi_slow^i u_l`` (20).

    ``X`` (..., n), ``U`` (..., m); the result has shape (..., S, p tau).
    """
    Th, Ph = mapped_point_matrices(design, model.N)
    X = np.asarray(X, dtype=float)
    U = np.asarray(U, dtype=float)
    return np.stack([X @ T.T + U @ P.T for T, P in zip(Th, Ph, strict=True)], axis=-2)


def held_window_error(design: FDIDesign, model: SlowModel, x0: ArrayLike,
                      U: ArrayLike) -> float:
    """Largest ``|xi_l - y_bar_{lN + tau}|`` over slow samples and sensors: checks (21b).

    ``y_bar`` is :func:`ftcbook.fdi.set_membership_fdi.reference_outputs` of the fast-sampled
    reference (19); zero up to rounding when ``N >= tau``.
    """
    X = model.simulate(x0, U)[:-1]
    U = np.asarray(U, dtype=float).reshape(-1, model.m)
    xbar, ubar = model.fast_reference(x0, U)
    Y = reference_outputs(design, xbar, ubar)
    idx = np.arange(U.shape[0]) * model.N + design.tau
    return float(np.abs(mapped_points(design, model, X, U) - Y[idx]).max())


# ----------------------------------------------------------------------------- obstacles
@dataclass(frozen=True)
class Polytope:
    """An obstacle ``{zeta : H zeta <= h}`` with ``h > 0`` (origin strictly inside)."""

    H: NDArray[np.float64]
    h: NDArray[np.float64]

    def gauge(self, points: ArrayLike) -> NDArray[np.float64]:
        """``max_j H_j zeta / h_j``: ``<= 1`` inside, ``> 1`` outside (shape of leading axes)."""
        P = np.asarray(points, dtype=float)
        return np.max(P @ (self.H / self.h[:, None]).T, axis=-1)

    def inflated(self, delta: float) -> Polytope:
        """``{H zeta <= h + delta |H_j|_2}``, a superset of ``O (+) delta B_2`` (Remark 6)."""
        if delta < 0:
            raise ValueError(f"delta must be >= 0; got {delta}")
        return Polytope(self.H, self.h + delta * np.linalg.norm(self.H, axis=1))


def require_origin_inside(H: ArrayLike, h: ArrayLike, name: str = "obstacle") -> Polytope:
    """Return ``Polytope(H, h)`` after checking ``h > 0`` (the gauge form of (25) needs it).

    Raises
    ------
    ObstacleOriginError
        If some ``h_j <= 0`` (the origin is not an interior point).
    ValueError
        On shape mismatches or non-finite entries.
    """
    H = np.atleast_2d(np.asarray(H, dtype=float))
    h = np.asarray(h, dtype=float).reshape(-1)
    if H.shape[0] != h.shape[0]:
        raise ValueError(f"{name}: H has {H.shape[0]} rows but h has {h.shape[0]} entries")
    if not (np.all(np.isfinite(H)) and np.all(np.isfinite(h))):
        raise ValueError(f"{name}: H and h must be finite")
    if np.any(h <= 0):
        raise ObstacleOriginError(f"{name}: min h = {h.min():.3g} <= 0, the origin is not "
                                  "strictly inside; translate the obstacle first")
    return Polytope(H, h)


def governor_obstacles(design: FDIDesign, n_directions: int | None = 32,
                       inflate: Sequence[float] | float = 0.0) -> tuple[Polytope, ...]:
    """The obstacles of (17) as :class:`Polytope`: circumscribed ``n_directions``-gons
    (``None``: the exact H-representations), optionally inflated per sensor (Remark 6)."""
    S = design.n_sensors
    delta = np.broadcast_to(np.asarray(inflate, dtype=float), (S,))
    out = []
    for i in range(S):
        H, h = obstacle_halfspaces(design, i, n_directions)
        out.append(require_origin_inside(H, h, f"obstacle {i}").inflated(float(delta[i])))
    return tuple(out)


def polytope_vertices(P: Polytope) -> NDArray[np.float64]:
    """Vertices of the bounded polytope ``P`` (origin inside), by halfspace intersection.

    They give the polar ``{w : V w <= 1} = {H' mu : mu >= 0, h' mu = 1}``, the set of
    separating normals of the dual of (25).
    """
    from scipy.spatial import HalfspaceIntersection

    hs = HalfspaceIntersection(np.column_stack([P.H, -P.h]), np.zeros(P.H.shape[1]))
    V = hs.intersections
    keep = []
    for v in V:
        if not any(np.linalg.norm(v - k) < 1e-9 * max(1.0, np.linalg.norm(v)) for k in keep):
            keep.append(v)
    V = np.array(keep)
    if np.any(P.H @ V.T > P.h[:, None] + 1e-7 * np.abs(P.h)[:, None]):
        raise ValueError("vertex enumeration failed: a vertex violates the halfspaces")
    return V


# ----------------------------------------------------------------------------- LP (25)
@dataclass(frozen=True)
class SegmentLP:
    """Solution of the LP (25) of one segment: ``lambda_``, ``alpha`` and its dual (mu, nu)."""

    lambda_: float
    alpha: float
    mu: NDArray[np.float64]
    nu: float


def segment_lp(P: Polytope, a: ArrayLike, b: ArrayLike) -> SegmentLP:
    """Solve the LP (25) for the segment ``alpha a + (1 - alpha) b``, ``alpha in [0, 1]``.

    ``min lambda s.t. H (b + alpha (a - b)) <= lambda h, 0 <= alpha <= 1`` (the paper's (25b)
    ``1 <= lambda`` dropped, module docstring). HiGHS; the multipliers of the facet rows and of
    ``alpha <= 1`` are returned as ``mu >= 0``, ``nu >= 0``.

    Raises
    ------
    LPFailure
        If HiGHS does not report an optimal solution.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    Hd = P.H @ (a - b)
    # variables (alpha, lambda); rows: alpha H d - lambda h <= -H b
    A_ub = np.column_stack([Hd, -P.h])
    res = linprog(c=[0.0, 1.0], A_ub=A_ub, b_ub=-(P.H @ b), bounds=[(0.0, 1.0), (None, None)],
                  method="highs")
    if res.status != 0:
        raise LPFailure(f"LP (25) failed: HiGHS status {res.status} ({res.message})")
    mu = np.maximum(-np.asarray(res.ineqlin.marginals), 0.0)
    nu = max(-float(res.upper.marginals[0]), 0.0)
    return SegmentLP(lambda_=float(res.x[1]), alpha=float(res.x[0]), mu=mu, nu=nu)


def segment_dual_lp(P: Polytope, a: ArrayLike, b: ArrayLike) -> SegmentLP:
    """Solve the dual of (25) explicitly (module docstring) and return its value and (mu, nu).

    ``max mu' H b - nu s.t. h' mu = 1, mu' H (a - b) + nu >= 0, mu >= 0, nu >= 0``; the value
    equals ``lambda*`` of :func:`segment_lp` by strong duality (``alpha`` is NaN here).

    Raises
    ------
    LPFailure
        If HiGHS does not report an optimal solution.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    Nf = P.H.shape[0]
    c = -np.concatenate([P.H @ b, [-1.0]])
    A_ub = -np.concatenate([P.H @ (a - b), [1.0]])[None, :]
    A_eq = np.concatenate([P.h, [0.0]])[None, :]
    res = linprog(c=c, A_ub=A_ub, b_ub=[0.0], A_eq=A_eq, b_eq=[1.0],
                  bounds=[(0.0, None)] * (Nf + 1), method="highs")
    if res.status != 0:
        raise LPFailure(f"dual of LP (25) failed: HiGHS status {res.status} ({res.message})")
    return SegmentLP(lambda_=-float(res.fun), alpha=float("nan"), mu=res.x[:Nf],
                     nu=float(res.x[Nf]))


def dual_certificate_holds(P: Polytope, a: ArrayLike, b: ArrayLike, mu: ArrayLike, nu: float,
                           level: float = 1.0, tol: float = 1e-9) -> bool:
    """Whether ``(mu, nu)`` is dual feasible for (25) with value ``>= level`` (up to ``tol``):
    then, by weak duality, ``lambda* >= level`` and (``level > 1``) the segment misses ``P``."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    mu = np.asarray(mu, dtype=float)
    return bool(np.all(mu >= -tol) and nu >= -tol and abs(P.h @ mu - 1.0) <= tol
                and mu @ P.H @ (a - b) + nu >= -tol and mu @ P.H @ b - nu >= level - tol)


# ----------------------------------------------------------------------------- Remark 6
def curvature_bound(design: FDIDesign, model: SlowModel, u_bound: float = ex.U_BOUND,
                    x_bound: float = ex.X_BOUND,
                    du_bound: float | None = None) -> NDArray[np.float64]:
    """A priori bound, per sensor, on the distance of the inter-sample points from the segment.

    For ``0 < j < N`` the fast output at ``lN + tau + j`` minus the point
    ``(1 - j/N) xi_l + (j/N) xi_{l+1}`` of the segment is linear in ``(x_l, u_l, u_{l+1} - u_l)``;
    its largest Euclidean norm over the box ``|x| <= x_bound``, ``|u| <= u_bound``,
    ``|u_{l+1} - u_l| <= du_bound`` (default ``2 u_bound``) is attained at a vertex. Zero for
    ``N = 1``. Remark 6 of the paper: enlarge the obstacles by it.
    """
    mapped_point_matrices(design, model.N)  # checks N >= tau
    n, m, N, tau = model.n, model.m, model.N, design.tau
    du = 2 * u_bound if du_bound is None else float(du_bound)
    if u_bound <= 0 or x_bound <= 0 or du < 0:
        raise ValueError("bounds must be positive")
    out = np.zeros(design.n_sensors)
    if N == 1:
        return out
    # columns: unit x, unit u0, unit du  -> deviation
    basis = np.eye(n + 2 * m)
    cols = {i: [] for i in range(design.n_sensors)}
    for e in basis:
        x, u0, d = e[:n], e[n:n + m], e[n + m:]
        xs, us = [x], [u0] * N + [u0 + d] * N
        for s in range(2 * N):
            xs.append(model.A @ xs[-1] + model.B @ us[s])
        for i in range(design.n_sensors):
            T, P = design.theta[i], design.phi_B[i]
            xi0 = T @ xs[0] + P @ np.concatenate(us[:tau])
            xi1 = T @ xs[N] + P @ np.concatenate(us[N:N + tau])
            devs = [T @ xs[j] + P @ np.concatenate(us[j:j + tau])
                    - ((1 - j / N) * xi0 + (j / N) * xi1) for j in range(1, N)]
            cols[i].append(np.stack(devs))
    radii = np.concatenate([[x_bound] * n, [u_bound] * m, [du] * m])
    for i in range(design.n_sensors):
        G = np.stack(cols[i], axis=-1)  # (N-1, p tau, n + 2m)
        best = 0.0
        for signs in itertools.product((-1.0, 1.0), repeat=n + 2 * m):
            v = radii * np.asarray(signs)
            best = max(best, float(np.linalg.norm(G @ v, axis=1).max()))
        out[i] = best
    return out


def point_segment_distance(P: ArrayLike, a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Euclidean distance of the points ``P`` (k, d) from the segment ``[a, b]``."""
    P = np.atleast_2d(np.asarray(P, dtype=float))
    a = np.asarray(a, dtype=float)
    d = np.asarray(b, dtype=float) - a
    dd = float(d @ d)
    t = np.zeros(P.shape[0]) if dd == 0 else np.clip((P - a) @ d / dd, 0.0, 1.0)
    return np.linalg.norm(P - (a + t[:, None] * d), axis=1)


# ----------------------------------------------------------------------------- governor
@dataclass(frozen=True)
class GovernorConfig:
    """Parameters of the governor (22) (defaults: Sec. 4 of the paper).

    Attributes
    ----------
    N, Np : int
        Sample multiplier and prediction horizon.
    u_bound, x_bound : float
        ``|u|_inf <= u_bound``, ``|x|_inf <= x_bound`` (22b).
    Q, R : float
        Weights (times the identity) of the cost (22a).
    margin : float
        Required gauge margin: ``lambda >= 1 + margin`` (points: ``H_j xi >= (1 + margin) h_j``).
    n_directions : int or None
        Facets of the circumscribed polygons used in the governor (``None``: exact, ~1400).
    inflate : float or sequence or 'a_priori'
        Remark 6 enlargement per sensor (``'a_priori'``: :func:`curvature_bound` with
        ``du_bound``).
    du_bound : float or None
        Optional rate bound ``|u_{l+1} - u_l|_inf <= du_bound`` added to (22b) (also across the
        previous applied input).
    facet_iterations : int
        Maximal facet re-selections of the sequential QP.
    nlp_solver : {'ipopt', 'snopt'}
        Solver of the dual reformulation.
    dual_form : {'polar', 'mu'}
        ``'mu'``: the explicit dual of (25) with one multiplier per facet, tied to the separating
        normal ``w = H' mu``; ``'polar'``: the same set of normals written as
        ``{w : V w <= 1}`` with ``V`` the obstacle's vertices (the polar polytope), fewer
        variables and no degenerate ``mu`` (module docstring).
    mpcc_sigma0, mpcc_shrink, mpcc_sigma_min : float
        Scholtes schedule of ``'mpcc_scholtes'`` (:func:`ftcbook.mpcc.mpcc.solve_scholtes`):
        ``mu_j g_j <= sigma``, ``sigma = sigma0, sigma0 shrink, ...`` down to ``sigma_min``
        (default 1e-4, 1e-6, 1e-8: the start is already complementary, and the 7-stage
        schedule from 1e-2 by 0.1 reached the same plans at about twice the time).
    mpcc_tol : float
        Complementarity and feasibility tolerance of the MPCC answers, and the slack allowed in
        the a-posteriori check ``lambda* >= 1 + margin - mpcc_tol`` (and ``lambda* > 1``) of the
        LP (25) on the governor's polygons.
    """

    N: int = ex.N_SLOW
    Np: int = ex.N_PREDICTION
    u_bound: float = ex.U_BOUND
    x_bound: float = ex.X_BOUND
    Q: float = 1.0
    R: float = 1.0
    margin: float = 1e-2
    n_directions: int | None = 32
    inflate: float | tuple[float, ...] | str = 0.0
    du_bound: float | None = None
    facet_iterations: int = 5
    nlp_solver: str = "ipopt"
    dual_form: str = "polar"
    mpcc_sigma0: float = 1e-4
    mpcc_shrink: float = 1e-2
    mpcc_sigma_min: float = 1e-8
    mpcc_tol: float = 1e-6

    def __post_init__(self) -> None:
        if self.Np < 1 or self.N < 1:
            raise ValueError(f"N and Np must be >= 1; got N={self.N}, Np={self.Np}")
        if self.u_bound <= 0 or self.x_bound <= 0:
            raise ValueError("u_bound and x_bound must be positive")
        if self.Q <= 0 or self.R < 0:
            raise ValueError("Q must be > 0 and R >= 0")
        if self.margin < 0:
            raise ValueError(f"margin must be >= 0; got {self.margin}")
        if self.facet_iterations < 1:
            raise ValueError("facet_iterations must be >= 1")
        if self.nlp_solver not in ("ipopt", "snopt"):
            raise ValueError(f"nlp_solver must be 'ipopt' or 'snopt'; got {self.nlp_solver!r}")
        if isinstance(self.inflate, str) and self.inflate != "a_priori":
            raise ValueError(f"inflate must be a number, a sequence or 'a_priori'; "
                             f"got {self.inflate!r}")
        if self.dual_form not in ("polar", "mu"):
            raise ValueError(f"dual_form must be 'polar' or 'mu'; got {self.dual_form!r}")
        if self.du_bound is not None and self.du_bound <= 0:
            raise ValueError("du_bound must be positive")
        if not 0 < self.mpcc_sigma_min <= self.mpcc_sigma0:
            raise ValueError(f"need 0 < mpcc_sigma_min <= mpcc_sigma0; got "
                             f"{self.mpcc_sigma_min}, {self.mpcc_sigma0}")
        if not 0 < self.mpcc_shrink < 1:
            raise ValueError(f"mpcc_shrink must lie in (0, 1); got {self.mpcc_shrink}")
        if not 0 < self.mpcc_tol < 1:
            raise ValueError(f"mpcc_tol must lie in (0, 1); got {self.mpcc_tol}")


@dataclass(frozen=True)
class Plan:
    """One solve of the governor: inputs ``U`` (Np, m), states ``X`` (Np + 1, n) incl. ``x_0``.

    ``status`` is ``'optimal'``, ``'segment_qp'`` or ``'infeasible'``; ``U``/``X`` are ``None``
    when infeasible. ``solver`` names what produced the plan, ``detail`` the solver outcome.
    """

    status: str
    U: NDArray[np.float64] | None
    X: NDArray[np.float64] | None
    cost: float
    solve_time: float
    solver: str
    detail: str
    iterations: int = 0

    @property
    def success(self) -> bool:
        """Whether a plan was produced."""
        return self.U is not None


def _quiet_symbolic(fn):
    """numpy emits spurious 'invalid value' warnings on object arrays of Drake expressions."""
    import functools

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with np.errstate(invalid="ignore"):
            return fn(*args, **kwargs)

    return wrapper


class Governor:
    """The slow-rate reference governor (22) with point-wise or segment (dual) exclusion.

    Parameters
    ----------
    design : FDIDesign
        FDI design giving ``Theta``, ``Phi`` and the obstacles of (17).
    config : GovernorConfig
    """

    def __init__(self, design: FDIDesign, config: GovernorConfig | None = None) -> None:
        self.design = design
        self.config = config or GovernorConfig()
        c = self.config
        self.model = slow_model(design.A, design.B, c.N)
        self.theta, self.phi = mapped_point_matrices(design, c.N)
        if c.inflate == "a_priori":
            delta = curvature_bound(design, self.model, c.u_bound, c.x_bound, c.du_bound)
        else:
            delta = np.broadcast_to(np.asarray(c.inflate, dtype=float), (design.n_sensors,))
        self.inflation = np.array(delta, dtype=float)
        self.obstacles = governor_obstacles(design, c.n_directions, self.inflation)
        self.vertices = tuple(polytope_vertices(P) for P in self.obstacles)

    # -- helpers
    def _check(self, x0: ArrayLike, r_x: ArrayLike, r_u: ArrayLike,
               xi_prev: ArrayLike | None, u_prev: ArrayLike | None) -> tuple:
        n, m, Np, S = self.model.n, self.model.m, self.config.Np, self.design.n_sensors
        x0 = np.asarray(x0, dtype=float)
        r_x = np.asarray(r_x, dtype=float)
        r_u = np.asarray(r_u, dtype=float)
        if x0.shape != (n,) or r_x.shape != (Np, n) or r_u.shape != (Np, m):
            raise ValueError(f"expected x0 ({n},), r_x ({Np}, {n}), r_u ({Np}, {m}); got "
                             f"{x0.shape}, {r_x.shape}, {r_u.shape}")
        if xi_prev is not None:
            xi_prev = np.asarray(xi_prev, dtype=float)
            if xi_prev.shape != (S, self.design.p * self.design.tau):
                raise ValueError(f"xi_prev must have shape ({S}, {self.design.p * self.design.tau})"
                                 f"; got {xi_prev.shape}")
        if u_prev is not None:
            u_prev = np.asarray(u_prev, dtype=float)
            if u_prev.shape != (m,):
                raise ValueError(f"u_prev must have shape ({m},); got {u_prev.shape}")
        if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(r_x)) and np.all(np.isfinite(r_u))):
            raise ValueError("x0 and the references must be finite")
        return x0, r_x, r_u, xi_prev, u_prev

    def cost(self, x0: ArrayLike, U: ArrayLike, r_x: ArrayLike, r_u: ArrayLike) -> float:
        """Cost (22a): ``sum_l Q |x_l - r_l|^2 + R |u_{l-1} - u^r_{l-1}|^2``, ``l = 1..Np``."""
        X = self.model.simulate(x0, U)[1:]
        return float(self.config.Q * np.sum((X - r_x) ** 2)
                     + self.config.R * np.sum((np.asarray(U) - r_u) ** 2))

    def _xi(self, x0: NDArray, U: NDArray) -> NDArray:
        """Mapped points ``xi_l`` (Np, S, p tau) of a plan."""
        X = self.model.simulate(x0, U)[:-1]
        return mapped_points(self.design, self.model, X, U)

    def _explicit_points(self, prog: MathematicalProgram, xi: list, xi_w: NDArray,
                         init_pairs: list) -> dict[tuple[int, int], NDArray]:
        """Mapped points as variables tied by linear equalities, so that the bilinear terms of
        the dual and MPCC forms stay two-dimensional; their warm starts go to ``init_pairs``."""
        pdim = self.design.p * self.design.tau
        XI = {}
        for ell in range(self.config.Np):
            for i in range(self.design.n_sensors):
                v = prog.NewContinuousVariables(pdim, f"xi_{ell}_{i}")
                prog.AddLinearEqualityConstraint(v - xi[ell][i], np.zeros(pdim))
                XI[ell, i] = v
                init_pairs.append((v, xi_w[ell, i]))
        return XI

    def _segments(self, has_prev: bool) -> list[tuple[int, int]]:
        """Index pairs of the constrained segments (-1 = the previous applied point)."""
        Np = self.config.Np
        segs = [(-1, 0)] if has_prev else []
        segs += [(ell, ell + 1) for ell in range(Np - 1)]
        if not segs:  # Np = 1 without a previous point: the point itself
            segs = [(0, 0)]
        return segs

    @_quiet_symbolic
    def _base_program(self, x0: NDArray, r_x: NDArray, r_u: NDArray,
                      u_prev: NDArray | None) -> tuple:
        c, n, m = self.config, self.model.n, self.model.m
        prog = MathematicalProgram()
        U = prog.NewContinuousVariables(c.Np, m, "u")
        X = prog.NewContinuousVariables(c.Np, n, "x")
        prog.AddBoundingBoxConstraint(-c.u_bound, c.u_bound, U.reshape(-1))
        prog.AddBoundingBoxConstraint(-c.x_bound, c.x_bound, X.reshape(-1))
        Ab, Bb = self.model.A_slow, self.model.B_slow
        prev = x0
        for ell in range(c.Np):
            # (18): x_{l+1} = A_slow x_l + B_slow u_l
            rhs = Ab @ prev + Bb @ U[ell]
            prog.AddLinearEqualityConstraint(X[ell] - rhs, np.zeros(n))
            prev = X[ell]
            prog.AddQuadraticErrorCost(c.Q * np.eye(n), r_x[ell], X[ell])
            if c.R > 0:
                prog.AddQuadraticErrorCost(c.R * np.eye(m), r_u[ell], U[ell])
        if c.du_bound is not None:
            prevs = ([u_prev] if u_prev is not None else []) + [U[ell] for ell in range(c.Np)]
            for a, b in itertools.pairwise(prevs):
                e = b - a
                for k in range(m):
                    prog.AddLinearConstraint(e[k], -c.du_bound, c.du_bound)
        states = [x0] + [X[ell] for ell in range(c.Np - 1)]
        xi = [[self.theta[i] @ states[ell] + self.phi[i] @ U[ell]
               for i in range(self.design.n_sensors)] for ell in range(c.Np)]
        return prog, U, X, xi

    @_quiet_symbolic
    def _facet_qp(self, x0: NDArray, r_x: NDArray, r_u: NDArray, xi_prev: NDArray | None,
                  u_prev: NDArray | None, U_warm: NDArray,
                  pairs: list[tuple[int, int]]) -> tuple[Plan, list]:
        """Sequential facet-fixed QP: each pair ``(a, b)`` of indices of mapped points (``a = b``
        for a point, ``-1`` = ``xi_prev``) is kept on the outer side of one facet per obstacle."""
        c = self.config
        lvl = 1.0 + c.margin
        t0 = time.perf_counter()
        best: Plan | None = None
        seen: set = set()
        U_cur = U_warm
        detail = "no QP solved"
        iters = 0
        facets_best: list = []
        for _ in range(c.facet_iterations):
            xi_w = self._xi(x0, U_cur)

            def pt(k: int, i: int, xi_w: NDArray = xi_w) -> NDArray:
                return xi_prev[i] if k < 0 else xi_w[k, i]

            choice = []
            for a, b in pairs:
                for i, P in enumerate(self.obstacles):
                    g = np.minimum(P.H @ pt(a, i) / P.h, P.H @ pt(b, i) / P.h)
                    if a < 0:  # only facets that the fixed previous point is beyond
                        g = np.where(P.H @ xi_prev[i] >= lvl * P.h - 1e-12, g, -np.inf)
                    choice.append(int(np.argmax(g)))
            key = tuple(choice)
            if key in seen:
                break
            seen.add(key)
            iters += 1
            prog, U, X, xi = self._base_program(x0, r_x, r_u, u_prev)
            infeasible_const = False
            q = 0
            for a, b in pairs:
                for i, P in enumerate(self.obstacles):
                    j = choice[q]
                    q += 1
                    for k in {a, b}:
                        if k < 0:
                            if P.H[j] @ xi_prev[i] < lvl * P.h[j] - 1e-12:
                                infeasible_const = True
                            continue
                        prog.AddLinearConstraint(P.H[j] @ xi[k][i] >= lvl * P.h[j])
            if infeasible_const:
                # the fixed previous point is not beyond that facet: no QP with this choice
                detail = "previous point not beyond the selected facet"
                continue
            res = ClarabelSolver().Solve(prog)
            if not res.is_success():
                detail = f"Clarabel: {res.get_solution_result()}"
                U_cur = U_warm if best is None else best.U
                if best is not None:
                    break
                continue
            Us = res.GetSolution(U)
            cost = self.cost(x0, Us, r_x, r_u)
            if best is None or cost < best.cost:
                best = Plan("optimal", Us, self.model.simulate(x0, Us), cost, 0.0, "clarabel",
                            "solved", iters)
                facets_best = choice
            U_cur = Us
        dt = time.perf_counter() - t0
        if best is None:
            return Plan("infeasible", None, None, float("nan"), dt, "clarabel", detail,
                        iters), []
        return Plan(best.status, best.U, best.X, best.cost, dt, "clarabel",
                    f"solved; {iters} facet selection(s)", iters), facets_best

    def solve_pointwise(self, x0: ArrayLike, r_x: ArrayLike, r_u: ArrayLike,
                        U_warm: ArrayLike | None = None, xi_prev: ArrayLike | None = None,
                        u_prev: ArrayLike | None = None) -> Plan:
        """Governor (22) with (20) at the slow samples ``xi_0..xi_{Np-1}`` (sequential QP).

        ``r_x`` (Np, n): targets ``r_1..r_Np``; ``r_u`` (Np, m): ``u^r_0..u^r_{Np-1}``;
        ``U_warm`` (Np, m) the warm start (default ``r_u``). ``xi_prev`` is unused here (the
        point-wise method does not look at segments) but checked. Returns a :class:`Plan`.
        """
        x0, r_x, r_u, xi_prev, u_prev = self._check(x0, r_x, r_u, xi_prev, u_prev)
        Uw = r_u if U_warm is None else np.asarray(U_warm, dtype=float).reshape(r_u.shape)
        pairs = [(ell, ell) for ell in range(self.config.Np)]
        plan, _ = self._facet_qp(x0, r_x, r_u, None, u_prev, Uw, pairs)
        return plan

    @_quiet_symbolic
    def solve_dual(self, x0: ArrayLike, r_x: ArrayLike, r_u: ArrayLike,
                   U_warm: ArrayLike | None = None, xi_prev: ArrayLike | None = None,
                   u_prev: ArrayLike | None = None) -> Plan:
        """Governor (22) with the segment exclusion (23) via the dual of (25) (NLP, bilinear).

        Warm start: the facet-fixed segment QP from ``U_warm`` (default ``r_u``); if it fails,
        the point-wise plan. Multipliers: LP (25) duals at the warm start. The NLP result is
        used only when the solver reports success; otherwise the segment-QP plan (status
        ``'segment_qp'``) or ``'infeasible'``.
        """
        x0, r_x, r_u, xi_prev, u_prev = self._check(x0, r_x, r_u, xi_prev, u_prev)
        c = self.config
        lvl = 1.0 + c.margin
        t0 = time.perf_counter()
        Uw = r_u if U_warm is None else np.asarray(U_warm, dtype=float).reshape(r_u.shape)
        segs = self._segments(xi_prev is not None)
        qp, _ = self._facet_qp(x0, r_x, r_u, xi_prev, u_prev, Uw, segs)
        start = qp.U
        if start is None:
            pw, _ = self._facet_qp(x0, r_x, r_u, None, u_prev, Uw,
                                   [(ell, ell) for ell in range(c.Np)])
            start = pw.U if pw.U is not None else Uw
        prog, U, X, xi = self._base_program(x0, r_x, r_u, u_prev)
        xi_w = self._xi(x0, start)
        X_w = self.model.simulate(x0, start)[1:]
        init_pairs = [(U, start), (X, X_w)]
        pdim = self.design.p * self.design.tau
        XI = self._explicit_points(prog, xi, xi_w, init_pairs)
        for a, b in segs:
            for i, P in enumerate(self.obstacles):
                # w = H' mu is the separating normal; nu the multiplier of alpha <= 1
                w = prog.NewContinuousVariables(pdim, f"w_{a}_{b}_{i}")
                nu = prog.NewContinuousVariables(1, f"nu_{a}_{b}_{i}")
                prog.AddBoundingBoxConstraint(0.0, np.inf, nu)
                wa = xi_prev[i] if a < 0 else xi_w[a, i]
                lp = segment_dual_lp(P, wa, xi_w[b, i])
                if c.dual_form == "mu":
                    mu = prog.NewContinuousVariables(P.H.shape[0], f"mu_{a}_{b}_{i}")
                    prog.AddBoundingBoxConstraint(np.zeros(P.h.shape[0]), 1.0 / P.h, mu)
                    prog.AddLinearEqualityConstraint(P.h[None, :], [1.0], mu)
                    prog.AddLinearEqualityConstraint(w - P.H.T @ mu, np.zeros(pdim))
                    init_pairs.append((mu, lp.mu))
                else:  # polar: {H' mu : mu >= 0, h' mu = 1} = {w : V w <= 1}, V the vertices
                    V = self.vertices[i]
                    prog.AddLinearConstraint(V, -np.inf * np.ones(V.shape[0]),
                                             np.ones(V.shape[0]), w)
                init_pairs.append((w, P.H.T @ lp.mu))
                init_pairs.append((nu, np.array([lp.nu])))
                ea = xi_prev[i] if a < 0 else XI[a, i]
                eb = XI[b, i]
                prog.AddConstraint(w.dot(ea - eb) + nu[0] >= 0)
                prog.AddConstraint(w.dot(eb) - nu[0] >= lvl)
        solver = IpoptSolver() if c.nlp_solver == "ipopt" else SnoptSolver()
        opts = SolverOptions()
        if c.nlp_solver == "ipopt":
            opts.SetOption(solver.solver_id(), "print_level", 0)
            opts.SetOption(solver.solver_id(), "tol", 1e-8)
            opts.SetOption(solver.solver_id(), "max_iter", 300)
        init = np.zeros(prog.num_vars())
        for var, val in init_pairs:
            prog.SetDecisionVariableValueInVector(var, val, init)
        res = solver.Solve(prog, init, opts)
        dt = time.perf_counter() - t0
        if res.is_success():
            Us = res.GetSolution(U)
            return Plan("optimal", Us, self.model.simulate(x0, Us), self.cost(x0, Us, r_x, r_u),
                        dt, c.nlp_solver, str(res.get_solution_result()))
        if qp.success:
            return Plan("segment_qp", qp.U, qp.X, qp.cost, dt, "clarabel",
                        f"{c.nlp_solver} failed ({res.get_solution_result()}); segment QP used")
        return Plan("infeasible", None, None, float("nan"), dt, c.nlp_solver,
                    f"{c.nlp_solver}: {res.get_solution_result()}; segment QP: {qp.detail}")

    @_quiet_symbolic
    def _kkt_program(self, x0: NDArray, r_x: NDArray, r_u: NDArray, xi_prev: NDArray | None,
                     u_prev: NDArray | None, start: NDArray,
                     segs: list[tuple[int, int]]) -> tuple[MPCC, NDArray, NDArray]:
        """The governor (22) with every LP (25) replaced by its KKT conditions (27).

        For a segment ``[a, b]`` and a polygon ``{H zeta <= h}`` (``N_f`` facets) the variables
        are ``alpha``, ``lambda``, ``mu in R^{N_f}`` (facet rows), ``nu_0``, ``nu_1``
        (``alpha >= 0``, ``alpha <= 1``), the point ``p = b + alpha (a - b)`` and the normal
        ``w = H' mu`` (auxiliary, so that the bilinear terms are two-dimensional):

            stationarity  h' mu = 1,   w' (a - b) - nu_0 + nu_1 = 0,
            primal        g = lambda h - H p >= 0,   0 <= alpha <= 1,
            complementarity  0 <= mu _|_ g >= 0,  0 <= nu_0 _|_ alpha >= 0,
                             0 <= nu_1 _|_ 1 - alpha >= 0,

        and the outer constraint ``lambda >= 1 + margin``. These KKT conditions characterise the
        optimum of the LP, so ``lambda = lambda*(a, b)``. Returns the MPCC, the input variables
        ``U`` and the start vector (``start`` plan, LP (25) solutions and multipliers at it;
        ``nu_0`` from stationarity).

        Raises
        ------
        LPFailure
            If an LP (25) of the start fails.
        """
        c = self.config
        lvl = 1.0 + c.margin
        prog, U, X, xi = self._base_program(x0, r_x, r_u, u_prev)
        xi_w = self._xi(x0, start)
        init_pairs = [(U, start), (X, self.model.simulate(x0, start)[1:])]
        pdim = self.design.p * self.design.tau
        XI = self._explicit_points(prog, xi, xi_w, init_pairs)
        mp = MPCC(prog)
        for a, b in segs:
            for i, P in enumerate(self.obstacles):
                nf = P.H.shape[0]
                tag = f"{a}_{b}_{i}"
                al = prog.NewContinuousVariables(1, f"alpha_{tag}")
                la = prog.NewContinuousVariables(1, f"lambda_{tag}")
                mu = prog.NewContinuousVariables(nf, f"mu_{tag}")
                nu = prog.NewContinuousVariables(2, f"nu_{tag}")
                p = prog.NewContinuousVariables(pdim, f"p_{tag}")
                w = prog.NewContinuousVariables(pdim, f"w_{tag}")
                prog.AddBoundingBoxConstraint(0.0, 1.0, al)
                prog.AddBoundingBoxConstraint(lvl, np.inf, la)        # outer: lambda >= 1 + m
                prog.AddBoundingBoxConstraint(np.zeros(nf), 1.0 / P.h, mu)
                prog.AddBoundingBoxConstraint(0.0, np.inf, nu)
                prog.AddLinearEqualityConstraint(P.h[None, :], [1.0], mu)
                prog.AddLinearEqualityConstraint(w - P.H.T @ mu, np.zeros(pdim))
                ea = xi_prev[i] if a < 0 else XI[a, i]
                eb = XI[b, i]
                for k in range(pdim):          # p = b + alpha (a - b): bilinear in (alpha, xi)
                    prog.AddConstraint(p[k] - eb[k] - al[0] * (ea[k] - eb[k]) == 0)
                prog.AddConstraint(w.dot(ea - eb) - nu[0] + nu[1] == 0)
                g = la[0] * P.h - P.H @ p
                prog.AddLinearConstraint(np.column_stack([P.h, -P.H]), np.zeros(nf),
                                         np.full(nf, np.inf), np.concatenate([la, p]))
                mp.add_complementarity(mu, g, f"mu_g_{tag}")
                mp.add_complementarity(nu, np.array([al[0], 1.0 - al[0]]), f"nu_alpha_{tag}")
                wa = xi_prev[i] if a < 0 else xi_w[a, i]
                wb = xi_w[b, i]
                lp = segment_lp(P, wa, wb)
                nu0 = max(float(lp.mu @ P.H @ (wa - wb)) + lp.nu, 0.0)
                init_pairs += [(al, [lp.alpha]), (la, [max(lp.lambda_, lvl)]), (mu, lp.mu),
                               (nu, [nu0, lp.nu]), (p, wb + lp.alpha * (wa - wb)),
                               (w, P.H.T @ lp.mu)]
        init = np.zeros(prog.num_vars())
        for var, val in init_pairs:
            prog.SetDecisionVariableValueInVector(var, np.asarray(val, dtype=float), init)
        return mp, U, init

    def _segments_clear(self, x0: NDArray, Us: NDArray, xi_prev: NDArray | None,
                        segs: list[tuple[int, int]]) -> float:
        """Smallest LP (25) ``lambda*`` of a plan's segments on the governor's polygons."""
        xi_s = self._xi(x0, Us)
        lam = np.inf
        for a, b in segs:
            for i, P in enumerate(self.obstacles):
                ea = xi_prev[i] if a < 0 else xi_s[a, i]
                lam = min(lam, segment_lp(P, ea, xi_s[b, i]).lambda_)
        return float(lam)

    def solve_mpcc(self, x0: ArrayLike, r_x: ArrayLike, r_u: ArrayLike,
                   U_warm: ArrayLike | None = None, xi_prev: ArrayLike | None = None,
                   u_prev: ArrayLike | None = None, solver: str = "scholtes") -> Plan:
        """Governor (22) with the segment exclusion (23) via the KKT conditions (27) of (25).

        The paper's route: one MPCC (:meth:`_kkt_program`) over the same segments and the same
        ``n_directions``-gons as :meth:`solve_dual`, solved through :mod:`ftcbook.mpcc.mpcc` by

        * ``solver='scholtes'``: Scholtes' relaxation ``mu_j g_j <= sigma`` with
          sigma-continuation (``config.mpcc_sigma0 .. mpcc_sigma_min``) under IPOPT;
        * ``solver='snopt'``: one SNOPT solve with Drake's exact
          ``LinearComplementarityConstraint``.

        Warm start: the facet-fixed segment QP of :meth:`solve_dual` started from ``U_warm``
        (the shifted previous plan; default ``r_u``), with ``(alpha, lambda, mu, nu)`` the LP (25)
        solutions and multipliers at it; if that MPCC solve fails, a second attempt starts from
        ``U_warm`` itself. An MPCC answer is used only if :mod:`ftcbook.mpcc.mpcc` accepts it
        (solver success, smooth constraints and complementarity within ``config.mpcc_tol``)
        *and* the exact LP (25) of every segment on the governor's polygons gives
        ``lambda* >= 1 + margin - mpcc_tol`` and ``lambda* > 1``. Otherwise the documented
        fallback of :meth:`solve_dual`: the segment-QP plan (status ``'segment_qp'``) or
        ``'infeasible'`` (then :func:`run_governor` applies the shifted plan).

        Raises
        ------
        ValueError
            On bad shapes or an unknown ``solver``.
        """
        if solver not in ("scholtes", "snopt"):
            raise ValueError(f"solver must be 'scholtes' or 'snopt'; got {solver!r}")
        x0, r_x, r_u, xi_prev, u_prev = self._check(x0, r_x, r_u, xi_prev, u_prev)
        c = self.config
        lvl = 1.0 + c.margin
        t0 = time.perf_counter()
        Uw = r_u if U_warm is None else np.asarray(U_warm, dtype=float).reshape(r_u.shape)
        segs = self._segments(xi_prev is not None)
        qp, _ = self._facet_qp(x0, r_x, r_u, xi_prev, u_prev, Uw, segs)
        starts = [qp.U] if qp.U is not None else []
        if not starts or not np.allclose(qp.U, Uw, atol=1e-9):
            starts.append(Uw)
        name = "ipopt-scholtes" if solver == "scholtes" else "snopt-lcc"
        failures = []
        for start in starts:
            try:
                mp, U, init = self._kkt_program(x0, r_x, r_u, xi_prev, u_prev, start, segs)
                res = self._run_mpcc(mp, init, solver)
            except (MPCCSolveError, LPFailure) as err:
                failures.append(str(err))
                continue
            Us = np.asarray(res.value(U), dtype=float).reshape(c.Np, self.model.m)
            try:
                lam = self._segments_clear(x0, Us, xi_prev, segs)
            except LPFailure as err:
                failures.append(f"check: {err}")
                continue
            if not (lam >= lvl - c.mpcc_tol and lam > 1.0):
                failures.append(f"{name}: accepted point fails the LP (25) check, lambda* = "
                                f"{lam:.6g} < 1 + margin - tol")
                continue
            dt = time.perf_counter() - t0
            detail = (f"{res.statuses[-1]}; {res.iterations} NLP solve(s), sigma {res.sigma:.3g}, "
                      f"residual {res.complementarity_residual:.2g}, lambda* {lam:.6g}")
            return Plan("optimal", Us, self.model.simulate(x0, Us), self.cost(x0, Us, r_x, r_u),
                        dt, name, detail, res.iterations)
        dt = time.perf_counter() - t0
        why = " | ".join(failures)
        if qp.success:
            return Plan("segment_qp", qp.U, qp.X, qp.cost, dt, "clarabel",
                        f"{name} failed ({why}); segment QP used")
        return Plan("infeasible", None, None, float("nan"), dt, name,
                    f"{name}: {why}; segment QP: {qp.detail}")

    def _run_mpcc(self, mp: MPCC, init: NDArray, solver: str) -> MPCCResult:
        """One MPCC solve (:func:`ftcbook.mpcc.mpcc.solve_scholtes` or ``solve_snopt_lcc``)."""
        c = self.config
        if solver == "scholtes":
            opts = SolverOptions()
            sid = IpoptSolver().solver_id()
            opts.SetOption(sid, "print_level", 0)
            opts.SetOption(sid, "tol", 1e-8)
            opts.SetOption(sid, "max_iter", 300)
            return solve_scholtes(mp, init, sigma0=c.mpcc_sigma0, shrink=c.mpcc_shrink,
                                  sigma_min=c.mpcc_sigma_min, solver="ipopt",
                                  complementarity_tol=c.mpcc_tol, feasibility_tol=c.mpcc_tol,
                                  solver_options=opts)
        return solve_snopt_lcc(mp, init, complementarity_tol=c.mpcc_tol,
                               feasibility_tol=c.mpcc_tol)

    def solve(self, method: str, *args, **kwargs) -> Plan:
        """Dispatch to :meth:`solve_pointwise`, :meth:`solve_dual` or :meth:`solve_mpcc`
        (``'mpcc_scholtes'``, ``'mpcc_snopt'``)."""
        if method == "pointwise":
            return self.solve_pointwise(*args, **kwargs)
        if method == "dual":
            return self.solve_dual(*args, **kwargs)
        if method == "mpcc_scholtes":
            return self.solve_mpcc(*args, solver="scholtes", **kwargs)
        if method == "mpcc_snopt":
            return self.solve_mpcc(*args, solver="snopt", **kwargs)
        raise ValueError(f"method must be one of {METHODS}; got {method!r}")


# ----------------------------------------------------------------------------- reference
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
    if radius <= 0 or steps_per_turn <= 0 or T < 1:
        raise ValueError("radius, steps_per_turn and T must be positive")
    Bs = model.B_slow
    if Bs.shape[0] != Bs.shape[1] or abs(np.linalg.det(Bs)) < 1e-12:
        raise ValueError("the circle feed-forward needs a square invertible B_slow")
    k = np.arange(T + 1)
    ang = phase + 2 * np.pi * k / steps_per_turn
    R = radius * np.column_stack([np.cos(ang), np.sin(ang)])
    Ur = np.linalg.solve(Bs, (R[1:] - R[:-1] @ model.A_slow.T).T).T
    return R, Ur


# ----------------------------------------------------------------------------- certificate
@dataclass(frozen=True)
class StepCertificate:
    """Solver-independent check of one governed step ``k`` (segment ``[xi_{k-1}, xi_k]``).

    Attributes (per sensor where a tuple)
    ----------
    fast_margin : tuple of float
        min over the step's fast outputs (19) of the exact obstacle margin (> 0: outside).
    dense_margin : tuple of float
        min over ``N_DENSE`` points of the segment of the exact margin (NaN at step 0).
    lp_lambda : tuple of float
        ``lambda*`` of the LP (25) against the exact H-representation (NaN at step 0).
    endpoint_margin : tuple of float
        Exact margin of ``xi_k``.
    deviation : tuple of float
        Largest distance of the step's fast outputs from the segment (Remark 6).
    remark6_lambda : tuple of float
        LP (25) ``lambda*`` against the exact obstacle inflated by ``deviation``.
    certified : bool
        (a), (b) and (c) all hold for every sensor.
    corner_cut : bool
        The slow samples are outside but (a) or (c) fails.
    """

    step: int
    fast_margin: tuple[float, ...]
    dense_margin: tuple[float, ...]
    lp_lambda: tuple[float, ...]
    endpoint_margin: tuple[float, ...]
    deviation: tuple[float, ...]
    remark6_lambda: tuple[float, ...]
    certified: bool
    corner_cut: bool


def certify_run(design: FDIDesign, model: SlowModel, x0: ArrayLike, U: ArrayLike,
                n_dense: int = N_DENSE) -> list[StepCertificate]:
    """Certify every step of a governed slow sequence against the exact obstacles (module doc).

    Parameters
    ----------
    design : FDIDesign
    model : SlowModel
    x0 : array_like, shape (n,)
        Initial slow state.
    U : array_like, shape (T, m)
        Applied slow inputs ``u_0..u_{T-1}``.
    n_dense : int
        Points per segment in check (b).

    Returns
    -------
    list of StepCertificate
        One per slow step ``k = 0..T-1``; step 0 has no previous point (only (a) at ``xi_0``).
    """
    if n_dense < 2:
        raise ValueError(f"n_dense must be >= 2; got {n_dense}")
    U = np.asarray(U, dtype=float).reshape(-1, model.m)
    T, N, tau = U.shape[0], model.N, design.tau
    X = model.simulate(x0, U)
    xbar, ubar = model.fast_reference(x0, U)
    Y = reference_outputs(design, xbar, ubar)  # (TN+1, S, p tau)
    XI = mapped_points(design, model, X[:-1], U)
    exact = [require_origin_inside(t.H, t.h, f"exact obstacle {i}")
             for i, t in enumerate(design.obstacle_test)]
    S = design.n_sensors
    alpha = np.linspace(0.0, 1.0, n_dense)
    out = []
    for k in range(T):
        t_hi = k * N + tau
        t_lo = max(tau, (k - 1) * N + tau + 1)
        fm, dm, lam, em, dev, lam6 = [], [], [], [], [], []
        for i in range(S):
            test = design.obstacle_test[i]
            pts = Y[t_lo:t_hi + 1, i]
            fm.append(float(test.margin(pts).min()))
            em.append(float(test.margin(XI[k, i]).min()))
            if k == 0:
                dm.append(float("nan"))
                lam.append(float("nan"))
                dev.append(0.0)
                lam6.append(float("nan"))
                continue
            a, b = XI[k - 1, i], XI[k, i]
            seg = alpha[:, None] * a + (1 - alpha[:, None]) * b
            dm.append(float(test.margin(seg).min()))
            lam.append(segment_lp(exact[i], a, b).lambda_)
            d = float(point_segment_distance(pts, a, b).max())
            dev.append(d)
            lam6.append(segment_lp(exact[i].inflated(d), a, b).lambda_)
        fast_ok = all(v > 0 for v in fm)
        if k == 0:
            certified = fast_ok
            cut = False
        else:
            certified = fast_ok and all(v > 0 for v in dm) and all(v > 1 for v in lam)
            ends_ok = all(v > 0 for v in em) and all(
                float(design.obstacle_test[i].margin(XI[k - 1, i]).min()) > 0 for i in range(S))
            cut = ends_ok and (not fast_ok or not all(v > 1 for v in lam))
        out.append(StepCertificate(k, tuple(fm), tuple(dm), tuple(lam), tuple(em), tuple(dev),
                                   tuple(lam6), bool(certified), bool(cut)))
    return out


# ----------------------------------------------------------------------------- run
@dataclass(frozen=True)
class StepRecord:
    """One governed slow step of :func:`run_governor` (see :data:`STATUSES`)."""

    step: int
    reference: NDArray[np.float64]
    x: NDArray[np.float64]
    u: NDArray[np.float64] | None
    cost: float
    solve_time: float
    status: str
    solver: str
    detail: str
    certificate: StepCertificate | None = None
    x_fast: NDArray[np.float64] | None = None
    u_fast: NDArray[np.float64] | None = None

    @property
    def certified(self) -> bool:
        """Whether the solver-independent certificate holds for this step."""
        return self.certificate is not None and self.certificate.certified


@dataclass(frozen=True)
class GovernorRun:
    """Result of :func:`run_governor`.

    ``X`` (T + 1, n) and ``U`` (T, m) are the governed slow sequence over the ``T`` steps that
    produced a reference; ``xbar``, ``ubar`` the fast-rate reference (19) for the FDI loop;
    ``stopped`` is True when a step was infeasible without fallback (the run ends there).
    """

    method: str
    records: list[StepRecord]
    X: NDArray[np.float64]
    U: NDArray[np.float64]
    xbar: NDArray[np.float64]
    ubar: NDArray[np.float64]
    reference: NDArray[np.float64]
    stopped: bool
    config: GovernorConfig
    inflation: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))


def run_governor(method: str, n_steps: int, design: FDIDesign | None = None,
                 config: GovernorConfig | None = None, steps_per_turn: int = 200,
                 radius: float = ex.REFERENCE_RADIUS, x0: ArrayLike | None = None,
                 progress: bool = False, certify: bool = True) -> GovernorRun:
    """Run the governor (22) in receding horizon along the ideal circle.

    Parameters
    ----------
    method : {'pointwise', 'dual', 'mpcc_scholtes', 'mpcc_snopt'}
    n_steps : int
        Slow steps.
    design : FDIDesign, optional
        Default :func:`ftcbook.fdi.set_membership_fdi.paper_design`.
    config : GovernorConfig, optional
    steps_per_turn : int
        Slow steps per turn of the ideal circle (:func:`circle_slow_reference`).
    radius : float
    x0 : array_like, optional
        Initial slow state (default: the first circle point).
    progress : bool
        Show a tqdm bar.
    certify : bool
        Attach :func:`certify_run` certificates to the records.

    Returns
    -------
    GovernorRun
        Per-step records; a failed solve applies the shifted previous plan
        (``'fallback_shifted'``); with no planned input left the run stops (``'infeasible'``).
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}; got {method!r}")
    if not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ValueError(f"n_steps must be an integer >= 1; got {n_steps!r}")
    design = design or paper_design()
    gov = Governor(design, config)
    c, model = gov.config, gov.model
    R, Ur = circle_slow_reference(model, radius, steps_per_turn, n_steps + c.Np)
    x = R[0].copy() if x0 is None else np.asarray(x0, dtype=float)
    if x.shape != (model.n,):
        raise ValueError(f"x0 must have shape ({model.n},); got {x.shape}")
    Xs, Us, records = [x], [], []
    last_plan: NDArray | None = None
    age = 0
    xi_prev = None
    u_prev = None
    stopped = False
    it = range(int(n_steps))
    if progress:
        from tqdm import tqdm
        it = tqdm(it, desc=f"governor {method}")
    for k in it:
        r_x, r_u = R[k + 1:k + 1 + c.Np], Ur[k:k + c.Np]
        if last_plan is not None and age + 1 < c.Np:
            warm = np.vstack([last_plan[age + 1:], np.repeat(last_plan[-1:], age + 1, axis=0)])
        else:
            warm = r_u
        plan = gov.solve(method, x, r_x, r_u, U_warm=warm, xi_prev=xi_prev, u_prev=u_prev)
        if plan.success:
            u, status, last_plan, age = plan.U[0], plan.status, plan.U, 0
            cost = plan.cost
        elif last_plan is not None and age + 1 < c.Np:
            u, status = fallback_step(last_plan, age), "fallback_shifted"
            age += 1
            rest = last_plan[age:]
            pad = np.repeat(r_u[-1:], c.Np - rest.shape[0], axis=0)
            cost = gov.cost(x, np.vstack([rest, pad]), r_x, r_u)
        else:
            records.append(StepRecord(k, R[k], x, None, float("nan"), plan.solve_time,
                                      "infeasible", plan.solver, plan.detail))
            stopped = True
            break
        xf = model.fast_samples(x, u)
        records.append(StepRecord(k, R[k], x, u, cost, plan.solve_time, status, plan.solver,
                                  plan.detail, None, xf[:-1], np.tile(u, (model.N, 1))))
        xi_prev = mapped_points(design, model, x, u)
        u_prev = u
        x = model.step(x, u)
        Xs.append(x)
        Us.append(u)
    U_arr = np.array(Us).reshape(-1, model.m)
    X_arr = np.array(Xs)
    xbar, ubar = model.fast_reference(X_arr[0], U_arr)
    if certify and U_arr.shape[0]:
        certs = certify_run(design, model, X_arr[0], U_arr)
        records = [StepRecord(**{**r.__dict__, "certificate": certs[r.step]})
                   if r.step < len(certs) else r for r in records]
    return GovernorRun(method, records, X_arr, U_arr, xbar, ubar, R[:n_steps + 1], stopped, c,
                       gov.inflation)


def fallback_step(last_plan: ArrayLike, age: int) -> NDArray[np.float64]:
    """The documented fallback: the input ``age + 1`` of the last solved plan (Np, m).

    Raises
    ------
    ValueError
        If the plan has no input left (``age + 1 >= Np``): the caller must stop.
    """
    P = np.asarray(last_plan, dtype=float)
    if P.ndim != 2 or age + 1 >= P.shape[0] or age < 0:
        raise ValueError(f"no planned input left: plan of {P.shape[0] if P.ndim == 2 else 0} "
                         f"inputs already used {age + 1} time(s)")
    return P[age + 1]
