"""The closed loop of Fig. 1: plant (1), observers (4), residual tests, switch and feedback (6).

:func:`simulate_fdi` runs many trials at once (numpy over the first axis), with sensor losses (8)
injected by a fault mask and bounded signals from :mod:`ftcbook.fdi.signals`; it records what
the guarantee of Sec. 3 is about (flags, windows, the estimator fed back, membership of the
faulty residual set), which :mod:`ftcbook.fdi.scoring` counts.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import choice, finite_array, integer
from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.membership import Membership
from ftcbook.fdi.references import require_nominal_reference
from ftcbook.fdi.residuals import fault_flags, reference_output, residual, select_estimator
from ftcbook.fdi.signals import box_noise, fault_mask, zonotope_points


@dataclass(frozen=True)
class FDISimulation:
    """Closed-loop run of :func:`simulate_fdi`; arrays have the trials on the first axis.

    Attributes
    ----------
    x : (B, T+1, n)
        Plant states.
    xhat : (B, T+1, S, n)
        Observer estimates.
    u : (B, T, m)
        Applied inputs (6).
    y : (B, T, S, p)
        Measurements (1b), or ``eta^{i,F}`` while faulty (8).
    residual : (B, T, S, p tau)
        Residuals (9); NaN for ``t < tau``.
    flagged : (B, T, S)
        Decision ``r^i_t not in R^{i,H}`` (False for ``t < tau``).
    selected : (B, T)
        Estimator used by the feedback at ``t`` (the switch).
    faulty : (B, T, S)
        Fault mask (True where the sample is faulty).
    window : (B, T, S) int8
        Status of the residual window ``[t-tau+1, t]``: 0 healthy, 1 mixed, 2 entirely faulty,
        -1 no residual (``t < tau``).
    in_faulty_set : (B, T, S)
        Whether ``r^i_t in R^{i,F}_t`` (15) (False for ``t < tau``).
    no_healthy : (B, T)
        Every estimator was excluded; the switch kept the previous one.
    """

    x: NDArray[np.float64]
    xhat: NDArray[np.float64]
    u: NDArray[np.float64]
    y: NDArray[np.float64]
    residual: NDArray[np.float64]
    flagged: NDArray[np.bool_]
    selected: NDArray[np.intp]
    faulty: NDArray[np.bool_]
    window: NDArray[np.int8]
    in_faulty_set: NDArray[np.bool_]
    no_healthy: NDArray[np.bool_]




def simulate_fdi(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike,
                 faults: Sequence[tuple[int, int, int | None]] | ArrayLike = (),
                 rng: np.random.Generator | int | None = None, n_trials: int = 1,
                 noise: str | NDArray = "mixed", initial: str = "random", dwell: int = 0,
                 w: ArrayLike | None = None, eta: ArrayLike | None = None,
                 eta_fault: ArrayLike | None = None, z0: ArrayLike | None = None,
                 xtilde0: ArrayLike | None = None,
                 prehistory: ArrayLike | None = None) -> FDISimulation:
    """Simulate plant (1), observers (4), residuals (9), decisions, switch and feedback (6).

    At each ``t``: measure (faulty sensors output ``eta^{i,F}``, eq. (8)); for ``t >= tau``
    form the residuals (9) and flag ``r^i_t not in R^{i,H}``; the switch picks the lowest-index
    estimator not flagged at any of the last ``dwell + 1`` steps (``dwell=0``: the paper's rule,
    only the current decision); apply ``u_t = u_bar_t + K (x_bar_{t-tau+1} -
    x_hat^{i_t}_{t-tau+1})``; update the observers and the plant.

    The run starts from the lifted tracking error ``zeta_0 = [z_0; ...; z_{-tau+1}]`` and the
    estimation errors ``x~^i_0``; for ``t - tau + 1 < 0`` the feedback term uses
    ``K (d_{t-tau+1} - z_{t-tau+1})`` with the pre-history ``d`` of feedback estimation errors.
    Together this is a state of the lifted loop (12), so the sets apply from ``t = 0`` when
    ``zeta_0 in S^tau_z``, ``x~^i_0 in S~^i`` and ``d`` in the box of the ``S~^i``.

    Parameters
    ----------
    design : FDIDesign
    xbar, ubar : array_like, shapes (T + 1, n), (T, m)
        A reference obeying (2) (checked).
    faults : list of (sensor, onset, end) or bool array
        See :func:`~ftcbook.fdi.signals.fault_mask`.
    rng : numpy Generator or seed
    n_trials : int
        Independent trials run together (vectorised).
    noise : str or bool array over trials
        :func:`~ftcbook.fdi.signals.box_noise` mode for ``w``, ``eta``, ``eta^F`` not given
        explicitly.
    initial : {'random', 'zero'}
        ``'random'``: ``zeta_0``, ``x~^i_0`` and ``d`` drawn in ``S^tau_z``, ``S~^i``, the box
        (:func:`~ftcbook.fdi.signals.zonotope_points`, mode ``noise``); ``'zero'``: all zero.
    dwell : int
        Extra steps an estimator stays excluded after its last flag (see
        :func:`~ftcbook.fdi.recovery.recovery_steps`: ``dwell >= d + tau - 1`` guarantees a
        recovered observer).
    w, eta, eta_fault : array_like, optional
        Shapes (B, T, r), (B, T, S, p), (B, T, S, p).
    z0, xtilde0, prehistory : array_like, optional
        Shapes (B, n tau) (newest first), (B, S, n), (B, tau - 1, n) (times ``-tau+1..-1``).

    Returns
    -------
    FDISimulation
    """
    if not isinstance(rng, (np.random.Generator, np.random.BitGenerator,
                            np.random.SeedSequence, type(None))):
        integer(rng, "rng", low=0)
    rng = np.random.default_rng(rng)
    xbar, ubar = _checked_run(design, xbar, ubar, n_trials, dwell, initial)
    Bt, T = int(n_trials), ubar.shape[0]
    mask = fault_mask(faults, Bt, T, design.n_sensors)
    signals = _signals(design, rng, Bt, T, noise, w, eta, eta_fault)
    start = _initial_state(design, rng, Bt, noise, initial == "zero", z0, xtilde0, prehistory)
    return _run_loop(design, xbar, ubar, mask, dwell, signals, start)


def _checked_run(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike, n_trials: int,
                 dwell: int, initial: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The reference as arrays after checking it (2) and the run's options."""
    xbar = np.asarray(xbar, dtype=float)
    ubar = np.asarray(ubar, dtype=float)
    require_nominal_reference(design.A, design.B, xbar, ubar)
    integer(n_trials, "n_trials", 1)
    integer(dwell, "dwell", 0)
    choice(initial, ("random", "zero"), "initial")
    return xbar, ubar


