"""What a closed-loop run shows about the guarantee of Sec. 3: false alarms, missed detections,
fault events and their detection delays, and the chain of set memberships behind them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, finite_matrix, integer
from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.membership import Membership
from ftcbook.fdi.simulation import FDISimulation


@dataclass(frozen=True)
class FaultEvents:
    """The fault events of a simulation (one per maximal run of faulty samples of a sensor).

    Attributes
    ----------
    trial, onset, sensor : ndarray of int
        Where each event is: trial index, first faulty sample, sensor.
    last : ndarray of int
        Last faulty sample of the event.
    first_flag : ndarray of int
        First sample at or after the onset where that sensor is flagged (``T`` if never).
    detected : ndarray of bool
        Flagged before ``last + tau - 1`` (the last window that still holds a faulty sample).
    """

    trial: NDArray[np.intp]
    onset: NDArray[np.intp]
    sensor: NDArray[np.intp]
    last: NDArray[np.intp]
    first_flag: NDArray[np.intp]
    detected: NDArray[np.bool_]

    @property
    def delay(self) -> NDArray[np.intp]:
        """Samples from the onset to the first flag."""
        return self.first_flag - self.onset


def fault_events(sim: FDISimulation, tau: int) -> FaultEvents:
    """Extract the fault events of ``sim`` and whether and when each was flagged (vectorised)."""
    integer(tau, "tau", low=1)
    Bt, T, S = sim.flagged.shape
    t_idx = np.arange(T)
    flag_t = np.where(sim.flagged, t_idx[None, :, None], T)
    next_flag = np.minimum.accumulate(flag_t[:, ::-1], axis=1)[:, ::-1]
    f = sim.faulty
    onset = f & ~np.concatenate([np.zeros((Bt, 1, S), bool), f[:, :-1]], axis=1)
    ending = f & ~np.concatenate([f[:, 1:], np.zeros((Bt, 1, S), bool)], axis=1)
    b, t0, s = np.nonzero(onset)
    # the matching end: first ending at or after the onset
    end_t = np.where(ending, t_idx[None, :, None], T)
    last = np.minimum.accumulate(end_t[:, ::-1], axis=1)[:, ::-1][b, t0, s]
    first = next_flag[b, t0, s]
    return FaultEvents(b, t0, s, last, first, first <= np.minimum(last + tau - 1, T - 1))


def score_simulation(design: FDIDesign, sim: FDISimulation, xbar: ArrayLike,
                     separated: ArrayLike | None = None) -> dict[str, object]:
    """Count what the guarantee of Sec. 3 promises and what happened in a run.

    Parameters
    ----------
    design : FDIDesign
    sim : FDISimulation
    xbar : array_like, shape (T + 1, n)
        The reference of the run.
    separated : array_like of bool, shape (T + 1, S), optional
        Where (17) holds (from :func:`ftcbook.fdi.separation.separation_margins` ``> 0``);
        missed detections are then split by it.

    Returns
    -------
    dict
        ``false_alarms`` (flag with an entirely healthy window) and ``healthy_tests``;
        ``missed_detections`` (no flag with an entirely faulty window) and ``faulty_tests``;
        ``faulty_outside_RF`` (residual of an entirely faulty window outside ``R^{i,F}_k``);
        per fault event (an onset of ``y^i = eta^{i,F}``): ``faults``, ``undetected_faults``
        (no flag while the window holds faulty samples), ``delay_histogram`` (first flag minus
        onset, samples) and ``max_delay``; ``feedback_outside_S`` (the delayed estimate used in
        (6) has its error outside its ``S~^i``), ``tracking_outside_Sstar`` (``z_t`` outside
        ``S^{tau,*}_z``), ``no_healthy_steps``; with ``separated`` also
        ``missed_where_separated`` / ``missed_where_not_separated``, ``faulty_tests_separated``;
        the same keys ``..._per_sensor`` as lists.
    """
    xbar = finite_matrix(xbar, (None, sim.x.shape[-1]), "xbar")
    if separated is not None:
        finite_array(separated, "separated", (None, design.n_sensors))
    tau, S = design.tau, design.n_sensors
    Bt, T, _ = sim.flagged.shape
    healthy_w, faulty_w = sim.window == 0, sim.window == 2
    fa = sim.flagged & healthy_w
    md = ~sim.flagged & faulty_w
    out: dict[str, object] = {
        "trials": Bt, "steps": T,
        "healthy_tests": int(healthy_w.sum()), "false_alarms": int(fa.sum()),
        "false_alarms_per_sensor": fa.sum(axis=(0, 1)).tolist(),
        "faulty_tests": int(faulty_w.sum()), "missed_detections": int(md.sum()),
        "missed_detections_per_sensor": md.sum(axis=(0, 1)).tolist(),
        "faulty_outside_RF": int((faulty_w & ~sim.in_faulty_set).sum()),
        "no_healthy_steps": int(sim.no_healthy.sum()),
    }
    if separated is not None:
        sep = np.broadcast_to(np.asarray(separated, dtype=bool)[:T], (Bt, T, S))
        out["faulty_tests_separated"] = int((faulty_w & sep).sum())
        out["missed_where_separated"] = int((md & sep).sum())
        out["missed_where_not_separated"] = int((md & ~sep).sum())
    # fault events and detection delays
    ev = fault_events(sim, tau)
    b, s, detected = ev.trial, ev.sensor, ev.detected
    delays = ev.delay[detected]
    hist = np.bincount(delays) if delays.size else np.zeros(0, int)
    out.update({
        "faults": int(b.size), "undetected_faults": int((~detected).sum()),
        "delay_histogram": {int(k): int(v) for k, v in enumerate(hist) if v},
        "max_delay": int(delays.max()) if delays.size else None,
        "faults_per_sensor": np.bincount(s, minlength=S).tolist(),
    })
    # the chain of the guarantee: feedback estimates in S~, tracking error in S^{tau,*}
    z = sim.x - xbar[None, :, :]
    star = Membership.of(design.tracking_star)
    out["feedback_outside_S"] = feedback_outside_sets(design, sim)
    out["tracking_outside_Sstar"] = int((~star.contains(z)).sum())
    out["max_abs_tracking_error"] = float(np.abs(z).max())
    return out


def feedback_outside_sets(design: FDIDesign, sim: FDISimulation) -> int:
    """Samples where the delayed estimate used in (6), ``x_hat^{i_t}_{t-tau+1}``, has its error
    outside its ``S~^i`` (the premise of Corollary 5; broken by a repaired observer)."""
    tau, S = design.tau, design.n_sensors
    Bt, T, _ = sim.flagged.shape
    rows = np.arange(Bt)
    tests = [Membership.of(e.Omega) for e in design.estimation]
    outside = 0
    for t in range(tau - 1, T):
        td = t - tau + 1
        sel = sim.selected[:, t]
        err = sim.x[:, td] - sim.xhat[rows, td, sel]
        for i in range(S):
            on = sel == i
            if on.any():
                outside += int((~tests[i].contains(err[on])).sum())
    return outside
