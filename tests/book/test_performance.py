"""The performance appendix's rows, on small hand-made artifacts with known values."""

import json
from pathlib import Path

import pytest

from ftcbook.book import performance as perf
from ftcbook.book.manifest import sha256

MACHINE = {"machine": "x86_64", "cpu_count": 4, "platform": "Linux-test", "processor": ""}
VERSIONS = {"python": "3.11.7", "numpy": "2.4.6", "cvxpy": "1.9.3"}


def write_tree(root):
    """Every benchmark of the registry as a minimal artifact and manifest under ``root``."""
    for name, b in perf.BENCHMARKS.items():
        art = {"machine": MACHINE, "repeats": 5, "blas_threads": "1"}
        if name.startswith("governor"):
            art = {}                                  # the governor's timings keep no machine
        if name == "campaign on Dask":
            art.update(load_average_before=[0.5, 0, 0], load_average_after=[1.25, 0, 0])
        (root / b.artifact).parent.mkdir(parents=True, exist_ok=True)
        (root / b.artifact).write_text(json.dumps(art))
        man = {"platform": "Linux x86_64", "versions": VERSIONS,   # the manifest lists the
               "timing": {Path(b.artifact).name: sha256(root / b.artifact)}}   # artifact
        (root / b.manifest).write_text(json.dumps(man))


def test_machine_rows_read_machine_timing_rule_and_load(tmp_path):
    write_tree(tmp_path)
    rows = {r["benchmark"]: r for r in perf.machine_rows(tmp_path)}
    assert list(rows) == list(perf.BENCHMARKS)
    dyn = rows["manipulator dynamics"]
    assert (dyn["machine"], dyn["cores"], dyn["platform"]) == ("x86_64", 4, "Linux-test")
    assert dyn["timing"] == "best of 5 interleaved rounds" and dyn["load average"] is None
    assert dyn["versions"] == "numpy 2.4.6, python 3.11.7"          # cvxpy is not listed
    gov = rows["governor programs"]
    assert (gov["machine"], gov["cores"], gov["platform"]) == (None, None, "Linux x86_64")
    assert rows["campaign on Dask"]["load average"] == "0.50 → 1.25"
    assert rows["re-planning outer loop"]["timing"].endswith("BLAS threads: 1")


def test_load_names_the_make_target_or_rejects_the_name(tmp_path):
    with pytest.raises(FileNotFoundError, match="make bench"):
        perf.load("book build", tmp_path)
    with pytest.raises(ValueError, match="unknown benchmark"):
        perf.load("nothing", tmp_path)