def _given(a: ArrayLike | None, shape: tuple[int, ...], name: str,
           make: Callable[[], NDArray[np.float64]]) -> NDArray[np.float64]:
    """``a`` checked to have ``shape``, or ``make()`` when it is not given."""
    if a is None:
        return make()
    return finite_array(a, name, shape, nonempty=False)


def _signals(design: FDIDesign, rng: np.random.Generator, Bt: int, T: int, noise: str | NDArray,
             w: ArrayLike | None, eta: ArrayLike | None,
             eta_fault: ArrayLike | None) -> tuple[NDArray, NDArray, NDArray]:
    """Disturbance ``w``, noise ``eta`` and faulty output ``eta^{i,F}``, given or drawn in that
    order by :func:`ftcbook.fdi.signals.box_noise` in ``W``, ``V^i``, ``V^{i,F}``."""
    r, S, p = design.E.shape[1], design.n_sensors, design.p
    wb = np.abs(design.W.generators).sum(axis=1)
    w = _given(w, (Bt, T, r), "w", lambda: box_noise(rng, wb, (Bt, T, r), noise))
    vb = np.stack([np.abs(v.generators).sum(1) for v in design.V])  # (S, p)
    vfb = np.stack([np.abs(v.generators).sum(1) for v in design.V_fault])
    eta = _given(eta, (Bt, T, S, p), "eta", lambda: box_noise(rng, vb, (Bt, T, S, p), noise))
    eta_fault = _given(eta_fault, (Bt, T, S, p), "eta_fault",
                       lambda: box_noise(rng, vfb, (Bt, T, S, p), noise))
    return w, eta, eta_fault


def _initial_state(design: FDIDesign, rng: np.random.Generator, Bt: int, noise: str | NDArray,
                   zero: bool, z0: ArrayLike | None, xtilde0: ArrayLike | None,
                   prehistory: ArrayLike | None) -> tuple[NDArray, NDArray, NDArray]:
    """``zeta_0``, ``x~^i_0`` and the pre-history ``d``, given, zero, or drawn in that order in
    ``S^tau_z``, ``S~^i`` and the box of the ``S~^i``."""
    n, S, tau = design.n, design.n_sensors, design.tau

    def initial_lifted() -> NDArray[np.float64]:
        if zero:
            return np.zeros((Bt, n * tau))
        return zonotope_points(rng, design.tracking.Omega, Bt, noise)

    def initial_errors() -> NDArray[np.float64]:
        if zero:
            return np.zeros((Bt, S, n))
        return np.stack([zonotope_points(rng, e.Omega, Bt, noise) for e in design.estimation],
                        axis=1)

    def initial_prehistory() -> NDArray[np.float64]:
        if zero:
            return np.zeros((Bt, tau - 1, n))
        pts = zonotope_points(rng, design.estimation_box, Bt * (tau - 1), noise)
        return pts.reshape(Bt, tau - 1, n)

    zeta0 = _given(z0, (Bt, n * tau), "z0", initial_lifted)
    xt0 = _given(xtilde0, (Bt, S, n), "xtilde0", initial_errors)
    pre = _given(prehistory, (Bt, tau - 1, n), "prehistory", initial_prehistory)
    return zeta0, xt0, pre


