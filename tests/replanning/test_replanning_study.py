"""The checks and table rows of the re-planning chapter (ftcbook.replanning.study), on values."""

import numpy as np
import pytest

from ftcbook.replanning import study
from ftcbook.replanning.discrete_tsm import (
    DiscreteTSM,
    reaching_band,
    reaching_limit,
    time_to_reach,
)
from ftcbook.replanning.holonomic_robot import HolonomicRobot, input_uncertainty
from ftcbook.replanning.problem import ReplanningProblem, case_study

TSM, ROBOT = DiscreteTSM(), HolonomicRobot()


def small_problem(n=60, period=10):
    d1, d2 = input_uncertainty(n, 1.0, 0)
    return ReplanningProblem(TSM, np.array([[-1.0, -0.6], [0.0, 0.0]]), d1, d2, period)


def test_parameter_rows_read_the_gains():
    rows = study.parameter_rows(TSM, ROBOT)
    assert len(rows) == 8 and all(len(r) == 3 for r in rows)
    assert rows[0][1] == "0.03 s, 300" and rows[1][1] == "2.0, 11/9"
    assert rows[2][1] == "0.05, 3/5" and rows[7][1] == "0.942 m/s"


def test_inner_loop_checks():
    assert study.reaching_law_gap(ROBOT, TSM) < 1e-12
    on = study.start_on_manifold(ROBOT, TSM)
    assert np.abs(on.s[0]).max() < 1e-12 and np.allclose(on.e1[0], [-1.0, -0.6])
    band = reaching_band(TSM)
    assert band / 2 < np.abs(on.s).max() <= band * 1.001
    limit = reaching_limit(TSM)
    up, down = study.reaching_growth(TSM, 1.05 * limit), study.reaching_growth(TSM, 0.9 * limit, 3)
    assert len(up) == 5 and up[0] == pytest.approx(1.05 * limit) and np.all(np.diff(up) > 0)
    assert len(down) == 4 and np.all(np.diff(down) < 0)
    s1 = 0.9 * limit - TSM.reaching(np.array([0.9 * limit]))[0]
    assert down[1] == pytest.approx(abs(s1))


def test_ode_times_match_the_closed_form():
    assert study.ode_hit_time(9 / 11, 1e-12) == pytest.approx(
        time_to_reach(1.0, 2.0, 9 / 11, 1e-12), rel=1e-5)
    assert study.ode_hit_time(11 / 9, 1e-3) == pytest.approx(
        time_to_reach(1.0, 2.0, 11 / 9, 1e-3), rel=1e-6)
    assert study.ode_hit_time(11 / 9, 1e-3, t_max=5.0) == np.inf
    t = np.array([0.0, 1.0, 4.0])
    closed = [study.manifold_error(tk, 11 / 9) for tk in t]
    assert closed[0] == 1.0 and np.allclose(study.ode_solution(11 / 9, t), closed, rtol=1e-7)
    # at the printed time (5.14) of γ = 11/9 the error is still (1 + 2·(2/9)·2.25)^(-9/2)
    assert study.manifold_error(2.25, 11 / 9) == pytest.approx(2.0 ** -4.5)
    with pytest.raises(ValueError, match="gamma > 1"):
        study.manifold_error(1.0, 9 / 11)


def test_without_replanning_is_the_zero_offset_rollout():
    pb = case_study()
    base = study.without_replanning(ROBOT, TSM, pb)
    assert np.allclose(base.e1, pb.rollout(np.zeros((pb.n_slow, 2))).e1, atol=1e-12)


