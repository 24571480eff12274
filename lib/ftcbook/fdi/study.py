"""The computations of chapter 1 that are not methods of the paper: checks of the sets by brute
force, the comparison of switch rules after a repair, and the rows of the chapter's tables.

Functions return numbers or rows (dicts) for :func:`ftcbook.book.tables.show_table`; the chapter
shows them and states what they prove.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.gains import GainMatch
from ftcbook.fdi.membership import Membership
from ftcbook.fdi.recovery import fault_error_bound, recovery_steps
from ftcbook.fdi.signals import box_noise
from ftcbook.fdi.simulation import FDISimulation, simulate_fdi
from ftcbook.sets.invariance import homothetic_rpi

Fault = tuple[int, int, int]
"""A sensor loss ``(sensor, onset, end)`` (end exclusive), as in
:func:`ftcbook.fdi.signals.fault_mask`."""


def gain_rows(matches: Sequence[GainMatch]) -> list[dict[str, Any]]:
    """One row per sensor: printed gain, its error poles (5), the poles that reproduce it and
    their unrounded pole-placement gain (:func:`ftcbook.fdi.gains.match_printed_gains`)."""
    return [{"sensor": m.sensor + 1,
             "printed gain $L^i$": np.round(m.gain.ravel(), 3).tolist(),
             "poles of $A - L^iC^i$": np.round(m.poles.real, 4).tolist(),
             "poles that reproduce it": m.reproducing_poles.tolist(),
             "re-designed gain": np.round(m.redesigned_gain.ravel(), 4).tolist()}
            for m in matches]


def invariant_set_rows(design: FDIDesign) -> dict[str, dict[str, Any]]:
    """The RPI sets of the design by name: steps ``s``, ``alpha``, certified ``eps``, generators
    and the :func:`ftcbook.sets.invariance.verify_rpi` margin (``S~^i`` of (5), ``S^tau_z``)."""
    sets = [(f"$\\tilde S^{i + 1}$", S, m) for i, (S, m) in
            enumerate(zip(design.estimation, design.estimation_margins, strict=True))]
    sets.append((f"$S^\\tau_z$ ({design.n * design.tau}-D)", design.tracking,
                 design.tracking_margin))
    return {name: {"s": S.s, "α": S.alpha, "certified ε": S.eps,
                   "generators": S.Omega.n_generators, "RPI margin": margin}
            for name, S, margin in sets}


def vertex_driven_inside(design: FDIDesign, rng: np.random.Generator | int | None = 0,
                         n_trajectories: int = 2000, steps: int = 300) -> list[bool]:
    """Whether the error (5) of each observer, started at zero and driven by noise and
    disturbance at random vertices of ``V^i`` and ``W``, stays in ``S~^i`` at every step.

    A brute-force check of the sets: the vertices are the extreme inputs.
    """
    rng = np.random.default_rng(rng)
    vb = [np.abs(v.generators).sum(axis=1) for v in design.V]
    wb = np.abs(design.W.generators).sum(axis=1)
    inside = []
    for i, S in enumerate(design.estimation):
        F, L = design.A - design.L[i] @ design.C[i], design.L[i]
        x = np.zeros((n_trajectories, design.n))
        ok = True
        for _ in range(steps):
            eta = box_noise(rng, vb[i], (n_trajectories, design.p), "vertex")
            w = box_noise(rng, wb, (n_trajectories, wb.size), "vertex")
            x = x @ F.T - eta @ L.T + w @ design.E.T
            ok &= bool(S.Omega.contains(x, tol=1e-9).all())
        inside.append(ok)
    return inside


def homothety_scalings(design: FDIDesign) -> list[float]:
    """Smallest ``gamma`` with ``gamma S~^i`` invariant for (5)
    (:func:`ftcbook.sets.invariance.homothetic_rpi`, the Rakovic-Fiacchini idea); ``<= 1``
    confirms each ``S~^i``."""
    return [float(homothetic_rpi(design.A - design.L[i] @ design.C[i],
                                 (-design.L[i] @ design.V[i]) + (design.E @ design.W),
                                 S.Omega)[0])
            for i, S in enumerate(design.estimation)]


def recovery_dwell(design: FDIDesign, xbar: ArrayLike,
                   faults: Sequence[Fault]) -> tuple[list[int], int]:
    """Healthy steps each repaired observer needs to re-enter ``S~^i``
    (:func:`ftcbook.fdi.recovery.recovery_steps` from
    :func:`ftcbook.fdi.recovery.fault_error_bound` over the fault) and the dwell
    ``max + tau - 1`` that keeps it out of the feedback until then."""
    xbar = np.asarray(xbar, dtype=float)
    steps = [recovery_steps(design, i, fault_error_bound(design, i, xbar[on:end]))
             for i, on, end in faults]
    return steps, max(steps) + design.tau - 1


@dataclass(frozen=True)
class SwitchRun:
    """A closed-loop run with one switch rule, and what it shows.

    Attributes
    ----------
    sim : FDISimulation
    inside_star : float
        Fraction of samples (all trials) with the tracking error in ``S^{tau,*}_z``.
    flags_before_fault : int
        Flags raised on each faulty sensor before its fault (false alarms), summed.
    delays : list of int
        Per fault, the worst detection delay over the trials (samples after the onset).
    max_abs_tracking : float
        Largest ``|z|`` component.
    """

    sim: FDISimulation
    inside_star: float
    flags_before_fault: int
    delays: list[int]
    max_abs_tracking: float


def switch_run(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike, faults: Sequence[Fault],
               dwell: int, rng: int = 3, n_trials: int = 200) -> SwitchRun:
    """:func:`ftcbook.fdi.simulation.simulate_fdi` with ``dwell``, scored as a
    :class:`SwitchRun`."""
    xbar = np.asarray(xbar, dtype=float)
    sim = simulate_fdi(design, xbar, ubar, faults=faults, rng=rng, n_trials=n_trials,
                       dwell=dwell)
    z = sim.x - xbar[None]
    star = Membership.of(design.tracking_star)
    inside = star.contains(z.reshape(-1, design.n)).reshape(z.shape[:2]).mean()
    early = sum(int(sim.flagged[:, design.tau:on, i].sum()) for i, on, _ in faults)
    delays = [int(np.argmax(sim.flagged[:, on:, i], axis=1).max()) for i, on, _ in faults]
    return SwitchRun(sim, float(inside), early, delays, float(np.abs(z).max()))


def switch_rows(runs: Mapping[str, SwitchRun]) -> dict[str, dict[str, Any]]:
    """Rows of the switch comparison, by rule."""
    return {name: {"z in $S^{\\tau,*}_z$ (% of samples)": 100 * r.inside_star,
                   "flags on sensors before their fault": r.flags_before_fault,
                   "worst detection delay (samples)": max(r.delays),
                   "max abs z": r.max_abs_tracking}
            for name, r in runs.items()}


def bench_rows(bench: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Rows of the ``bench_rpi`` artifact: per sensor and ``eps``, set sizes and the times of our
    zonotope construction (on plain floats, like the baseline, by the default route, warm and
    cold; by the numpy route; and outward-rounded), and of the vertex-enumeration baseline (ms),
    with the ratio of the warm times and of the cold ones."""
    return [{"sensor": sensor, "ε": float(eps), "s": r["s"], "generators": r["generators"],
             "vertices": r["vertices_baseline"], "ours (ms)": 1e3 * r["seconds_ours"],
             "ours, cold (ms)": 1e3 * r["seconds_ours_cold"],
             "numpy route (ms)": 1e3 * r["seconds_numpy"],
             "outward (ms)": 1e3 * r["seconds_outward"],
             "baseline (ms)": 1e3 * r["seconds_baseline"],
             "baseline / ours": r["ratio_baseline_over_ours"],
             "baseline / ours, cold": r["ratio_baseline_over_ours_cold"]}
            for sensor, entry in bench["sensors"].items()
            for eps, r in entry["results"].items()]


