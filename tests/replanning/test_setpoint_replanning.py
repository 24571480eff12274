"""The Hamiltonian outer loop (thesis eqs 5.25–5.37), its sweeps, and the NLP optimum."""

import numpy as np
import pytest

from ftcbook.replanning.discrete_tsm import DiscreteTSM
from ftcbook.replanning.holonomic_robot import HolonomicRobot, input_uncertainty, simulate
from ftcbook.replanning.nlp import NLPFailed, compiled_oracle, nlp_optimum
from ftcbook.replanning.problem import R_STAR, ReplanningProblem, case_study
from ftcbook.replanning.receding_horizon import receding_horizon
from ftcbook.replanning.sweeps import SweepDidNotConverge, sweep, sweep_quasi_newton

TSM = DiscreteTSM()


def small_problem(n=90, period=10, size=1.0, seed=0):
    d1, d2 = input_uncertainty(n, size, seed)
    return ReplanningProblem(TSM, np.array([[-1.0, -0.6], [0.0, 0.0]]), d1, d2, period)


@pytest.mark.parametrize("period", [1, 10, 7])
def test_costate_gradient_matches_finite_differences(period):
    pb = small_problem(n=60, period=period)
    rng = np.random.default_rng(period)
    dr = 0.05 * rng.standard_normal((pb.n_slow, pb.axes))
    g = pb.gradient(dr)
    fd = np.zeros_like(dr)
    eps = 1e-6
    for idx in np.ndindex(dr.shape):
        step = np.zeros_like(dr)
        step[idx] = eps
        fd[idx] = (pb.cost(dr + step) - pb.cost(dr - step)) / (2 * eps)
    assert np.abs(g - fd).max() <= 1e-6 * np.abs(fd).max()


def test_rollout_equals_the_robot_driven_by_the_controller():
    pb = case_study(size=1.5)
    rng = np.random.default_rng(4)
    dr = 0.1 * rng.standard_normal((pb.n_slow, pb.axes))
    robot = HolonomicRobot()
    r_star = np.tile(R_STAR, (robot.n_samples + 2, 1))
    r = r_star[: robot.n_samples + 1] + pb.rollout(dr).dr
    tr = simulate(robot, TSM, r_star, r, np.zeros((2, 2)), pb.d1, pb.d2)
    assert np.allclose(tr.e1, pb.rollout(dr).e1, atol=1e-12)


def test_printed_update_diverges_and_says_so():
    pb = case_study()
    with np.errstate(all="ignore"), pytest.raises(SweepDidNotConverge, match="diverged"):
        sweep(pb, update="thesis", relaxation=1.0)


def test_sweep_reports_non_convergence_instead_of_returning():
    pb = small_problem()
    with pytest.raises(SweepDidNotConverge, match="did not converge") as info:
        sweep(pb, update="gradient", relaxation=0.5, tau=0.05, max_iter=3)
    assert info.value.iterations == 3 and len(info.value.history) == 3
    with pytest.raises(SweepDidNotConverge, match="without converging"):
        sweep_quasi_newton(pb, max_iter=2)


def test_nlp_optimum_is_no_worse_than_any_other_method():
    pb = small_problem(n=90)
    nlp = nlp_optimum(pb)
    others = {"none": pb.cost(np.zeros((pb.n_slow, pb.axes))),
              "sweep": sweep_quasi_newton(pb).cost,
              "receding": receding_horizon(pb, window=3).cost}
    try:
        others["fixed_step"] = sweep(pb, update="gradient", relaxation=0.5, tau=0.05,
                                        max_iter=400).cost
    except SweepDidNotConverge as err:
        others["fixed_step"] = min(err.history)
    for name, j in others.items():
        assert nlp.cost <= j * (1 + 1e-9), name
    assert others["none"] > 1.5 * nlp.cost   # re-planning matters on this case
    assert np.isclose(others["sweep"], nlp.cost, rtol=1e-6)   # and the sweep finds the optimum


def test_receding_horizon_applies_a_consistent_sequence():
    pb = small_problem(n=90)
    rh = receding_horizon(pb, window=3)
    assert rh.fallbacks == 0 and rh.step_seconds.shape == (pb.n_slow,)
    # committed look-ahead: the online run is the closed loop of its own applied offsets
    assert np.allclose(rh.rollout.e1, pb.rollout(rh.dr).e1, atol=1e-12)
    assert np.isclose(rh.cost, pb.cost(rh.dr))


def test_fixed_first_offset_is_respected():
    pb = small_problem(n=60)
    res = sweep_quasi_newton(pb, fix_first=[0.3, -0.2])
    assert np.allclose(res.dr[0], [0.3, -0.2])


