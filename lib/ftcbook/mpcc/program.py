"""The MPCC problem: a smooth Drake program plus pairs ``0 <= G_i(x) _|_ H_i(x) >= 0``.

In each pair both members are non-negative and at least one is zero. No feasible point
satisfies MFCQ: where ``G_i = 0 < H_i`` the active constraints ``G_i >= 0`` and ``G_i H_i <= 0``
have opposite gradients ``grad G_i`` and ``H_i grad G_i``, so no direction enters the interior
of both; where ``G_i = H_i = 0`` the product has a zero gradient.
The feasible set has no interior and the multiplier sets are unbounded, which is why interior-point
and plain SQP solvers stall, cycle or declare infeasibility; the methods of this package
(:mod:`~ftcbook.mpcc.scholtes`, :mod:`~ftcbook.mpcc.penalty`, :mod:`~ftcbook.mpcc.snopt_lcc`)
each pose a better-behaved NLP instead. :class:`MPCC` holds the smooth part as a Drake program
and the pairs as symbolic expressions, and evaluates the checks every answer must pass.
"""

from __future__ import annotations

import re

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.solvers import MathematicalProgram
from pydrake.symbolic import (
    DecomposeAffineExpressions,
    Evaluate,
    Expression,
    Polynomial,
    Variable,
)

__all__ = ["MPCC", "add_pair_bounds"]


_NON_FINITE = re.compile(r"(?<![\w.])(nan|inf)(?![\w.])", re.IGNORECASE)
"""A NaN or infinite constant in the printed form of a Drake expression."""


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
        self._jacobian_cache: tuple[int, tuple] | None = None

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
            if _NON_FINITE.search(str(e)):
                raise ValueError(f"{label}[{k}] = {e} holds NaN or infinity")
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

    def pair_jacobians(self, x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The Jacobians ``(dG/dx, dH/dx)`` at ``x``, each of shape ``(num_pairs, num_vars)``.

        Affine members (the usual case) are decomposed once, by Drake's
        ``DecomposeAffineExpressions``, into a constant matrix; the others keep a symbolic
        gradient that is evaluated at ``x``. The decomposition is cached until a pair is added.
        """
        xv = self.check_x(x)
        affine_rows, affine_A, other = self._jacobian_structure()
        J = np.zeros((2 * len(self._G), xv.size))
        J[affine_rows] = affine_A
        if other:
            env = dict(zip(self.prog.decision_variables(), xv, strict=True))
            for row, cols, grad in other:
                J[row, cols] = Evaluate(grad, env).ravel()
        return J[: len(self._G)], J[len(self._G):]

    def _jacobian_structure(self) -> tuple:
        """Rows of the affine members with their constant Jacobian, and the symbolic gradients
        of the others, for the stacked members ``(G, H)``."""
        if self._jacobian_cache is not None and self._jacobian_cache[0] == len(self._G):
            return self._jacobian_cache[1]
        index = self._index()
        members = self._G + self._H
        affine = [k for k, e in enumerate(members)
                  if e.is_polynomial() and Polynomial(e).TotalDegree() <= 1]
        A = np.zeros((len(affine), self.prog.num_vars()))
        if affine:
            M, _, variables = DecomposeAffineExpressions(np.array([members[k] for k in affine]))
            A[:, [index[v.get_id()] for v in variables]] = M
        linear = set(affine)
        other = []
        for k, e in enumerate(members):
            if k not in linear:
                variables = list(e.GetVariables())
                grad = np.array([e.Differentiate(v) for v in variables], dtype=object)
                other.append((k, [index[v.get_id()] for v in variables], grad.reshape(-1, 1)))
        structure = (np.array(affine, dtype=int), A, other)
        self._jacobian_cache = (len(self._G), structure)
        return structure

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


def add_pair_bounds(prog: MathematicalProgram, problem: MPCC) -> None:
    """Add ``G_i >= 0`` and ``H_i >= 0`` of every pair of ``problem`` to ``prog``."""
    for g, h, name in problem.pairs:
        prog.AddConstraint(g >= 0).evaluator().set_description(f"{name}.G>=0")
        prog.AddConstraint(h >= 0).evaluator().set_description(f"{name}.H>=0")
