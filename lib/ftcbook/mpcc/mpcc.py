"""Mathematical programs with complementarity constraints (MPCC) on Drake's MathematicalProgram.

An MPCC is a smooth program plus pairs ``0 <= G_i(x) _|_ H_i(x) >= 0`` (both non-negative, at
least one zero). No feasible point satisfies MFCQ: where ``G_i = 0 < H_i`` the active constraints
``G_i >= 0`` and ``G_i H_i <= 0`` have opposite gradients ``grad G_i`` and ``H_i grad G_i``, so no
direction enters the interior of both; where ``G_i = H_i = 0`` the product has a zero gradient.
The feasible set has no interior and the multiplier sets are unbounded, which is why interior-point
and plain SQP solvers stall, cycle or declare infeasibility. Scholtes' relaxation (2001) replaces
``G_i H_i = 0`` by ``G_i H_i <= sigma`` (with ``G, H >= 0``), which gives an interior for
``sigma > 0``, and drives ``sigma -> 0`` warm-starting each NLP from the last. Under MPCC-LICQ,
limits of its KKT points are C-stationary; they are M-stationary when the relaxed solutions satisfy
second-order necessary conditions, and strongly stationary when no pair is biactive at the limit.

:class:`MPCC` holds the smooth part as a Drake program and the pairs as symbolic expressions.
:func:`solve_scholtes` runs the relaxation under IPOPT (or SNOPT); :func:`solve_penalty` is the
exact-penalty variant (``rho * sum G_i H_i`` added to the cost); :func:`solve_snopt_lcc` hands the
exact complementarity to SNOPT through Drake's ``LinearComplementarityConstraint``, applied to
slack variables ``s = G(x)``, ``t = H(x)`` (see :func:`build_lcc_program`). Drake's IPOPT
interface refuses that constraint type ("IpoptSolver is unable to solve a MathematicalProgram
with ... LinearComplementarityConstraint"), so only SNOPT can take the exact form. Drake passes it
to SNOPT as ``s, t >= 0`` plus the single equality row ``2 s t = 0`` per binding (one binding per
pair here, so the rows are not aggregated). Every returned point is checked against the original
program's constraints and against the complementarity tolerance; a failure raises
:class:`MPCCSolveError`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.solvers import (
    IpoptSolver,
    MathematicalProgram,
    MathematicalProgramResult,
    SnoptSolver,
    SolverId,
    SolverInterface,
    SolverOptions,
)
from pydrake.symbolic import Evaluate, Expression, Variable

__all__ = [
    "MPCC",
    "MPCCResult",
    "MPCCSolveError",
    "build_lcc_program",
    "solve_penalty",
    "solve_scholtes",
    "solve_snopt_lcc",
]

_SOLVERS = {"ipopt": IpoptSolver, "snopt": SnoptSolver}
_IPOPT_DEFAULTS: dict[str, float] = {"bound_relax_factor": 0.0}
_SNOPT_DEFAULTS: dict[str, float] = {"Major feasibility tolerance": 1e-9}
_LCC_M = np.array([[0.0, 1.0], [1.0, 0.0]])   # 0 <= (s, t) _|_ (t, s) >= 0  <=>  s, t >= 0, st = 0


class MPCCSolveError(RuntimeError):
    """An NLP stage of an MPCC method failed, or its answer fails the final checks.

    Attributes
    ----------
    method : str
        ``"scholtes"``, ``"penalty"`` or ``"snopt_lcc"``.
    stage : int
        Index of the failing NLP solve (0 for the first).
    status : str
        Drake's ``SolutionResult`` name plus the solver's own code, or the failed check.
    parameter : float
        Relaxation ``sigma`` or penalty ``rho`` of that stage (NaN for ``snopt_lcc``).
    """

    def __init__(self, method: str, stage: int, status: str, parameter: float, detail: str):
        self.method = method
        self.stage = stage
        self.status = status
        self.parameter = parameter
        where = f"stage {stage}"
        if not math.isnan(parameter):
            where += f" (parameter {parameter:.3g})"
        super().__init__(f"{method}: {where} failed with status {status}: {detail}")


@dataclass(frozen=True)
class MPCCResult:
    """Answer of an MPCC method, checked against the original program.

    Attributes
    ----------
    x : ndarray
        Values of ``problem.prog.decision_variables()``, in that order.
    objective : float
        Cost of the original program at ``x`` (relaxation and penalty terms excluded).
    sigma : float
        Final Scholtes parameter; 0.0 for :func:`solve_snopt_lcc`, NaN for :func:`solve_penalty`.
    penalty : float
        Final penalty weight of :func:`solve_penalty`; NaN for the other methods.
    complementarity_residual : float
        ``max_i |min(G_i(x), H_i(x))|``.
    constraint_violation : float
        Largest violation of the original program's constraints at ``x``.
    iterations : int
        Number of NLP solves.
    statuses : tuple of str
        Status of every NLP solve, in order.
    wall_time : float
        Seconds spent, model building included.
    method : str
        ``"scholtes"``, ``"penalty"`` or ``"snopt_lcc"``.
    polished : bool
        Whether the point comes from the active-set polish of :func:`solve_scholtes`.
    """

    x: NDArray[np.float64]
    objective: float
    sigma: float
    penalty: float
    complementarity_residual: float
    constraint_violation: float
    iterations: int
    statuses: tuple[str, ...]
    wall_time: float
    method: str
    _index: dict[int, int] = field(repr=False, compare=False)
    polished: bool = False

    def value(self, v: Variable | ArrayLike) -> float | NDArray[np.float64]:
        """Value of a decision variable (or an array of them) of ``problem.prog`` at ``x``.

        Raises
        ------
        ValueError
            If an entry is not a decision variable of ``problem.prog``.
        """
        if isinstance(v, Variable):
            return float(self.x[self._position(v)])
        arr = np.asarray(v, dtype=object)
        return np.array([self.x[self._position(e)] for e in arr.ravel()]).reshape(arr.shape)

    def _position(self, v: object) -> int:
        if not isinstance(v, Variable) or v.get_id() not in self._index:
            raise ValueError(f"{v!r} is not a decision variable of the solved program")
        return self._index[v.get_id()]


class MPCC:
    """A smooth Drake program plus complementarity pairs ``0 <= G_i(x) _|_ H_i(x) >= 0``.

    Build the smooth part on :attr:`prog` (costs and constraints, any Drake type the chosen
    solver accepts), then declare pairs with :meth:`add_complementarity`. The solvers never modify
    :attr:`prog`; they work on clones.

    Parameters
    ----------
    prog : MathematicalProgram, optional
        Program holding the smooth part; a fresh one if omitted.

    Examples
    --------
    >>> mp = MPCC()
    >>> z = mp.prog.NewContinuousVariables(2, "z")
    >>> _ = mp.prog.AddQuadraticCost((z[0] - 1) ** 2 + (z[1] - 1) ** 2)
    >>> mp.add_complementarity(z[0], z[1])
    """

    def __init__(self, prog: MathematicalProgram | None = None):
        if prog is not None and not isinstance(prog, MathematicalProgram):
            raise ValueError(f"prog must be a pydrake MathematicalProgram; got {type(prog)!r}")
        self.prog = MathematicalProgram() if prog is None else prog
        self._G: list[Expression] = []
        self._H: list[Expression] = []
        self._names: list[str] = []

    # -- building ---------------------------------------------------------------------------

    def add_complementarity(self, G: ArrayLike, H: ArrayLike, name: str = "comp") -> None:
        """Declare ``0 <= G_i _|_ H_i >= 0`` for matching entries of ``G`` and ``H``.

        Parameters
        ----------
        G, H : Expression, Variable or 1-D array of them
            Same length; every entry must depend on decision variables of :attr:`prog`.
            Linear entries keep the relaxed programs' extra constraints linear.
        name : str
            Prefix of the pair names (used in constraint descriptions).

        Raises
        ------
        ValueError
            On mismatched shapes, an empty pair list, a constant entry, a non-symbolic entry or
            a variable that is not a decision variable of :attr:`prog`.
        """
        g = self._as_expressions(G, "G")
        h = self._as_expressions(H, "H")
        if g.size != h.size:
            raise ValueError(f"G and H must have the same length; got {g.size} and {h.size}")
        if g.size == 0:
            raise ValueError("G and H are empty; give at least one complementarity pair")
        start = len(self._G)
        for k, (gk, hk) in enumerate(zip(g, h, strict=True)):
            self._G.append(gk)
            self._H.append(hk)
            self._names.append(f"{name}[{start + k}]")

    def _as_expressions(self, E: ArrayLike, label: str) -> NDArray[np.object_]:
        arr = np.asarray(E, dtype=object)
        if arr.ndim > 1:
            raise ValueError(f"{label} must be a scalar or a 1-D array; got shape {arr.shape}")
        known = {v.get_id() for v in self.prog.decision_variables()}
        out = []
        for k, e in enumerate(np.atleast_1d(arr)):
            if isinstance(e, Variable):
                e = Expression(e)
            if not isinstance(e, Expression):
                raise ValueError(
                    f"{label}[{k}] must be a pydrake symbolic Expression or Variable; got "
                    f"{type(e).__name__}"
                )
            variables = list(e.GetVariables())
            if not variables:
                raise ValueError(f"{label}[{k}] = {e} is constant; a pair needs decision variables")
            stray = [v for v in variables if v.get_id() not in known]
            if stray:
                raise ValueError(
                    f"{label}[{k}] uses {stray[0]}, which is not a decision variable of prog"
                )
            out.append(e)
        return np.array(out, dtype=object)

    # -- inspection -------------------------------------------------------------------------

    @property
    def num_pairs(self) -> int:
        """Number of complementarity pairs."""
        return len(self._G)

    @property
    def pairs(self) -> tuple[tuple[Expression, Expression, str], ...]:
        """``(G_i, H_i, name_i)`` for every pair."""
        return tuple(zip(self._G, self._H, self._names, strict=True))

    def check_x(self, x: ArrayLike, name: str = "x") -> NDArray[np.float64]:
        """``x`` as a finite float vector with one entry per decision variable of :attr:`prog`.

        Raises
        ------
        ValueError
            On a wrong shape or a NaN / infinite entry.
        """
        a = np.asarray(x, dtype=float)
        n = self.prog.num_vars()
        if a.shape != (n,):
            raise ValueError(f"{name} must have shape ({n},) (one per decision variable); "
                             f"got {np.shape(x)}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be finite; it holds NaN or infinity")
        return a

    def evaluate_pairs(self, x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(G(x), H(x))`` as float vectors."""
        xv = self.check_x(x)
        if not self._G:
            return np.zeros(0), np.zeros(0)
        env = dict(zip(self.prog.decision_variables(), xv, strict=True))
        G = Evaluate(np.array(self._G, dtype=object).reshape(-1, 1), env).ravel()
        H = Evaluate(np.array(self._H, dtype=object).reshape(-1, 1), env).ravel()
        return G, H

    def complementarity_residual(self, x: ArrayLike) -> float:
        """``max_i |min(G_i(x), H_i(x))|`` (0 when there are no pairs)."""
        if not self._G:
            return 0.0
        G, H = self.evaluate_pairs(x)
        return float(np.max(np.abs(np.minimum(G, H))))

    def constraint_violation(self, x: ArrayLike) -> float:
        """Largest violation of the constraints of :attr:`prog` (not the pairs) at ``x``."""
        xv = self.check_x(x)
        worst = 0.0
        for binding in self.prog.GetAllConstraints():
            val = np.atleast_1d(self.prog.EvalBinding(binding, xv))
            lb = binding.evaluator().lower_bound()
            ub = binding.evaluator().upper_bound()
            with np.errstate(invalid="ignore"):
                v = np.maximum(np.maximum(lb - val, val - ub), 0.0)
            if v.size:
                worst = max(worst, float(np.nanmax(v)))
        return worst

    def objective(self, x: ArrayLike) -> float:
        """Sum of the costs of :attr:`prog` at ``x``."""
        xv = self.check_x(x)
        return float(sum(np.sum(self.prog.EvalBinding(c, xv)) for c in self.prog.GetAllCosts()))

    def _index(self) -> dict[int, int]:
        return {v.get_id(): k for k, v in enumerate(self.prog.decision_variables())}

    def _require_pairs(self) -> None:
        if not self._G:
            raise ValueError("the MPCC has no complementarity pairs; solve prog as a plain NLP")


