"""What each MPCC method promises about the stationarity of its answers, and how that promise is
enforced before an answer is returned.

* Scholtes' relaxation: limits of KKT points of the relaxed NLPs are C-stationary under
  MPCC-LICQ (Scholtes 2001, Thm 3.1); without biactive pairs C- and S-stationarity coincide.
  Promise **C**.
* Exact penalty ``f + rho sum G_i H_i`` with ``G, H >= 0``: a KKT point of the penalised NLP
  that is complementary is S-stationary (its bound multipliers on ``I_0`` are the MPCC's
  ``gamma_i, nu_i >= 0``; Hu & Ralph 2004, Thm 5.2; Ralph & Wright 2004). Promise **S**.
* Exact complementarity under SNOPT: a KKT point of the NLP reformulation ``s, t >= 0,
  s t = 0`` is S-stationary (Fletcher, Leyffer, Ralph & Scholtes 2006, Thm 3.2). Promise **S**.

Every promise includes S-stationarity wherever no pair is biactive (there the levels agree).
:func:`certify` classifies the point; a point that is not S-stationary is polished on the branch
its multipliers point to (and on the default branch), and a polished point that is S-stationary
and meets the tolerances replaces it. A point still below its method's promise is refused with
the status ``"not stationary (<kind>)"``: a non-stationary point is never returned.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ftcbook.mpcc.polish import branch_from_multipliers, polish_point
from ftcbook.mpcc.stationarity import Stationarity, classify

if TYPE_CHECKING:
    from ftcbook.mpcc.stages import Stages

__all__ = ["PROMISES", "STATIONARITY_TOL", "certify", "stationarity_of"]

PROMISES = {"scholtes": "C", "penalty": "S", "snopt_lcc": "S"}
"""The weakest stationarity level each method returns."""

STATIONARITY_TOL = 1e-5
"""Residual tolerance of the certificates (see :func:`~ftcbook.mpcc.stationarity.classify`):
ten times SNOPT's default major optimality tolerance (1e-6), which its stage solves meet in
SNOPT's own scaling only (on scholtes3 SNOPT stops at ``x1 = 1 - 1e-6``, residual 1e-6)."""


def stationarity_of(stages: Stages, x: NDArray[np.float64]) -> Stationarity:
    """The certificate of ``x`` with the run's tolerances (activity: the larger of the
    complementarity and feasibility tolerances)."""
    active = max(stages.complementarity_tol, stages.feasibility_tol)
    return classify(stages.problem, x, STATIONARITY_TOL, active_tol=active)


def _branches(stages: Stages, x: NDArray[np.float64], st: Stationarity) -> list[NDArray]:
    """The polish branches to try: the multipliers' choice, then the smaller members."""
    G, H = stages.problem.evaluate_pairs(x)
    active = max(stages.complementarity_tol, stages.feasibility_tol)
    guided = branch_from_multipliers(G, H, st.gamma, st.nu, active)
    default = G <= H
    return [guided] if np.array_equal(guided, default) else [guided, default]


def certify(stages: Stages, x: NDArray[np.float64],
            parameter: float) -> tuple[NDArray[np.float64], Stationarity, bool]:
    """Certify ``x`` (which meets the run's tolerances) for the run's method.

    Returns ``(x, certificate, polished)``: ``x`` itself when it is S-stationary; else the
    first polished point that is S-stationary and meets the tolerances; else ``x`` when it
    reaches the method's promise (:data:`PROMISES`).

    Raises
    ------
    MPCCSolveError
        With status ``"not stationary (<kind>)"`` if neither ``x`` nor a polish reaches the
        promise, or ``"time limit"`` from a polish solve.
    """
    st = stationarity_of(stages, x)
    if st.kind == "S":
        return x, st, False
    promise = PROMISES.get(stages.method, "S")
    fallback = None
    for fix_g in _branches(stages, x, st):
        xp, ok = polish_point(stages, x, fix_g)
        if not ok or stages.check(xp) is not None:
            continue
        sp = stationarity_of(stages, xp)
        if sp.kind == "S":
            return xp, sp, True
        if fallback is None and sp.at_least(promise):
            fallback = (xp, sp, True)
    if st.at_least(promise):
        return x, st, False
    if fallback is not None:
        return fallback
    raise stages.fail(f"not stationary ({st.kind})", parameter,
                      f"the point is {st.describe()}; the {stages.method} method promises "
                      f"{promise}-stationarity and the polish did not reach it")
