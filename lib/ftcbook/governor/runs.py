"""The governor (22) in receding horizon along the ideal circle, and what a failed step does
(governor paper, Sec. 3-4).

Every run starts at the first point of the circle of
:func:`ftcbook.governor.slow_model.circle_slow_reference` (``n_steps + Np`` points); step ``k``
tracks ``r_{k+1..k+Np}`` and ``u^r_{k..k+Np-1}``, with the previous applied mapped point as
``xi_{-1}`` and the shifted previous plan as warm start.

**Failures.** A step whose solver fails applies the next input of the last solved plan (status
``'fallback_shifted'``; that input was constrained by the same exclusion when the plan was made,
and the slow model is deterministic, so the applied point is the planned one). If no planned
input is left the run stops with status ``'infeasible'`` and no reference is produced for that
step -- never a silent bad reference. At the end every applied step is certified against the
exact obstacles (:func:`ftcbook.governor.certificate.certify_run`). The baselines run through
the same loop (:func:`receding_horizon`, used by :mod:`ftcbook.governor.baseline_runs`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, integer
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import FDIDesign, paper_design
from ftcbook.governor.certificate import StepCertificate, certify_run
from ftcbook.governor.config import METHODS, GovernorConfig
from ftcbook.governor.reference_governor import Governor
from ftcbook.governor.slow_model import circle_slow_reference, mapped_points

STATUSES = ("optimal", "segment_qp", "fallback_shifted", "infeasible")
"""Step statuses of :func:`run_governor` (module docstring)."""


@dataclass(frozen=True)
class StepRecord:
    """One governed slow step of :func:`run_governor` (see :data:`STATUSES`)."""

    step: int
    reference: NDArray[np.float64]
    x: NDArray[np.float64]
    u: NDArray[np.float64] | None
    cost: float
    solve_time: float
    status: str
    solver: str
    detail: str
    certificate: StepCertificate | None = None
    x_fast: NDArray[np.float64] | None = None
    u_fast: NDArray[np.float64] | None = None
    phases: tuple[tuple[str, float], ...] = ()

    @property
    def certified(self) -> bool:
        """Whether the solver-independent certificate holds for this step."""
        return self.certificate is not None and self.certificate.certified


@dataclass(frozen=True)
class GovernorRun:
    """Result of :func:`run_governor`.

    ``X`` (T + 1, n) and ``U`` (T, m) are the governed slow sequence over the ``T`` steps that
    produced a reference; ``xbar``, ``ubar`` the fast-rate reference (19) for the FDI loop;
    ``stopped`` is True when a step was infeasible without fallback (the run ends there).
    """

    method: str
    records: list[StepRecord]
    X: NDArray[np.float64]
    U: NDArray[np.float64]
    xbar: NDArray[np.float64]
    ubar: NDArray[np.float64]
    reference: NDArray[np.float64]
    stopped: bool
    config: GovernorConfig
    inflation: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))


def fallback_step(last_plan: ArrayLike, age: int) -> NDArray[np.float64]:
    """The documented fallback: the input ``age + 1`` of the last solved plan (Np, m).

    Raises
    ------
    ValueError
        If the plan has no input left (``age + 1 >= Np``): the caller must stop.
    """
    P = finite_array(last_plan, "last_plan", nonempty=False)
    age = integer(age, "age", 0)
    if P.ndim != 2 or age + 1 >= P.shape[0]:
        raise ValueError(f"no planned input left: plan of {P.shape[0] if P.ndim == 2 else 0} "
                         f"inputs already used {age + 1} time(s)")
    return P[age + 1]


@dataclass(frozen=True)
class Outcome:
    """One step of :func:`receding_horizon`: the applied input (None: the run stopped), its
    cost (22a), status, and what the step's solver returned (``answer``)."""

    step: int
    x: NDArray[np.float64]
    u: NDArray[np.float64] | None
    cost: float
    status: str
    answer: object


@dataclass(frozen=True)
class Horizon:
    """The applied slow sequence of :func:`receding_horizon`: ``X`` (T + 1, n), ``U`` (T, m),
    the circle points ``R`` and the per-step outcomes."""

    outcomes: list[Outcome]
    X: NDArray[np.float64]
    U: NDArray[np.float64]
    R: NDArray[np.float64]
    stopped: bool


Solve = Callable[[int, NDArray, NDArray, NDArray, NDArray, NDArray | None, NDArray | None,
                  NDArray | None], tuple[object, object]]
"""``solve(k, x, r_x, r_u, U_warm, xi_prev, u_prev, x_prev) -> (answer, plan)``: ``plan`` has ``U``
(None on failure), ``status`` and ``cost``."""


def check_run(method: str, methods: Sequence[str], n_steps: int) -> None:
    """Raise ValueError on an unknown ``method`` or a bad ``n_steps``."""
    if method not in methods:
        raise ValueError(f"method must be one of {tuple(methods)}; got {method!r}")
    if not isinstance(n_steps, (int, np.integer)) or isinstance(n_steps, bool) or n_steps < 1:
        raise ValueError(f"n_steps must be an integer >= 1; got {n_steps!r}")


