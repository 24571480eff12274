"""Feedback-error learning (FBE, Kawato) with a CMAC feed-forward: chapter 4 of Smith's thesis.

The plant ``y' = F(y, x)`` (eq. 4.1) has the state ``y = (p, v)`` of one mechanical degree of
freedom. The feed-forward ``x_a = A(.; w)`` is a CMAC (eq. 4.6) whose input is either the time
``t`` (fig. 4.5b) or the reference ``(p_d, v_d, a_d)`` — that is ``(y_d, y_d')`` without the
repeated ``v_d`` (fig. 4.5a). The feedback is the PD law ``x_q = k_p (p_d - p) + k_v (v_d - v)``
(eq. 4.9), the plant input is ``x = x_a + x_q`` and the CMAC is trained with the feedback signal as
its error, ``w' = alpha (d x_a / d w)^T x_q`` (eq. 4.7). Everything is discretised by Euler's
method with step ``h``; one *iteration* is one pass over the whole reference.

*Output limiting* (Sec. 4.11) adds a second, competing rule that trains ``x_a`` towards zero:
``w' = -beta (d x_a / d w)^T x_a``.

The loop is a plain Python loop over time because every step's training changes the next step's
output (overlapping tiles); the CMAC addresses of a pass are computed once, vectorised, since they
depend only on the reference.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import choice, instance
from ftcbook.learning.cmac import CMAC


class DivergenceError(RuntimeError):
    """The loop's state or feed-forward left the allowed bound (or became non-finite)."""

    def __init__(self, message: str, iteration: int, step: int) -> None:
        super().__init__(message)
        self.iteration = iteration
        self.step = step


# -- plants ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Plant:
    """One mechanical degree of freedom: ``p' = v``, ``v' = accel(p, v, x)``.

    ``inverse(p, v, a)`` is the input that produces acceleration ``a`` in state ``(p, v)`` — the
    perfect inverse model that FBE's feed-forward should learn (Sec. 4.3).
    """

    name: str
    accel: Callable[[float, float, float], float]
    inverse: Callable[[ArrayLike, ArrayLike, ArrayLike], NDArray[np.float64]]
    params: dict[str, float] = field(default_factory=dict)
    vector_accel: Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
                           NDArray[np.float64]] | None = None
    """``accel`` on arrays of states and inputs, for many loops at once
    (:func:`ftcbook.learning.batch.learn_many`); None if the plant has none."""


def unit_mass() -> Plant:
    """The unit mass driven by a force ``x`` along a line, eq. (4.8) of the thesis."""
    return Plant("unit mass", lambda p, v, x: x,
                 lambda p, v, a: np.asarray(a, dtype=float) + 0.0 * np.asarray(p),
                 vector_accel=lambda p, v, x: x)


