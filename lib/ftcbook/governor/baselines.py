"""Baselines for one step of the reference governor (22) with segment exclusion (23)-(26).

Stoican, Petzke, Prodan & Streif (IFAC SAFEPROCESS 2018), Sec. 3. The governor of
:mod:`ftcbook.governor.governor` solves the non-convex step locally (sequential facet QPs, and IPOPT on the
dual of the LP (25)). This module gives two references for it, on the *same* data (slow model
(18), mapped points (20)-(21) ``xi = Theta_slow x + Phi_slow u``, circumscribed 32-facet obstacles
``{zeta : H zeta <= h}`` with ``h > 0``, gauge level ``1 + margin``, the constrained segments and
the cost (22a) of :class:`ftcbook.governor.governor.Governor`):

**Exact exclusion, polar form.** For a segment ``[a, b]`` and an obstacle ``P = {H zeta <= h}``
the LP (25) (``min lambda : H (alpha a + (1 - alpha) b) <= lambda h, 0 <= alpha <= 1``) has the dual
``max mu' H b - nu : h' mu = 1, mu' H (a - b) + nu >= 0, mu, nu >= 0`` (docstring of
:mod:`ftcbook.governor.governor`). The best ``nu`` is ``max(0, mu' H (b - a))``, so the dual value is
``min(w' a, w' b)`` with ``w = H' mu``, and ``w`` ranges over ``conv{H_j / h_j}`` -- the polar of
``P``. Hence, by LP duality (26),

    lambda* >= 1 + margin  <=>  exists w in conv{H_j / h_j} :  w' a, w' b >= 1 + margin,

a separating line ``w' zeta = 1`` with both end points beyond it (level ``1 + margin``). This is
exact, and bilinear only in ``(w, xi)``: two products per coordinate, instead of one per facet.

**MILP (shared face).** Restricting ``w`` to the vertices ``H_j / h_j`` gives: some facet ``j``
with ``H_j xi_a >= (1 + margin) h_j`` *and* ``H_j xi_b >= (1 + margin) h_j``. Binaries ``b_j``
(``sum_j b_j >= 1``) switch these rows on by big-M,

    H_j xi_e >= (1 + margin) h_j - M_{e,j} (1 - b_j),     e in {a, b},

with ``M_{e,j} = max(0, (1 + margin) h_j - min H_j xi_e)`` and the minimum taken over the bounds
(22b): ``min H_j xi_e = -x_bound |H_j Theta|_1 - u_bound |H_j Phi|_1`` for a planned state, and
``H_j Theta x_0 - u_bound |H_j Phi|_1`` for ``xi_0`` (``x_0`` is data). These ``M`` are valid
(the row is slack for every admissible point when ``b_j = 0``) and the tightest that the box
allows facet by facet. For the fixed previous point ``xi_{-1}`` the facets it is not beyond are
fixed to ``b_j = 0``. The feasible set is a subset of the exact one: a segment that misses the
polygon by passing around a corner (separated only by a non-facet direction) is excluded, so the
MILP is *conservative*: its optimum of the true cost is ``>=`` the exact optimum.

HiGHS has no MIQP, so the cost (22a) is replaced by its *outer* piecewise-linear approximation:
each squared scalar term ``e^2`` (``e = x_{l,k} - r_{l,k}`` or ``u_{l,k} - u^r_{l,k}``, weight
``Q`` or ``R``) by an epigraph variable above the tangents at ``0`` and
``+-e_min g^k`` (``k = 0, 1, ...``) up to the largest admissible ``|e|`` (:class:`PWLCost`).
Between tangency points ``p < q`` of equal sign the envelope ``f`` satisfies
``0 <= e^2 - f(e) <= ((q - p) / (q + p))^2 e^2 = ((g - 1) / (g + 1))^2 e^2`` (the worst point is
the tangents' intersection), and ``e^2 - f(e) <= e_min^2 / 4`` on ``|e| <= e_min``. So the MILP
objective is a lower bound on the true cost of its own solution, within the relative factor
``rho = ((g - 1)/(g + 1))^2`` (1.2 % for ``g = 1.25``) plus ``n_terms e_min^2 / 4`` absolutely;
:class:`BaselineSolution` reports both numbers. Solved by HiGHS through
:func:`scipy.optimize.milp`.

**SCIP (exact, global).** The polar form above with ``w = H' mu``, ``mu >= 0``, ``h' mu = 1``
(linear), the bilinear rows ``w' xi_a >= 1 + margin``, ``w' xi_b >= 1 + margin`` (``xi`` auxiliary
variables, bounded from (22b); linear for the fixed ``xi_{-1}``), the exact quadratic cost as an
epigraph, bounds and dynamics. SCIP's spatial branch and bound solves it to global optimality
(up to ``gap``) or reports its primal and dual bounds at the time limit.

**Receding horizon** (:func:`run_baseline`): the conventions of
:func:`ftcbook.governor.governor.run_governor` -- the circle of
:func:`ftcbook.governor.governor.circle_slow_reference` with ``n_steps + Np`` points, start at the first
point, targets ``r_{k+1..k+Np}`` and
``u^r_{k..k+Np-1}``, the previous applied mapped point as ``xi_{-1}``, the per-step cost is the
true cost (22a) of the solved plan (:meth:`ftcbook.governor.governor.Governor.cost`), the shifted previous
plan on a failed solve (``'fallback_shifted'``), stop when none is left (``'infeasible'``), and
:func:`ftcbook.governor.governor.certify_run` against the exact obstacles at the end.

**MILP-seeded dual** (``'milp_dual'``, :func:`solve_milp_dual`): the MILP's plan as the start of
the governor's local dual NLP. The MILP picks the side of every obstacle globally (for its
conservative facet choice); the NLP then drops the facet restriction and the PWL cost error. The
NLP's plan is kept only when IPOPT succeeds and it costs no more than the MILP's; where the MILP
has no plan (its shared facet is more restrictive than the exact exclusion) the NLP runs alone.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import Bounds, LinearConstraint, milp

from ftcbook.fdi import example as ex
from ftcbook.fdi.set_membership_fdi import FDIDesign, paper_design
from ftcbook.governor.governor import (
    Governor,
    GovernorConfig,
    Polytope,
    StepCertificate,
    certify_run,
    circle_slow_reference,
    fallback_step,
    mapped_points,
    require_origin_inside,
)

BASELINES = ("milp", "scip", "milp_dual")
"""Solvers of :func:`solve_step` / :func:`run_baseline`."""
SOLUTION_STATUSES = ("optimal", "time_limit", "no_solution", "infeasible")
"""Statuses of :class:`BaselineSolution`: proven optimal (up to the relative gap); stopped at the
time limit with an incumbent (``gap`` says how far from proven); stopped with no incumbent;
proven infeasible. Any other solver outcome raises :class:`SolverFailure`."""
RUN_STATUSES = ("optimal", "time_limit", "fallback_shifted", "infeasible")
"""Step statuses of :func:`run_baseline` (module docstring)."""
PREV_TOL = 1e-9
"""Tolerance on the fixed previous point being beyond a facet (as in the governor, 1e-12 relative
is too tight for data that went through a solver)."""


class SolverFailure(RuntimeError):
    """A solver returned an outcome that is neither a solution, a time limit nor infeasibility."""


# ----------------------------------------------------------------------------- problem data
@dataclass(frozen=True)
class StepProblem:
    """Data of one governor step (22) with segment exclusion (23).

    Attributes
    ----------
    A_slow, B_slow : ndarray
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
        Optional rate bound ``|u_{l+1} - u_l|_inf <= du_bound`` (as in :class:`GovernorConfig`).
    """

    A_slow: NDArray[np.float64]
    B_slow: NDArray[np.float64]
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

    def __post_init__(self) -> None:
        n, m = self.B_slow.shape
        if self.A_slow.shape != (n, n):
            raise ValueError(f"A_slow must be ({n}, {n}); got {self.A_slow.shape}")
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
        data = [self.x0, self.r_x, self.r_u] + ([self.xi_prev] if self.xi_prev is not None else [])
        if not all(np.all(np.isfinite(a)) for a in data):
            raise ValueError("x0, r_x, r_u and xi_prev must be finite")
        if self.u_bound <= 0 or self.x_bound <= 0 or self.Q <= 0 or self.R < 0 or self.margin < 0:
            raise ValueError("need u_bound, x_bound, Q > 0 and R, margin >= 0")
        if self.du_bound is not None and self.du_bound <= 0:
            raise ValueError(f"du_bound must be positive; got {self.du_bound}")

    @property
    def Np(self) -> int:
        """Prediction horizon."""
        return self.r_x.shape[0]

    @property
    def n(self) -> int:
        """State dimension."""
        return self.B_slow.shape[0]

    @property
    def m(self) -> int:
        """Input dimension."""
        return self.B_slow.shape[1]

    @property
    def S(self) -> int:
        """Number of obstacles."""
        return len(self.obstacles)

    @property
    def level(self) -> float:
        """Gauge level ``1 + margin`` a segment must reach (26)."""
        return 1.0 + self.margin

    def segments(self) -> list[tuple[int, int]]:
        """Constrained segments as index pairs (``-1`` = ``xi_prev``), as in the governor:
        ``[xi_{-1}, xi_0]`` (with ``xi_prev``) and ``[xi_l, xi_{l+1}]``, ``l = 0..Np-2``; for
        ``Np = 1`` without ``xi_prev`` the point ``xi_0`` itself (``(0, 0)``)."""
        segs = [(-1, 0)] if self.xi_prev is not None else []
        segs += [(ell, ell + 1) for ell in range(self.Np - 1)]
        return segs or [(0, 0)]

    def states(self, U: ArrayLike) -> NDArray[np.float64]:
        """``x_0..x_Np`` of (18) under the inputs ``U`` (Np, m); shape (Np + 1, n)."""
        U = np.asarray(U, dtype=float).reshape(self.Np, self.m)
        X = [self.x0]
        for u in U:
            X.append(self.A_slow @ X[-1] + self.B_slow @ u)
        return np.array(X)

    def mapped(self, U: ArrayLike) -> NDArray[np.float64]:
        """Mapped points ``xi_l^i = Theta^i x_l + Phi^i u_l`` (20), shape (Np, S, d)."""
        U = np.asarray(U, dtype=float).reshape(self.Np, self.m)
        X = self.states(U)[:-1]
        return np.stack([X @ T.T + U @ P.T for T, P in zip(self.theta, self.phi, strict=True)],
                        axis=1)

    def cost(self, U: ArrayLike) -> float:
        """The true cost (22a): ``sum_l Q |x_l - r_l|^2 + R |u_{l-1} - u^r_{l-1}|^2``."""
        U = np.asarray(U, dtype=float).reshape(self.Np, self.m)
        X = self.states(U)[1:]
        return float(self.Q * np.sum((X - self.r_x) ** 2) + self.R * np.sum((U - self.r_u) ** 2))

    def segment_gauges(self, U: ArrayLike) -> NDArray[np.float64]:
        """``lambda*`` of the LP (25) of every constrained segment and obstacle, in closed form.

        ``lambda*`` is the minimum over ``alpha in [0, 1]`` of the convex piecewise-linear
        ``max_j H_j (b + alpha (a - b)) / h_j``; it is attained at an end point or where two
        pieces cross, all of which are enumerated. Shape (n_segments, S).
        """
        xi = self.mapped(U)
        out = np.empty((len(self.segments()), self.S))
        for s, (a, b) in enumerate(self.segments()):
            for i, P in enumerate(self.obstacles):
                pa = self.xi_prev[i] if a < 0 else xi[a, i]
                out[s, i] = min_gauge_on_segment(P, pa, xi[b, i])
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


def min_gauge_on_segment(P: Polytope, a: ArrayLike, b: ArrayLike) -> float:
    """``lambda* = min_{alpha in [0,1]} max_j H_j (b + alpha (a - b)) / h_j`` (LP (25)), exactly.

    The objective is convex and piecewise linear in ``alpha``: its minimum is at ``alpha in
    {0, 1}`` or at a crossing of two pieces; all are evaluated (``O(N_f^2)``, no solver).
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    G = P.H / P.h[:, None]
    c0, c1 = G @ b, G @ (a - b)  # piece j: c0_j + alpha c1_j
    dc = c1[:, None] - c1[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        al = (c0[None, :] - c0[:, None]) / dc
    cand = np.concatenate([[0.0, 1.0], al[np.isfinite(al) & (al > 0) & (al < 1)]])
    return float(np.min(np.max(c0[None, :] + cand[:, None] * c1[None, :], axis=1)))


def step_problem(governor: Governor, x0: ArrayLike, r_x: ArrayLike, r_u: ArrayLike,
                 xi_prev: ArrayLike | None = None, u_prev: ArrayLike | None = None,
                 obstacles: Sequence[Polytope] | None = None) -> StepProblem:
    """The :class:`StepProblem` of one step of ``governor`` (its model, maps, polygons, bounds,
    weights, margin and rate bound). ``obstacles`` overrides the governor's polygons."""
    c = governor.config
    return StepProblem(
        A_slow=governor.model.A_slow, B_slow=governor.model.B_slow,
        theta=tuple(governor.theta), phi=tuple(governor.phi),
        obstacles=tuple(governor.obstacles if obstacles is None else obstacles),
        x0=np.asarray(x0, dtype=float), r_x=np.asarray(r_x, dtype=float),
        r_u=np.asarray(r_u, dtype=float),
        xi_prev=None if xi_prev is None else np.asarray(xi_prev, dtype=float),
        u_prev=None if u_prev is None else np.asarray(u_prev, dtype=float),
        u_bound=c.u_bound, x_bound=c.x_bound, Q=c.Q, R=c.R, margin=c.margin,
        du_bound=c.du_bound)


# ----------------------------------------------------------------------------- solutions
@dataclass(frozen=True)
class BaselineSolution:
    """Result of :func:`solve_milp` or :func:`solve_scip` (statuses: :data:`SOLUTION_STATUSES`).

    Attributes
    ----------
    status : str
    U, X : ndarray or None
        Plan (Np, m) and states ``x_0..x_Np`` (recomputed from ``U`` by (18)); None without one.
    cost : float
        True cost (22a) of ``U`` (NaN without a plan).
    objective : float
        The solver's objective at its solution (MILP: the piecewise-linear cost, a lower bound on
        ``cost``; SCIP: the quadratic epigraph variable).
    primal_bound, dual_bound, gap : float
        Solver bounds on its own objective and relative gap (``inf``/NaN when not available).
    solve_time : float
        Wall-clock seconds (model build included).
    solver, detail : str
    min_lambda : float
        Smallest ``lambda*`` (25) over the constrained segments and obstacles at ``U`` (must be
        ``>= 1 + margin`` up to solver tolerances).
    bounds_violation : float
        :meth:`StepProblem.bounds_violation` of ``U``.
    size : dict
        Model size (variables, binaries or bilinear products, rows).
    """

    status: str
    U: NDArray[np.float64] | None
    X: NDArray[np.float64] | None
    cost: float
    objective: float
    primal_bound: float
    dual_bound: float
    gap: float
    solve_time: float
    solver: str
    detail: str
    min_lambda: float = float("nan")
    bounds_violation: float = float("nan")
    size: dict | None = None

    @property
    def success(self) -> bool:
        """Whether a plan was produced (``'optimal'`` or ``'time_limit'``)."""
        return self.U is not None


def _finish(problem: StepProblem, status: str, U: NDArray | None, objective: float,
            primal: float, dual: float, gap: float, t0: float, solver: str, detail: str,
            size: dict) -> BaselineSolution:
    dt = time.perf_counter() - t0
    if U is None:
        return BaselineSolution(status, None, None, float("nan"), float("nan"), primal, dual, gap,
                                dt, solver, detail, size=size)
    U = np.asarray(U, dtype=float).reshape(problem.Np, problem.m)
    return BaselineSolution(status, U, problem.states(U), problem.cost(U), objective, primal,
                            dual, gap, dt, solver, detail,
                            float(problem.segment_gauges(U).min()), problem.bounds_violation(U),
                            size)


def _point_bounds(problem: StepProblem, ell: int, i: int) -> tuple[NDArray, NDArray]:
    """Interval bounds of ``xi_ell^i`` from (22b) (``x_0`` is data)."""
    T, P = problem.theta[i], problem.phi[i]
    ur = problem.u_bound * np.abs(P).sum(axis=1)
    if ell == 0:
        c = T @ problem.x0
        return c - ur, c + ur
    r = problem.x_bound * np.abs(T).sum(axis=1) + ur
    return -r, r


# ----------------------------------------------------------------------------- MILP
@dataclass(frozen=True)
class PWLCost:
    """Tangent points of the outer piecewise-linear approximation of ``e^2`` (module docstring).

    Attributes
    ----------
    e_min : float
        Smallest non-zero tangent point (absolute error ``<= e_min^2 / 4`` below it).
    ratio : float
        Geometric ratio ``g`` of the tangent points (relative error ``((g-1)/(g+1))^2``).
    """

    e_min: float = 1e-3
    ratio: float = 1.25

    def __post_init__(self) -> None:
        if not (self.e_min > 0 and self.ratio > 1):
            raise ValueError(f"need e_min > 0 and ratio > 1; got {self.e_min}, {self.ratio}")

    @property
    def relative_error(self) -> float:
        """``rho = ((g - 1)/(g + 1))^2``: ``e^2 - f(e) <= rho e^2`` for ``|e| >= e_min``."""
        return ((self.ratio - 1) / (self.ratio + 1)) ** 2

    def points(self, e_max: float) -> NDArray[np.float64]:
        """Tangent points ``0, +-e_min g^k`` (``< e_max``) and ``+-e_max``."""
        if e_max <= 0:
            raise ValueError(f"e_max must be positive; got {e_max}")
        k = int(np.floor(np.log(e_max / self.e_min) / np.log(self.ratio))) + 1 \
            if e_max > self.e_min else 0
        pos = self.e_min * self.ratio ** np.arange(k)
        pos = np.concatenate([pos[pos < e_max], [e_max]])
        return np.concatenate([-pos[::-1], [0.0], pos])

    def envelope(self, e: ArrayLike, e_max: float) -> NDArray[np.float64]:
        """The approximation ``f(e) = max_k (2 e_k e - e_k^2)`` (for checks)."""
        p = self.points(e_max)
        e = np.asarray(e, dtype=float)
        return np.max(2 * p * e[..., None] - p ** 2, axis=-1)


def solve_milp(problem: StepProblem, pwl: PWLCost | None = None, time_limit: float = 60.0,
               mip_rel_gap: float = 1e-6) -> BaselineSolution:
    """One governor step (22) as a MILP: shared-face big-M exclusion, PWL cost (module doc).

    Parameters
    ----------
    problem : StepProblem
    pwl : PWLCost, optional
        Tangent points of the cost approximation (default ``PWLCost()``).
    time_limit : float
        HiGHS time limit (s).
    mip_rel_gap : float
        HiGHS relative MIP gap on the PWL objective.

    Returns
    -------
    BaselineSolution
        ``objective`` is the PWL value, ``cost`` the true quadratic cost at the solution.

    Raises
    ------
    SolverFailure
        If HiGHS ends with an unbounded/other status, or reports optimality without a point.
    ValueError
        On bad options.
    """
    if time_limit <= 0 or not (0 <= mip_rel_gap < 1):
        raise ValueError(f"need time_limit > 0 and 0 <= mip_rel_gap < 1; got {time_limit}, "
                         f"{mip_rel_gap}")
    pwl = pwl or PWLCost()
    t0 = time.perf_counter()
    p = problem
    Np, n, m, lvl = p.Np, p.n, p.m, p.level
    # variable layout: U (Np m) | X = x_1..x_Np (Np n) | t (Np (n + m)) | binaries
    iU, iX, it = 0, Np * m, Np * (m + n)
    n_cont = it + Np * (n + m)
    segs = p.segments()
    nf = [ob.H.shape[0] for ob in p.obstacles]
    pair_off = []
    nb = 0
    for _ in segs:
        for i in range(p.S):
            pair_off.append(n_cont + nb)
            nb += nf[i]
    nv = n_cont + nb
    rows: list[NDArray] = []
    lo: list[float] = []
    hi: list[float] = []

    def add(row: NDArray, lb: float, ub: float) -> None:
        rows.append(row)
        lo.append(lb)
        hi.append(ub)

    def ux(ell: int) -> tuple[slice, slice | None]:
        return (slice(iU + ell * m, iU + (ell + 1) * m),
                None if ell == 0 else slice(iX + (ell - 1) * n, iX + ell * n))

    # dynamics (18): x_{l+1} - A x_l - B u_l = 0 (x_0 data)
    for ell in range(Np):
        for k in range(n):
            r = np.zeros(nv)
            r[iX + ell * n + k] = 1.0
            r[iU + ell * m:iU + (ell + 1) * m] = -p.B_slow[k]
            rhs = 0.0
            if ell == 0:
                rhs = float(p.A_slow[k] @ p.x0)
            else:
                r[iX + (ell - 1) * n:iX + ell * n] = -p.A_slow[k]
            add(r, rhs, rhs)
    # rate bound (optional)
    if p.du_bound is not None:
        for ell in range(Np):
            for k in range(m):
                r = np.zeros(nv)
                r[iU + ell * m + k] = 1.0
                if ell == 0:
                    if p.u_prev is None:
                        continue
                    add(r, p.u_prev[k] - p.du_bound, p.u_prev[k] + p.du_bound)
                else:
                    r[iU + (ell - 1) * m + k] = -1.0
                    add(r, -p.du_bound, p.du_bound)
    # PWL epigraph: t >= w (2 e_k (v - ref) - e_k^2)  <=>  t - 2 w e_k v >= -w e_k^2 - 2 w e_k ref
    n_tangents = 0
    q = it
    for ell in range(Np):
        for _kind, w, idx, refs, bound in (("x", p.Q, iX + ell * n, p.r_x[ell], p.x_bound),
                                          ("u", p.R, iU + ell * m, p.r_u[ell], p.u_bound)):
            for k, ref in enumerate(refs):
                e_max = bound + abs(float(ref))
                pts = pwl.points(e_max) if w > 0 else np.array([0.0])
                for ek in pts:
                    r = np.zeros(nv)
                    r[q] = 1.0
                    r[idx + k] = -2 * w * ek
                    add(r, -w * ek ** 2 - 2 * w * ek * float(ref), np.inf)
                    n_tangents += 1
                q += 1
    # segment exclusion, shared face with big-M
    ub = np.full(nv, np.inf)
    lb = np.full(nv, -np.inf)
    ub[iU:iU + Np * m], lb[iU:iU + Np * m] = p.u_bound, -p.u_bound
    ub[iX:iX + Np * n], lb[iX:iX + Np * n] = p.x_bound, -p.x_bound
    lb[it:n_cont] = 0.0
    lb[n_cont:], ub[n_cont:] = 0.0, 1.0
    q = 0
    no_facet = []
    for a, b in segs:
        for i, ob in enumerate(p.obstacles):
            off = pair_off[q]
            q += 1
            T, P = p.theta[i], p.phi[i]
            HT, HP = ob.H @ T, ob.H @ P
            for e in sorted({a, b}):
                if e < 0:
                    beyond = ob.H @ p.xi_prev[i] >= lvl * ob.h - PREV_TOL
                    ub[off:off + nf[i]][~beyond] = 0.0
                    continue
                # min of H_j xi over the box of xi's inputs (x_e, u_e)
                su, sx = ux(e)
                min_h = -p.u_bound * np.abs(HP).sum(axis=1)
                min_h = min_h + (HT @ p.x0 if sx is None else -p.x_bound * np.abs(HT).sum(axis=1))
                M = np.maximum(lvl * ob.h - min_h, 0.0)
                for j in range(nf[i]):
                    r = np.zeros(nv)
                    r[su] = HP[j]
                    const = 0.0
                    if sx is None:
                        const = float(HT[j] @ p.x0)
                    else:
                        r[sx] = HT[j]
                    r[off + j] = -M[j]
                    add(r, lvl * ob.h[j] - M[j] - const, np.inf)
            r = np.zeros(nv)
            r[off:off + nf[i]] = 1.0
            add(r, 1.0, np.inf)
            if not np.any(ub[off:off + nf[i]] > 0):
                no_facet.append(i)
    size = {"variables": nv, "binaries": nb, "rows": len(rows), "tangents": n_tangents}
    if no_facet:
        return _finish(p, "infeasible", None, np.nan, np.inf, np.nan, np.nan, t0, "highs",
                       f"xi_prev is beyond no facet of obstacle(s) {no_facet} at level {lvl}",
                       size)
    c = np.zeros(nv)
    c[it:n_cont] = 1.0
    integrality = np.zeros(nv)
    integrality[n_cont:] = 1
    res = milp(c, constraints=LinearConstraint(np.array(rows), lo, hi), integrality=integrality,
               bounds=Bounds(lb, ub),
               options={"time_limit": float(time_limit), "mip_rel_gap": float(mip_rel_gap),
                        "disp": False})
    dual = _num(getattr(res, "mip_dual_bound", None))
    gap = _num(getattr(res, "mip_gap", None))
    if res.status == 0:
        if res.x is None:
            raise SolverFailure(f"HiGHS reported optimality without a point: {res.message}")
        return _finish(p, "optimal", res.x[:Np * m], float(res.fun), float(res.fun), dual, gap,
                       t0, "highs", res.message, size)
    if res.status == 1:
        if res.x is not None:
            return _finish(p, "time_limit", res.x[:Np * m], float(res.fun), float(res.fun), dual,
                           gap, t0, "highs", res.message, size)
        return _finish(p, "no_solution", None, np.nan, np.inf, dual, np.nan, t0, "highs",
                       res.message, size)
    if res.status == 2:
        return _finish(p, "infeasible", None, np.nan, np.inf, np.nan, np.nan, t0, "highs",
                       res.message, size)
    raise SolverFailure(f"HiGHS MILP failed: status {res.status} ({res.message})")


def _num(v: object) -> float:
    """``float(v)``, NaN for ``None``."""
    return float("nan") if v is None else float(v)


# ----------------------------------------------------------------------------- SCIP
def solve_scip(problem: StepProblem, time_limit: float = 60.0, gap: float = 1e-6,
               U_start: ArrayLike | None = None) -> BaselineSolution:
    """One governor step (22) with the exact segment exclusion, solved globally by SCIP.

    Polar form of the dual of (25) (module docstring): per segment ``[a, b]`` and obstacle,
    ``mu >= 0``, ``h' mu = 1``, ``w = H' mu``, ``w' xi_a >= 1 + margin``, ``w' xi_b >= 1 + margin``
    (bilinear in ``(w, xi)``); the exact quadratic cost (22a) as an epigraph; bounds (22b) and
    dynamics (18) as linear rows.

    Parameters
    ----------
    problem : StepProblem
    time_limit : float
        SCIP time limit (s).
    gap : float
        SCIP relative gap limit (``limits/gap``).
    U_start : array_like, optional
        A plan (Np, m) offered to SCIP as a starting solution (e.g. the MILP's); SCIP checks it
        (it is ignored if infeasible for the exact model).

    Returns
    -------
    BaselineSolution
        ``primal_bound``/``dual_bound``/``gap`` are SCIP's on the exact quadratic cost.

    Raises
    ------
    SolverFailure
        On a SCIP status other than optimal, gap limit, time limit and infeasible.
    ValueError
        On bad options.
    """
    from pyscipopt import Model, quicksum

    if time_limit <= 0 or not (0 <= gap < 1):
        raise ValueError(f"need time_limit > 0 and 0 <= gap < 1; got {time_limit}, {gap}")
    t0 = time.perf_counter()
    p = problem
    Np, n, m, lvl = p.Np, p.n, p.m, p.level
    mdl = Model("governor_step")
    mdl.hideOutput()
    mdl.setParam("limits/time", float(time_limit))
    mdl.setParam("limits/gap", float(gap))
    mdl.setParam("randomization/randomseedshift", 0)
    U = [[mdl.addVar(f"u_{ell}_{k}", lb=-p.u_bound, ub=p.u_bound) for k in range(m)]
         for ell in range(Np)]
    X = [[mdl.addVar(f"x_{ell + 1}_{k}", lb=-p.x_bound, ub=p.x_bound) for k in range(n)]
         for ell in range(Np)]
    for ell in range(Np):
        for k in range(n):
            prev = (float(p.A_slow[k] @ p.x0) if ell == 0
                    else quicksum(p.A_slow[k, j] * X[ell - 1][j] for j in range(n)))
            mdl.addCons(X[ell][k] == prev + quicksum(p.B_slow[k, j] * U[ell][j]
                                                     for j in range(m)))
    if p.du_bound is not None:
        for ell in range(Np):
            for k in range(m):
                if ell == 0 and p.u_prev is None:
                    continue
                prev = p.u_prev[k] if ell == 0 else U[ell - 1][k]
                mdl.addCons(U[ell][k] - prev <= p.du_bound)
                mdl.addCons(prev - U[ell][k] <= p.du_bound)
    # mapped points as bounded auxiliary variables
    segs = p.segments()
    used = sorted({e for s in segs for e in s if e >= 0})
    XI: dict[tuple[int, int], list] = {}
    for ell in used:
        for i in range(p.S):
            lo_pt, hi_pt = _point_bounds(p, ell, i)
            T, P = p.theta[i], p.phi[i]
            v = [mdl.addVar(f"xi_{ell}_{i}_{k}", lb=float(lo_pt[k]), ub=float(hi_pt[k]))
                 for k in range(T.shape[0])]
            for k in range(T.shape[0]):
                xs = (float(T[k] @ p.x0) if ell == 0
                      else quicksum(T[k, j] * X[ell - 1][j] for j in range(n)))
                mdl.addCons(v[k] == xs + quicksum(P[k, j] * U[ell][j] for j in range(m)))
            XI[ell, i] = v
    n_bilinear = 0
    for s, (a, b) in enumerate(segs):
        for i, ob in enumerate(p.obstacles):
            G = ob.H / ob.h[:, None]
            mu = [mdl.addVar(f"mu_{s}_{i}_{j}", lb=0.0, ub=float(1.0 / ob.h[j]))
                  for j in range(ob.H.shape[0])]
            mdl.addCons(quicksum(ob.h[j] * mu[j] for j in range(len(mu))) == 1.0)
            w = [mdl.addVar(f"w_{s}_{i}_{k}", lb=float(G[:, k].min()), ub=float(G[:, k].max()))
                 for k in range(ob.H.shape[1])]
            for k in range(len(w)):
                mdl.addCons(w[k] == quicksum(ob.H[j, k] * mu[j] for j in range(len(mu))))
            for e in sorted({a, b}):
                if e < 0:
                    mdl.addCons(quicksum(float(p.xi_prev[i][k]) * w[k] for k in range(len(w)))
                                >= lvl)
                else:
                    mdl.addCons(quicksum(w[k] * XI[e, i][k] for k in range(len(w))) >= lvl)
                    n_bilinear += len(w)
    tc = mdl.addVar("cost", lb=0.0, ub=None)
    quad = quicksum(p.Q * (X[ell][k] - float(p.r_x[ell, k])) * (X[ell][k] - float(p.r_x[ell, k]))
                    for ell in range(Np) for k in range(n))
    if p.R > 0:
        quad = quad + quicksum(p.R * (U[ell][k] - float(p.r_u[ell, k]))
                               * (U[ell][k] - float(p.r_u[ell, k]))
                               for ell in range(Np) for k in range(m))
    mdl.addCons(tc >= quad)
    mdl.setObjective(tc, "minimize")
    size = {"variables": mdl.getNVars(), "bilinear_products": n_bilinear,
            "rows": mdl.getNConss()}
    if U_start is not None:
        _offer_start(mdl, p, np.asarray(U_start, dtype=float).reshape(Np, m), U, X, XI, segs, tc)
    mdl.optimize()
    status = mdl.getStatus()
    nsol = mdl.getNSols()
    primal, dual = float(mdl.getPrimalbound()), float(mdl.getDualbound())
    g = float(mdl.getGap())
    detail = f"SCIP {status}, {mdl.getNNodes()} nodes, {mdl.getSolvingTime():.2f} s"
    if status in ("optimal", "gaplimit", "timelimit") and nsol > 0:
        sol = mdl.getBestSol()
        Us = np.array([[mdl.getSolVal(sol, v) for v in row] for row in U])
        st = "optimal" if status in ("optimal", "gaplimit") else "time_limit"
        return _finish(p, st, Us, float(mdl.getSolVal(sol, tc)), primal, dual, g, t0, "scip",
                       detail, size)
    if status == "timelimit":
        return _finish(p, "no_solution", None, np.nan, primal, dual, g, t0, "scip", detail, size)
    if status == "infeasible":
        return _finish(p, "infeasible", None, np.nan, np.inf, np.inf, np.nan, t0, "scip", detail,
                       size)
    raise SolverFailure(f"SCIP ended with status {status!r} ({nsol} solutions)")


def _offer_start(mdl, p: StepProblem, U0: NDArray, U: list, X: list, XI: dict,
                 segs: list[tuple[int, int]], tc) -> bool:
    """Offer the plan ``U0`` to SCIP with consistent auxiliary values (``w`` = the best facet
    vertex ``H_j / h_j`` of each segment, a valid point of the polar); returns SCIP's verdict."""
    sol = mdl.createSol()
    X0 = p.states(U0)
    xi = p.mapped(U0)
    for ell in range(p.Np):
        for k in range(p.m):
            mdl.setSolVal(sol, U[ell][k], float(U0[ell, k]))
        for k in range(p.n):
            mdl.setSolVal(sol, X[ell][k], float(X0[ell + 1, k]))
    for (ell, i), v in XI.items():
        for k, var in enumerate(v):
            mdl.setSolVal(sol, var, float(xi[ell, i, k]))
    names = {v.name: v for v in mdl.getVars()}
    for s, (a, b) in enumerate(segs):
        for i, ob in enumerate(p.obstacles):
            G = ob.H / ob.h[:, None]
            pa = p.xi_prev[i] if a < 0 else xi[a, i]
            j = int(np.argmax(np.minimum(G @ pa, G @ xi[b, i])))
            for jj in range(ob.H.shape[0]):
                mdl.setSolVal(sol, names[f"mu_{s}_{i}_{jj}"], 1.0 / ob.h[j] if jj == j else 0.0)
            for k in range(ob.H.shape[1]):
                mdl.setSolVal(sol, names[f"w_{s}_{i}_{k}"], float(G[j, k]))
    mdl.setSolVal(sol, tc, p.cost(U0))
    return bool(mdl.addSol(sol))


def solve_milp_dual(problem: StepProblem, governor: Governor, pwl: PWLCost | None = None,
                    time_limit: float = 60.0) -> BaselineSolution:
    """The MILP step (:func:`solve_milp`), then the dual NLP (:meth:`Governor.solve_dual`)
    started from its plan; the NLP's plan replaces the MILP's when IPOPT succeeds at no higher
    true cost (22a). Where the (conservative) MILP has no plan, the dual NLP alone (solver
    ``'ipopt'``). ``solve_time`` is the sum of both; ``solver`` says which plan was kept."""
    t0 = time.perf_counter()
    sol = solve_milp(problem, pwl, time_limit)
    p = problem
    if not sol.success:
        # The MILP's shared facet can be infeasible where the exact exclusion is not (e.g. a
        # previous point beyond no facet): then the dual NLP runs alone from the targets.
        nlp = governor.solve_dual(p.x0, p.r_x, p.r_u, xi_prev=p.xi_prev, u_prev=p.u_prev)
        if nlp.status != "optimal":
            return BaselineSolution(**{**sol.__dict__, "solve_time": time.perf_counter() - t0,
                                       "detail": f"{sol.detail}; dual NLP alone: {nlp.status}"})
        nan = float("nan")
        return _finish(p, "optimal", nlp.U, nlp.cost, nan, nan, nan, t0, "ipopt",
                       f"MILP {sol.status}; dual NLP alone {nlp.cost:.6g}", sol.size or {})
    nlp = governor.solve_dual(p.x0, p.r_x, p.r_u, U_warm=sol.U, xi_prev=p.xi_prev,
                              u_prev=p.u_prev)
    if nlp.status == "optimal" and nlp.cost <= sol.cost:
        return _finish(p, sol.status, nlp.U, nlp.cost, sol.primal_bound, sol.dual_bound,
                       sol.gap, t0, "highs+ipopt",
                       f"MILP {sol.cost:.6g} -> dual NLP {nlp.cost:.6g}", sol.size or {})
    return BaselineSolution(**{**sol.__dict__, "solve_time": time.perf_counter() - t0,
                               "solver": "highs",
                               "detail": f"{sol.detail}; dual NLP not kept ({nlp.status}, "
                                         f"cost {nlp.cost:.6g})"})


def solve_step(method: str, problem: StepProblem, governor: Governor | None = None,
               **options) -> BaselineSolution:
    """Dispatch to :func:`solve_milp` (``'milp'``), :func:`solve_scip` (``'scip'``) or
    :func:`solve_milp_dual` (``'milp_dual'``, which needs ``governor``)."""
    if method == "milp":
        return solve_milp(problem, **options)
    if method == "scip":
        return solve_scip(problem, **options)
    if method == "milp_dual":
        if governor is None:
            raise ValueError("method 'milp_dual' needs the governor whose dual NLP it runs")
        return solve_milp_dual(problem, governor, **options)
    raise ValueError(f"method must be one of {BASELINES}; got {method!r}")


# ----------------------------------------------------------------------------- receding horizon
@dataclass(frozen=True)
class BaselineStep:
    """One receding-horizon step of :func:`run_baseline` (status in :data:`RUN_STATUSES`)."""

    step: int
    problem: StepProblem
    u: NDArray[np.float64] | None
    cost: float
    solution: BaselineSolution
    status: str
    certificate: StepCertificate | None = None

    @property
    def certified(self) -> bool:
        """Whether :func:`ftcbook.governor.governor.certify_run` certifies this step."""
        return self.certificate is not None and self.certificate.certified


@dataclass(frozen=True)
class BaselineRun:
    """Result of :func:`run_baseline`: ``X`` (T + 1, n), ``U`` (T, m) the applied sequence."""

    method: str
    steps: list[BaselineStep]
    X: NDArray[np.float64]
    U: NDArray[np.float64]
    reference: NDArray[np.float64]
    stopped: bool
    config: GovernorConfig


def run_baseline(method: str, n_steps: int, design: FDIDesign | None = None,
                 config: GovernorConfig | None = None, steps_per_turn: int = 200,
                 radius: float = ex.REFERENCE_RADIUS, x0: ArrayLike | None = None,
                 progress: bool = False, certify: bool = True,
                 **options) -> BaselineRun:
    """Run a baseline in receding horizon along the circle (conventions of
    :func:`ftcbook.governor.governor.run_governor`; module docstring).

    Parameters
    ----------
    method : {'milp', 'scip', 'milp_dual'}
    n_steps : int
        Slow steps.
    design : FDIDesign, optional
        Default :func:`ftcbook.fdi.set_membership_fdi.paper_design`.
    config : GovernorConfig, optional
        Model, polygons, bounds, weights, margin (``nlp_solver`` is used by ``'milp_dual'``).
    steps_per_turn, radius, x0
        As in :func:`ftcbook.governor.governor.run_governor`.
    progress : bool
        tqdm bar.
    certify : bool
        Attach :func:`ftcbook.governor.governor.certify_run` certificates.
    **options
        Passed to :func:`solve_milp` / :func:`solve_scip` (e.g. ``time_limit``).

    Returns
    -------
    BaselineRun
    """
    if method not in BASELINES:
        raise ValueError(f"method must be one of {BASELINES}; got {method!r}")
    if not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ValueError(f"n_steps must be an integer >= 1; got {n_steps!r}")
    design = design or paper_design()
    gov = Governor(design, config)
    c, model = gov.config, gov.model
    R, Ur = circle_slow_reference(model, radius, steps_per_turn, int(n_steps) + c.Np)
    x = R[0].copy() if x0 is None else np.asarray(x0, dtype=float)
    if x.shape != (model.n,):
        raise ValueError(f"x0 must have shape ({model.n},); got {x.shape}")
    Xs, Us, steps = [x], [], []
    last_plan: NDArray | None = None
    age = 0
    xi_prev = u_prev = None
    stopped = False
    it: Sequence[int] = range(int(n_steps))
    if progress:
        from tqdm import tqdm
        it = tqdm(it, desc=f"governor baseline {method}")
    for k in it:
        prob = step_problem(gov, x, R[k + 1:k + 1 + c.Np], Ur[k:k + c.Np], xi_prev, u_prev)
        sol = solve_step(method, prob, gov, **options)
        if sol.success:
            u, status, last_plan, age, cost = sol.U[0], sol.status, sol.U, 0, sol.cost
        elif last_plan is not None and age + 1 < c.Np:
            u, status = fallback_step(last_plan, age), "fallback_shifted"
            age += 1
            rest = last_plan[age:]
            pad = np.repeat(prob.r_u[-1:], c.Np - rest.shape[0], axis=0)
            cost = prob.cost(np.vstack([rest, pad]))
        else:
            steps.append(BaselineStep(k, prob, None, float("nan"), sol, "infeasible"))
            stopped = True
            break
        steps.append(BaselineStep(k, prob, u, cost, sol, status))
        xi_prev = mapped_points(design, model, x, u)
        u_prev = u
        x = model.step(x, u)
        Xs.append(x)
        Us.append(u)
    U_arr = np.array(Us).reshape(-1, model.m)
    X_arr = np.array(Xs)
    if certify and U_arr.shape[0]:
        certs = certify_run(design, model, X_arr[0], U_arr)
        steps = [BaselineStep(**{**s.__dict__, "certificate": certs[s.step]})
                 if s.step < len(certs) else s for s in steps]
    return BaselineRun(method, steps, X_arr, U_arr, R[:int(n_steps) + 1], stopped, c)


def facet_choice_ok(problem: StepProblem, U: ArrayLike, tol: float = 1e-7) -> bool:
    """Whether every constrained segment has a facet that both end points are beyond at level
    ``1 + margin`` (the MILP's shared-face condition), up to ``tol`` (relative to ``h_j``)."""
    xi = problem.mapped(U)
    for (a, b), (i, ob) in itertools.product(problem.segments(), enumerate(problem.obstacles)):
        pa = problem.xi_prev[i] if a < 0 else xi[a, i]
        lv = problem.level * ob.h - tol * ob.h
        if not np.any((ob.H @ pa >= lv) & (ob.H @ xi[b, i] >= lv)):
            return False
    return True
