"""The FDI loop driven by governed references (pipelines/governor_fdi_loop.py), on tiny cases."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.fdi.recovery import fault_error_bound, recovery_steps
from ftcbook.fdi.references import circle_reference
from ftcbook.fdi.separation import separation_margins

PIPELINE = Path(__file__).resolve().parents[2] / "pipelines" / "governor_fdi_loop.py"
TAU = ex.TAU


@pytest.fixture(scope="module")
def loop():
    spec = importlib.util.spec_from_file_location("governor_fdi_loop", PIPELINE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def design():
    return paper_design()


def test_separated_reference_is_exact(loop, design):
    xb, ub = circle_reference(ex.A, ex.B, 25.0, 200, 60)
    assert np.all(separation_margins(design, xb, ub)[TAU:] > 0)
    scen = [[]] + [[(s, on, on + 8)] for s in range(3) for on in (5, 20, 40)]
    c = loop.score_reference(design, xb, ub, scen, 20, rng=0, dwell=30, batch=10)
    assert c["trials"] == 20 and c["faults"] > 0
    assert c["false_alarms"] == 0
    assert c["missed_detections"] == 0
    assert c["undetected_faults"] == 0
    assert c["max_delay"] <= TAU - 1
    assert c["ambiguous_faulty"] == 0 and c["ambiguous_healthy"] == 0
    assert c["per_instant"]["exact"] == c["per_instant"]["sensor_instants"]


def test_misses_only_where_separation_fails(loop, design):
    xb, ub = circle_reference(ex.A, ex.B, 25.0, 400, 120)
    sep = loop.separated_instants(design, xb, ub)
    assert not sep.all()
    # onsets whose faulty windows cover the instants where (17) fails (sensors 1 and 2)
    scen = [[(s, int(k) - TAU + 1, int(k) + 6)] for s in range(3)
            for k in np.flatnonzero(~sep[:, s])[::3]]
    assert scen
    c = loop.score_reference(design, xb, ub, scen, 20, rng=1, dwell=30, batch=20)
    assert c["false_alarms"] == 0
    assert c["missed_where_separated"] == 0
    assert c["missed_detections"] == c["missed_where_not_separated"]
    assert c["ambiguous_faulty_where_separated"] == 0
    assert c["per_instant"]["with_missed_detection_separated"] == 0


def test_fault_scenarios_reach_violations(loop):
    T, S = 50, 3
    sep = np.ones((T + 1, S), dtype=bool)
    sep[30, 1] = False
    scen = loop.fault_scenarios(sep, TAU, durations=(8,), spacing=25, near_offsets=(0, 4))
    assert scen[0] == []
    onsets = {(f[0][0], f[0][1]) for f in scen[1:]}
    assert (1, 30 - TAU + 1) in onsets and (1, 30 - TAU + 1 - 4) in onsets
    assert all(0 <= on <= T - TAU and end <= T for sc in scen[1:] for _, on, end in sc)
    with pytest.raises(ValueError, match="more than tau"):
        loop.fault_scenarios(np.ones((TAU + 1, S), dtype=bool), TAU)


def test_batched_recovery_matches_library(loop, design):
    xb, _ = circle_reference(ex.A, ex.B, 25.0, 400, 60)
    X0s = [fault_error_bound(design, 0, xb[on:on + 8]) for on in (0, 17, 40)]
    got = loop.batched_recovery_steps(design, 0, X0s)
    assert got.tolist() == [recovery_steps(design, 0, X) for X in X0s]


def test_score_reference_rejects_bad_arguments(loop, design):
    xb, ub = circle_reference(ex.A, ex.B, 25.0, 200, 20)
    with pytest.raises(ValueError, match="n_trials"):
        loop.score_reference(design, xb, ub, [[]], 0, rng=0, dwell=0)
    with pytest.raises(ValueError, match="scenario"):
        loop.score_reference(design, xb, ub, [], 1, rng=0, dwell=0)