# -- helpers ----------------------------------------------------------------------------------


def _make_solver(solver: str) -> SolverInterface:
    if not isinstance(solver, str) or solver.lower() not in _SOLVERS:
        raise ValueError(f"solver must be one of {sorted(_SOLVERS)}; got {solver!r}")
    s = _SOLVERS[solver.lower()]()
    if not (s.available() and s.enabled()):
        raise RuntimeError(f"{solver} is not available/enabled in this Drake build")
    return s


def _options(solver: SolverInterface, user: SolverOptions | None,
             relaxed: bool = True) -> SolverOptions:
    """Our defaults for the relaxed / penalised NLPs, overridden by anything the caller set.

    IPOPT relaxes every bound by ``bound_relax_factor * max(1, |bound|)`` (default 1e-8), so a
    pair such as ``4 x + 8 y - 120 >= 0`` comes back violated by ~1e-6 although the complementarity
    check is on the unrelaxed pairs: the relaxation is switched off. SNOPT's default feasibility
    tolerance (1e-6) would bound the attainable residual of ``G_i H_i <= sigma`` at ~1e-6, so
    the stages use 1e-9. ``relaxed=False`` (exact LCC form) keeps SNOPT's defaults.
    """
    if user is not None and not isinstance(user, SolverOptions):
        raise ValueError(f"solver_options must be a pydrake SolverOptions; got {type(user)!r}")
    opts = SolverOptions()
    sid = solver.solver_id()
    if sid == IpoptSolver.id():
        defaults = _IPOPT_DEFAULTS
    else:
        defaults = _SNOPT_DEFAULTS if relaxed else {}
    for key, value in defaults.items():
        opts.SetOption(sid, key, value)
    if user is not None:
        for solver_name, entries in user.options.items():
            for key, value in entries.items():
                opts.SetOption(SolverId(solver_name), key, value)
    return opts


