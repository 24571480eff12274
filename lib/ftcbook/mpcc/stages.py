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
from ftcbook.mpcc.program import MPCC
from ftcbook.mpcc.result import MPCCResult, MPCCSolveError

__all__ = ["Stages", "add_pair_bounds", "make_solver", "positive", "solver_options", "status"]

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


def add_pair_bounds(prog: MathematicalProgram, problem: MPCC) -> None:
    """Add ``G_i >= 0`` and ``H_i >= 0`` of every pair of ``problem`` to ``prog``."""
    for g, h, name in problem.pairs:
        prog.AddConstraint(g >= 0).evaluator().set_description(f"{name}.G>=0")
        prog.AddConstraint(h >= 0).evaluator().set_description(f"{name}.H>=0")


@dataclass
class Stages:
    """The NLP solves of one run of an MPCC method, and the acceptance tests of its answer.

    Build with :meth:`start`; :meth:`solve` runs one stage and records its status;
    :meth:`finish` checks the final point and packages it.
    """

    problem: MPCC
    method: str
    solver: SolverInterface
    options: SolverOptions
    complementarity_tol: float
    feasibility_tol: float
    t0: float
    statuses: list[str] = field(default_factory=list)

    @classmethod
    def start(cls, problem: MPCC, method: str, solver: str, user_options: SolverOptions | None,
              complementarity_tol: float, feasibility_tol: float, t0: float,
              relaxed: bool = True) -> Stages:
        """Validate the tolerances and options and make the solver (``t0``: the run's start)."""
        complementarity_tol = positive(complementarity_tol, "complementarity_tol")
        feasibility_tol = positive(feasibility_tol, "feasibility_tol")
        t0 = finite(t0, "t0")
        nlp = make_solver(solver)
        opts = solver_options(nlp, user_options, relaxed=relaxed)
        return cls(problem, method, nlp, opts, complementarity_tol, feasibility_tol, t0)

    def solve(self, prog: MathematicalProgram, guess: ArrayLike,
              label: str = "") -> tuple[NDArray[np.float64] | None, str]:
        """Solve one stage from ``guess``; record ``label`` + its status.

        Returns the values of ``problem.prog``'s decision variables (the first of ``prog``), or
        None if the solver did not report success, and the status.
        """
        guess = finite_vector(guess, "guess", prog.num_vars())
        with no_system_exit("the MPCC stage solver"):
            result = self.solver.Solve(prog, guess, self.options)
        text = status(result)
        self.statuses.append(label + text)
        if not result.is_success():
            return None, text
        return np.asarray(result.get_x_val(), dtype=float)[: self.problem.prog.num_vars()], text

    def fail(self, what: str, parameter: float, detail: str) -> MPCCSolveError:
        """The error of the last stage: its status or failed check ``what``, its relaxation or
        penalty ``parameter``, and a ``detail`` sentence."""
        return MPCCSolveError(self.method, len(self.statuses) - 1, what, parameter, detail)

    def finish(self, x: NDArray[np.float64], *, sigma: float, penalty: float, parameter: float,
               polished: bool = False) -> MPCCResult:
        """Check the final point against the original MPCC and package it.

        Raises
        ------
        MPCCSolveError
            If ``x`` violates the smooth constraints by more than ``feasibility_tol`` or misses
            complementarity by more than ``complementarity_tol``.
        """
        problem = self.problem
        residual = problem.complementarity_residual(x)
        violation = problem.constraint_violation(x)
        if violation > self.feasibility_tol:
            raise self.fail("constraint check failed", parameter,
                            f"the point violates the smooth constraints by {violation:.3g} "
                            f"(> feasibility_tol {self.feasibility_tol:.3g})")
        if residual > self.complementarity_tol:
            raise self.fail("complementarity check failed", parameter,
                            f"max|min(G, H)| = {residual:.3g} > complementarity_tol "
                            f"{self.complementarity_tol:.3g}")
        return MPCCResult(
            x=x, objective=problem.objective(x), sigma=sigma, penalty=penalty,
            complementarity_residual=residual, constraint_violation=violation,
            iterations=len(self.statuses), statuses=tuple(self.statuses),
            wall_time=time.perf_counter() - self.t0, method=self.method,
            _index=problem._index(), polished=polished,
        )