def pendulum(inertia: float, gravity_torque: float, friction: float = 0.0,
             name: str = "pendulum") -> Plant:
    """``M v' = x - b v - G cos p``: a rigid body turning about a horizontal axis.

    ``p`` is the elevation of the line through the pivot and the centre of mass above the
    horizontal, ``G`` the gravity torque when it is horizontal.
    """
    for label, val in (("inertia", inertia), ("gravity_torque", gravity_torque),
                       ("friction", friction)):
        if not np.isfinite(val) or val < 0 or (label == "inertia" and val == 0):
            raise ValueError(f"{label} must be finite and non-negative (inertia positive); "
                             f"got {val!r}")
    m, g, b = float(inertia), float(gravity_torque), float(friction)

    def accel(p: float, v: float, x: float) -> float:
        return (x - b * v - g * math.cos(p)) / m

    def inverse(p: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        return m * np.asarray(a, float) + b * np.asarray(v, float) + g * np.cos(p)

    def vector_accel(p: NDArray[np.float64], v: NDArray[np.float64],
                     x: NDArray[np.float64]) -> NDArray[np.float64]:
        return (x - b * v - g * np.cos(p)) / m

    return Plant(name, accel, inverse, {"inertia": m, "gravity_torque": g, "friction": b},
                 vector_accel)


def arm_joint(arm: object, friction: float = 0.0) -> Plant:
    """Joint 2 (the shoulder) of the chapter-3 arm with joints 1 and 3 held at zero.

    With the elbow locked straight the links beyond joint 2 form one rigid body, so its torque is
    ``M_22 a + G_2(p)`` with constant ``M_22`` and ``G_2(p) = G_2(0) cos p`` (elevation angle);
    both are taken from the Newton–Euler model (:mod:`ftcbook.arm.newton_euler`).
    """
    from ftcbook.arm import newton_euler as ne
    from ftcbook.arm.parameters import ArmParameters

    instance(arm, ArmParameters, "arm")
    m22 = float(ne.mass_matrix(arm, np.zeros(3))[1, 1])
    g0 = float(ne.gravity_torques(arm, np.zeros(3))[1])
    return pendulum(m22, g0, friction, name=f"arm joint 2 ({getattr(arm, 'name', 'arm')})")


# -- references --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Reference:
    """A sampled desired trajectory: ``y[k] = (p_d, v_d)`` at ``t = k h`` for ``k = 0..N`` and
    ``ydot[k] = (p_d', v_d')`` for the steps ``k = 0..N-1``."""

    h: float
    y: NDArray[np.float64]
    ydot: NDArray[np.float64]

    def __post_init__(self) -> None:
        y = np.asarray(self.y, dtype=float)
        ydot = np.asarray(self.ydot, dtype=float)
        if not (np.isfinite(self.h) and self.h > 0):
            raise ValueError(f"step size h must be positive and finite; got {self.h!r}")
        if y.ndim != 2 or y.shape[1] != 2 or y.shape[0] < 2:
            raise ValueError(f"y must have shape (N+1, 2) with N >= 1; got {y.shape}")
        if ydot.shape != (y.shape[0] - 1, 2):
            raise ValueError(f"ydot must have shape ({y.shape[0] - 1}, 2); got {ydot.shape}")
        if not (np.all(np.isfinite(y)) and np.all(np.isfinite(ydot))):
            raise ValueError("the reference must be finite")
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "ydot", ydot)

    @property
    def n_steps(self) -> int:
        """Number of Euler steps ``N`` in one pass."""
        return self.ydot.shape[0]

    @property
    def t(self) -> NDArray[np.float64]:
        """Times ``k h`` of the steps, ``k = 0..N-1``."""
        return self.h * np.arange(self.n_steps)

    @property
    def duration(self) -> float:
        """Length ``N h`` of one pass."""
        return self.h * self.n_steps

    def state_inputs(self) -> NDArray[np.float64]:
        """``(p_d, v_d, a_d)`` at each step: fig. 4.5a's CMAC input (``v_d`` is not repeated)."""
        return np.column_stack([self.y[:-1], self.ydot[:, 1]])

    def with_step(self, t_step: float, jump: float, impulse: bool = False) -> Reference:
        """The same reference with ``p_d`` raised by ``jump`` from ``t_step`` on (a
        discontinuity, Sec. 4.10).

        By default the velocity reference is left unchanged (it cannot show a step). With
        ``impulse`` the velocity carries the step as Euler sees it: ``v_d`` gains ``jump / h``
        on the last step before ``t_step`` (and ``a_d`` the matching pair ``± jump / h^2``), so
        ``y_d[k+1] = y_d[k] + h y_d'[k]`` still holds wherever it held before.
        """
        if not (0 < t_step < self.duration):
            raise ValueError(f"t_step must lie inside (0, {self.duration}); got {t_step!r}")
        if not np.isfinite(jump):
            raise ValueError(f"jump must be finite; got {jump!r}")
        y, ydot = self.y.copy(), self.ydot.copy()
        k0 = int(np.argmax(np.arange(y.shape[0]) * self.h >= t_step - 1e-12))
        y[k0:, 0] += jump
        if impulse:
            y[k0 - 1, 1] += jump / self.h
            ydot[k0 - 1, 0] += jump / self.h
            if k0 >= 2:
                ydot[k0 - 2, 1] += jump / self.h ** 2
            ydot[k0 - 1, 1] -= jump / self.h ** 2
        return Reference(self.h, y, ydot)