def test_error_paths():
    pb = small_problem(n=30)
    with pytest.raises(ValueError, match="shape"):
        pb.cost(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="finite"):
        pb.cost(np.full((pb.n_slow, 2), np.nan))
    d1, d2 = input_uncertainty(30)
    with pytest.raises(ValueError, match="period"):
        ReplanningProblem(TSM, pb.e0, d1, d2, 0)
    with pytest.raises(ValueError, match="e0 must have shape"):
        ReplanningProblem(TSM, np.zeros(2), d1, d2)
    with pytest.raises(ValueError, match="finite"):
        ReplanningProblem(TSM, np.full((2, 2), np.inf), d1, d2)
    with pytest.raises(ValueError, match="update must be"):
        sweep(pb, update="newton")
    with pytest.raises(ValueError, match="relaxation"):
        sweep(pb, relaxation=0.0)
    with pytest.raises(ValueError, match="window"):
        receding_horizon(pb, window=0)
    with pytest.raises(ValueError, match="guard width tau"):
        pb.costates(pb.rollout(np.zeros((pb.n_slow, 2))), tau=-1.0)
    with pytest.raises(NLPFailed, match="IPOPT did not solve"):
        nlp_optimum(pb, max_iter=1)


def test_compiled_oracle_equals_the_costate_gradient_and_gives_the_same_online_run():
    n, dh = 30, np.array([[1e-3, -2e-3], [3e-3, 1e-3]])
    e0 = np.array([[-1.0, -0.6], [0.2, 0.0]])
    pb = ReplanningProblem(TSM, e0, np.tile(dh[0], (n, 1)), np.tile(dh[1], (n, 1)), 10)
    dr = 0.1 * np.random.default_rng(0).standard_normal((pb.n_slow, 2))
    j, g = compiled_oracle(TSM, n, 10, 2)(dr, e0, dh)
    j_ref, g_ref = pb.cost_and_gradient(dr)
    assert np.isclose(j, j_ref, rtol=1e-12) and np.allclose(g, g_ref, rtol=1e-9, atol=1e-12)
    small = small_problem(n=60)
    a = receding_horizon(small, window=3)
    b = receding_horizon(small, window=3, compiled=True)
    assert np.allclose(a.dr, b.dr, atol=1e-6) and np.isclose(a.cost, b.cost, rtol=1e-9)


def test_receding_horizon_defaults_replay_the_numpy_sweep():
    """By default the loop poses windows of 5 outer periods (cut at the horizon's end) and
    solves each by the numpy quasi-Newton sweep: replaying recorded windows through
    :func:`sweep_quasi_newton` gives exactly the offsets it applied (IPOPT would not)."""
    pb = small_problem(n=36, period=6)
    run = receding_horizon(pb)
    assert [w.n for w in run.windows] == [30, 30, 24, 18, 12, 6]
    assert [len(w.warm) for w in run.windows] == [5, 5, 4, 3, 2, 1]
    for z in (0, 1, 5):                          # unpinned, pinned, nothing left to choose
        w = run.windows[z]
        local = ReplanningProblem(TSM, w.e0, np.tile(w.d_hat[0], (w.n, 1)),
                                  np.tile(w.d_hat[1], (w.n, 1)), 6)
        plan = sweep_quasi_newton(local, dr0=w.warm, gtol=1e-6, max_iter=200,
                                  fix_first=w.pinned).dr
        assert np.array_equal(run.dr[z], plan[0])


def test_sweeps_with_nothing_to_choose_or_one_iteration():
    """One outer period with its offset pinned: the sweep returns that offset, its exact J and
    a one-entry history; ``max_iter=1`` is a valid limit (one iteration, then the report)."""
    pb = small_problem(n=10, period=10)
    res = sweep_quasi_newton(pb, fix_first=[0.2, -0.1])
    assert np.array_equal(res.dr, [[0.2, -0.1]]) and res.iterations == 0
    assert res.cost == pytest.approx(pb.cost(np.array([[0.2, -0.1]])), rel=1e-14)
    assert res.history == [res.cost]
    with pytest.raises(SweepDidNotConverge) as info:
        sweep(small_problem(), update="gradient", relaxation=0.5, tau=0.05, max_iter=1)
    assert info.value.iterations == 1 and len(info.value.history) == 1


def test_set_point_shape_is_named_in_the_error():
    """The set-point must have two samples more than the tracked one; the message says so."""
    robot = HolonomicRobot(n_samples=10)
    r = np.zeros((11, 2))
    with pytest.raises(ValueError, match=r"r_star must have shape \(12, 2\); got \(11, 2\)"):
        simulate(robot, TSM, np.zeros((11, 2)), r, np.zeros((2, 2)), 0.0, 0.0)
