"""The published and the corrected observer compared: transfer functions and simulations.

Each function runs one study of chapter 3 on a :class:`~ftcbook.ncs.observer.SampledPlant` and
returns rows (dicts) or summary numbers; the chapter shows them and checks them against the
paper. ``gains`` maps a design's name to its gain ``F``; every simulation closes the loop with a
state feedback ``K_c`` on the estimate (:func:`ftcbook.ncs.example.stabilising_feedback`).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.ncs import eigenstructure as es
from ftcbook.ncs import model_matching as mm
from ftcbook.ncs import observer as no


def left_eigenvector(L: ArrayLike, value: float = 0.0) -> NDArray[np.float64]:
    """The left eigenvector ``h`` of ``L`` (``h L = lambda h``) for the eigenvalue ``lambda``
    nearest ``value``, scaled so that ``h[0] = 1`` (which must not vanish)."""
    left = np.linalg.eig(np.asarray(L, dtype=float).T)
    h = left.eigenvectors[:, np.argmin(np.abs(left.eigenvalues - value))].real
    if abs(h[0]) < 1e-12:
        raise ValueError("the eigenvector's first entry vanishes; it cannot be scaled by it")
    return h / h[0]


def plain_pole_placement(Phi: ArrayLike, C: ArrayLike, tau: int,
                         poles: ArrayLike) -> NDArray[np.float64]:
    """A gain ``F`` with ``eig(Phi - F C Phi^-tau) = poles`` from python-control's ``place`` on
    the dual pair, ignoring eigenvectors: the spectrum of a decoupled design, not its
    decoupling."""
    Phi = np.asarray(Phi, dtype=float)
    G = es.effective_output(Phi, np.atleast_2d(np.asarray(C, dtype=float)), tau)
    return ct.place(Phi.T, G.T, list(poles)).T


def transfer_rows(plant: no.SampledPlant, gains: Mapping[str, ArrayLike], Q: ArrayLike, tau: int,
                  n_direct: int = 2001) -> list[dict[str, object]]:
    """Per design: the largest gain of ``G_rd`` (state space (7) and eq. (11) evaluated directly
    on ``n_direct`` points of the unit circle), of ``G_rf`` (12), and of ``G_rd`` for the
    immediately available residual ``r_w = Q (w - what)``."""
    grid = np.exp(1j * np.linspace(0.0, np.pi, n_direct))
    rows = []
    for name, F in gains.items():
        rows.append({
            "design": name,
            "max σ(G_rd), state space": no.frequency_gain(no.g_rd(plant, F, Q, tau))[1].max(),
            "max |(11)|, direct": np.max(np.abs(no.eq11_response(plant, F, Q, tau, grid))),
            "max σ(G_rf)": no.frequency_gain(no.g_rf(plant, F, Q, tau))[1].max(),
            "max σ(G_rd), r_w": no.frequency_gain(
                no.g_rd(plant, F, Q, tau, residual="delayed"))[1].max()})
    return rows


def grf_markov(plant: no.SampledPlant, F: ArrayLike, Q: ArrayLike, tau: int,
               count: int = 4) -> NDArray[np.float64]:
    """The first ``count`` Markov parameters of ``G_rf`` (12), shape ``(count, faults)`` for a
    scalar residual: the impulse response of the residual to each fault."""
    return no.markov_parameters(mm.minimal(no.g_rf(plant, F, Q, tau)), count)[:, 0, :]


def unstable_mode(plant: no.SampledPlant, gains: Mapping[str, ArrayLike], Q: ArrayLike,
                  tau: int, feedback: ArrayLike, d: ArrayLike) -> dict[str, no.Simulation]:
    """Fault-free closed-loop runs under the disturbance sequence ``d``, one per design."""
    d = np.asarray(d, dtype=float)
    u, f = np.zeros((len(d), 1)), np.zeros((len(d), plant.Gamma_f.shape[1]))
    return {name: no.simulate(plant, F, Q, tau, u, d, f, feedback=feedback)
            for name, F in gains.items()}


def growth_per_step(e: ArrayLike, window: int = 5) -> float:
    """Geometric mean growth of ``|e(k)|`` over the last ``window`` steps of a run."""
    norm = np.linalg.norm(np.asarray(e, dtype=float), axis=1)
    if len(norm) <= window:
        raise ValueError(f"need more than {window} steps; got {len(norm)}")
    return float((norm[-1] / norm[-1 - window]) ** (1 / window))


def joint_spectral_bound(Ls: list[NDArray[np.float64]], length: int = 6) -> float:
    """``max rho(L_i1 ... L_ik)^(1/k)`` over all products of ``k = length`` of the ``L_tau``.

    A lower bound on the joint spectral radius of the switched error; it equals it when the
    ``L_tau`` have rank one with a common range (as the decoupled gains of the example do)."""
    return max(max(abs(np.linalg.eigvals(np.linalg.multi_dot(p)))) ** (1 / length)
               for p in itertools.product(Ls, repeat=length))


def switched_delay(plant: no.SampledPlant, Q: ArrayLike, feedback: ArrayLike,
                   rng: np.random.Generator, steps: int = 40, delays: tuple[int, ...] = (0, 1, 2),
                   free_pole: float = 0.3) -> dict[str, object]:
    """A random delay ``tau_k`` in ``delays`` with one decoupled gain per delay (same ``Q``).

    Draws, in order, the delays, a disturbance in ``[-1, 1]`` and output noise of standard
    deviation 0.01; an actuator fault of 1 starts half-way. Returns the ``gains``, the run with
    noise and fault (``"sim"``), the relative mismatch of its error against a direct iteration
    of (7), :func:`joint_spectral_bound` of the ``L_tau`` and the largest fault-free,
    noise-free residual after ``k = 0``.
    """
    gains = {t: es.decoupled_observer(plant.Phi, plant.C, plant.Gamma_d, t, [free_pole], Q=Q).F
             for t in delays}
    tau_seq = rng.integers(min(delays), max(delays) + 1, steps)
    d = rng.uniform(-1, 1, (steps, 1))
    f = np.zeros((steps, 2))
    f[steps // 2:, 1] = 1.0
    v = 0.01 * rng.standard_normal((steps, 2))
    x0, u = np.array([0.5, -0.2]), np.zeros((steps, 1))
    sim = no.simulate(plant, gains, Q, tau_seq, u, d, f, x0=x0, noise=v, feedback=feedback)
    e_direct = no.propagate_error(plant, gains, tau_seq, d, f, x0, noise=v)
    clean = no.simulate(plant, gains, Q, tau_seq, u, d, np.zeros_like(f), x0=x0,
                        feedback=feedback)
    Ls = [no.observer_matrix(plant.Phi, plant.C, gains[t], t) for t in delays]
    return {"gains": gains, "sim": sim, "d": d, "f": f,
            "mismatch": float(np.max(np.abs(sim.e - e_direct)) / np.max(np.abs(sim.e))),
            "rho6": joint_spectral_bound(Ls, 6),
            "max |r| fault-free": float(np.abs(clean.r[1:]).max())}


@dataclass(frozen=True)
class FaultResponses:
    """Residuals of Figs. 2 and 3: fault-free, both faults, and each fault's part alone."""

    t: NDArray[np.float64]
    d: NDArray[np.float64]
    r_fault_free: NDArray[np.float64]
    r_faults: NDArray[np.float64]
    parts: NDArray[np.float64]
    """``(faults, K)``: the residual's response to each fault alone, without disturbance."""


def fault_responses(plant: no.SampledPlant, F: ArrayLike, Q: ArrayLike, tau: int,
                    feedback: ArrayLike, d: ArrayLike, onsets: tuple[float, float] = (4.0, 7.0),
                    amplitude: float = 10.0) -> FaultResponses:
    """The scenario of Figs. 2–3: disturbance ``d``, then step faults of ``amplitude`` from
    ``onsets`` seconds (sensor fault first, actuator fault second)."""
    d = np.asarray(d, dtype=float)
    K = len(d)
    t = np.arange(K) * plant.T
    u = np.zeros((K, 1))
    f = np.zeros((K, 2))
    for j, onset in enumerate(onsets):
        f[t >= onset, j] = amplitude

    def run(dist, faults):
        return no.simulate(plant, F, Q, tau, u, dist, faults, feedback=feedback).r[:, 0]

    parts = np.array([run(np.zeros_like(d), f * (np.arange(2) == j)) for j in range(2)])
    return FaultResponses(t, d[:, 0], run(d, np.zeros_like(f)), run(d, f), parts)
