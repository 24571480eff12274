"""Baseline: the MILP-seeded dual -- the MILP's plan as the start of the governor's local dual
NLP (governor paper, Sec. 3; :mod:`ftcbook.governor.milp`, :mod:`ftcbook.governor.dual`).

The MILP picks the side of every obstacle globally (for its conservative facet choice); the NLP
then drops the facet restriction and the PWL cost error. The NLP's plan is kept only when IPOPT
succeeds and it costs no more than the MILP's; where the MILP has no plan (its shared facet is
more restrictive than the exact exclusion) the NLP runs alone.
"""

from __future__ import annotations

import time

from ftcbook.governor.baseline_solution import BaselineSolution, finish
from ftcbook.governor.milp import PWLCost, solve_milp
from ftcbook.governor.reference_governor import Governor
from ftcbook.governor.step import StepProblem


def solve_milp_dual(problem: StepProblem, governor: Governor, pwl: PWLCost | None = None,
                    time_limit: float = 60.0) -> BaselineSolution:
    """The MILP step (:func:`ftcbook.governor.milp.solve_milp`), then the dual NLP
    (:meth:`ftcbook.governor.reference_governor.Governor.solve_dual`) started from its plan; the
    NLP's plan replaces the MILP's when IPOPT succeeds at no higher true cost (22a). Where the
    (conservative) MILP has no plan, the dual NLP alone (solver ``'ipopt'``). ``solve_time`` is
    the sum of both; ``solver`` says which plan was kept."""
    t0 = time.perf_counter()
    sol = solve_milp(problem, pwl, time_limit)
    p = problem
    if not sol.success:
        # The MILP's shared facet can be infeasible where the exact exclusion is not (e.g. a
        # previous point beyond no facet): then the dual NLP runs alone from the targets.
        nlp = governor.solve_dual(p.x0, p.r_x, p.r_u, xi_prev=p.xi_prev, u_prev=p.u_prev,
                                  x_prev=p.x_prev)
        if nlp.status != "optimal":
            return BaselineSolution(**{**sol.__dict__, "solve_time": time.perf_counter() - t0,
                                       "detail": f"{sol.detail}; dual NLP alone: {nlp.status}"})
        nan = float("nan")
        return finish(p, "optimal", nlp.U, nlp.cost, nan, nan, nan, t0, "ipopt",
                      f"MILP {sol.status}; dual NLP alone {nlp.cost:.6g}", sol.size or {})
    nlp = governor.solve_dual(p.x0, p.r_x, p.r_u, U_warm=sol.U, xi_prev=p.xi_prev,
                              u_prev=p.u_prev, x_prev=p.x_prev)
    if nlp.status == "optimal" and nlp.cost <= sol.cost:
        return finish(p, sol.status, nlp.U, nlp.cost, sol.primal_bound, sol.dual_bound,
                      sol.gap, t0, "highs+ipopt",
                      f"MILP {sol.cost:.6g} -> dual NLP {nlp.cost:.6g}", sol.size or {})
    return BaselineSolution(**{**sol.__dict__, "solve_time": time.perf_counter() - t0,
                               "solver": "highs",
                               "detail": f"{sol.detail}; dual NLP not kept ({nlp.status}, "
                                         f"cost {nlp.cost:.6g})"})