def _status(result: MathematicalProgramResult) -> str:
    name = result.get_solution_result().name
    details = result.get_solver_details()
    if hasattr(details, "info"):                               # SNOPT
        return f"{name} (SNOPT info {details.info})"
    if hasattr(details, "ConvertStatusToString"):              # IPOPT
        return f"{name} (IPOPT {details.ConvertStatusToString()})"
    return name


def _positive(value: float, name: str) -> float:
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a positive finite number; got {value!r}")
    return v


def _add_pair_bounds(prog: MathematicalProgram, problem: MPCC) -> None:
    for g, h, name in problem.pairs:
        prog.AddConstraint(g >= 0).evaluator().set_description(f"{name}.G>=0")
        prog.AddConstraint(h >= 0).evaluator().set_description(f"{name}.H>=0")


def _finish(problem: MPCC, method: str, x: NDArray[np.float64], *, sigma: float, penalty: float,
            statuses: list[str], t0: float, complementarity_tol: float,
            feasibility_tol: float, parameter: float, polished: bool = False) -> MPCCResult:
    """Check the final point against the original MPCC and package it."""
    residual = problem.complementarity_residual(x)
    violation = problem.constraint_violation(x)
    stage = len(statuses) - 1
    if violation > feasibility_tol:
        raise MPCCSolveError(method, stage, "constraint check failed", parameter,
                             f"the point violates the smooth constraints by {violation:.3g} "
                             f"(> feasibility_tol {feasibility_tol:.3g})")
    if residual > complementarity_tol:
        raise MPCCSolveError(method, stage, "complementarity check failed", parameter,
                             f"max|min(G, H)| = {residual:.3g} > complementarity_tol "
                             f"{complementarity_tol:.3g}")
    return MPCCResult(
        x=x, objective=problem.objective(x), sigma=sigma, penalty=penalty,
        complementarity_residual=residual, constraint_violation=violation,
        iterations=len(statuses), statuses=tuple(statuses),
        wall_time=time.perf_counter() - t0, method=method, _index=problem._index(),
        polished=polished,
    )