def receding_horizon(gov: Governor, n_steps: int, solve: Solve, steps_per_turn: int,
                     radius: float, x0: ArrayLike | None, progress: str | None) -> Horizon:
    """Run ``solve`` in receding horizon along the circle with the fallback of the module
    docstring; ``progress`` is the title of a tqdm bar (None: no bar)."""
    integer(n_steps, "n_steps", low=1)
    c, model = gov.config, gov.model
    R, Ur = circle_slow_reference(model, radius, steps_per_turn, int(n_steps) + c.Np)
    x = R[0].copy() if x0 is None else np.asarray(x0, dtype=float)
    if x.shape != (model.n,):
        raise ValueError(f"x0 must have shape ({model.n},); got {x.shape}")
    Xs, Us, outcomes = [x], [], []
    last_plan: NDArray | None = None
    age = 0
    xi_prev = u_prev = x_prev = None
    stopped = False
    it: Sequence[int] = range(int(n_steps))
    if progress:
        from tqdm import tqdm
        it = tqdm(it, desc=progress)
    for k in it:
        r_x, r_u = R[k + 1:k + 1 + c.Np], Ur[k:k + c.Np]
        if last_plan is not None and age + 1 < c.Np:
            warm = np.vstack([last_plan[age + 1:], np.repeat(last_plan[-1:], age + 1, axis=0)])
        else:
            warm = r_u
        answer, plan = solve(k, x, r_x, r_u, warm, xi_prev, u_prev, x_prev)
        if plan.U is not None:
            u, status, last_plan, age, cost = plan.U[0], plan.status, plan.U, 0, plan.cost
        elif last_plan is not None and age + 1 < c.Np:
            u, status = fallback_step(last_plan, age), "fallback_shifted"
            age += 1
            rest = last_plan[age:]
            pad = np.repeat(r_u[-1:], c.Np - rest.shape[0], axis=0)
            cost = gov.cost(x, np.vstack([rest, pad]), r_x, r_u)
        else:
            outcomes.append(Outcome(k, x, None, float("nan"), "infeasible", answer))
            stopped = True
            break
        outcomes.append(Outcome(k, x, u, cost, status, answer))
        xi_prev = mapped_points(gov.design, model, x, u)
        u_prev, x_prev = u, x
        x = model.step(x, u)
        Xs.append(x)
        Us.append(u)
    return Horizon(outcomes, np.array(Xs), np.array(Us).reshape(-1, model.m),
                   R[:int(n_steps) + 1], stopped)


def with_certificates(design: FDIDesign, gov: Governor, run: Horizon, records: list,
                      certify: bool) -> list:
    """The records (dataclasses with ``step`` and ``certificate``) with the certificate of
    :func:`ftcbook.governor.certificate.certify_run` of their step attached (if ``certify``)."""
    if not (certify and run.U.shape[0]):
        return records
    certs = certify_run(design, gov.model, run.X[0], run.U)
    return [dataclasses.replace(r, certificate=certs[r.step]) if r.step < len(certs) else r
            for r in records]


def run_governor(method: str, n_steps: int, design: FDIDesign | None = None,
                 config: GovernorConfig | None = None, steps_per_turn: int = 200,
                 radius: float = ex.REFERENCE_RADIUS, x0: ArrayLike | None = None,
                 progress: bool = False, certify: bool = True) -> GovernorRun:
    """Run the governor (22) in receding horizon along the ideal circle.

    Parameters
    ----------
    method : {'pointwise', 'dual', 'mpcc_scholtes', 'mpcc_snopt'}
    n_steps : int
        Slow steps.
    design : FDIDesign, optional
        Default :func:`ftcbook.fdi.design.paper_design`.
    config : GovernorConfig, optional
    steps_per_turn : int
        Slow steps per turn of the ideal circle (:func:`circle_slow_reference`).
    radius : float
    x0 : array_like, optional
        Initial slow state (default: the first circle point).
    progress : bool
        Show a tqdm bar.
    certify : bool
        Attach :func:`certify_run` certificates to the records.

    Returns
    -------
    GovernorRun
        Per-step records; a failed solve applies the shifted previous plan
        (``'fallback_shifted'``); with no planned input left the run stops (``'infeasible'``).
    """
    check_run(method, METHODS, n_steps)
    design = design or paper_design()
    gov = Governor(design, config)

    def solve(k, x, r_x, r_u, warm, xi_prev, u_prev, x_prev):
        plan = gov.solve(method, x, r_x, r_u, U_warm=warm, xi_prev=xi_prev, u_prev=u_prev,
                         x_prev=x_prev)
        return plan, plan

    run = receding_horizon(gov, n_steps, solve, steps_per_turn, radius, x0,
                           f"governor {method}" if progress else None)
    records = [_record(gov, run.R, o) for o in run.outcomes]
    xbar, ubar = gov.model.fast_reference(run.X[0], run.U)
    records = with_certificates(design, gov, run, records, certify)
    return GovernorRun(method, records, run.X, run.U, xbar, ubar, run.R, run.stopped,
                       gov.config, gov.inflation)


def _record(gov: Governor, R: NDArray, o: Outcome) -> StepRecord:
    """The :class:`StepRecord` of one outcome, with the fast-rate reference (19) of the step."""
    plan = o.answer
    if o.u is None:
        return StepRecord(o.step, R[o.step], o.x, None, float("nan"), plan.solve_time,
                          "infeasible", plan.solver, plan.detail, phases=plan.phases)
    xf = gov.model.fast_samples(o.x, o.u)
    return StepRecord(o.step, R[o.step], o.x, o.u, o.cost, plan.solve_time, o.status,
                      plan.solver, plan.detail, None, xf[:-1], np.tile(o.u, (gov.model.N, 1)),
                      plan.phases)
