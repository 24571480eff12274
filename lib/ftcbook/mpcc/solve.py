"""One entry point for the MPCC methods, :func:`solve_mpcc`, whose default is a cascade.

The default route (``method="default"``):

1. Scholtes' relaxation under IPOPT with the active-set polish from ``x0``
   (:func:`~ftcbook.mpcc.scholtes.solve_scholtes`): the interior relaxation is the most
   robust of the three on the MacMPEC problems and ignores a start near a spurious corner
   better than the exact forms (Hoheisel, Kanzow & Schwartz 2013 compare the relaxations).
   An S-stationary answer ends the cascade.
2. Otherwise (the relaxation failed, or stopped at a C- or M-stationary point), the exact
   penalty under IPOPT (:func:`~ftcbook.mpcc.penalty.solve_penalty`, which promises S) from
   the relaxation's point and from ``x0``.
3. If still no answer is S-stationary and SNOPT is available, the exact complementarity form
   under SNOPT (:func:`~ftcbook.mpcc.snopt_lcc.solve_snopt_lcc`) from the best point so far.

Every answer carries its certificate (:mod:`~ftcbook.mpcc.certify`); the cascade returns the
certified answer with the smallest objective (the stronger certificate on a tie). The routes
share one wall-clock budget ``time_limit``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from ftcbook.book.checks import choice
from ftcbook.mpcc.penalty import solve_penalty
from ftcbook.mpcc.program import MPCC
from ftcbook.mpcc.result import MPCCResult, MPCCSolveError
from ftcbook.mpcc.scholtes import solve_scholtes
from ftcbook.mpcc.snopt_lcc import solve_snopt_lcc
from ftcbook.mpcc.stages import DEFAULT_TIME_LIMIT, make_solver, positive, time_limit_value
from ftcbook.mpcc.stationarity import LEVELS

__all__ = ["METHODS", "solve_mpcc"]

METHODS: dict[str, Callable[..., MPCCResult]] = {
    "scholtes": solve_scholtes, "penalty": solve_penalty, "snopt_lcc": solve_snopt_lcc}
"""The single routes by name; ``"default"`` is the cascade."""

_DEFAULT_KW = ("complementarity_tol", "feasibility_tol", "time_limit")


def _better(a: MPCCResult, b: MPCCResult | None) -> bool:
    """Whether ``a`` beats ``b``: smaller objective (1e-9 relative), then the stronger level."""
    if b is None:
        return True
    gap = a.objective - b.objective
    if abs(gap) > 1e-9 * max(1.0, abs(b.objective)):
        return gap < 0
    return LEVELS.index(a.stationarity.kind) < LEVELS.index(b.stationarity.kind)


def _snopt_available() -> bool:
    try:
        make_solver("snopt")
    except RuntimeError:
        return False
    return True


def solve_mpcc(problem: MPCC, x0: ArrayLike, method: str = "default",
               **kw: float | None) -> MPCCResult:
    """Solve an MPCC by one route, or by the default cascade (see the module docstring).

    Parameters
    ----------
    problem : MPCC
    x0 : array_like
        Start, one value per decision variable of ``problem.prog``.
    method : {"default", "scholtes", "penalty", "snopt_lcc"}
    **kw
        For a named route, its keyword arguments. For ``"default"``: ``complementarity_tol``,
        ``feasibility_tol`` (both 1e-6) and ``time_limit`` (seconds for the whole cascade,
        default 60; None for none).

    Returns
    -------
    MPCCResult
        Its ``method`` names the route that produced it.

    Raises
    ------
    ValueError
        On an unknown method or keyword, or bad arguments.
    MPCCSolveError
        If no route returns a certified answer (method ``"default"``, the routes' errors in the
        message), or ``"time limit"`` when the budget is spent before any answer.
    """
    choice(method, ("default", *METHODS), "method")
    if method != "default":
        return METHODS[method](problem, x0, **kw)
    unknown = sorted(set(kw) - set(_DEFAULT_KW))
    if unknown:
        raise ValueError(f"unknown keyword(s) {unknown} for method 'default'; it takes "
                         f"{list(_DEFAULT_KW)}")
    t0 = time.perf_counter()
    problem._require_pairs()
    x = problem.check_x(x0, "x0")
    tols = {k: positive(kw.get(k, 1e-6), k) for k in _DEFAULT_KW[:2]}
    limit = time_limit_value(kw.get("time_limit", DEFAULT_TIME_LIMIT))
    return _cascade(problem, x, tols, limit, t0)


def _cascade(problem: MPCC, x0: np.ndarray, tols: dict[str, float], limit: float | None,
             t0: float) -> MPCCResult:
    """Scholtes, then the penalty from its point and ``x0``, then SNOPT; the best answer."""
    best: MPCCResult | None = None
    errors: list[str] = []

    def attempt(route: Callable[..., MPCCResult], start: np.ndarray) -> None:
        nonlocal best
        remaining = None if limit is None else limit - (time.perf_counter() - t0)
        if remaining is not None and remaining <= 0:
            raise MPCCSolveError("default", len(errors), "time limit", math.nan,
                                 f"time_limit {limit:g} s spent" + "".join(
                                     f"; {e}" for e in errors))
        try:
            result = route(problem, start, time_limit=remaining, **tols)
        except MPCCSolveError as err:
            if err.status == "time limit" and best is None:
                raise
            errors.append(str(err))
            return
        if _better(result, best):
            best = result

    def settled() -> bool:
        return best is not None and best.stationarity.kind == "S"

    attempt(solve_scholtes, x0)
    if not settled():
        starts = [x0] if best is None else [best.x, x0]
        for start in starts:
            attempt(solve_penalty, start)
    if not settled() and _snopt_available():
        attempt(solve_snopt_lcc, x0 if best is None else best.x)
    if best is None:
        raise MPCCSolveError("default", len(errors), "no certified answer", math.nan,
                             " | ".join(errors))
    return best
