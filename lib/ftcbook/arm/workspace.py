"""Reading the inverse-kinematics study of ``pipelines/workspace_manipulator.py`` into rows.

The pipeline evaluates the thesis's printed formulas (3.18)–(3.25) on a grid of targets under
both readings of ``theta_2`` and with the two repairs, checks our all-branch solver on the same
grid and on a grid of configurations, and runs Drake's ``InverseKinematics`` program.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def thesis_ik_rows(grid: Mapping[str, Any]) -> list[dict[str, object]]:
    """Per reading of the printed formulas: the share of reachable targets solved exactly
    (error < 1 µm), the median error, and the share solved where the target is in front of
    joint 2 with the forearm outward; last, our solver's row."""
    rows = [{"formulas": name, "exact (error < 1 µm)": f"{100 * r['fraction_exact']:.1f} %",
             "median error": f"{r['median_error_m']:.3g} m",
             "exact where target in front of joint 2 and forearm outward":
                 f"{100 * r['fraction_exact_where_forearm_outward']:.1f} %"}
            for name, r in grid["thesis"].items()]
    rows.append({"formulas": "ours, all branches (atan2)",
                 "exact (error < 1 µm)": f"100 % of {grid['n_reachable']} reachable targets",
                 "median error": "—",
                 "exact where target in front of joint 2 and forearm outward":
                     f"max error {grid['max_fk_error_m']:.1e} m"})
    return rows


def drake_ik_rows(drake_ik: list[Mapping[str, Any]]) -> list[dict[str, object]]:
    """Per solver of Drake's ``InverseKinematics``: targets, solved, the largest tool error,
    the largest distance of a solution to the nearest of our branches, and the failures."""
    return [{"solver": r["solver"], "targets": r["targets"], "solved": r["solved"],
             "max FK error (m)": r["max_fk_error_m"],
             "max distance to one of our branches (rad)": r["max_gap_to_a_branch_rad"],
             "failures": "; ".join(r["failures"]) or "—"} for r in drake_ik]
