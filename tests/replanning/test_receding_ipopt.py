"""The compiled window solver (nlp.CompiledWindow) and its like-for-like peer, IPOPT on the same
windows (window_ipopt.WindowIPOPT), cross-checked on values against each other and against the
numpy costates (ReplanningProblem.cost_and_gradient)."""

import time

import numpy as np
import pytest

from ftcbook.replanning import nlp
from ftcbook.replanning import receding_horizon as rh
from ftcbook.replanning.discrete_tsm import DiscreteTSM
from ftcbook.replanning.holonomic_robot import input_uncertainty
from ftcbook.replanning.problem import ReplanningProblem
from ftcbook.replanning.sweeps import SweepDidNotConverge, sweep_quasi_newton
from ftcbook.replanning.window_ipopt import WindowIPOPT

TSM = DiscreteTSM()
E0 = np.array([[-1.0, -0.6], [0.2, 0.0]])
D_HAT = np.array([[1e-3, -2e-3], [3e-3, 1e-3]])


def window_problem(n, period, e0=E0, d_hat=D_HAT):
    return ReplanningProblem(TSM, e0, np.tile(d_hat[0], (n, 1)), np.tile(d_hat[1], (n, 1)),
                             period)


def small_run():
    d1, d2 = input_uncertainty(60, 1.0, 0)
    pb = ReplanningProblem(TSM, np.array([[-1.0, -0.6], [0.0, 0.0]]), d1, d2, 10)
    return pb, rh.receding_horizon(pb, window=3, compiled=True)


@pytest.mark.parametrize(("n", "period"), [(30, 10), (25, 10), (7, 3), (4, 1)])
def test_compiled_window_equals_the_numpy_costates(n, period):
    """J and ∂J/∂Δr of the generated C against the numpy forward rollout and costate pass."""
    pb = window_problem(n, period)
    cw = nlp.compiled_window(TSM, n, period, 2)
    rng = np.random.default_rng(n)
    for _ in range(3):
        dr = 0.1 * rng.standard_normal((pb.n_slow, 2))
        j, g = cw.cost_and_gradient(dr, E0, D_HAT)
        j_ref, g_ref = pb.cost_and_gradient(dr)
        assert j == pytest.approx(j_ref, rel=1e-9, abs=0)
        assert np.allclose(g, g_ref, rtol=1e-9, atol=1e-9 * np.abs(g_ref).max())
        # the interpreted route (no C compiler) evaluates the same expression
        j_i, g_i = nlp.compiled_oracle(TSM, n, period, 2)(dr, E0, D_HAT)
        assert j_i == pytest.approx(j_ref, rel=1e-9) and np.allclose(g_i, g_ref, rtol=1e-9,
                                                                     atol=1e-12)
    assert 0 < cw.evaluation_seconds(dr, E0, D_HAT, calls=10, rounds=2) < 1e-2


@pytest.mark.parametrize("pinned", [False, True])
def test_compiled_window_meets_its_stopping_rule_and_matches_scipy(pinned):
    pb = window_problem(30, 10)
    warm = np.full((3, 2), 0.05)
    fix = np.array([0.08, 0.02]) if pinned else None
    sol = nlp.compiled_window(TSM, 30, 10, 2).solve(warm, E0, D_HAT, fix_first=fix, gtol=1e-8)
    g = pb.gradient(sol.dr)[1 if pinned else 0:]          # numpy gradient at its answer
    assert np.abs(g).max() <= 1e-8 and sol.residual <= 1e-8
    assert sol.cost == pytest.approx(pb.cost(sol.dr), rel=1e-12)
    if pinned:
        assert np.array_equal(sol.dr[0], fix)
    ref = sweep_quasi_newton(pb, dr0=warm, gtol=1e-8, max_iter=500, fix_first=fix)
    assert sol.cost == pytest.approx(ref.cost, rel=1e-9)
    assert np.allclose(sol.dr, ref.dr, atol=1e-5)
    with pytest.raises(SweepDidNotConverge, match="iteration limit"):
        nlp.compiled_window(TSM, 30, 10, 2).solve(np.zeros((3, 2)), E0, D_HAT, max_iter=1)


