"""First-order data of an MPCC at a point: the cost gradient, every constraint row of the
smooth program with its bounds and gradient, and the pairs with their Jacobians.

The stationarity tests of :mod:`~ftcbook.mpcc.stationarity` are linear algebra on these
arrays. Linear constraints (bounding boxes, linear (in)equalities) give their matrix directly;
every other cost or constraint is differentiated by forward-mode automatic differentiation
(Drake's ``AutoDiffXd`` through the evaluator's ``Eval``); the pairs by
:meth:`~ftcbook.mpcc.program.MPCC.pair_jacobians`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.solvers import Binding, LinearConstraint, MathematicalProgram

from ftcbook.mpcc.program import MPCC

__all__ = ["Linearisation", "linearise"]


@dataclass(frozen=True)
class Linearisation:
    """The MPCC's values and gradients at ``x``.

    Attributes
    ----------
    x : ndarray, shape (n,)
    grad_f : ndarray, shape (n,)
        Gradient of the total cost.
    values, lower, upper : ndarray, shape (m,)
        Every constraint row of ``problem.prog`` (bindings in ``GetAllConstraints`` order, rows
        in order) with its bounds (infinite where absent).
    jacobian : ndarray, shape (m, n)
        Their gradients.
    G, H : ndarray, shape (p,)
        The pair members.
    JG, JH : ndarray, shape (p, n)
        Their Jacobians.
    """

    x: NDArray[np.float64]
    grad_f: NDArray[np.float64]
    values: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    jacobian: NDArray[np.float64]
    G: NDArray[np.float64]
    H: NDArray[np.float64]
    JG: NDArray[np.float64]
    JH: NDArray[np.float64]


def _value_and_gradient(prog: MathematicalProgram, binding: Binding,
                        x: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
    """Value and gradient of one binding at ``x`` and the global columns of its variables."""
    cols = np.asarray(prog.FindDecisionVariableIndices(binding.variables()), dtype=int)
    local = x[cols]
    evaluator = binding.evaluator()
    if isinstance(evaluator, LinearConstraint):
        A = np.asarray(evaluator.GetDenseA(), dtype=float)
        return A @ local, A, cols
    out = np.atleast_1d(evaluator.Eval(InitializeAutoDiff(local)))
    value = np.asarray(ExtractValue(out), dtype=float).ravel()
    grad = np.asarray(ExtractGradient(out), dtype=float).reshape(value.size, local.size)
    return value, grad, cols


def linearise(problem: MPCC, x: ArrayLike) -> Linearisation:
    """Values and gradients of the cost, the smooth constraints and the pairs at ``x``.

    Raises
    ------
    ValueError
        If ``x`` is not a finite vector with one entry per decision variable.
    """
    xv = problem.check_x(x)
    prog = problem.prog
    n = xv.size
    grad_f = np.zeros(n)
    for binding in prog.GetAllCosts():
        _, grad, cols = _value_and_gradient(prog, binding, xv)
        np.add.at(grad_f, cols, grad.sum(axis=0))
    values, lower, upper, rows = [], [], [], []
    for binding in prog.GetAllConstraints():
        value, grad, cols = _value_and_gradient(prog, binding, xv)
        dense = np.zeros((value.size, n))
        np.add.at(dense.T, cols, grad.T)
        values.append(value)
        lower.append(np.asarray(binding.evaluator().lower_bound(), dtype=float))
        upper.append(np.asarray(binding.evaluator().upper_bound(), dtype=float))
        rows.append(dense)
    G, H = problem.evaluate_pairs(xv)
    JG, JH = problem.pair_jacobians(xv)

    def stack(parts: list, width: int | None = None) -> NDArray[np.float64]:
        if parts:
            return np.concatenate(parts) if width is None else np.vstack(parts)
        return np.zeros(0) if width is None else np.zeros((0, width))

    return Linearisation(xv, grad_f, stack(values), stack(lower), stack(upper), stack(rows, n),
                         G, H, JG, JH)