def test_dynamics_and_invariant_set_rows():
    bench = {"states": 100, "models": {"m": {"name": "arm", "seconds_per_state": {
        "inverse_dynamics": {"ours_batched": 1e-7, "pinocchio_loop": 4e-7, "drake_loop": 2e-6},
        "mass_matrix": {"ours_batched": 2e-7, "pinocchio_crba_loop": 5e-7}},
        "compiled": {"peer": "built", "floor_seconds_per_state": 1e-8, "seconds_per_state": {
            "ours": {"1": 3e-6}, "ours_raw": {"1": 6e-7}, "peer": {"1": 1e-6},
            "ours_mass": {"1": 2e-6}, "peer_mass": {"1": 4e-6},
            "ours_fd": {"1": 5e-6}, "peer_fd": {"1": 1e-5}}}}}}
    rows = perf.dynamics_rows(bench)
    assert [(r["quantity"], r["ours"], r["peer"]) for r in rows[:3]] == [
        ("τ", "numpy, batched", "Pinocchio rnea, Python loop"),
        ("τ", "numpy, batched", "Drake, Python loop"),
        ("M", "numpy, batched", "Pinocchio crba, Python loop")]
    assert rows[0]["ours / peer"] == pytest.approx(0.25) and rows[0]["floor (ns/state)"] is None
    call, raw, mass, fd = rows[3:]
    assert (call["batch"], call["ours (ns/state)"], call["ours / peer"]) == \
        (1, pytest.approx(3000.0), pytest.approx(3.0))
    assert raw["ours / floor"] == pytest.approx(60.0) and raw["peer"] == "compiled Pinocchio"
    assert raw["floor (ns/state)"] == pytest.approx(10.0, rel=1e-12)     # 1e-8 s, in ns
    assert mass["ours / peer"] == pytest.approx(0.5) and fd["ours / peer"] == pytest.approx(0.5)
    assert set(perf.FORMATS["dynamics"]) <= set(rows[0])
    rpi = {"sensors": {"1": {"results": {"1e-02": {
        "s": 7, "generators": 10, "vertices_baseline": 40, "seconds_ours": 0.002,
        "seconds_ours_cold": 0.004, "seconds_numpy": 0.003,
        "seconds_outward": 0.0025, "seconds_baseline": 0.05, "ratio_baseline_over_ours": 25.0,
        "ratio_baseline_over_ours_cold": 12.5}}}}}
    assert perf.invariant_set_rows(rpi) == [{
        "sensor": "1", "ε": 0.01, "s": 7, "generators": 10, "vertices": 40, "ours (ms)": 2.0,
        "ours, cold (ms)": 4.0, "numpy route (ms)": 3.0, "outward (ms)": 2.5,
        "baseline (ms)": 50.0, "baseline / ours": 25.0, "baseline / ours, cold": 12.5}]
    rpi["scaling"] = {"cases": [{"n": 4, "s": 9, "generators": 36, "seconds_ours": 3e-4,
                                 "seconds_numpy": 6e-4, "seconds_floor": 1e-4,
                                 "ratio_ours_over_floor": 3.0, "floor_gflops": 0.5,
                                 "seconds_flop_floor": 2e-6, "ratio_ours_over_flop_floor": 150}]}
    assert perf.invariant_set_scaling_rows(rpi) == [{
        "n": 4, "s": 9, "generators": 36, "ours (ms)": pytest.approx(0.3),
        "numpy route (ms)": pytest.approx(0.6), "floor (ms)": pytest.approx(0.1),
        "ours / floor": 3.0, "floor GFLOP/s": 0.5, "flop floor (µs)": pytest.approx(2.0),
        "ours / flop floor": 150}]


def test_governor_rows_show_every_largest_time_in_ms():
    """Without a spot check, every row has its largest solve time, in milliseconds."""
    timing = {k: {"solve_time": {"median": 0.1, "p95": 0.2, "max": 0.25 * (i + 1)}}
              for i, k in enumerate(("pointwise", "dual", "dual_exact", "dual_exact_qp",
                                     "mpcc_scholtes", "mpcc_snopt"))}
    baselines = {"milp_summary": {"median": 0.3, "max": 0.5},
                 "milp_dual_summary": {"median": 0.2, "max": 0.75}, "spot": []}
    rows = perf.governor_rows(timing, baselines)
    assert [r["max ms"] for r in rows] == [250.0, 500.0, 750.0, 1000.0, 1250.0, 1500.0,
                                           500.0, 750.0]


def test_governor_rows_are_ratios_to_the_dual_median():
    st = {"median": 0.1, "p95": 0.2, "max": 0.4}
    timing = {k: {"solve_time": dict(st)}
              for k in ("pointwise", "dual", "dual_exact", "dual_exact_qp", "mpcc_snopt")}
    timing["mpcc_scholtes"] = {"solve_time": {"median": 0.5, "p95": 1.0, "max": 2.0}}
    baselines = {"milp_summary": {"median": 0.3, "max": 0.6},
                 "milp_dual_summary": {"median": 0.2, "max": 0.9},
                 "spot": [{"step": 7, "scip": {"solve_time": 4.0}}]}
    rows = {r["method"]: r for r in perf.governor_rows(timing, baselines)}
    assert list(rows) == ["pointwise", "dual", "dual_exact", "dual_exact_qp", "mpcc_scholtes",
                          "mpcc_snopt", "milp", "milp_dual", "SCIP, step 7"]
    assert rows["dual"]["median / dual's"] == 1.0
    assert rows["mpcc_scholtes"]["median / dual's"] == pytest.approx(5.0)
    assert rows["mpcc_scholtes"]["p95 ms"] == pytest.approx(1000.0)
    assert rows["milp"]["p95 ms"] is None and rows["milp"]["max ms"] == pytest.approx(600.0)
    assert rows["SCIP, step 7"]["median / dual's"] == pytest.approx(40.0)
    assert rows["SCIP, step 7"]["max ms"] is None