# -- Scholtes relaxation ---------------------------------------------------------------------


def scholtes_program(problem: MPCC, sigma: float) -> MathematicalProgram:
    """Clone of ``problem.prog`` with ``G >= 0``, ``H >= 0`` and ``G_i H_i <= sigma``."""
    sigma = _positive(sigma, "sigma")
    prog = problem.prog.Clone()
    _add_pair_bounds(prog, problem)
    for g, h, name in problem.pairs:
        prog.AddConstraint(g * h <= sigma).evaluator().set_description(f"{name}.GH<=sigma")
    return prog


def polish_program(problem: MPCC, x: ArrayLike) -> MathematicalProgram:
    """The tightened NLP at ``x``: clone of ``problem.prog`` with ``G >= 0``, ``H >= 0`` and, in
    every pair, the member that is smaller at ``x`` fixed to zero.

    Its feasible points are feasible for the MPCC (one branch of each pair), so a solution is an
    exactly complementary local point; near a relaxed solution whose pairs are not both nearly
    zero it is the branch the relaxation converges to (the TNLP of Scheel and Scholtes, 2000).
    """
    x = problem.check_x(x)
    G, H = problem.evaluate_pairs(x)
    prog = problem.prog.Clone()
    _add_pair_bounds(prog, problem)
    for (g, h, name), gi, hi in zip(problem.pairs, G, H, strict=True):
        fixed, label = (g, "G") if gi <= hi else (h, "H")
        prog.AddConstraint(fixed == 0).evaluator().set_description(f"{name}.{label}==0")
    return prog