def bench_sets_agree(bench: Mapping[str, Any], tol: float = 1e-9) -> bool:
    """Whether both constructions gave the same set (support functions within ``tol``,
    relative) and it is invariant (margin ``> -tol``), for every entry of ``bench_rpi``."""
    return all(r["support_rel_diff"] < tol and r["rpi_margin"] > -tol
               for entry in bench["sensors"].values() for r in entry["results"].values())


CAMPAIGNS = {"separated": "reference keeps (16), dwell",
             "violated": "reference violates (16)",
             "no_dwell": "reference keeps (16), no dwell",
             "recovery": "repair, then trust again"}
"""The campaigns of ``fdi_campaign`` shown in the chapter, with their labels."""


def campaign_rows(campaign: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Counts of each campaign of :data:`CAMPAIGNS`, by label (tests, false alarms, missed
    detections, worst delay, samples with the tracking error outside ``S^{tau,*}_z``)."""
    keys = {"trials": "trials", "healthy tests": "healthy_tests",
            "false alarms": "false_alarms", "faulty windows": "faulty_tests",
            "missed": "missed_detections", "worst delay": "max_delay",
            "z outside $S^{\\tau,*}_z$": "tracking_outside_Sstar"}
    return {label: {col: campaign[key]["counts"][k] for col, k in keys.items()}
            for key, label in CAMPAIGNS.items()}