def reference_from_positions(p: ArrayLike, h: float) -> Reference:
    """A reference that Euler's method can follow exactly, from ``N+2`` sampled positions.

    ``v_d[k] = (p[k+1] - p[k]) / h`` and ``a_d[k] = (v_d[k+1] - v_d[k]) / h``, so
    ``y_d[k+1] = y_d[k] + h y_d'[k]`` holds to rounding.
    """
    p = np.asarray(p, dtype=float)
    if p.ndim != 1 or p.size < 3:
        raise ValueError(f"p must be a vector of at least 3 samples; got shape {p.shape}")
    v = np.diff(p) / h
    a = np.diff(v) / h
    return Reference(h, np.column_stack([p[:-1], v]), np.column_stack([v[:-1], a]))


def reference_from_input(plant: Plant, x: ArrayLike, y0: ArrayLike, h: float) -> Reference:
    """The trajectory the plant follows under the input sequence ``x`` from ``y0`` (Euler).

    ``x`` is then, by construction, the exact feed-forward for this reference.
    """
    x = np.asarray(x, dtype=float)
    y = np.empty((x.size + 1, 2))
    y[0] = np.asarray(y0, dtype=float)
    ydot = np.empty((x.size, 2))
    for k in range(x.size):
        p, v = y[k]
        ydot[k] = (v, plant.accel(p, v, x[k]))
        y[k + 1] = (p + h * v, v + h * ydot[k, 1])
    return Reference(h, y, ydot)


# -- the loop ----------------------------------------------------------------------------------
@dataclass
class PassResult:
    """One pass over the reference: states ``(N+1, 2)``, and ``x_a``, ``x_q`` per step."""

    y: NDArray[np.float64]
    x_a: NDArray[np.float64]
    x_q: NDArray[np.float64]

    def rms_error(self, reference: Reference) -> float:
        """RMS position tracking error ``p_d - p`` over the pass."""
        instance(reference, Reference, "reference")
        return float(np.sqrt(np.mean((reference.y[:, 0] - self.y[:, 0]) ** 2)))


@dataclass
class LearningCurve:
    """Per-iteration RMS tracking error, peak ``|x_a|``, peak ``|x_q|``, and how the run ended.

    ``status`` is ``"completed"`` or ``"diverged"`` (then ``diverged_at`` is the iteration, 1-based,
    that left the bound, and the arrays stop before it).
    """

    rms_error: NDArray[np.float64]
    peak_xa: NDArray[np.float64]
    peak_xq: NDArray[np.float64]
    status: str
    diverged_at: int | None
    snapshots: dict[int, PassResult]