def solve_scholtes(problem: MPCC, x0: ArrayLike, sigma0: float = 1.0, shrink: float = 0.1,
                   sigma_min: float = 1e-9, solver: str = "ipopt", *,
                   complementarity_tol: float = 1e-6, feasibility_tol: float = 1e-6,
                   max_retries: int = 2, polish: bool = True,
                   solver_options: SolverOptions | None = None) -> MPCCResult:
    """Scholtes' relaxation with sigma-continuation, and an active-set polish.

    Solves ``min f(x)`` s.t. the smooth constraints, ``G >= 0``, ``H >= 0``, ``G_i H_i <= sigma``
    for ``sigma = sigma0, sigma0*shrink, ...`` down to ``sigma_min``, each NLP warm-started from
    the previous solution. Stops early at a stage whose solution has complementarity residual
    at most ``complementarity_tol`` while every product constraint is inactive
    (``G_i H_i <= sigma / 2``): that point is stationary for the NLP without the products, a
    relaxation of the MPCC, and (up to the residual) feasible for the MPCC, so shrinking sigma
    further would not move it. Otherwise the schedule runs to ``sigma_min``, whose solution must
    pass the acceptance tests (at an active product the objective error is ``O(sigma)``). If a
    stage after the first fails, sigma is moved back halfway (geometrically) towards the last
    successful value, at most ``max_retries`` times in a row. If the last stage's point still
    misses ``complementarity_tol`` (at ``sigma_min`` a pair can keep ``min(G, H)`` near
    ``sigma / max(G, H)``), ``polish`` solves :func:`polish_program` from it once and keeps the
    answer if that NLP succeeds with a smaller residual.

    Parameters
    ----------
    problem : MPCC
        The problem; not modified.
    x0 : array_like
        Start, one value per decision variable of ``problem.prog``.
    sigma0, shrink, sigma_min : float
        Schedule: ``sigma0 >= sigma_min > 0`` and ``0 < shrink < 1``.
    solver : {"ipopt", "snopt"}
        NLP solver of the stages.
    complementarity_tol, feasibility_tol : float
        Acceptance tests of the final point: ``max|min(G, H)|`` and the largest violation of
        the smooth constraints.
    max_retries : int
        Consecutive retries of a failed stage with a larger sigma.
    polish : bool
        Try the active-set polish when the last stage misses ``complementarity_tol``.
    solver_options : SolverOptions, optional
        Passed to every solve, over our defaults (IPOPT ``bound_relax_factor = 0``; SNOPT
        ``Major feasibility tolerance = 1e-9``).

    Returns
    -------
    MPCCResult

    Raises
    ------
    ValueError
        On bad arguments or a problem without pairs.
    MPCCSolveError
        If the first stage fails, a later stage fails ``max_retries + 1`` times in a row, or
        the final point fails the acceptance tests.
    """
    t0 = time.perf_counter()
    problem._require_pairs()
    x = problem.check_x(x0, "x0")
    sigma0 = _positive(sigma0, "sigma0")
    sigma_min = _positive(sigma_min, "sigma_min")
    if sigma_min > sigma0:
        raise ValueError(f"sigma_min ({sigma_min:g}) must not exceed sigma0 ({sigma0:g})")
    shrink = float(shrink)
    if not 0.0 < shrink < 1.0:
        raise ValueError(f"shrink must lie in (0, 1); got {shrink!r}")
    if int(max_retries) != max_retries or max_retries < 0:
        raise ValueError(f"max_retries must be a non-negative integer; got {max_retries!r}")
    complementarity_tol = _positive(complementarity_tol, "complementarity_tol")
    feasibility_tol = _positive(feasibility_tol, "feasibility_tol")
    nlp = _make_solver(solver)
    opts = _options(nlp, solver_options)
    n = problem.prog.num_vars()

    statuses: list[str] = []
    sigma, last_good, retries = sigma0, math.nan, 0
    while True:
        prog = scholtes_program(problem, sigma)
        result = nlp.Solve(prog, x, opts)
        status = _status(result)
        statuses.append(status)
        if not result.is_success():
            if math.isnan(last_good) or retries >= max_retries:
                raise MPCCSolveError("scholtes", len(statuses) - 1, status, sigma,
                                     "the relaxed NLP was not solved"
                                     + ("" if math.isnan(last_good) else
                                        f" after {retries} retries with a larger sigma"))
            retries += 1
            sigma = math.sqrt(last_good * sigma)
            continue
        x = np.asarray(result.get_x_val(), dtype=float)[:n]
        last_good, retries = sigma, 0
        G, H = problem.evaluate_pairs(x)
        feasible = float(np.max(np.abs(np.minimum(G, H)))) <= complementarity_tol
        if sigma <= sigma_min or (feasible and float(np.max(G * H)) <= 0.5 * sigma):
            break
        sigma *= shrink
        if sigma <= sigma_min * (1.0 + 1e-6):        # no extra stage for a rounding residue
            sigma = sigma_min
    polished = False
    residual = problem.complementarity_residual(x)
    if polish and residual > complementarity_tol:
        result = nlp.Solve(polish_program(problem, x), x, opts)
        statuses.append(f"polish: {_status(result)}")
        if result.is_success():
            xp = np.asarray(result.get_x_val(), dtype=float)[:n]
            if problem.complementarity_residual(xp) < residual:
                x, polished = xp, True
    return _finish(problem, "scholtes", x, sigma=sigma, penalty=math.nan, statuses=statuses,
                   t0=t0, complementarity_tol=complementarity_tol,
                   feasibility_tol=feasibility_tol, parameter=sigma, polished=polished)