def test_replanning_and_campaign_rows():
    timing = {"seconds_per_outer_step": {"main": {"sweep": 0.01, "receding": 0.004,
                                                  "receding_compiled": 0.001, "nlp": 0.02}}}
    (row,) = perf.replanning_rows(timing)
    assert row["case"] == "main" and row["receding, compiled ms"] == pytest.approx(1.0)
    assert row["IPOPT / compiled"] == pytest.approx(20.0)
    bench = {"rows": [{"mode": "sync", "workers": 0, "best_s": 2.0, "trials_per_s": 50.0,
                       "speedup_vs_sync": 1.0, "startup_s": 0.0}]}
    assert perf.campaign_rows(bench) == [{"mode": "sync", "workers": 0, "best s": 2.0,
                                          "trials / s": 50.0, "vs in-process": 1.0,
                                          "cluster start-up s": 0.0}]


def test_the_committed_artifacts_give_one_row_per_entry():
    rpi = perf.load("invariant sets (mRPI)")
    assert len(perf.invariant_set_rows(rpi)) == sum(len(s["results"])
                                                     for s in rpi["sensors"].values())
    rp = perf.load("re-planning outer loop")
    assert len(perf.replanning_rows(rp)) == len(rp["seconds_per_outer_step"])


def test_replanning_like_for_like_rows_take_the_fastest_ipopt():
    stats = lambda med, worst=None: {"median": med, "max": 2 * med,  # noqa: E731
                                     **({} if worst is None else {"worst": worst})}
    bench = {"cases": {"main": {
        "windows_solved": 29, "ours_seconds": stats(2e-4), "ipopt_seconds": stats(3e-2),
        "ipopt_jit_seconds": stats(2e-2), "ipopt_exact_seconds": stats(1e-2),
        "fastest_ipopt_over_ours": stats(50.0, worst=8.0), "ours_over_floor": stats(2.0),
        "ipopt_build_seconds": {"ipopt n=20": 0.3, "ipopt_jit n=20": 4.0}}}}
    (row,) = perf.replanning_like_for_like_rows(bench)
    assert row["fastest IPOPT ms (median)"] == pytest.approx(10.0)
    assert row["ours ms (median)"] == pytest.approx(0.2) and row["ours ms (worst)"] == \
        pytest.approx(0.4)
    assert row["IPOPT / ours (worst window)"] == 8.0 and row["IPOPT build s (max)"] == 4.0
    assert set(perf.FORMATS["replanning like for like"]) <= set(row)


def test_campaign_figure_draws_the_cluster_rates_and_the_in_process_line():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bench = {"n_trials": 100, "chunk_size": 10, "rows": [
        {"workers": 2, "trials_per_s": 80.0}, {"workers": 0, "trials_per_s": 50.0},
        {"workers": 1, "trials_per_s": 40.0}]}
    fig = perf.campaign_figure(bench)
    ax = fig.axes[0]
    assert ax.lines[0].get_xydata().tolist() == [[2.0, 80.0], [1.0, 40.0]]
    assert list(ax.lines[1].get_ydata()) == [50.0, 50.0]          # the in-process rate
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["local cluster", "in process"]
    assert ax.get_title() == "100 trials, chunks of 10"
    plt.close(fig)