class FBEController:
    """FBE control of a 1-DOF plant along a repeated reference (figs 4.1 and 4.5 of the thesis).

    Parameters
    ----------
    plant, reference
        The plant and the reference it repeats each iteration.
    cmac
        The feed-forward ``A``; its input is ``t`` (``inputs="time"``, fig. 4.5b, 1-D CMAC over
        ``[0, N h]``) or ``(p_d, v_d, a_d)`` (``inputs="state"``, fig. 4.5a, 3-D CMAC).
    kp, kv
        PD gains of ``Q`` (eq. 4.9).
    alpha
        Learning rate of eq. (4.7).
    limit_rate
        Output-limiting rate ``beta`` (Sec. 4.11); 0 switches it off.
    bound
        Divergence threshold on ``|p|``, ``|v|`` and ``|x_a|``.
    """

    def __init__(self, plant: Plant, reference: Reference, cmac: CMAC, kp: float, kv: float,
                 alpha: float, *, limit_rate: float = 0.0, inputs: str = "time",
                 bound: float = 1e6) -> None:
        instance(plant, Plant, "plant")
        instance(reference, Reference, "reference")
        instance(cmac, CMAC, "cmac")
        for label, val in (("kp", kp), ("kv", kv), ("alpha", alpha), ("limit_rate", limit_rate),
                           ("bound", bound)):
            if not np.isfinite(val) or val < 0:
                raise ValueError(f"{label} must be finite and non-negative; got {val!r}")
        if bound == 0:
            raise ValueError("bound must be positive")
        if inputs not in ("time", "state"):
            raise ValueError(f"inputs must be 'time' (fig. 4.5b) or 'state' (fig. 4.5a); "
                             f"got {inputs!r}")
        want = 1 if inputs == "time" else 3
        if cmac.dim != want:
            raise ValueError(f"inputs={inputs!r} needs a {want}-input CMAC; got {cmac.dim} inputs")
        self.plant, self.reference, self.cmac = plant, reference, cmac
        self.kp, self.kv, self.alpha, self.beta = float(kp), float(kv), float(alpha), \
            float(limit_rate)
        self.inputs, self.bound = inputs, float(bound)
        self.iteration = 0
        self._idx = cmac.active(self.cmac_inputs())
        self._fast = all(np.unique(r).size == r.size for r in self._idx)

    def cmac_inputs(self) -> NDArray[np.float64]:
        """The CMAC's input at each step of a pass, ``(N, dim)``."""
        if self.inputs == "time":
            return self.reference.t[:, None]
        return self.reference.state_inputs()

    def feedforward(self) -> NDArray[np.float64]:
        """The current feed-forward ``x_a`` along the reference (no training)."""
        return self.cmac.weights[self._idx].sum(axis=1)

    def target(self) -> NDArray[np.float64]:
        """The feed-forward a perfect inverse would give: ``F^{-1}(y_d, y_d')`` at each step."""
        ref = self.reference
        return self.plant.inverse(ref.y[:-1, 0], ref.y[:-1, 1], ref.ydot[:, 1])

    def run_pass(self, y0: ArrayLike | None = None, train: bool = True,
                 feedforward: ArrayLike | None = None) -> PassResult:
        """One pass over the reference from ``y0`` (default ``y_d(0)``), training if asked.

        ``feedforward`` (one value per step) replaces the CMAC's output, to run the loop with a
        fixed feed-forward such as the plant's exact inverse; the CMAC is then not trained.

        Raises
        ------
        DivergenceError
            If the state or ``x_a`` leaves ``bound`` or stops being finite.
        ValueError
            If ``y0`` is not a finite pair.
        """
        ref = self.reference
        y_start = ref.y[0] if y0 is None else np.asarray(y0, dtype=float)
        if y_start.shape != (2,) or not np.all(np.isfinite(y_start)):
            raise ValueError(f"y0 must be a finite (position, velocity) pair; got {y0!r}")
        n, h = ref.n_steps, ref.h
        fixed = None
        if feedforward is not None:
            fixed = np.asarray(feedforward, dtype=float).reshape(-1)
            if fixed.shape != (n,) or not np.all(np.isfinite(fixed)):
                raise ValueError(f"feedforward must be {n} finite values, one per step; "
                                 f"got shape {np.shape(feedforward)}")
            fixed = fixed.tolist()
            train = False
        w, idx = self.cmac.weights, self._idx
        pd, vd = ref.y[:, 0].tolist(), ref.y[:, 1].tolist()
        accel = self.plant.accel
        kp, kv, gain, beta, bound = self.kp, self.kv, h * self.alpha, h * self.beta, self.bound
        y = np.empty((n + 1, 2))
        x_a = np.empty(n)
        x_q = np.empty(n)
        p, v = float(y_start[0]), float(y_start[1])
        y[0] = p, v
        self.iteration += 1
        for k in range(n):
            ik = idx[k]
            xa = float(w[ik].sum()) if fixed is None else fixed[k]
            xq = kp * (pd[k] - p) + kv * (vd[k] - v)
            acc = accel(p, v, xa + xq)
            p, v = p + h * v, v + h * acc
            if not (abs(p) <= bound and abs(v) <= bound and abs(xa) <= bound):
                raise DivergenceError(
                    f"FBE diverged in iteration {self.iteration} at t = {k * h:.4g}: "
                    f"|p|, |v| or |x_a| exceeded {bound:g} (p={p:.3g}, v={v:.3g}, x_a={xa:.3g})",
                    self.iteration, k)
            if train:
                delta = gain * xq - beta * xa  # eq. (4.7), plus output limiting towards 0
                if self._fast:
                    w[ik] += delta
                else:
                    np.add.at(w, ik, delta)
            x_a[k], x_q[k] = xa, xq
            y[k + 1] = p, v
        return PassResult(y, x_a, x_q)

    def learn(self, n_iterations: int, y0: ArrayLike | None = None,
              snapshots: Sequence[int] = ()) -> LearningCurve:
        """Train for ``n_iterations`` passes; record the learning curve and chosen passes.

        Divergence is reported through ``status`` (the run stops there), never as an overflow.
        """
        if isinstance(n_iterations, bool) or int(n_iterations) != n_iterations \
                or n_iterations < 1:
            raise ValueError(f"n_iterations must be a positive integer; got {n_iterations!r}")
        rms, pxa, pxq, snaps = [], [], [], {}
        for i in range(1, int(n_iterations) + 1):
            try:
                r = self.run_pass(y0, train=True)
            except DivergenceError:
                return LearningCurve(np.array(rms), np.array(pxa), np.array(pxq), "diverged", i,
                                     snaps)
            rms.append(r.rms_error(self.reference))
            pxa.append(float(np.abs(r.x_a).max()))
            pxq.append(float(np.abs(r.x_q).max()))
            if i in snapshots:
                snaps[i] = r
        return LearningCurve(np.array(rms), np.array(pxa), np.array(pxq), "completed", None,
                             snaps)