# -- exact penalty ----------------------------------------------------------------------------


def penalty_program(problem: MPCC, rho: float) -> MathematicalProgram:
    """Clone of ``problem.prog`` with ``G >= 0``, ``H >= 0`` and cost ``+ rho * sum G_i H_i``."""
    rho = _positive(rho, "rho")
    prog = problem.prog.Clone()
    _add_pair_bounds(prog, problem)
    total = sum((g * h for g, h, _ in problem.pairs), Expression(0.0))
    prog.AddCost(rho * total)
    return prog


def solve_penalty(problem: MPCC, x0: ArrayLike, rho0: float = 1.0, growth: float = 10.0,
                  rho_max: float = 1e8, solver: str = "ipopt", *,
                  complementarity_tol: float = 1e-6, feasibility_tol: float = 1e-6,
                  solver_options: SolverOptions | None = None) -> MPCCResult:
    """Exact-penalty method: ``min f + rho * sum_i G_i H_i`` s.t. smooth constraints, ``G, H >= 0``.

    ``G_i H_i >= 0`` on the constraint set, so the penalty is an l1-type exact penalty of the
    complementarity: beyond a finite ``rho`` (above the MPCC multipliers of the pairs) a
    strongly stationary point of the MPCC is stationary for the penalised NLP with zero residual.
    ``rho`` grows by ``growth`` from ``rho0`` until the residual is at most
    ``complementarity_tol``; each NLP is warm-started from the previous solution.

    Raises
    ------
    ValueError
        On bad arguments or a problem without pairs.
    MPCCSolveError
        If a stage fails, ``rho`` would exceed ``rho_max`` before complementarity holds, or the
        final point fails the acceptance tests.
    """
    t0 = time.perf_counter()
    problem._require_pairs()
    x = problem.check_x(x0, "x0")
    rho0 = _positive(rho0, "rho0")
    rho_max = _positive(rho_max, "rho_max")
    if rho_max < rho0:
        raise ValueError(f"rho_max ({rho_max:g}) must not be below rho0 ({rho0:g})")
    growth = float(growth)
    if not (math.isfinite(growth) and growth > 1.0):
        raise ValueError(f"growth must be a finite number above 1; got {growth!r}")
    complementarity_tol = _positive(complementarity_tol, "complementarity_tol")
    feasibility_tol = _positive(feasibility_tol, "feasibility_tol")
    nlp = _make_solver(solver)
    opts = _options(nlp, solver_options)
    n = problem.prog.num_vars()

    statuses: list[str] = []
    rho = rho0
    while True:
        result = nlp.Solve(penalty_program(problem, rho), x, opts)
        status = _status(result)
        statuses.append(status)
        if not result.is_success():
            raise MPCCSolveError("penalty", len(statuses) - 1, status, rho,
                                 "the penalised NLP was not solved")
        x = np.asarray(result.get_x_val(), dtype=float)[:n]
        if problem.complementarity_residual(x) <= complementarity_tol or rho >= rho_max:
            break
        rho = min(rho * growth, rho_max)
    return _finish(problem, "penalty", x, sigma=math.nan, penalty=rho, statuses=statuses, t0=t0,
                   complementarity_tol=complementarity_tol, feasibility_tol=feasibility_tol,
                   parameter=rho)


