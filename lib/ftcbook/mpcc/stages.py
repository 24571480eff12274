"""The NLP solves every MPCC method makes: the solver and its options, the status of each solve,
and the acceptance tests of the final point against the original program.

:class:`Stages` is one method's run: it validates the tolerances, makes the solver, solves the
stage NLPs warm-started by the caller, records each status, and :meth:`Stages.finish` checks the
last point (smooth constraints and complementarity) and packages it as an :class:`MPCCResult`.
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

from ftcbook.book.checks import finite, finite_vector, no_system_exit
from ftcbook.mpcc.certify import certify
from ftcbook.mpcc.program import MPCC, add_pair_bounds
from ftcbook.mpcc.result import MPCCResult, MPCCSolveError
from ftcbook.mpcc.stationarity import Stationarity

__all__ = ["DEFAULT_TIME_LIMIT", "Stages", "add_pair_bounds", "make_solver", "positive",
           "solver_options", "status", "time_limit_value"]

DEFAULT_TIME_LIMIT = 60.0
"""Default wall-clock limit of one run of a method, seconds."""

_SOLVERS = {"ipopt": IpoptSolver, "snopt": SnoptSolver}
_IPOPT_DEFAULTS: dict[str, float] = {"bound_relax_factor": 0.0}
_SNOPT_DEFAULTS: dict[str, float] = {"Major feasibility tolerance": 1e-9}


def make_solver(solver: str) -> SolverInterface:
    """The Drake solver named ``"ipopt"`` or ``"snopt"``.

    Raises
    ------
    ValueError
        On another name.
    RuntimeError
        If this Drake build lacks the solver.
    """
    if not isinstance(solver, str) or solver.lower() not in _SOLVERS:
        raise ValueError(f"solver must be one of {sorted(_SOLVERS)}; got {solver!r}")
    s = _SOLVERS[solver.lower()]()
    if not (s.available() and s.enabled()):
        raise RuntimeError(f"{solver} is not available/enabled in this Drake build")
    return s


def solver_options(solver: SolverInterface, user: SolverOptions | None,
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


def status(result: MathematicalProgramResult) -> str:
    """Drake's ``SolutionResult`` name plus the solver's own status (SNOPT info, IPOPT text)."""
    name = result.get_solution_result().name
    details = result.get_solver_details()
    if hasattr(details, "info"):                               # SNOPT
        return f"{name} (SNOPT info {details.info})"
    if hasattr(details, "ConvertStatusToString"):              # IPOPT
        return f"{name} (IPOPT {details.ConvertStatusToString()})"
    return name


def positive(value: float, name: str) -> float:
    """``value`` as a float, or ValueError unless it is positive and finite."""
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a positive finite number; got {value!r}")
    return v


def time_limit_value(value: float | None) -> float | None:
    """``value`` as a float, or None; ValueError unless it is None or positive and finite."""
    return None if value is None else positive(value, "time_limit")


def _with_time(options: SolverOptions, solver: SolverInterface,
               remaining: float) -> SolverOptions:
    """A copy of ``options`` with the solver's wall-clock limit set to ``remaining`` seconds
    (IPOPT ``max_wall_time``, SNOPT ``Time limit``) unless the caller set one."""
    sid = solver.solver_id()
    key = "max_wall_time" if sid == IpoptSolver.id() else "Time limit"
    opts = SolverOptions()
    for solver_name, entries in options.options.items():
        for k, value in entries.items():
            opts.SetOption(SolverId(solver_name), k, value)
    if key not in options.options.get(sid.name(), {}):
        opts.SetOption(sid, key, max(float(remaining), 1e-3))
    return opts


@dataclass
class Stages:
    """The NLP solves of one run of an MPCC method, and the acceptance tests of its answer.

    Build with :meth:`start`; :meth:`solve` runs one stage, records its status and keeps the
    last point that met both tolerances (:attr:`accepted`); :meth:`finish` checks the final
    point (or falls back to the accepted one), certifies its stationarity
    (:func:`~ftcbook.mpcc.certify.certify`) and packages it.
    """

    problem: MPCC
    method: str
    solver: SolverInterface
    options: SolverOptions
    complementarity_tol: float
    feasibility_tol: float
    t0: float
    time_limit: float | None = DEFAULT_TIME_LIMIT
    statuses: list[str] = field(default_factory=list)
    solutions: list[NDArray[np.float64] | None] = field(default_factory=list)
    accepted: tuple[NDArray[np.float64], float, float, int] | None = None
    """``(x, sigma, penalty, stage)`` of the last stage whose point met both tolerances."""

    @classmethod
    def start(cls, problem: MPCC, method: str, solver: str, user_options: SolverOptions | None,
              complementarity_tol: float, feasibility_tol: float, t0: float,
              relaxed: bool = True, time_limit: float | None = DEFAULT_TIME_LIMIT) -> Stages:
        """Validate the tolerances, options and ``time_limit`` (seconds for the whole run from
        ``t0``, or None) and make the solver."""
        complementarity_tol = positive(complementarity_tol, "complementarity_tol")
        feasibility_tol = positive(feasibility_tol, "feasibility_tol")
        t0 = finite(t0, "t0")
        time_limit = time_limit_value(time_limit)
        nlp = make_solver(solver)
        opts = solver_options(nlp, user_options, relaxed=relaxed)
        return cls(problem, method, nlp, opts, complementarity_tol, feasibility_tol, t0,
                   time_limit)

    def elapsed(self) -> float:
        """Seconds since the run's start."""
        return time.perf_counter() - self.t0

    def _time_error(self) -> MPCCSolveError:
        return MPCCSolveError(self.method, len(self.statuses), "time limit", math.nan,
                              f"{self.elapsed():.3g} s spent, time_limit {self.time_limit:g} s")

    def solve(self, prog: MathematicalProgram, guess: ArrayLike, label: str = "", *,
              sigma: float = math.nan,
              penalty: float = math.nan) -> tuple[NDArray[np.float64] | None, str]:
        """Solve one stage from ``guess``; record ``label`` + its status.

        Returns the values of ``problem.prog``'s decision variables (the first of ``prog``), or
        None if the solver did not report success, and the status. A point that meets both
        tolerances becomes :attr:`accepted` (with the stage's ``sigma`` / ``penalty``).

        Raises
        ------
        MPCCSolveError
            With status ``"time limit"`` if the run's ``time_limit`` is spent before the solve,
            or the solve fails after spending it.
        """
        guess = finite_vector(guess, "guess", prog.num_vars())
        opts = self.options
        if self.time_limit is not None:
            if self.elapsed() >= self.time_limit:
                raise self._time_error()
            opts = _with_time(self.options, self.solver, self.time_limit - self.elapsed())
        with no_system_exit("the MPCC stage solver"):
            result = self.solver.Solve(prog, guess, opts)
        text = status(result)
        self.statuses.append(label + text)
        if not result.is_success():
            self.solutions.append(None)
            if self.time_limit is not None and self.elapsed() >= self.time_limit:
                raise self._time_error()
            return None, text
        x = np.asarray(result.get_x_val(), dtype=float)[: self.problem.prog.num_vars()]
        self.solutions.append(x)
        if self.check(x) is None:
            self.accepted = (x, sigma, penalty, len(self.statuses) - 1)
        return x, text

    def fail(self, what: str, parameter: float, detail: str) -> MPCCSolveError:
        """The error of the last stage: its status or failed check ``what``, its relaxation or
        penalty ``parameter``, and a ``detail`` sentence."""
        return MPCCSolveError(self.method, len(self.statuses) - 1, what, parameter, detail)

    def check(self, x: NDArray[np.float64]) -> tuple[str, str] | None:
        """None if ``x`` meets both tolerances, else the failed check and a sentence."""
        problem = self.problem
        violation = problem.constraint_violation(x)
        if violation > self.feasibility_tol:
            return ("constraint check failed",
                    f"the point violates the smooth constraints by {violation:.3g} "
                    f"(> feasibility_tol {self.feasibility_tol:.3g})")
        residual = problem.complementarity_residual(x)
        if residual > self.complementarity_tol:
            return ("complementarity check failed",
                    f"max|min(G, H)| = {residual:.3g} > complementarity_tol "
                    f"{self.complementarity_tol:.3g}")
        return None

    def finish(self, x: NDArray[np.float64], *, sigma: float, penalty: float, parameter: float,
               polished: bool = False, failure: MPCCSolveError | None = None) -> MPCCResult:
        """Check the final point against the original MPCC, certify it and package it.

        A point that fails the checks is replaced by :attr:`accepted`, the last stage's point
        that met them, when there is one. The point's stationarity is then certified by
        :func:`~ftcbook.mpcc.certify.certify` (polished when below the method's promise).

        Raises
        ------
        MPCCSolveError
            ``failure`` (a later stage's error) or the failed check if the point misses a
            tolerance and no stage met them; ``"not stationary (<kind>)"`` if neither the point
            nor its polish reaches the method's promise.
        """
        x = self.problem.check_x(x, "x")
        failed = self.check(x)
        if failed is not None:
            if self.accepted is None:
                raise failure if failure is not None else self.fail(*failed[:1], parameter,
                                                                    failed[1])
            x, sigma, penalty, _ = self.accepted
            parameter = sigma if self.method == "scholtes" else penalty
        x, stationarity, upgraded = certify(self, x, parameter)
        return self._result(x, stationarity, sigma, penalty, polished or upgraded)

    def _result(self, x: NDArray[np.float64], stationarity: Stationarity, sigma: float,
                penalty: float, polished: bool) -> MPCCResult:
        problem = self.problem
        produced = [k for k, s in enumerate(self.solutions)
                    if s is not None and np.array_equal(s, x)]
        return MPCCResult(
            x=x, objective=problem.objective(x), sigma=sigma, penalty=penalty,
            complementarity_residual=problem.complementarity_residual(x),
            constraint_violation=problem.constraint_violation(x),
            iterations=len(self.statuses), statuses=tuple(self.statuses),
            wall_time=time.perf_counter() - self.t0, method=self.method,
            stationarity=stationarity, _index=problem._index(), polished=polished,
            stage=produced[-1] if produced else -1,
        )
