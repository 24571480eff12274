"""Chapter 1's computations (ftcbook.fdi.study): brute-force checks of the sets, the switch
comparison and the rows of the chapter's tables, on values."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ftcbook.fdi import example as ex
from ftcbook.fdi import study
from ftcbook.fdi.design import FDIDesign, paper_design
from ftcbook.fdi.gains import match_printed_gains
from ftcbook.fdi.recovery import fault_error_bound, recovery_steps
from ftcbook.fdi.references import circle_reference


@pytest.fixture(scope="module")
def design() -> FDIDesign:
    return paper_design()


def _scaled(design: FDIDesign, factor: float) -> FDIDesign:
    """The design with every ``S~^i`` scaled about the origin by ``factor``."""
    est = tuple(dataclasses.replace(e, Omega=e.Omega * factor) for e in design.estimation)
    return dataclasses.replace(design, estimation=est)


def test_gain_rows_give_the_matched_poles() -> None:
    rows = study.gain_rows(match_printed_gains())
    assert [r["sensor"] for r in rows] == [1, 2, 3]
    assert rows[0]["poles that reproduce it"] == [0.9, 0.95]
    assert rows[1]["poles that reproduce it"] == [0.94, 0.945]
    assert rows[1]["poles of $A - L^iC^i$"] == [0.94, 0.945]
    printed = np.round(ex.PRINTED_OBSERVER_GAINS[1], 3).ravel().tolist()
    assert rows[2]["printed gain $L^i$"] == printed


def test_invariant_set_rows(design: FDIDesign) -> None:
    rows = study.invariant_set_rows(design)
    assert list(rows) == ["$\\tilde S^1$", "$\\tilde S^2$", "$\\tilde S^3$", "$S^\\tau_z$ (4-D)"]
    assert rows["$\\tilde S^2$"]["s"] == design.estimation[1].s
    assert rows["$\\tilde S^3$"]["generators"] == design.estimation[2].Omega.n_generators
    assert rows["$\\tilde S^1$"]["RPI margin"] == design.estimation_margins[0]
    assert np.isnan(rows["$S^\\tau_z$ (4-D)"]["RPI margin"])  # not verified by default
    assert all(r["certified ε"] <= 1e-3 for r in rows.values())


def test_vertex_driven_errors_stay_in_the_sets_and_escape_smaller_ones(design) -> None:
    assert study.vertex_driven_inside(design, rng=0, n_trajectories=200, steps=150) == [True] * 3
    shrunk = _scaled(design, 0.5)  # random vertex walks go beyond half of each set
    assert study.vertex_driven_inside(shrunk, rng=0, n_trajectories=200, steps=150) == [False] * 3


def test_homothety_scales_inversely_with_the_set(design: FDIDesign) -> None:
    gamma = np.array(study.homothety_scalings(design))
    assert np.all(gamma <= 1 + 1e-9) and np.all(gamma > 0.5)
    np.testing.assert_allclose(study.homothety_scalings(_scaled(design, 2.0)), gamma / 2,
                               rtol=1e-9)


def test_recovery_dwell(design: FDIDesign) -> None:
    xbar, _ = circle_reference(ex.A, ex.B, 25.0, 200, 120)
    faults = [(0, 10, 40), (2, 50, 60)]
    steps, dwell = study.recovery_dwell(design, xbar, faults)
    assert steps == [recovery_steps(design, i, fault_error_bound(design, i, xbar[on:end]))
                     for i, on, end in faults]
    assert dwell == max(steps) + ex.TAU - 1 and min(steps) > 0


def test_switch_run_counts_what_the_simulation_shows(design: FDIDesign) -> None:
    xbar, ubar = circle_reference(ex.A, ex.B, 25.0, 200, 150)
    faults = [(0, 20, 50), (1, 90, 120)]
    _, dwell = study.recovery_dwell(design, xbar, faults)
    run = study.switch_run(design, xbar, ubar, faults, dwell=dwell, rng=4, n_trials=6)
    f = run.sim.flagged
    assert run.flags_before_fault == int(f[:, ex.TAU:20, 0].sum() + f[:, ex.TAU:90, 1].sum()) == 0
    assert run.delays == [int(np.argmax(f[:, on:, i], axis=1).max()) for i, on, _ in faults]
    assert max(run.delays) <= ex.TAU - 1
    assert run.inside_star == 1.0
    assert run.max_abs_tracking == pytest.approx(np.abs(run.sim.x - xbar).max())
    rows = study.switch_rows({"a": run})
    assert rows["a"]["z in $S^{\\tau,*}_z$ (% of samples)"] == 100.0
    assert rows["a"]["worst detection delay (samples)"] == max(run.delays)
    with pytest.raises(dataclasses.FrozenInstanceError):   # a run's record cannot be edited
        run.delays = []
    # without a seed, a run is the chapter's (seed 3): the same draws, not another sample
    again = study.switch_run(design, xbar, ubar, faults, dwell=dwell, n_trials=2)
    seeded = study.switch_run(design, xbar, ubar, faults, dwell=dwell, rng=3, n_trials=2)
    np.testing.assert_array_equal(again.sim.x, seeded.sim.x)
    assert not np.array_equal(again.sim.x[:, :60], run.sim.x[:2, :60])    # seed 4 differs


def test_bench_rows_and_agreement() -> None:
    entry = {"s": 10, "generators": 20, "vertices_baseline": 40, "seconds_ours": 0.002,
             "seconds_ours_cold": 0.004, "seconds_numpy": 0.005,
             "seconds_outward": 0.003, "seconds_baseline": 0.05, "ratio_baseline_over_ours": 25.0,
             "ratio_baseline_over_ours_cold": 12.0,
             "support_rel_diff": 1e-15, "rpi_margin": -1e-17}
    bench = {"sensors": {"1": {"results": {"1e-02": entry}},
                         "2": {"results": {"1e-03": dict(entry, rpi_margin=-1e-3)}}}}
    rows = study.bench_rows(bench)
    assert [(r["sensor"], r["ε"]) for r in rows] == [("1", 1e-2), ("2", 1e-3)]
    assert rows[0]["ours (ms)"] == pytest.approx(2.0)
    assert rows[0]["outward (ms)"] == pytest.approx(3.0)
    assert rows[0]["baseline (ms)"] == pytest.approx(50.0)
    assert rows[0]["baseline / ours"] == 25.0
    assert rows[0]["ours, cold (ms)"] == pytest.approx(4.0)
    assert rows[0]["numpy route (ms)"] == pytest.approx(5.0)
    assert rows[0]["baseline / ours, cold"] == 12.0
    assert not study.bench_sets_agree(bench)
    del bench["sensors"]["2"]
    assert study.bench_sets_agree(bench)


def test_campaign_rows() -> None:
    counts = {"trials": 5, "healthy_tests": 100, "false_alarms": 0, "faulty_tests": 30,
              "missed_detections": 2, "max_delay": 1, "tracking_outside_Sstar": 0}
    camp = {k: {"counts": dict(counts, trials=j)} for j, k in enumerate(study.CAMPAIGNS)}
    rows = study.campaign_rows(camp)
    assert list(rows) == list(study.CAMPAIGNS.values())
    assert [r["trials"] for r in rows.values()] == [0, 1, 2, 3]
    assert rows["reference violates (16)"]["missed"] == 2
    assert rows["reference violates (16)"]["z outside $S^{\\tau,*}_z$"] == 0