# -- exact complementarity under SNOPT ------------------------------------------------------


def build_lcc_program(problem: MPCC) -> tuple[MathematicalProgram, NDArray[np.object_]]:
    """Clone of ``problem.prog`` with slacks ``s = G(x)``, ``t = H(x)`` and ``0 <= s _|_ t >= 0``.

    Each pair gets its own ``LinearComplementarityConstraint`` on ``(s_i, t_i)`` with
    ``M = [[0, 1], [1, 0]]``, ``q = 0``; linear ``G_i``/``H_i`` give linear equalities.

    Returns
    -------
    prog : MathematicalProgram
        The new program; its first decision variables are those of ``problem.prog``.
    slacks : ndarray of Variable, shape (num_pairs, 2)
        ``(s_i, t_i)`` per pair.
    """
    problem._require_pairs()
    prog = problem.prog.Clone()
    slacks = prog.NewContinuousVariables(problem.num_pairs, 2, "st")
    for i, (g, h, name) in enumerate(problem.pairs):
        prog.AddConstraint(slacks[i, 0] == g).evaluator().set_description(f"{name}.s=G")
        prog.AddConstraint(slacks[i, 1] == h).evaluator().set_description(f"{name}.t=H")
        prog.AddLinearComplementarityConstraint(_LCC_M, np.zeros(2), slacks[i]) \
            .evaluator().set_description(f"{name}.s_|_t")
    return prog, slacks


def solve_snopt_lcc(problem: MPCC, x0: ArrayLike, *, complementarity_tol: float = 1e-6,
                    feasibility_tol: float = 1e-6,
                    solver_options: SolverOptions | None = None) -> MPCCResult:
    """One SNOPT solve of the exact MPCC, via Drake's ``LinearComplementarityConstraint``.

    The complementarity is not relaxed (see :func:`build_lcc_program`), so SNOPT faces the
    MFCQ-free problem directly: its SQP with elastic mode often copes, but it may stop with
    "nonlinear infeasibilities minimized" (SNOPT info 13) at a feasible point or wander to a
    non-optimal corner. The slacks start at ``G(x0)``, ``H(x0)``. The default tolerance is
    SNOPT's own feasibility tolerance (1e-6).

    Raises
    ------
    ValueError
        On bad arguments or a problem without pairs.
    MPCCSolveError
        If SNOPT does not report success, or the point fails the acceptance tests.
    """
    t0 = time.perf_counter()
    x = problem.check_x(x0, "x0")
    complementarity_tol = _positive(complementarity_tol, "complementarity_tol")
    feasibility_tol = _positive(feasibility_tol, "feasibility_tol")
    snopt = _make_solver("snopt")
    opts = _options(snopt, solver_options, relaxed=False)
    prog, slacks = build_lcc_program(problem)
    G, H = problem.evaluate_pairs(x)
    guess = np.empty(prog.num_vars())
    guess[prog.FindDecisionVariableIndices(problem.prog.decision_variables())] = x
    guess[prog.FindDecisionVariableIndices(slacks[:, 0])] = G
    guess[prog.FindDecisionVariableIndices(slacks[:, 1])] = H
    result = snopt.Solve(prog, guess, opts)
    status = _status(result)
    if not result.is_success():
        raise MPCCSolveError("snopt_lcc", 0, status, math.nan,
                             "SNOPT did not solve the exact complementarity program")
    xs = np.asarray(result.get_x_val(), dtype=float)[: problem.prog.num_vars()]
    return _finish(problem, "snopt_lcc", xs, sigma=0.0, penalty=math.nan, statuses=[status],
                   t0=t0, complementarity_tol=complementarity_tol,
                   feasibility_tol=feasibility_tol, parameter=math.nan)
