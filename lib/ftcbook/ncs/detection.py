"""Reading the detection study of ``pipelines/ncs_detection.py``: the quiet threshold.

The pipeline sweeps the threshold ``J`` of the test ``|r(k)| > J`` for each (noise, fault,
observer) case. The figure of merit read here is the smallest threshold at which no run raised a
false alarm, with the detection probability and mean delay the test achieves there.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ftcbook.book.checks import finite_vector


def cases(det: Mapping[str, Any]) -> dict[tuple[float, str, str], Mapping[str, Any]]:
    """The pipeline's cases keyed ``(sigma, fault, observer)``."""
    return {(c["sigma"], c["fault"], c["observer"]): c for c in det["cases"]}


def batch_check_error(det: Mapping[str, Any]) -> float:
    """The pipeline's cross-check of its batched simulation against the reference simulation:
    the decade of the largest error (``batch_check_error_decade``, what the pipeline records
    now), or the largest error itself in an artifact of an earlier run
    (``batch_check_max_error``).

    Raises
    ------
    ValueError
        If the artifact records neither.
    """
    for key in ("batch_check_error_decade", "batch_check_max_error"):
        if key in det:
            return float(det[key])
    raise ValueError("the detection artifact records no batch cross-check error")


def quiet_threshold(case: Mapping[str, Any], thresholds: Any) -> tuple[float, float, float]:
    """``(J, detection probability, mean delay)`` at the smallest threshold with no false alarm
    in any run.

    Raises
    ------
    ValueError
        If every threshold of the sweep raised a false alarm somewhere.
    """
    quiet = np.asarray(case["false_alarm_probability"]) == 0
    thresholds = finite_vector(thresholds, "thresholds", quiet.size)
    if not quiet.any():
        raise ValueError("no threshold of the sweep is free of false alarms")
    i = int(np.argmax(quiet))
    return float(thresholds[i]), float(case["detection_probability"][i]), \
        float(case["mean_delay"][i])


def quiet_rows(det: Mapping[str, Any]) -> list[dict[str, object]]:
    """One row per case: :func:`quiet_threshold` with the case's noise, fault and observer."""
    J = np.asarray(det["thresholds"])
    rows = []
    for (sigma, fault, observer), c in cases(det).items():
        j0, pd, delay = quiet_threshold(c, J)
        rows.append({"σ": sigma, "fault": fault, "observer": observer,
                     "smallest J with no false alarm": j0, "detection prob.": pd,
                     "mean delay": delay})
    return rows
