"""Our kinematics and Newton–Euler dynamics against Drake and Pinocchio: agreement and speed.

:func:`kinematics_gap` and :func:`dynamics_gaps` build the same arm in the peer libraries
(:mod:`ftcbook.arm.multibody`) and return the largest disagreement at given states;
:func:`bench_rows` reads the timings of ``pipelines/bench_manipulator.py`` into table rows.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ftcbook.arm import kinematics as kin
from ftcbook.arm import multibody as mb
from ftcbook.arm import newton_euler as ne
from ftcbook.arm.parameters import ArmParameters
from ftcbook.book.checks import instance


def kinematics_gap(arm: ArmParameters, q: ArrayLike) -> float:
    """Largest distance (m) between the closed-form tool position, the chained transforms of
    eq. (3.5) and Drake's kinematics, over the poses ``q`` of shape ``(B, 3)``."""
    instance(arm, ArmParameters, "arm")
    q = np.asarray(q, dtype=float)
    closed = kin.forward_kinematics(arm, q)
    chain = kin.link_transforms(arm, q)[:, 3, :3, 3]
    plant, context = mb.drake_plant(arm)
    drake = mb.drake_tool_position(plant, context, q)
    return float(max(np.abs(chain - closed).max(), np.abs(drake - closed).max()))


def _pinocchio(arm: ArmParameters, q, qd, qdd) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's ``rnea`` torques and ``crba`` mass matrices (upper triangle mirrored)."""
    model, data = mb.pinocchio_model(arm)
    tau = np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, qdd, strict=True)])
    M = []
    for a in q:
        Mq = pin.crba(model, data, a)
        M.append(np.triu(Mq) + np.triu(Mq, 1).T)
    return tau, np.array(M)


def dynamics_gaps(arm: ArmParameters, q: ArrayLike, qd: ArrayLike,
                  qdd: ArrayLike) -> dict[str, float]:
    """Largest disagreement of our ``tau`` (3.17), ``M``, ``V`` and ``G`` (3.26) with Drake's
    ``MultibodyPlant`` and Pinocchio at the states ``(q, qd, qdd)``, each ``(B, 3)``
    (N m for torques, kg m² for ``M``)."""
    instance(arm, ArmParameters, "arm")
    q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
    plant, context = mb.drake_plant(arm)
    tau_pin, M_pin = _pinocchio(arm, q, qd, qdd)
    tau, M = ne.inverse_dynamics(arm, q, qd, qdd), ne.mass_matrix(arm, q)
    return {
        "τ vs Drake": np.abs(tau - mb.drake_inverse_dynamics(plant, context, q, qd, qdd)).max(),
        "τ vs Pinocchio": np.abs(tau - tau_pin).max(),
        "M vs Drake": np.abs(M - mb.drake_mass_matrix(plant, context, q)).max(),
        "M vs Pinocchio": np.abs(M - M_pin).max(),
        "V vs Drake": np.abs(ne.bias_terms(arm, q, qd) - mb.drake_bias(plant, context, q, qd)
                             ).max(),
        "G vs Drake": np.abs(ne.gravity_torques(arm, q) - mb.drake_gravity(plant, context, q)
                             ).max()}


BENCH_FORMAT = {"ours / Drake": ".3f", "ours, one state per call (µs)": ".0f",
                **{c: ".2f" for c in ("ours, batched (µs)", "Pinocchio rnea loop (µs)",
                                      "Drake loop (µs)", "ours / Pinocchio", "M: ours / crba")}}
"""Number formats of the :func:`bench_rows` columns for :func:`ftcbook.book.tables.show_table`."""


def bench_rows(bench: Mapping[str, Any]) -> list[dict[str, object]]:
    """One row per model of the benchmark: per-state times (µs) of our batched recursion,
    Pinocchio's ``rnea`` and Drake's ``CalcInverseDynamics`` called in a loop, their ratios,
    our code called one state at a time, and our batched mass matrix against ``crba``."""
    rows = []
    for m in bench["models"].values():
        t, r = m["seconds_per_state"]["inverse_dynamics"], m["ratios"]
        rows.append({"model": m["name"], "ours, batched (µs)": 1e6 * t["ours_batched"],
                     "Pinocchio rnea loop (µs)": 1e6 * t["pinocchio_loop"],
                     "Drake loop (µs)": 1e6 * t["drake_loop"],
                     "ours / Pinocchio": r["ours_batched/pinocchio"],
                     "ours / Drake": r["ours_batched/drake"],
                     "ours, one state per call (µs)": 1e6 * t["ours_single_state_loop"],
                     "M: ours / crba": r["mass_matrix_ours_batched/pinocchio"]})
    return rows
