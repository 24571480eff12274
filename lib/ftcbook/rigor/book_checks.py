"""The rigorous re-checks that chapters 1 and 2 print (issue 19), as small functions over the
book's own objects: the estimation-error sets ``S~^i`` of (5) (invariance, Definition 1 of
Stoican et al. 2018, and the certified ``eps`` of Rakovic et al. 2005), the observers' Schur
stability, the separation (16)-(17) of inflated sets, and the governor's step exclusion (23)-(26)
against the exact obstacles.

Every function returns :class:`~ftcbook.rigor.verdict.Verdict` objects computed by
:mod:`ftcbook.rigor`; nothing here decides a claim in floating point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from flint import fmpq
from numpy.typing import ArrayLike, NDArray

from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.separation import reference_outputs, separation_margins
from ftcbook.governor.obstacles import require_origin_inside
from ftcbook.governor.segment_lp import segment_lp
from ftcbook.governor.slow_model import SlowModel, mapped_points
from ftcbook.rigor.invariance import prove_mrpi_eps, prove_rpi
from ftcbook.rigor.polytope import ExactPolytope
from ftcbook.rigor.separation import prove_disjoint
from ftcbook.rigor.stability import prove_schur_stable
from ftcbook.rigor.verdict import Verdict, all_of, float_up
from ftcbook.sets.invariance import mrpi_outer, verify_rpi
from ftcbook.sets.zonotope import Zonotope


def error_system(design: FDIDesign, i: int) -> tuple[NDArray, NDArray, Zonotope]:
    """``(A - L^i C^i, [-L^i, E], V^i x W)`` of the estimation error (5) of sensor ``i``."""
    if not 0 <= i < design.n_sensors:
        raise ValueError(f"i must be a sensor index in [0, {design.n_sensors}); got {i}")
    F = design.A - design.L[i] @ design.C[i]
    return F, np.hstack([-design.L[i], design.E]), design.V[i].cartesian_product(design.W)


def scaled(Z: Zonotope, gamma: float) -> Zonotope:
    """``c + gamma (Z - c)``: ``Z`` scaled by ``gamma > 0`` about its centre."""
    if not np.isfinite(gamma) or gamma <= 0:
        raise ValueError(f"gamma must be finite and > 0; got {gamma}")
    return Zonotope(Z.center, Z.generators * gamma)


def inflation_factor(witness: fmpq, steps: tuple[float, ...] = (1e-12, 1e-9, 1e-6)) -> float:
    """The first ``1 + s`` (``s`` in ``steps``) that is ``>= witness``, the exact smallest RPI
    scaling of :func:`~ftcbook.rigor.invariance.prove_rpi`; ``ValueError`` if none is."""
    for s in steps:
        if fmpq(*(1 + s).as_integer_ratio()) >= witness:
            return 1 + s
    raise ValueError(f"witness {float(witness)!r} exceeds 1 + {max(steps)}")


@dataclass(frozen=True)
class EstimationProof:
    """Rigorous verdicts of one ``S~^i``: ``rpi`` (the set as computed), ``inflated`` (``None``
    unless ``rpi`` is refuted: ``c + gamma (S - c)`` with ``gamma`` from
    :func:`inflation_factor`), ``eps`` (the printed ``eps``), ``eps_proved`` (the exact best
    ``eps`` rounded up to a float, with ``eps_verdict`` proving it) and ``schur`` (observer)."""

    rpi: Verdict
    gamma: float
    inflated: Verdict | None
    eps: Verdict
    eps_proved: float
    eps_verdict: Verdict
    schur: Verdict

    def eps_excess(self, printed: float) -> float:
        """``eps_exact / printed - 1`` (exact, then rounded): how far the best provable ``eps``
        lies above the ``printed`` one, relative (negative when the printed one holds)."""
        return float(self.eps.witness["eps_exact"] / fmpq(*float(printed).as_integer_ratio()) - 1)


def plain_float_sets(design: FDIDesign, eps: float,
                     route: str = "numpy") -> list[tuple[float, Verdict]]:
    """Each ``S~^i`` again by Algorithm 1 on the floats as they come (``outward=False``, at the
    design's ``eps``, by the search ``route`` of :func:`~ftcbook.sets.invariance.mrpi_outer`): its
    float margin (:func:`~ftcbook.sets.invariance.verify_rpi`) and the exact verdict on it as
    computed, for comparison with the outward-rounded sets of the design."""
    out = []
    for i in range(design.n_sensors):
        F, Bd, D = error_system(design, i)
        plain = mrpi_outer(F, D, eps, B=Bd, outward=False, route=route).Omega
        out.append((verify_rpi(F, D, plain, B=Bd), prove_rpi(F, D, plain, B=Bd)))
    return out


def prove_estimation_set(design: FDIDesign, i: int) -> EstimationProof:
    """Prove (or refute) the invariance and the certified ``eps`` of ``S~^i`` (eq. (5)),
    inflating a refuted set by :func:`inflation_factor` and proving the inflated one RPI."""
    F, Bd, D = error_system(design, i)
    S = design.estimation[i]
    rpi = prove_rpi(F, D, S.Omega, B=Bd)
    gamma, inflated = 1.0, None
    if rpi.refuted:
        gamma = inflation_factor(rpi.witness["inflation"])
        inflated = prove_rpi(F, D, scaled(S.Omega, gamma), B=Bd)
    eps = prove_mrpi_eps(F, D, S.s, S.eps, B=Bd)
    best = float_up(eps.witness["eps_exact"])
    eps_v = eps if eps.proved else prove_mrpi_eps(F, D, S.s, best, B=Bd)
    return EstimationProof(rpi, gamma, inflated, eps, best if not eps.proved else S.eps, eps_v,
                           prove_schur_stable(F))


def prove_points_outside_scaled(Z: Zonotope, gamma: float, points: ArrayLike, H: ArrayLike,
                                h: ArrayLike) -> list[Verdict]:
    """Prove each point outside ``gamma Z`` (scaled about the origin), exactly, with the normal
    of the most violated float facet of ``{H x <= h}`` (an outer description of ``Z``) as the
    separating direction (:func:`~ftcbook.rigor.separation.prove_disjoint`)."""
    P = np.atleast_2d(np.asarray(points, dtype=float))
    H, h = np.asarray(H, dtype=float), np.asarray(h, dtype=float)
    if P.shape[1] != Z.dim or H.shape != (h.size, Z.dim) or not np.all(np.isfinite(P)):
        raise ValueError(f"points must be finite with {Z.dim} columns and H of shape "
                         f"({h.size}, {Z.dim}); got {P.shape} and {H.shape}")
    Zg = Zonotope(Z.center * gamma, Z.generators * gamma)
    zero = np.zeros((Z.dim, 1))
    return [prove_disjoint(Zg, Zonotope(p, zero), normal=H[int(np.argmax(H @ p - h))])
            for p in P]


def prove_governed_steps(polytopes: list[ExactPolytope], XI: NDArray, Y: NDArray, N: int,
                         tau: int, duals: list[list[NDArray | None]] | None = None,
                         steps: list[int] | None = None) -> list[Verdict]:
    """Prove every listed step ``k`` of a governed run outside the exact obstacles: for each
    sensor ``i`` the segment ``[XI[k-1, i], XI[k, i]]`` (26) and the fast outputs ``Y[t, i]``,
    ``t`` in the step's window (19) (the same points as
    :func:`ftcbook.governor.certificate.certify_run`), by Farkas certificates; ``duals[k][i]``
    (the LP (25) multipliers ``mu``) are re-checked first when given. One verdict per step,
    the conjunction of its parts (its margin the smallest inf-norm distance bound)."""
    XI, Y = np.asarray(XI, dtype=float), np.asarray(Y, dtype=float)
    S = len(polytopes)
    if XI.ndim != 3 or XI.shape[1] != S or Y.ndim != 3 or Y.shape[1] != S:
        raise ValueError(f"XI and Y must have shape (T, {S}, d); got {XI.shape}, {Y.shape}")
    out = []
    for k in range(XI.shape[0]) if steps is None else steps:
        t_hi, t_lo = k * N + tau, max(tau, (k - 1) * N + tau + 1)
        parts = []
        for i, P in enumerate(polytopes):
            if k > 0:
                y = None if duals is None else duals[k][i]
                parts.append(P.segment_outside(XI[k - 1, i], XI[k, i], y))
            parts += [P.point_outside(Y[t, i]) for t in range(t_lo, t_hi + 1)]
        out.append(all_of(f"step {k}: segments and fast samples outside the exact obstacles",
                          parts))
    return out


def verdict_row(claim: str, v: Verdict, float_margin: float = float("nan")) -> dict[str, object]:
    """A row of a "rigorous verdicts" table from :meth:`Verdict.row`: claim, float margin (the
    floating-point check's, NaN if none), rigorous verdict, proved margin (the proved lower
    bound of the verdict's measure), seconds."""
    r = v.row()
    return {"claim": claim, "float margin": float_margin, "rigorous verdict": r["verdict"],
            "proved margin": r["lower"], "seconds": r["seconds"]}


def closest_steps(records: list[dict], n: int) -> list[int]:
    """The ``n`` steps of a governed run whose certificate margins (fast and dense, every
    sensor; :class:`ftcbook.governor.certificate.StepCertificate`) come closest to an obstacle,
    in increasing step order."""
    if not 1 <= n <= len(records):
        raise ValueError(f"n must be in [1, {len(records)}]; got {n}")
    near = [float(np.nanmin(np.asarray([*r["fast_margin"], *r["dense_margin"]], dtype=float)))
            for r in records]
    return sorted(int(k) for k in np.argsort(near, kind="stable")[:n])


def prove_run_steps(design: FDIDesign, model: SlowModel, run: dict,
                    steps: list[int]) -> list[Verdict]:
    """:func:`prove_governed_steps` for the listed steps of a recorded governed run (``run``:
    ``xbar``, ``ubar`` and ``records`` with the applied ``u``, as ``data/governor/runs.json``
    holds), re-checking the multipliers of the LP (25) against each exact obstacle first."""
    xbar, ubar = np.asarray(run["xbar"], float), np.asarray(run["ubar"], float)
    U = np.array([r["u"] for r in run["records"]], dtype=float)
    XI = mapped_points(design, model, model.simulate(xbar[0], U)[:-1], U)
    Y = reference_outputs(design, xbar, ubar)
    exact = [require_origin_inside(t.H, t.h, f"exact obstacle {i}")
             for i, t in enumerate(design.obstacle_test)]
    duals: list[list[NDArray | None]] = [[None] * len(exact) for _ in range(U.shape[0])]
    for k in steps:
        if k > 0:
            duals[k] = [segment_lp(P, XI[k - 1, i], XI[k, i]).mu for i, P in enumerate(exact)]
    polys = [ExactPolytope(t.H, t.h) for t in design.obstacle_test]
    return prove_governed_steps(polys, XI, Y, model.N, design.tau, duals, steps)


def estimation_rows(proofs: list[EstimationProof],
                    float_margins: tuple[float, ...]) -> list[dict[str, object]]:
    """The :func:`verdict_row` rows of the ``S~^i`` (numbered from 1): invariance with its float
    margin, the inflated set when there is one, the proved ``eps`` and the observer."""
    if len(float_margins) != len(proofs):
        raise ValueError(f"float_margins must have {len(proofs)} entries; got "
                         f"{len(float_margins)}")
    rows = []
    for i, (pr, m) in enumerate(zip(proofs, float_margins, strict=True), start=1):
        rows.append(verdict_row(f"S~^{i} RPI", pr.rpi, m))
        if pr.inflated is not None:
            rows.append(verdict_row(f"S~^{i} scaled by 1 + {pr.gamma - 1:.0e} RPI", pr.inflated))
        rows.append(verdict_row(f"S~^{i}: ε = {pr.eps_proved:.16g} certified", pr.eps_verdict))
        rows.append(verdict_row(f"observer {i}: ρ(A − L C) < 1", pr.schur))
    return rows


def prove_closest_separation(design: FDIDesign, gamma: float, xbar: ArrayLike, ubar: ArrayLike,
                             n: int = 10) -> list[Verdict]:
    """Prove (17) for the ``n`` samples of the reference ``(xbar, ubar)`` closest to each
    sensor's obstacle (float margins of :func:`ftcbook.fdi.separation.separation_margins`),
    against the obstacle scaled by ``gamma >= 1`` about the origin
    (:func:`prove_points_outside_scaled`). Valid for inflated ``S~^i`` because every set of
    (14) is centred at the origin (checked), so each term grows by at most ``gamma``."""
    if not np.isfinite(gamma) or gamma < 1:
        raise ValueError(f"gamma must be finite and >= 1; got {gamma}")
    if not all(np.array_equal(Z.center, np.zeros(Z.dim))
               for Z in (*design.obstacles, *design.healthy, design.estimation_box)):
        raise ValueError("design: the residual sets must be centred at the origin")
    Y = reference_outputs(design, xbar, ubar)
    margins = separation_margins(design, xbar, ubar)
    out: list[Verdict] = []
    for i, T in enumerate(design.obstacle_test):
        near = design.tau + np.argsort(margins[design.tau:, i], kind="stable")[:n]
        out += prove_points_outside_scaled(design.obstacles[i], gamma, Y[near, i], T.H, T.h)
    return out