def _test_window(design: FDIDesign, t: int, y: NDArray, mask: NDArray, xbar: NDArray,
                 ubar: NDArray, faulty_tests: Sequence[Membership]) -> tuple:
    """At ``t >= tau``: residuals (9), membership of ``R^{i,F}_t`` (15), the decisions and the
    window status (0 healthy, 1 mixed, 2 entirely faulty)."""
    tau, S = design.tau, design.n_sensors
    res = np.empty((y.shape[0], S, design.p * tau))
    in_F = np.empty((y.shape[0], S), dtype=bool)
    yw = y[:, t - tau + 1:t + 1].transpose(0, 2, 1, 3)  # (B, S, tau, p)
    for i in range(S):
        res[:, i] = residual(design, i, yw[:, i], xbar[t - tau], ubar[t - tau:t])
        ybar = reference_output(design, i, xbar[t - tau], ubar[t - tau:t])
        in_F[:, i] = faulty_tests[i].contains(res[:, i] + ybar)
    nf = mask[:, t - tau + 1:t + 1].sum(axis=1)
    window = np.where(nf == 0, 0, np.where(nf == tau, 2, 1))
    return res, in_F, fault_flags(design, res), window


def _run_loop(design: FDIDesign, xbar: NDArray, ubar: NDArray, mask: NDArray, dwell: int,
              signals: tuple[NDArray, NDArray, NDArray],
              start: tuple[NDArray, NDArray, NDArray]) -> FDISimulation:
    """Step the loop of :func:`simulate_fdi` from its drawn signals and initial state."""
    A, B, E, K, tau = design.A, design.B, design.E, design.K, design.tau
    w, eta, eta_fault = signals
    zeta0, xt0, pre = start
    n, S, p, (T, m), Bt = design.n, design.n_sensors, design.p, ubar.shape, mask.shape[0]
    Cs = np.stack(design.C)  # (S, p, n)
    Ls = np.stack(design.L)  # (S, n, p)
    x = np.empty((Bt, T + 1, n))
    xhat = np.empty((Bt, T + 1, S, n))
    u = np.empty((Bt, T, m))
    y = np.empty((Bt, T, S, p))
    res = np.full((Bt, T, S, p * tau), np.nan)
    flagged = np.zeros((Bt, T, S), dtype=bool)
    in_F = np.zeros((Bt, T, S), dtype=bool)
    selected = np.zeros((Bt, T), dtype=np.intp)
    no_healthy = np.zeros((Bt, T), dtype=bool)
    window = np.full((Bt, T, S), -1, dtype=np.int8)
    x[:, 0] = xbar[0] + zeta0[:, :n]
    xhat[:, 0] = x[:, 0, None, :] - xt0
    # Feedback errors x~ - z at times -tau+1..-1 (index j -> time j - tau + 1).
    z_pre = zeta0.reshape(Bt, tau, n)[:, ::-1][:, :-1]  # z_{-tau+1..-1}
    e_pre = pre - z_pre
    last_flag = np.full((Bt, S), -np.inf)
    prev = np.zeros(Bt, dtype=np.intp)
    rows = np.arange(Bt)
    VF_test = [Membership.of(design.V_fault[i].power(tau)) for i in range(S)]
    for t in range(T):
        healthy_y = np.einsum("spn,bn->bsp", Cs, x[:, t]) + eta[:, t]
        y[:, t] = np.where(mask[:, t, :, None], eta_fault[:, t], healthy_y)
        if t >= tau:
            res[:, t], in_F[:, t], flagged[:, t], window[:, t] = _test_window(
                design, t, y, mask, xbar, ubar, VF_test)
        last_flag = np.where(flagged[:, t], t, last_flag)
        excluded = last_flag >= t - dwell
        sel = select_estimator(excluded, prev)
        no_healthy[:, t] = excluded.all(axis=1)
        selected[:, t] = sel
        prev = sel
        td = t - tau + 1
        corr = xbar[td] - xhat[rows, td, sel] if td >= 0 else e_pre[:, td + tau - 1]
        u[:, t] = ubar[t] + corr @ K.T
        innov = y[:, t] - np.einsum("spn,bsn->bsp", Cs, xhat[:, t])
        xhat[:, t + 1] = (xhat[:, t] @ A.T + (u[:, t] @ B.T)[:, None, :]
                          + np.einsum("snp,bsp->bsn", Ls, innov))
        x[:, t + 1] = x[:, t] @ A.T + u[:, t] @ B.T + w[:, t] @ E.T
    return FDISimulation(x=x, xhat=xhat, u=u, y=y, residual=res, flagged=flagged,
                         selected=selected, faulty=mask, window=window, in_faulty_set=in_F,
                         no_healthy=no_healthy)