# -- the convex program ------------------------------------------------------------------------
@dataclass(frozen=True)
class FeedforwardFit:
    """Least-squares CMAC weights for the perfect-inverse feed-forward, and the fit's residual."""

    weights: NDArray[np.float64]
    target: NDArray[np.float64]
    fitted: NDArray[np.float64]
    residual_rms: float
    status: str


def best_feedforward(controller: FBEController, solver: str = "CLARABEL") -> FeedforwardFit:
    """``min_w ||Phi w - x*||^2`` over the CMAC weights, ``x* = F^{-1}(y_d, y_d')`` (convex QP).

    ``Phi`` is the CMAC's ``d x_a / d w`` along the reference, so the optimum is the best
    feed-forward the CMAC can represent: the floor for the online result's residual.

    Raises
    ------
    RuntimeError
        If the solver does not report an optimal solution.
    """
    instance(controller, FBEController, "controller")
    choice(solver, cp.installed_solvers(), "solver")
    phi = controller.cmac.features(controller.cmac_inputs())
    target = controller.target()
    w = cp.Variable(phi.shape[1])
    # scaled by 1/N so the objective is the mean square, well conditioned for any pass length
    prob = cp.Problem(cp.Minimize(cp.sum_squares(phi @ w - target) / target.size))
    prob.solve(solver=solver)
    if prob.status != cp.OPTIMAL or w.value is None:
        raise RuntimeError(f"least-squares feed-forward fit failed: solver {solver} returned "
                           f"status {prob.status!r}")
    fitted = phi @ w.value
    return FeedforwardFit(np.asarray(w.value), target, fitted,
                          float(np.sqrt(np.mean((fitted - target) ** 2))), prob.status)


def feedforward_residual(controller: FBEController) -> float:
    """RMS of ``x_a - x*`` along the reference for the controller's current weights."""
    instance(controller, FBEController, "controller")
    return float(np.sqrt(np.mean((controller.feedforward() - controller.target()) ** 2)))
