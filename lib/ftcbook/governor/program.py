"""The convex core of the governor (22) as a Drake ``MathematicalProgram``, and what the programs
built on it share: the mapped points as variables, start vectors, warm starts, IPOPT options.

The core holds the inputs ``u_0..u_{Np-1}`` and states ``x_1..x_Np``, the dynamics (18) as
linear equalities, the bounds (22b) (and an optional input-rate bound), the cost (22a) and the
mapped points (20) as linear expressions. The exclusion constraints are added by
:mod:`ftcbook.governor.pointwise` (facets at the slow samples), :mod:`ftcbook.governor.dual`
(the dual of the LP (25) on every segment) and :mod:`ftcbook.governor.mpcc_route` (the KKT
conditions (27) of (25)).
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.solvers import IpoptSolver, MathematicalProgram, SolverOptions

from ftcbook.book.checks import finite_array, no_system_exit
from ftcbook.governor.step import StepProblem


def quiet_symbolic(fn):
    """numpy emits spurious 'invalid value' warnings on object arrays of Drake expressions;
    a Drake assertion (``SystemExit``) becomes :class:`ftcbook.book.checks.SolverExit`."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with np.errstate(invalid="ignore"), no_system_exit("Drake"):
            return fn(*args, **kwargs)

    return wrapper


@quiet_symbolic
def base_program(step: StepProblem) -> tuple[MathematicalProgram, NDArray, NDArray, list]:
    """The governor (22) without exclusion: returns the program, the input and state variables
    ``U`` (Np, m), ``X`` (Np, n) and the mapped points ``xi[l][i]`` as expressions (20)."""
    n, m, Np = step.n, step.m, step.Np
    prog = MathematicalProgram()
    U = prog.NewContinuousVariables(Np, m, "u")
    X = prog.NewContinuousVariables(Np, n, "x")
    prog.AddBoundingBoxConstraint(-step.u_bound, step.u_bound, U.reshape(-1))
    prog.AddBoundingBoxConstraint(-step.x_bound, step.x_bound, X.reshape(-1))
    Ab, Bb = step.model.A_slow, step.model.B_slow
    prev = step.x0
    for ell in range(Np):
        # (18): x_{l+1} = A_slow x_l + B_slow u_l
        rhs = Ab @ prev + Bb @ U[ell]
        prog.AddLinearEqualityConstraint(X[ell] - rhs, np.zeros(n))
        prev = X[ell]
        prog.AddQuadraticErrorCost(step.Q * np.eye(n), step.r_x[ell], X[ell])
        if step.R > 0:
            prog.AddQuadraticErrorCost(step.R * np.eye(m), step.r_u[ell], U[ell])
    if step.du_bound is not None:
        prevs = ([step.u_prev] if step.u_prev is not None else []) + [U[ell] for ell in range(Np)]
        for a, b in itertools.pairwise(prevs):
            e = b - a
            for k in range(m):
                prog.AddLinearConstraint(e[k], -step.du_bound, step.du_bound)
    states = [step.x0] + [X[ell] for ell in range(Np - 1)]
    xi = [[step.theta[i] @ states[ell] + step.phi[i] @ U[ell] for i in range(step.S)]
          for ell in range(Np)]
    return prog, U, X, xi


@quiet_symbolic
def lifted_program(step: StepProblem,
                   start: NDArray) -> tuple[MathematicalProgram, NDArray, dict, NDArray, list,
                                            list]:
    """:func:`base_program` with the mapped points as variables ``XI[l, i]`` tied by linear
    equalities, so that the bilinear terms of the dual and MPCC forms stay two-dimensional.

    Returns the program, ``U``, ``XI``, the mapped points ``xi_w`` of the plan ``start``, the
    warm-start pairs ``(variables, values)`` of ``U``, ``X`` and ``XI`` at ``start``, and the
    states ``x_0..x_{Np-1}`` (``x_0`` data, then variables).
    """
    prog, U, X, xi = base_program(step)
    xi_w = step.mapped(start)
    init_pairs = [(U, start), (X, step.states(start)[1:])]
    pdim = step.theta[0].shape[0]
    XI = {}
    for ell in range(step.Np):
        for i in range(step.S):
            v = prog.NewContinuousVariables(pdim, f"xi_{ell}_{i}")
            prog.AddLinearEqualityConstraint(v - xi[ell][i], np.zeros(pdim))
            XI[ell, i] = v
            init_pairs.append((v, xi_w[ell, i]))
    return prog, U, XI, xi_w, init_pairs, [step.x0] + [X[ell] for ell in range(step.Np - 1)]


def initial_vector(prog: MathematicalProgram, init_pairs: list) -> NDArray[np.float64]:
    """The start vector of ``prog``: zeros, with the given ``(variables, values)`` pairs set."""
    init = np.zeros(prog.num_vars())
    for var, val in init_pairs:
        prog.SetDecisionVariableValueInVector(var, np.asarray(val, dtype=float), init)
    return init


def ipopt_options() -> SolverOptions:
    """IPOPT quiet, ``tol = 1e-8``, at most 300 iterations (the dual NLP and Scholtes' stages)."""
    opts = SolverOptions()
    sid = IpoptSolver().solver_id()
    opts.SetOption(sid, "print_level", 0)
    opts.SetOption(sid, "tol", 1e-8)
    opts.SetOption(sid, "max_iter", 300)
    return opts


def warm_start(step: StepProblem, U_warm: ArrayLike | None) -> NDArray[np.float64]:
    """The warm start ``U_warm`` as an (Np, m) array; the input targets ``r_u`` by default."""
    return step.r_u if U_warm is None else finite_array(U_warm, "U_warm").reshape(step.r_u.shape)
