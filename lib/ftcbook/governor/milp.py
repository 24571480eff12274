"""Baseline: one governor step (22) as a MILP with shared-face big-M exclusion and a
piecewise-linear cost (governor paper, Sec. 3; HiGHS through :func:`scipy.optimize.milp`).

The exact exclusion of a segment ``[a, b]`` from ``P = {H zeta <= h}`` is, by the polar form of
the dual of (25) (:mod:`ftcbook.governor.scip`), a separating normal ``w in conv{H_j / h_j}``
with ``w' a, w' b >= 1 + margin``. Restricting ``w`` to the vertices ``H_j / h_j`` gives: some
facet ``j`` with ``H_j xi_a >= (1 + margin) h_j`` *and* ``H_j xi_b >= (1 + margin) h_j``.
Binaries ``b_j`` (``sum_j b_j >= 1``) switch these rows on by big-M,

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
:class:`ftcbook.governor.baseline_solution.BaselineSolution` reports both numbers. Solved by
HiGHS through :func:`scipy.optimize.milp`.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import Bounds, LinearConstraint, milp

from ftcbook.book.checks import finite_array, integer, nonnegative, positive
from ftcbook.governor.baseline_solution import BaselineSolution, SolverFailure, finish, number
from ftcbook.governor.step import StepProblem

PREV_TOL = 1e-9
"""Tolerance on the fixed previous point being beyond a facet (as in the governor, 1e-12 relative
is too tight for data that went through a solver)."""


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
        if not (positive(self.e_min, "e_min") > 0 and positive(self.ratio, "ratio") > 1):
            raise ValueError(f"need e_min > 0 and ratio > 1; got {self.e_min}, {self.ratio}")

    @property
    def relative_error(self) -> float:
        """``rho = ((g - 1)/(g + 1))^2``: ``e^2 - f(e) <= rho e^2`` for ``|e| >= e_min``."""
        return ((self.ratio - 1) / (self.ratio + 1)) ** 2

    def points(self, e_max: float) -> NDArray[np.float64]:
        """Tangent points ``0, +-e_min g^k`` (``< e_max``) and ``+-e_max``."""
        positive(e_max, "e_max")
        k = int(np.floor(np.log(e_max / self.e_min) / np.log(self.ratio))) + 1 \
            if e_max > self.e_min else 0
        pos = self.e_min * self.ratio ** np.arange(k)
        pos = np.concatenate([pos[pos < e_max], [e_max]])
        return np.concatenate([-pos[::-1], [0.0], pos])

    def envelope(self, e: ArrayLike, e_max: float) -> NDArray[np.float64]:
        """The approximation ``f(e) = max_k (2 e_k e - e_k^2)`` (for checks)."""
        e = finite_array(e, "e", nonempty=False)
        p = self.points(e_max)
        return np.max(2 * p * e[..., None] - p ** 2, axis=-1)



@dataclass(frozen=True)
class MILPLayout:
    """Variable layout of :func:`solve_milp`: ``U`` (Np m) | ``X = x_1..x_Np`` (Np n) |
    epigraph ``t`` (Np (n + m)) | binaries, one block of ``nf[i]`` per segment and obstacle
    starting at ``pair_off``."""

    Np: int
    n: int
    m: int
    nf: tuple[int, ...]
    pair_off: tuple[int, ...]
    nv: int

    @property
    def iU(self) -> int:
        """First input variable."""
        return 0

    @property
    def iX(self) -> int:
        """First state variable."""
        return self.Np * self.m

    @property
    def it(self) -> int:
        """First epigraph variable."""
        return self.Np * (self.m + self.n)

    @property
    def n_cont(self) -> int:
        """Number of continuous variables (the binaries follow)."""
        return self.it + self.Np * (self.n + self.m)

    def ux(self, ell: int) -> tuple[slice, slice | None]:
        """Slices of ``u_ell`` and ``x_ell`` (None for the data ``x_0``)."""
        integer(ell, "ell", low=0, high=self.Np - 1)
        m, n = self.m, self.n
        return (slice(self.iU + ell * m, self.iU + (ell + 1) * m),
                None if ell == 0 else slice(self.iX + (ell - 1) * n, self.iX + ell * n))


def milp_layout(p: StepProblem) -> MILPLayout:
    """The :class:`MILPLayout` of a step."""
    n_cont = p.Np * (p.m + p.n) + p.Np * (p.n + p.m)
    nf = tuple(ob.H.shape[0] for ob in p.obstacles)
    pair_off = []
    nb = 0
    for _ in p.segments():
        for i in range(p.S):
            pair_off.append(n_cont + nb)
            nb += nf[i]
    return MILPLayout(p.Np, p.n, p.m, nf, tuple(pair_off), n_cont + nb)


class Rows:
    """Rows ``lo <= row x <= hi`` of a linear program, collected in order."""

    def __init__(self, nv: int) -> None:
        integer(nv, "nv", low=1)
        self.nv = nv
        self.rows: list[NDArray] = []
        self.lo: list[float] = []
        self.hi: list[float] = []

    def new(self) -> NDArray[np.float64]:
        """A zero row."""
        return np.zeros(self.nv)

    def add(self, row: NDArray, lb: float, ub: float) -> None:
        """Append the row ``lb <= row x <= ub``."""
        self.rows.append(row)
        self.lo.append(lb)
        self.hi.append(ub)


def add_dynamics(p: StepProblem, L: MILPLayout, rows: Rows) -> None:
    """Dynamics (18): ``x_{l+1} - A x_l - B u_l = 0`` (``x_0`` data), and the optional rate
    bound ``|u_l - u_{l-1}| <= du_bound`` (across ``u_prev`` too)."""
    A, B, n, m = p.model.A_slow, p.model.B_slow, p.n, p.m
    for ell in range(p.Np):
        for k in range(n):
            r = rows.new()
            r[L.iX + ell * n + k] = 1.0
            r[L.iU + ell * m:L.iU + (ell + 1) * m] = -B[k]
            rhs = 0.0
            if ell == 0:
                rhs = float(A[k] @ p.x0)
            else:
                r[L.iX + (ell - 1) * n:L.iX + ell * n] = -A[k]
            rows.add(r, rhs, rhs)
    if p.du_bound is None:
        return
    for ell in range(p.Np):
        for k in range(m):
            r = rows.new()
            r[L.iU + ell * m + k] = 1.0
            if ell == 0:
                if p.u_prev is None:
                    continue
                rows.add(r, p.u_prev[k] - p.du_bound, p.u_prev[k] + p.du_bound)
            else:
                r[L.iU + (ell - 1) * m + k] = -1.0
                rows.add(r, -p.du_bound, p.du_bound)


def add_pwl_cost(p: StepProblem, L: MILPLayout, rows: Rows, pwl: PWLCost) -> int:
    """The PWL epigraph of (22a): ``t >= w (2 e_k (v - ref) - e_k^2)``, i.e.
    ``t - 2 w e_k v >= -w e_k^2 - 2 w e_k ref``, per scalar term; returns the tangent count."""
    n_tangents = 0
    q = L.it
    for ell in range(p.Np):
        for _kind, w, idx, refs, bound in (("x", p.Q, L.iX + ell * p.n, p.r_x[ell], p.x_bound),
                                          ("u", p.R, L.iU + ell * p.m, p.r_u[ell], p.u_bound)):
            for k, ref in enumerate(refs):
                e_max = bound + abs(float(ref))
                pts = pwl.points(e_max) if w > 0 else np.array([0.0])
                for ek in pts:
                    r = rows.new()
                    r[q] = 1.0
                    r[idx + k] = -2 * w * ek
                    rows.add(r, -w * ek ** 2 - 2 * w * ek * float(ref), np.inf)
                    n_tangents += 1
                q += 1
    return n_tangents


def variable_bounds(p: StepProblem, L: MILPLayout) -> tuple[NDArray, NDArray]:
    """Bounds (22b) on ``U`` and ``X``, ``t >= 0`` and binaries in ``[0, 1]``."""
    ub = np.full(L.nv, np.inf)
    lb = np.full(L.nv, -np.inf)
    ub[L.iU:L.iU + p.Np * p.m], lb[L.iU:L.iU + p.Np * p.m] = p.u_bound, -p.u_bound
    ub[L.iX:L.iX + p.Np * p.n], lb[L.iX:L.iX + p.Np * p.n] = p.x_bound, -p.x_bound
    lb[L.it:L.n_cont] = 0.0
    lb[L.n_cont:], ub[L.n_cont:] = 0.0, 1.0
    return lb, ub


def add_shared_face(p: StepProblem, L: MILPLayout, rows: Rows, ub: NDArray) -> list[int]:
    """The shared-face big-M exclusion of every segment and obstacle (module docstring);
    fixes ``b_j = 0`` in ``ub`` for the facets the previous point is not beyond. Returns the
    obstacles for which the previous point is beyond no facet (the step is then infeasible)."""
    lvl = p.level
    q = 0
    no_facet = []
    for a, b in p.segments():
        for i, ob in enumerate(p.obstacles):
            off, nf = L.pair_off[q], L.nf[i]
            q += 1
            HT, HP = ob.H @ p.theta[i], ob.H @ p.phi[i]
            for e in sorted({a, b}):
                if e < 0:
                    beyond = ob.H @ p.xi_prev[i] >= lvl * ob.h - PREV_TOL
                    ub[off:off + nf][~beyond] = 0.0
                    continue
                # min of H_j xi over the box of xi's inputs (x_e, u_e)
                su, sx = L.ux(e)
                min_h = -p.u_bound * np.abs(HP).sum(axis=1)
                min_h = min_h + (HT @ p.x0 if sx is None else -p.x_bound * np.abs(HT).sum(axis=1))
                M = np.maximum(lvl * ob.h - min_h, 0.0)
                for j in range(nf):
                    r = rows.new()
                    r[su] = HP[j]
                    const = 0.0
                    if sx is None:
                        const = float(HT[j] @ p.x0)
                    else:
                        r[sx] = HT[j]
                    r[off + j] = -M[j]
                    rows.add(r, lvl * ob.h[j] - M[j] - const, np.inf)
            r = rows.new()
            r[off:off + nf] = 1.0
            rows.add(r, 1.0, np.inf)
            if not np.any(ub[off:off + nf] > 0):
                no_facet.append(i)
    return no_facet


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
    if time_limit != np.inf:                     # inf: HiGHS's "no limit"
        positive(time_limit, "time_limit")
    if time_limit <= 0 or not (0 <= mip_rel_gap < 1):
        raise ValueError(f"need time_limit > 0 and 0 <= mip_rel_gap < 1; got {time_limit}, "
                         f"{mip_rel_gap}")
    pwl = pwl or PWLCost()
    t0 = time.perf_counter()
    p = problem
    L = milp_layout(p)
    rows = Rows(L.nv)
    add_dynamics(p, L, rows)
    n_tangents = add_pwl_cost(p, L, rows, pwl)
    lb, ub = variable_bounds(p, L)
    no_facet = add_shared_face(p, L, rows, ub)
    size = {"variables": L.nv, "binaries": L.nv - L.n_cont, "rows": len(rows.rows),
            "tangents": n_tangents}
    if no_facet:
        return finish(p, "infeasible", None, np.nan, np.inf, np.nan, np.nan, t0, "highs",
                      f"xi_prev is beyond no facet of obstacle(s) {no_facet} at level {p.level}",
                      size)
    c = np.zeros(L.nv)
    c[L.it:L.n_cont] = 1.0
    integrality = np.zeros(L.nv)
    integrality[L.n_cont:] = 1
    res = milp(c, constraints=LinearConstraint(np.array(rows.rows), rows.lo, rows.hi),
               integrality=integrality, bounds=Bounds(lb, ub),
               options={"time_limit": float(time_limit), "mip_rel_gap": float(mip_rel_gap),
                        "disp": False})
    return highs_solution(p, res, t0, size)


def highs_solution(p: StepProblem, res, t0: float, size: dict) -> BaselineSolution:
    """The :class:`BaselineSolution` of a HiGHS result ``res`` (:func:`scipy.optimize.milp`)."""
    dual = number(getattr(res, "mip_dual_bound", None))
    gap = number(getattr(res, "mip_gap", None))
    k = p.Np * p.m
    if res.status == 0:
        if res.x is None:
            raise SolverFailure(f"HiGHS reported optimality without a point: {res.message}")
        return finish(p, "optimal", res.x[:k], float(res.fun), float(res.fun), dual, gap,
                      t0, "highs", res.message, size)
    if res.status == 1:
        if res.x is not None:
            return finish(p, "time_limit", res.x[:k], float(res.fun), float(res.fun), dual,
                          gap, t0, "highs", res.message, size)
        return finish(p, "no_solution", None, np.nan, np.inf, dual, np.nan, t0, "highs",
                      res.message, size)
    if res.status == 2:
        return finish(p, "infeasible", None, np.nan, np.inf, np.nan, np.nan, t0, "highs",
                      res.message, size)
    raise SolverFailure(f"HiGHS MILP failed: status {res.status} ({res.message})")


def facet_choice_ok(problem: StepProblem, U: ArrayLike, tol: float = 1e-7) -> bool:
    """Whether every constrained segment has a facet that both end points are beyond at level
    ``1 + margin`` (the MILP's shared-face condition), up to ``tol`` (relative to ``h_j``)."""
    nonnegative(tol, "tol")
    xi = problem.mapped(U)
    for (a, b), (i, ob) in itertools.product(problem.segments(), enumerate(problem.obstacles)):
        pa = problem.point(a, i, xi)
        lv = problem.level * ob.h - tol * ob.h
        if not np.any((ob.H @ pa >= lv) & (ob.H @ xi[b, i] >= lv)):
            return False
    return True