def test_ipopt_on_the_loops_windows_gives_our_optimum():
    """IPOPT, built once per window length, on the windows the receding loop posed."""
    pb, run = small_run()
    assert run.fallbacks == 0 and len(run.windows) == pb.n_slow
    solvers = {}
    checked = 0
    for w in run.windows:
        if len(w.warm) == 1 and w.pinned is not None:
            continue
        key = (w.n, w.pinned is not None)
        if key not in solvers:
            solvers[key] = WindowIPOPT(TSM, w.n, 10, 2, pinned=key[1])
            assert solvers[key].build_seconds > 0
        ip = solvers[key].solve(w.warm, w.e0, w.d_hat, w.pinned)
        ours = nlp.compiled_window(TSM, w.n, 10, 2).solve(w.warm, w.e0, w.d_hat,
                                                          fix_first=w.pinned)
        local = window_problem(w.n, 10, w.e0, w.d_hat)
        assert ip.cost == pytest.approx(ours.cost, rel=1e-7, abs=1e-10)
        assert ip.cost == pytest.approx(local.cost(ip.dr), rel=1e-12)   # J re-simulated
        assert np.allclose(ip.dr, ours.dr, atol=1e-4) and ip.seconds > 0
        if w.pinned is not None:
            assert np.array_equal(ip.dr[0], w.pinned)
        checked += 1
    assert checked == pb.n_slow - 1                  # the last window has one pinned offset
    by_ipopt = rh.receding_horizon(pb, window=3, method="ipopt")
    assert by_ipopt.fallbacks == 0
    assert by_ipopt.cost == pytest.approx(run.cost, rel=1e-7)
    assert np.allclose(by_ipopt.dr, run.dr, atol=1e-5)


def test_ipopt_window_with_an_exact_hessian_and_status_checked():
    pb = window_problem(20, 10)
    ip = WindowIPOPT(TSM, 20, 10, 2, pinned=False, hessian="exact", tol=1e-9)
    t0 = time.perf_counter()
    sol = ip.solve(np.zeros((2, 2)), E0, D_HAT)
    wall = time.perf_counter() - t0
    assert np.abs(pb.gradient(sol.dr)).max() < 1e-7
    assert 0 < sol.seconds <= wall                   # the solve's own wall time, in seconds
    with pytest.raises(nlp.NLPFailed, match="IPOPT did not solve the window"):
        WindowIPOPT(TSM, 30, 10, 2, pinned=False, max_iter=1).solve(np.zeros((3, 2)), E0,
                                                                    D_HAT)


def test_bad_input_is_refused_before_any_solver():
    cw = nlp.compiled_window(TSM, 30, 10, 2)
    ip = WindowIPOPT(TSM, 30, 10, 2, pinned=True)
    good = np.zeros((3, 2))
    with pytest.raises(ValueError, match="dr must have shape"):
        cw.solve(np.zeros((2, 2)), E0, D_HAT)
    with pytest.raises(ValueError, match="d_hat must be finite"):
        cw.solve(good, E0, np.array([[np.nan, 0.0], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="e0 must have shape"):
        cw.cost_and_gradient(good, np.zeros(4), D_HAT)
    with pytest.raises(ValueError, match="fix_first"):
        cw.solve(good, E0, D_HAT, fix_first=[0.0, np.inf])
    with pytest.raises(ValueError, match="gtol"):
        cw.solve(good, E0, D_HAT, gtol=0.0)
    with pytest.raises(ValueError, match="dr0 must be finite"):
        ip.solve(np.full((3, 2), np.nan), E0, D_HAT, [0.0, 0.0])
    with pytest.raises(ValueError, match="e0 must have shape"):
        ip.solve(good, np.zeros((2, 3)), D_HAT, [0.0, 0.0])
    with pytest.raises(ValueError, match="fix_first must be given"):
        ip.solve(good, E0, D_HAT)
    with pytest.raises(ValueError, match="fix_first must have shape"):
        ip.solve(good, E0, D_HAT, [0.0])
    with pytest.raises(ValueError, match="nothing left to choose"):
        WindowIPOPT(TSM, 10, 10, 2, pinned=True)
    with pytest.raises(ValueError, match="hessian must be one of"):
        WindowIPOPT(TSM, 30, 10, 2, pinned=False, hessian="newton")
    pb = window_problem(30, 10)
    with pytest.raises(ValueError, match="method must be one of"):
        rh.receding_horizon(pb, method="scipy")
    with pytest.raises(ValueError, match="contradicts"):
        rh.receding_horizon(pb, compiled=True, method="ipopt")


def test_without_a_c_compiler_the_interpreted_route_gives_the_same_run(monkeypatch):
    pb, run = small_run()
    monkeypatch.setattr(nlp, "compiler", lambda: None)
    monkeypatch.setattr(nlp, "_WARNED", [])
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        assert nlp.compiled_window.__wrapped__(TSM, 30, 10, 2) is None
    monkeypatch.setattr(rh, "compiled_window", lambda *args: None)
    slow = rh.receding_horizon(pb, window=3, compiled=True)       # CasADi Function + scipy
    numpy = rh.receding_horizon(pb, window=3)
    assert np.allclose(slow.dr, numpy.dr, atol=1e-6) and slow.cost == pytest.approx(numpy.cost,
                                                                                    rel=1e-9)
    assert slow.cost == pytest.approx(run.cost, rel=1e-6) and slow.fallbacks == 0
