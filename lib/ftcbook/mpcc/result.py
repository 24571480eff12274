"""The answer of an MPCC method, checked against the original program, and the error raised when
an NLP stage fails or the answer fails the checks."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.symbolic import Variable

from ftcbook.mpcc.stationarity import Stationarity

__all__ = ["MPCCResult", "MPCCSolveError"]


class MPCCSolveError(RuntimeError):
    """An NLP stage of an MPCC method failed, or its answer fails the final checks.

    Attributes
    ----------
    method : str
        ``"scholtes"``, ``"penalty"``, ``"snopt_lcc"`` or ``"default"``.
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
        Final Scholtes parameter; 0.0 for :func:`~ftcbook.mpcc.snopt_lcc.solve_snopt_lcc`, NaN
        for :func:`~ftcbook.mpcc.penalty.solve_penalty`.
    penalty : float
        Final penalty weight of :func:`~ftcbook.mpcc.penalty.solve_penalty`; NaN for the other
        methods.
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
    stationarity : Stationarity
        The point's certificate (:func:`~ftcbook.mpcc.stationarity.classify`): at least the
        method's promised level (:data:`~ftcbook.mpcc.certify.PROMISES`).
    polished : bool
        Whether the point comes from an active-set polish (:mod:`ftcbook.mpcc.polish`): the
        one of :func:`~ftcbook.mpcc.scholtes.solve_scholtes` or the certification's.
    stage : int
        Index in :attr:`statuses` of the solve that produced ``x`` (an earlier stage's when a
        later one failed and the last accepted point was kept).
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
    stationarity: Stationarity
    _index: dict[int, int] = field(repr=False, compare=False)
    polished: bool = False
    stage: int = -1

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
