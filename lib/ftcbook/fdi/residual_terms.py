"""The healthy residual of Lemma 2 rebuilt term by term from a closed-loop run (eq. (10)).

Stoican, Petzke, Prodan & Streif (IFAC SAFEPROCESS 2018), Lemma 2: while sensor ``i`` is
healthy, its residual (9) is a sum of known maps of the tracking error, the fed-back estimation
error, the disturbance and the noise,

    r^{i,H}_k = Theta z_{k-tau} + Phi_{C^i,A,BK} (x~_{[k-2tau+1,k-tau]} - z_{[k-2tau+1,k-tau]})
                + Phi_{C^i,A,E} w_{window} + eta^i_{[k-tau+1,k]}.

Two things in the printed (10) can be read two ways, and :func:`lemma2_terms` evaluates both:

* ``window``: the proof of Lemma 2 expands the outputs over ``w_{[k-tau,k-1]}`` (``tau``
  samples, as ``Phi^tau_{C^i,A,E}`` needs); the statement prints ``w_{[k-tau+1,k-1]}``
  (``tau - 1`` samples). ``'printed'`` applies ``Phi^tau`` to the printed window with the sample
  it lacks, ``w_{k-tau}``, taken as zero.
* ``estimator``: the control (6) feeds back the estimator ``i_t`` the switch picks at each ``t``,
  so the error in (10) is ``x~^{i_t}_{t-tau+1}`` (``'switched'``); the printed superscript ``i``
  (``'own'``) is right only while the feedback uses sensor ``i``'s estimator.

:func:`lemma2_gap` compares each reading with the residual the loop actually produced;
:func:`lemma2_readings` does it on a run with recorded extreme noise.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import choice, finite_array, integer
from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.signals import box_noise
from ftcbook.fdi.simulation import FDISimulation, simulate_fdi

WINDOWS = ("proof", "printed")
"""Readings of the disturbance window of (10): ``w_{[k-tau,k-1]}`` or ``w_{[k-tau+1,k-1]}``."""
ESTIMATORS = ("switched", "own")
"""Readings of the fed-back estimation error of (10): ``x~^{i_t}`` or ``x~^i``."""


def _signals(design: FDIDesign, sim: FDISimulation, xbar: ArrayLike, w: ArrayLike,
             eta: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
    """``xbar``, ``w``, ``eta`` checked against the run's shapes."""
    Bt, T = sim.u.shape[:2]
    xbar = finite_array(xbar, "xbar", (T + 1, design.n))
    w = finite_array(w, "w", (Bt, T, design.E.shape[1]))
    eta = finite_array(eta, "eta", (Bt, T, design.n_sensors, design.p))
    return xbar, w, eta


def lemma2_terms(design: FDIDesign, sim: FDISimulation, i: int, xbar: ArrayLike, w: ArrayLike,
                 eta: ArrayLike, window: str = "proof",
                 estimator: str = "switched") -> NDArray[np.float64]:
    """Right-hand side of (10) for sensor ``i`` at every sample of a run.

    Parameters
    ----------
    design : FDIDesign
    sim : FDISimulation
        A run of :func:`ftcbook.fdi.simulation.simulate_fdi`.
    i : int
        Sensor (0-based).
    xbar : array_like, shape (T + 1, n)
        The reference the run followed.
    w, eta : array_like, shapes (B, T, r), (B, T, S, p)
        The disturbance and healthy noise the run was given.
    window : {'proof', 'printed'}
        Disturbance window (module docstring).
    estimator : {'switched', 'own'}
        Whose estimation error is fed back (module docstring).

    Returns
    -------
    ndarray, shape (B, T, p tau)
        NaN for ``k < 2 tau - 1`` (the window reaches before the run).
    """
    i = integer(i, "sensor i", 0, design.n_sensors - 1)
    choice(window, WINDOWS, "window")
    choice(estimator, ESTIMATORS, "estimator")
    xbar, w, eta = _signals(design, sim, xbar, w, eta)
    tau, r = design.tau, design.E.shape[1]
    Bt, T = sim.u.shape[:2]
    out = np.full((Bt, T, design.p * tau), np.nan)
    rows = np.arange(Bt)
    PE = design.phi_E[i] if window == "proof" else design.phi_E[i][:, r:]
    for k in range(2 * tau - 1, T):
        z_old = sim.x[:, k - tau] - xbar[k - tau]
        e = []
        for t in range(k - tau, k):                    # inputs u_{[k-tau,k-1]}, oldest first
            td = t - tau + 1
            used = sim.selected[:, t] if estimator == "switched" else np.full(Bt, i)
            e.append(xbar[td] - sim.xhat[rows, td, used])  # x~^{i_t}_{td} - z_{td}
        w_win = w[:, k - tau:k] if window == "proof" else w[:, k - tau + 1:k]
        out[:, k] = (z_old @ design.theta[i].T + np.concatenate(e, axis=1) @ design.phi_BK[i].T
                     + w_win.reshape(Bt, -1) @ PE.T
                     + eta[:, k - tau + 1:k + 1, i].reshape(Bt, -1))
    return out


def lemma2_gap(design: FDIDesign, sim: FDISimulation, xbar: ArrayLike, w: ArrayLike,
               eta: ArrayLike, window: str = "proof", estimator: str = "switched") -> float:
    """Largest ``|r^i_k - (10)|`` over trials, sensors and the samples where (10) applies
    (sensor ``i`` healthy over its window, ``k >= 2 tau - 1``), for one reading of (10)."""
    gap = 0.0
    for i in range(design.n_sensors):
        terms = lemma2_terms(design, sim, i, xbar, w, eta, window, estimator)
        ok = (sim.window[:, :, i] == 0) & ~np.isnan(terms[..., 0])
        if not ok.any():
            raise ValueError(f"the run has no healthy window of sensor {i} to test (10) on")
        gap = max(gap, float(np.abs(sim.residual[:, :, i][ok] - terms[ok]).max()))
    return gap


def lemma2_readings(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike,
                    faults: list[tuple[int, int, int]], n_trials: int = 20,
                    seed: int = 11) -> dict[tuple[str, str], float]:
    """:func:`lemma2_gap` for the proof's reading of (10) and for each printed one, on a run of
    :func:`ftcbook.fdi.simulation.simulate_fdi` (switch without dwell) with the disturbance and
    noise drawn at the vertices of their boxes and kept.

    Keys ``(window, estimator)``: ``('proof', 'switched')``, ``('printed', 'switched')`` and
    ``('proof', 'own')``.
    """
    xbar = finite_array(xbar, "xbar")
    ubar = finite_array(ubar, "ubar")
    B = integer(n_trials, "n_trials", 1)
    rng = np.random.default_rng(integer(seed, "seed", 0))
    T, r, S, p = ubar.shape[0], design.E.shape[1], design.n_sensors, design.p
    w = box_noise(rng, np.abs(design.W.generators).sum(axis=1), (B, T, r), "vertex")
    vb = np.stack([np.abs(v.generators).sum(axis=1) for v in design.V])
    eta = box_noise(rng, vb, (B, T, S, p), "vertex")
    sim = simulate_fdi(design, xbar, ubar, faults=faults, rng=rng, n_trials=B, w=w, eta=eta)
    return {key: lemma2_gap(design, sim, xbar, w, eta, *key)
            for key in (("proof", "switched"), ("printed", "switched"), ("proof", "own"))}
