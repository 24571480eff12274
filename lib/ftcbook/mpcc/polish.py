"""The active-set polish of an MPCC point: fix one member of every pair to zero and solve the
resulting branch NLP (a piece of the tightened NLP, TNLP, of Scheel and Scholtes, 2000).

Its feasible points are feasible for the MPCC (one branch of each pair), so a solution is an
exactly complementary local point; near a relaxed solution whose pairs are not both nearly zero it
is the branch the relaxation converges to. By default the member that is smaller at ``x`` is
fixed; at a biactive pair a multiplier sign tells which branch descends (release the member whose
multiplier is negative, see :func:`branch_from_multipliers`), which is how the certification of
:mod:`~ftcbook.mpcc.certify` leaves a C- or M-stationary point that is not S-stationary.
:func:`~ftcbook.mpcc.scholtes.solve_scholtes` ends with the default polish when the last relaxed
point still misses the complementarity tolerance.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.solvers import MathematicalProgram

from ftcbook.book.checks import finite_vector
from ftcbook.mpcc.program import MPCC, add_pair_bounds

if TYPE_CHECKING:
    from ftcbook.mpcc.stages import Stages

__all__ = ["branch_from_multipliers", "polish_point", "polish_program"]


def polish_program(problem: MPCC, x: ArrayLike,
                   fix_g: ArrayLike | None = None) -> MathematicalProgram:
    """The branch NLP at ``x``: clone of ``problem.prog`` with ``G >= 0``, ``H >= 0`` and, in
    every pair, one member fixed to zero: ``G_i`` where ``fix_g[i]`` is true, else ``H_i``
    (default: the member that is smaller at ``x``).

    Raises
    ------
    ValueError
        On a bad ``x`` or a ``fix_g`` that is not one flag per pair.
    """
    x = problem.check_x(x)
    G, H = problem.evaluate_pairs(x)
    if fix_g is None:
        flags = G <= H
    else:
        flags = np.asarray(fix_g)
        if flags.shape != (problem.num_pairs,) or flags.dtype != bool:
            raise ValueError(f"fix_g must be {problem.num_pairs} booleans (one per pair); got "
                             f"{np.shape(fix_g)} of {flags.dtype}")
    prog = problem.prog.Clone()
    add_pair_bounds(prog, problem)
    for (g, h, name), fg in zip(problem.pairs, flags, strict=True):
        fixed, label = (g, "G") if fg else (h, "H")
        prog.AddConstraint(fixed == 0).evaluator().set_description(f"{name}.{label}==0")
    return prog


def branch_from_multipliers(G: ArrayLike, H: ArrayLike, gamma: ArrayLike, nu: ArrayLike,
                            biactive_tol: float) -> NDArray[np.bool_]:
    """Which member to fix per pair (True: ``G``) for a descending polish.

    Away from ``I_0`` the smaller member. On ``I_0`` (both members at most ``biactive_tol``)
    the member with the larger multiplier stays fixed and the other is released: a negative
    ``nu_i`` means ``f`` decreases as ``H_i`` grows (first order), so ``G_i`` is fixed
    (Scheel & Scholtes 2000, Sec. 2: the sign conditions of S-stationarity on ``I_0``).
    """
    G, H = finite_vector(G, "G"), finite_vector(H, "H", None)
    gamma, nu = finite_vector(gamma, "gamma", G.size), finite_vector(nu, "nu", G.size)
    flags = G <= H
    both = (G <= biactive_tol) & (H <= biactive_tol)
    flags[both] = nu[both] < gamma[both]
    return flags


def polish_point(stages: Stages, x: ArrayLike,
                 fix_g: ArrayLike | None = None) -> tuple[NDArray[np.float64], bool]:
    """Solve :func:`polish_program` at ``x`` once, warm-started at ``x``.

    Returns the polished point and True if that NLP succeeds with a complementarity residual
    below ``x``'s or within ``stages.complementarity_tol``, else ``x`` and False. The solve's
    status is recorded as ``"polish: ..."`` in ``stages``.
    """
    problem = stages.problem
    x = problem.check_x(x)
    xp, _ = stages.solve(polish_program(problem, x, fix_g), x, label="polish: ")
    if xp is None:
        return x, False
    residual = problem.complementarity_residual(xp)
    if residual < problem.complementarity_residual(x) or residual <= stages.complementarity_tol:
        return xp, True
    return x, False
