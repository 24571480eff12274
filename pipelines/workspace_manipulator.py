"""Pipeline: inverse kinematics of the thesis's arm over its whole workspace.

Checks, on dense grids, that (i) every branch of our geometric inverse kinematics maps back onto
its target, (ii) every configuration is among the branches of its own tool position, (iii) where
the thesis's printed formulas (3.18)-(3.25) hold, under two readings of its angle ``theta_2``, and
(iv) that Drake's ``InverseKinematics`` program (SNOPT and IPOPT) lands on one of our branches.

    python pipelines/workspace_manipulator.py --out data/manipulator
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ftcbook.arm.kinematics import (
    UnreachableTargetError,
    forward_kinematics,
    inverse_kinematics,
    inverse_kinematics_thesis,
    wrap,
)
from ftcbook.arm.multibody import drake_inverse_kinematics
from ftcbook.arm.parameters import irb120_point_mass
from ftcbook.book.manifest import library_sources, write_json, write_manifest

SEED = 0
ROOT = Path(__file__).resolve().parents[1]
# How the printed formulas are read: (transform of the printed angles, apply the repairs?).
READINGS = {
    # theta_2 as the elevation above the horizontal: the convention of eq. (3.23) and of our FK.
    "as printed, theta_2 from the horizontal": (lambda q: q, False),
    # theta_2 measured from the vertical, as arccos(P_y / n) in eq. (3.22) suggests.
    "as printed, theta_2 from the vertical": (lambda q: q * [1, -1, 1] + [0, np.pi / 2, 0],
                                              False),
    "with the two repairs": (lambda q: q, True),
}


def thesis_errors(arm, points):
    """FK error of the printed formulas per reading and sign of eq. (3.18), shape (R, 2, N)."""
    out = []
    for reading, corrected in READINGS.values():
        per_sign = []
        for sign in (1.0, -1.0):
            q = reading(inverse_kinematics_thesis(arm, points, sign, corrected))
            err = np.linalg.norm(forward_kinematics(arm, np.nan_to_num(q, nan=0.0)) - points,
                                 axis=1)
            per_sign.append(np.where(np.isnan(q).any(axis=1), np.inf, err))
        out.append(per_sign)
    return np.array(out)


def cartesian_grid(arm, n):
    """IK on an n^3 grid of targets in the cube around the arm."""
    axis = np.linspace(-0.95, 0.95, n)
    points = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3)
    branches = np.zeros(len(points), dtype=int)
    worst = 0.0
    for k, p in enumerate(tqdm(points, desc="IK on the Cartesian grid", mininterval=2)):
        try:
            sols = inverse_kinematics(arm, p)
        except UnreachableTargetError:
            continue
        except ValueError:       # on joint 1's axis
            continue
        branches[k] = len(sols)
        worst = max(worst, float(np.abs(forward_kinematics(arm, sols) - p).max()))
    reach = branches > 0
    err = thesis_errors(arm, points[reach])
    upper = points[reach, 1] >= 0
    thesis = {}
    # Targets in front of joint 2 (m >= 0) with a front-branch pose whose forearm points outward:
    # there the ranges of arccos in (3.22) and arcsin in (3.23) cover the answer.
    def outward(p):
        front = np.arctan2(-p[2], p[0])
        return np.hypot(p[0], p[2]) >= arm.lengths[0] and any(
            np.cos(q[1] + q[2]) >= 0 and abs(wrap(q[0] - front)) < 1e-9
            for q in inverse_kinematics(arm, p))

    forward = np.array([outward(p) for p in points[reach]])
    for r, name in enumerate(READINGS):
        best = err[r].min(axis=0)
        thesis[name] = {
            "fraction_exact": float(np.mean(best < 1e-6)),
            "fraction_exact_where_forearm_outward": float(np.mean(best[forward] < 1e-6)),
            "fraction_exact_plus_sign_given_pz_le_0": float(np.mean(
                err[r, 0][points[reach, 2] <= 0] < 1e-6)),
            "fraction_exact_minus_sign_given_pz_le_0": float(np.mean(
                err[r, 1][points[reach, 2] <= 0] < 1e-6)),
            "fraction_exact_upper": float(np.mean(best[upper] < 1e-6)),
            "fraction_exact_lower": float(np.mean(best[~upper] < 1e-6)),
            "median_error_m": float(np.median(best[np.isfinite(best)])),
            "fraction_nan": float(np.mean(~np.isfinite(best))),
        }
    return {
        "n_points": len(points),
        "n_reachable": int(reach.sum()),
        "branch_histogram": {str(b): int((branches == b).sum()) for b in range(5)},
        "max_fk_error_m": worst,
        "thesis": thesis,
    }


def joint_grid(arm, n):
    """Every configuration of an n^3 joint grid is among the IK branches of its tool position."""
    axis = np.linspace(-np.pi, np.pi, n, endpoint=False)
    qs = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3)
    worst_gap, skipped = 0.0, 0
    for q in tqdm(qs, desc="IK of the joint grid", mininterval=2):
        p = forward_kinematics(arm, q)
        if np.hypot(p[0], p[2]) < 1e-9:
            skipped += 1
            continue
        sols = inverse_kinematics(arm, p)
        worst_gap = max(worst_gap, float(np.abs(wrap(sols - q)).max(axis=1).min()))
    return {"n_configurations": len(qs), "skipped_on_axis": skipped,
            "max_angle_gap_rad": worst_gap}


def slice_map(arm, n):
    """Printed-formula error on the vertical plane z = 0 (x >= 0 side and behind), for a figure."""
    x = np.linspace(-0.95, 0.95, n)
    X, Y = np.meshgrid(x, x, indexing="xy")
    pts = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, 1e-3)])
    reach = np.zeros(len(pts), dtype=bool)
    for k, p in enumerate(pts):
        try:
            inverse_kinematics(arm, p)
            reach[k] = True
        except ValueError:
            pass
    err = thesis_errors(arm, pts).min(axis=1)    # best sign of eq. (3.18), per reading
    err = np.where(reach, err, np.nan)
    return {"x": x, "readings": list(READINGS), "error_m": err.reshape(len(READINGS), n, n)}


def drake_comparison(arm, n, rng):
    """Drake's InverseKinematics from random starts: does it land on one of our branches?"""
    rows = []
    q_true = rng.uniform(-np.pi, np.pi, (n, 3))
    q_start = rng.uniform(-np.pi, np.pi, (n, 3))
    for solver in ("snopt", "ipopt"):
        ok, fk, gap, failures = 0, 0.0, 0.0, []
        for qt, q0 in tqdm(list(zip(q_true, q_start, strict=True)), desc=f"Drake IK ({solver})",
                           mininterval=2):
            p = forward_kinematics(arm, qt)
            try:
                q = drake_inverse_kinematics(arm, p, q0, solver=solver)
            except RuntimeError as err:
                failures.append(str(err).split(": ")[-1])
                continue
            ok += 1
            fk = max(fk, float(np.abs(forward_kinematics(arm, q) - p).max()))
            sols = inverse_kinematics(arm, p)
            gap = max(gap, float(np.abs(wrap(sols - q)).max(axis=1).min()))
        rows.append({"solver": solver, "targets": n, "solved": ok, "max_fk_error_m": fk,
                     "max_gap_to_a_branch_rad": gap, "failures": sorted(set(failures))})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "data" / "manipulator")
    args = parser.parse_args()
    arm = irb120_point_mass()
    rng = np.random.default_rng(SEED)
    result = {
        "arm": {"lengths_m": arm.lengths},
        "cartesian_grid": cartesian_grid(arm, 25),
        "joint_grid": joint_grid(arm, 24),
        "slice_z0": slice_map(arm, 81),
        "drake_ik": drake_comparison(arm, 100, rng),
    }
    art = write_json(args.out / "workspace.json", result)
    inputs = [Path(__file__), *library_sources()]
    write_manifest(args.out, "workspace_manipulator", inputs, [art], seed=SEED)
    print(f"wrote {art}")


if __name__ == "__main__":
    main()
