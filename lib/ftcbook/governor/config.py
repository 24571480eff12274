"""Parameters of the reference governor (22) and the plan one solve returns (Sec. 3, Sec. 4),
as solved or as the documented fallback of a failed segment program.

The defaults are the example of Sec. 4: ``N = 2``, ``Np = 3``, ``|u|_inf <= 10``,
``|x|_inf <= 50``, ``Q = R = I`` in the cost (22a), 32-facet circumscribed obstacles and the gauge
margin ``lambda >= 1 + 1e-2``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ftcbook.book.checks import (
    choice,
    finite_array,
    in_interval,
    integer,
    nonnegative,
    positive,
)
from ftcbook.fdi import example as ex

if TYPE_CHECKING:
    from ftcbook.governor.step import StepProblem

METHODS = ("pointwise", "dual", "mpcc_scholtes", "mpcc_snopt")
"""Exclusion constraints of :class:`ftcbook.governor.reference_governor.Governor`: at slow
samples only (22c)-(20), segments (23) via the dual of the LP (25), or segments via the KKT
conditions (27) of (25) (an MPCC, solved by Scholtes' relaxation under IPOPT or by SNOPT with
exact complementarity)."""


@dataclass(frozen=True)
class GovernorConfig:
    """Parameters of the governor (22) (defaults: Sec. 4 of the paper).

    Attributes
    ----------
    N, Np : int
        Sample multiplier and prediction horizon.
    u_bound, x_bound : float
        ``|u|_inf <= u_bound``, ``|x|_inf <= x_bound`` (22b).
    Q, R : float
        Weights (times the identity) of the cost (22a).
    margin : float
        Required gauge margin: ``lambda >= 1 + margin`` (points: ``H_j xi >= (1 + margin) h_j``).
    n_directions : int or None
        Facets of the circumscribed polygons used in the governor (``None``: exact, ~1400).
    inflate : float or sequence or 'a_priori'
        Remark 6 enlargement per sensor (``'a_priori'``:
        :func:`ftcbook.governor.curvature.curvature_bound` with ``du_bound``).
    du_bound : float or None
        Optional rate bound ``|u_{l+1} - u_l|_inf <= du_bound`` added to (22b) (also across the
        previous applied input).
    facet_iterations : int
        Maximal facet re-selections of the sequential QP.
    nlp_solver : {'ipopt', 'snopt'}
        Solver of the dual reformulation.
    dual_form : {'polar', 'mu'}
        ``'mu'``: the explicit dual of (25) with one multiplier per facet, tied to the separating
        normal ``w = H' mu``; ``'polar'``: the same set of normals written as
        ``{w : V w <= 1}`` with ``V`` the obstacle's vertices (the polar polytope), fewer
        variables and no degenerate ``mu`` (:mod:`ftcbook.governor.dual`).
    mpcc_sigma0, mpcc_shrink, mpcc_sigma_min : float
        Scholtes schedule of ``'mpcc_scholtes'`` (:func:`ftcbook.mpcc.scholtes.solve_scholtes`):
        ``mu_j g_j <= sigma``, ``sigma = sigma0, sigma0 shrink, ...`` down to ``sigma_min``
        (default 1e-4, 1e-6, 1e-8: the start is already complementary, and the 7-stage
        schedule from 1e-2 by 0.1 reached the same plans at about twice the time).
    fast_samples : bool
        Also keep the fast inter-samples of every constrained segment out of the obstacles, each
        as a point with its own separating line (:mod:`ftcbook.governor.fast_samples`): exact
        where Remark 6 enlarges.
    warm_start : {'segment_qp', 'direct'}
        Start of the dual NLP: the facet-fixed segment QP solved from the warm plan (its plan is
        feasible, but one facet per segment pulls it into a conservative corner), or the warm
        plan itself with the LP (25) multipliers at it (the QP is then solved only as the
        fallback of a failed NLP).
    nlp_options : tuple of (str, value)
        Extra options of the dual NLP's solver, over :func:`ftcbook.governor.program.ipopt_options`
        (e.g. ``(("tol", 1e-6),)``).
    time_budget : float or None
        Wall-clock seconds one step of the dual route may take (the slow period for real time);
        IPOPT gets what is left as ``max_wall_time``, and a step whose budget is spent before an
        exact plan is found returns ``'infeasible'``, so that the receding loop applies the
        shifted previous plan (:mod:`ftcbook.governor.runs`). ``None``: no limit.
    mpcc_tol : float
        Complementarity and feasibility tolerance of the MPCC answers, and the slack allowed in
        the a-posteriori check ``lambda* >= 1 + margin - mpcc_tol`` (and ``lambda* > 1``) of the
        LP (25) on the governor's polygons.
    """

    N: int = ex.N_SLOW
    Np: int = ex.N_PREDICTION
    u_bound: float = ex.U_BOUND
    x_bound: float = ex.X_BOUND
    Q: float = 1.0
    R: float = 1.0
    margin: float = 1e-2
    n_directions: int | None = 32
    inflate: float | tuple[float, ...] | str = 0.0
    du_bound: float | None = None
    facet_iterations: int = 5
    nlp_solver: str = "ipopt"
    dual_form: str = "polar"
    mpcc_sigma0: float = 1e-4
    mpcc_shrink: float = 1e-2
    mpcc_sigma_min: float = 1e-8
    mpcc_tol: float = 1e-6
    fast_samples: bool = False
    time_budget: float | None = None
    warm_start: str = "segment_qp"
    nlp_options: tuple[tuple[str, float | int | str], ...] = ()

    def __post_init__(self) -> None:
        integer(self.N, "N", 1)
        integer(self.Np, "Np", 1)
        positive(self.u_bound, "u_bound")
        positive(self.x_bound, "x_bound")
        positive(self.Q, "Q")
        nonnegative(self.R, "R")
        nonnegative(self.margin, "margin")
        if self.n_directions is not None:
            integer(self.n_directions, "n_directions", 3)
        integer(self.facet_iterations, "facet_iterations", 1)
        choice(self.nlp_solver, ("ipopt", "snopt"), "nlp_solver")
        if isinstance(self.inflate, str):
            choice(self.inflate, ("a_priori",), "inflate")
        else:
            nonneg = finite_array(self.inflate, "inflate", nonempty=False)
            if nonneg.ndim > 1 or np.any(nonneg < 0):
                raise ValueError(f"inflate must be a number >= 0, a sequence of them or "
                                 f"'a_priori'; got {self.inflate!r}")
        choice(self.dual_form, ("polar", "mu"), "dual_form")
        if self.du_bound is not None:
            positive(self.du_bound, "du_bound")
        positive(self.mpcc_sigma0, "mpcc_sigma0")
        if not 0 < positive(self.mpcc_sigma_min, "mpcc_sigma_min") <= self.mpcc_sigma0:
            raise ValueError(f"need 0 < mpcc_sigma_min <= mpcc_sigma0; got "
                             f"{self.mpcc_sigma_min}, {self.mpcc_sigma0}")
        in_interval(self.mpcc_shrink, "mpcc_shrink", 0, 1, (False, False))
        in_interval(self.mpcc_tol, "mpcc_tol", 0, 1, (False, False))
        choice(self.warm_start, ("segment_qp", "direct"), "warm_start")
        for entry in self.nlp_options:
            if (not isinstance(entry, tuple) or len(entry) != 2 or not isinstance(entry[0], str)
                    or not isinstance(entry[1], (int, float, str)) or isinstance(entry[1], bool)):
                raise ValueError(f"nlp_options must be (name, number or string) pairs; got "
                                 f"{entry!r}")
        if self.time_budget is not None:
            positive(self.time_budget, "time_budget")
        if not isinstance(self.fast_samples, bool):
            raise ValueError(f"fast_samples must be a bool; got {self.fast_samples!r}")


EXACT = GovernorConfig(fast_samples=True, warm_start="direct", nlp_solver="snopt")
"""The book's recommended governor: the fast inter-samples kept out exactly, the NLP started
at the warm plan and solved by SNOPT (its default tolerances; the certificate's margin 1e-2 is
far above them). SNOPT rather than IPOPT because it keeps every step of the turn within the
slow period: the same program under IPOPT (:data:`EXACT_IPOPT`) is several times slower
(``pipelines/bench_governor.py``)."""
EXACT_IPOPT = GovernorConfig(fast_samples=True, warm_start="direct",
                             nlp_options=(("tol", 1e-6), ("mu_strategy", "adaptive")))
""":data:`EXACT` with the NLP solved by IPOPT to ``tol = 1e-6``, adaptive barrier update."""


@dataclass(frozen=True)
class Plan:
    """One solve of the governor: inputs ``U`` (Np, m), states ``X`` (Np + 1, n) incl. ``x_0``.

    ``status`` is ``'optimal'``, ``'segment_qp'`` or ``'infeasible'``; ``U``/``X`` are ``None``
    when infeasible. ``solver`` names what produced the plan, ``detail`` the solver outcome,
    ``phases`` where the time went (``(name, seconds)``, summed over the solves of the step).
    """

    status: str
    U: NDArray[np.float64] | None
    X: NDArray[np.float64] | None
    cost: float
    solve_time: float
    solver: str
    detail: str
    iterations: int = 0
    phases: tuple[tuple[str, float], ...] = ()

    @property
    def success(self) -> bool:
        """Whether a plan was produced."""
        return self.U is not None


def solved_plan(step: StepProblem, U: NDArray, solve_time: float, solver: str, detail: str,
                iterations: int = 0) -> Plan:
    """An ``'optimal'`` :class:`Plan` of the inputs ``U`` with its states and cost (22a)."""
    nonnegative(solve_time, "solve_time")
    integer(iterations, "iterations", low=0)
    return Plan("optimal", U, step.states(U), step.cost(U), solve_time, solver, detail,
                iterations)


def segment_qp_fallback(qp: Plan, solve_time: float, solver: str, why: str) -> Plan:
    """The documented fallback of a failed segment program: the facet-fixed segment QP's plan
    (status ``'segment_qp'``, still segment-exclusive) if it solved, else ``'infeasible'``."""
    nonnegative(solve_time, "solve_time")
    if qp.success:
        return Plan("segment_qp", qp.U, qp.X, qp.cost, solve_time, "clarabel",
                    f"{solver} failed ({why}); segment QP used")
    return Plan("infeasible", None, None, float("nan"), solve_time, solver,
                f"{solver}: {why}; segment QP: {qp.detail}")