def test_costate_and_stationarity_checks():
    pb = small_problem()
    dr = 0.05 * np.random.default_rng(1).standard_normal((pb.n_slow, 2))
    assert study.costate_gradient_gap(pb, dr, [(0, 0), (3, 1), (5, 0)]) < 1e-6
    corr, first = study.printed_stationarity(pb, tau=0.05)
    ro = pb.rollout(np.zeros((pb.n_slow, 2)))
    _, lam2, _, _ = pb.costates(ro, tau=0.05)
    assert np.allclose(first, -ro.eps1[0] + lam2[1] / (2 * TSM.h)) and -1 <= corr <= 1
    pts = np.random.default_rng(2).uniform(-1, 1, (4, 200))
    printed, fixed = study.rearrangement_residuals(TSM, *pts)
    assert fixed < 1e-9 and printed > 0.1
    steps = study.first_fixed_steps(pb, tau=0.05)
    assert steps["unguarded"] == pytest.approx(
        0.5 * np.abs(pb.gradient(np.zeros((pb.n_slow, 2)))).max() / pb.period)
    assert set(steps) == {"unguarded", "guarded"}


def test_settle_tail_and_outcome_rows():
    e1 = np.array([[0.5, 0.05], [0.2, 0.05], [0.05, 0.2], [0.01, -0.01]])
    assert study.settle(e1).tolist() == [2, 3]
    assert study.settle(0.01 * e1).tolist() == [0, 0]
    assert np.allclose(study.tail_mean(e1, samples=2), [0.03, 0.105])
    rows = study.outcome_rows({"a": e1}, {"a": 1.25})
    assert rows["a"]["largest e1, x, y (m)"] == "0.500, 0.200"
    assert rows["a"]["samples to |e1| < 0.1 m, x, y"] == "2, 3"
    assert rows["a"]["J (m²)"] == 1.25


def _case(j_none, j_nlp, gap):
    return {"none": {"cost": j_none}, "sweep": {"cost": j_nlp, "gap_to_nlp_percent": 1e-7},
            "receding": {"cost": j_nlp * (1 + gap / 100), "gap_to_nlp_percent": gap},
            "nlp": {"cost": j_nlp}}


def test_comparison_and_sensitivity_rows():
    main = _case(20.0, 5.0, 0.8) | {
        "receding_compiled": {"cost": 5.04, "gap_to_nlp_percent": 0.8},
        "nlp_speed_limited": {"cost": 15.0, "speed_limit": 0.9425}}
    main["sweep"]["gap_to_nlp_percent"] = 1e-7
    steps = {"sweep": 0.01, "receding": 0.0123, "receding_max": 0.05, "receding_compiled": 0.0011,
             "receding_compiled_max": 0.004, "nlp": 0.02, "nlp_speed_limited": 0.03}
    timing = {"seconds_per_outer_step": {"main": steps, "size_2": steps, "period_5": steps}}
    rows = study.comparison_rows(main, timing, {"none": 0.9, "optimal": 7.0, "online": 6.5})
    assert [r["J (m²)"] for r in rows][:3] == ["20.0000", "diverges", "5.0000"]
    assert rows[0]["vs IPOPT optimum"] == "+300 %" and rows[-1]["vs IPOPT optimum"] == "+200 %"
    assert rows[4]["time per outer step"] == "**1.10 ms** median, 4.0 ms max"
    assert rows[-1]["peak speed (m/s)"] == "≤ 0.94"
    results = {"sizes": [1.0, 2.0], "periods": [5, 10],
               "cases": {"main": main, "size_2": _case(40.0, 9.0, 2.5), "period_5": main}}
    assert study.sensitivity_cases(results, "sizes") == {1.0: "main", 2.0: "size_2"}
    assert study.sensitivity_cases(results, "periods") == {5: "period_5", 10: "main"}
    by_size = study.sensitivity_rows(results, timing, "sizes")
    assert list(by_size) == ["1", "2"] and by_size["2"]["J IPOPT"] == "9.000"
    assert by_size["2"]["online vs IPOPT"] == "2.50 %" and by_size["1"]["IPOPT / step"] == "20 ms"
    with pytest.raises(ValueError, match="sizes"):
        study.sensitivity_cases(results, "seeds")
