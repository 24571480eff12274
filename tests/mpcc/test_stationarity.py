"""Stationarity certificates of MPCC points (issue 16): hand-worked cases of S, M, C, weak and
non-stationary points, the sign of smooth multipliers, the promise every route keeps, the
fallback to an earlier stage, the time limit and the default cascade.

The concepts are those of Scheel & Scholtes (2000, Sec. 2); the MacMPEC problems are those of
``test_mpcc.py``.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from pydrake.solvers import IpoptSolver
from test_mpcc import PROBLEMS, gauvin, kth, scholtes3

from ftcbook.mpcc.certify import PROMISES
from ftcbook.mpcc.penalty import solve_penalty
from ftcbook.mpcc.polish import polish_program
from ftcbook.mpcc.program import MPCC
from ftcbook.mpcc.result import MPCCSolveError
from ftcbook.mpcc.scholtes import solve_scholtes
from ftcbook.mpcc.snopt_lcc import solve_snopt_lcc
from ftcbook.mpcc.solve import solve_mpcc
from ftcbook.mpcc.stages import Stages
from ftcbook.mpcc.stationarity import classify


def _two(cost, bound: float = 5.0) -> MPCC:
    """0 <= x1 _|_ x2 >= 0 with x <= bound (no bound duplicating a pair member, so the MPCC
    multipliers are unique) and the cost ``cost(x)``."""
    mp = MPCC()
    x = mp.prog.NewContinuousVariables(2, "x")
    mp.prog.AddBoundingBoxConstraint(-np.inf, bound, x)
    mp.prog.AddCost(cost(x))
    mp.add_complementarity(x[0], x[1])
    return mp


# -- hand-worked points ---------------------------------------------------------------------


def test_scholtes3_origin_is_c_not_m_not_b():
    """grad f(0) = (-1, -1) = gamma e1 + nu e2 (the bounds x >= 0 add multipliers of the same
    sign as gamma, nu <= 0, so the least-norm split leaves them 0): gamma = nu = -1, product 1 >
    0 (C), neither zero nor both positive (not M, not S); d = (1, 0) descends (not B)."""
    st = classify(scholtes3(), [0.0, 0.0])
    assert st.kind == "C" and st.at_least("C") and not st.at_least("M")
    assert st.b_stationary is False and st.branch_value == pytest.approx(-1.0, abs=1e-8)
    assert (st.n_IG, st.n_IH, st.n_I0) == (0, 0, 1)
    np.testing.assert_allclose([st.gamma[0], st.nu[0]], [-1.0, -1.0], atol=1e-6)
    assert st.residuals["C"] < 1e-8 and st.residuals["S"] > 0.5 and st.residuals["M"] > 0.5
    assert "C-stationary" in st.describe() and "not B-stationary" in st.describe()


def test_scholtes3_branch_points():
    # (1, 0): H = x2 = 0 < G, grad f = (0, -1) = nu e2, nu = -1 free on I_H: S.
    st = classify(scholtes3(), [1.0, 0.0])
    assert st.kind == "S" and st.b_stationary and (st.n_IG, st.n_IH, st.n_I0) == (0, 1, 0)
    assert st.nu[0] == pytest.approx(-1.0, abs=1e-6) and st.gamma[0] == 0.0
    # (0.5, 0) is feasible but grad f = (-0.5, -1) has a first entry nothing can cancel.
    st = classify(scholtes3(), [0.5, 0.0])
    assert st.kind == "none" and st.b_stationary is False
    assert st.residuals["S"] == pytest.approx(0.5, rel=1e-6)


def test_kth1_origin_is_strongly_stationary():
    # grad f = (1, 1); gamma and the bound multiplier of x1 >= 0 share the direction e1.
    st = classify(kth(1), [0.0, 0.0])
    assert st.kind == "S" and st.b_stationary and st.n_I0 == 1
    assert st.gamma[0] >= 0 and st.nu[0] >= 0
    # total multiplier on e1: grad f + lam e1 - gamma e1 = 0
    assert st.gamma[0] - st.lam[0] == pytest.approx(1.0, abs=1e-6)


def test_m_but_not_s_and_weak_but_not_c():
    """min -x2 (x <= 5): at the origin grad f = (0, -1) = gamma e1 + nu e2, so gamma = 0 and
    nu = -1: gamma nu = 0, so M (and C), but nu < 0 is not S, and d = (0, 1) descends.
    min x1 - x2: gamma = 1, nu = -1, product -1 < 0: weak only. (With bounds x >= 0 as well the
    bound multiplier of x1 could take gamma's part and make the second point M-stationary: the
    bounds duplicate G >= 0 and MPCC-LICQ fails.)"""
    st = classify(_two(lambda x: -x[1]), [0.0, 0.0])
    assert st.kind == "M" and st.b_stationary is False
    assert st.gamma[0] == pytest.approx(0.0, abs=1e-6) and st.nu[0] == pytest.approx(-1.0)
    st = classify(_two(lambda x: x[0] - x[1]), [0.0, 0.0])
    assert st.kind == "W" and st.at_least("W") and not st.at_least("C")
    assert st.residuals["C"] > 0.1 and st.b_stationary is False


@pytest.mark.parametrize("row, kind", [("upper", "S"), ("lower", "none"), ("equal", "S"),
                                       ("range", "S"), ("quadratic", "S")])
def test_sign_of_an_active_smooth_multiplier(row, kind):
    """scholtes3 plus one row active in x1 at (0.5, 0), where grad f = (-0.5, -1): x1 <= 0.5
    takes lambda = 0.5 >= 0 (S); x1 >= 0.5 would need lambda = 0.5 at a lower bound, the wrong
    sign (x1 -> 1 descends: not stationary); an equality takes any sign; the two-sided rows
    0.2 <= x1 <= 0.5 and 0.04 <= x1^2 <= 0.25 are at their upper bound (S)."""
    mp = scholtes3()
    x = mp.prog.decision_variables()
    if row == "upper":
        mp.prog.AddLinearConstraint(x[0] <= 0.5)
    elif row == "lower":
        mp.prog.AddLinearConstraint(x[0] >= 0.5)
    elif row == "equal":
        mp.prog.AddLinearEqualityConstraint(x[0] == 0.5)
    elif row == "range":
        mp.prog.AddLinearConstraint(np.array([[1.0, 0.0]]), [0.2], [0.5], x)
    else:
        mp.prog.AddConstraint(x[0] ** 2, 0.04, 0.25)
    st = classify(mp, [0.5, 0.0])
    assert st.kind == kind and st.n_active == 2
    if kind == "S":               # the row's gradient in x1 is 1 (also d(x1^2)/dx1 at 0.5)
        assert np.max(st.lam) == pytest.approx(0.5, abs=1e-6)
        assert np.sum(np.abs(st.lam) > 1e-6) == 1


def test_multipliers_match_ipopt_duals_on_the_tnlp():
    """gauvin at its optimum (2, 14, 0): G1 = 0 < H1 and H2 = u = 0 < G2, grad f = (4, 8, 0).
    By hand grad f = gamma1 (4, 8, 1) + nu2 (0, 0, 1): gamma1 = 1, nu2 = -1. IPOPT's dual of
    G1 == 0 in the tightened NLP (Drake's sign: grad f = dual * grad G1) agrees."""
    mp = gauvin()
    x = np.array([2.0, 14.0, 0.0])
    st = classify(mp, x)
    assert st.kind == "S" and (st.n_IG, st.n_IH, st.n_I0) == (1, 1, 0)
    assert st.gamma[0] == pytest.approx(1.0, abs=1e-6)
    assert st.nu[1] == pytest.approx(-1.0, abs=1e-6)
    prog = polish_program(mp, x)
    result = IpoptSolver().Solve(prog, x)
    assert result.is_success()
    np.testing.assert_allclose(result.GetSolution(prog.decision_variables()), x, atol=1e-6)
    fixed = [b for b in prog.GetAllConstraints()
             if b.evaluator().get_description() == "comp[0].G==0"]
    assert len(fixed) == 1
    assert float(result.GetDualSolution(fixed[0])[0]) == pytest.approx(st.gamma[0], abs=1e-5)
    # and an independent least-squares solve of the same two-column system
    coef, *_ = np.linalg.lstsq(np.array([[4.0, 0.0], [8.0, 0.0], [1.0, 1.0]]),
                               [4.0, 8.0, 0.0], rcond=None)
    np.testing.assert_allclose(coef, [st.gamma[0], st.nu[1]], atol=1e-6)


def test_enumeration_cap_reads_c_off_the_multipliers():
    """Beyond the cap B is undetermined and C is read off the W multipliers' signs: at the
    scholtes3 origin gamma = nu = -1, so C (not M)."""
    st = classify(scholtes3(), [0.0, 0.0], max_biactive_enumeration=0)
    assert st.kind == "C" and st.b_stationary is None
    assert st.residuals["C"] <= 1e-6 and np.isnan(st.residuals["M"])
    assert np.isnan(st.branch_value)
    np.testing.assert_allclose([st.gamma[0], st.nu[0]], [-1.0, -1.0], atol=1e-6)


def test_many_self_complementary_pairs_are_c_stationary():
    """Ten pairs y_i _|_ y_i (as in MacMPEC qpec2) and f = -2 sum y at y = 0: only gamma_i + nu_i
    = -2 is fixed; the least-norm split gamma = nu = -1 shows C beyond the enumeration cap."""
    mp = MPCC()
    y = mp.prog.NewContinuousVariables(10, "y")
    mp.prog.AddLinearCost(-2.0 * np.sum(y))
    mp.add_complementarity(y, y)
    st = classify(mp, np.zeros(10))
    assert st.n_I0 == 10 and st.kind == "C" and st.b_stationary is None
    np.testing.assert_allclose(st.gamma, -np.ones(10), atol=1e-6)
    np.testing.assert_allclose(st.nu, -np.ones(10), atol=1e-6)


# -- the routes keep their promises -----------------------------------------------------------

ROUTES = {
    "scholtes": lambda mp, x0: solve_scholtes(mp, x0),
    "scholtes-snopt": lambda mp, x0: solve_scholtes(mp, x0, solver="snopt"),
    "penalty": lambda mp, x0: solve_penalty(mp, x0),
    "snopt_lcc": lambda mp, x0: solve_snopt_lcc(mp, x0),
}


@pytest.mark.parametrize("route", list(ROUTES))
@pytest.mark.parametrize("name", list(PROBLEMS))
def test_every_answer_carries_its_promise(name, route):
    build, x0, _ = PROBLEMS[name]
    mp = build()
    try:
        result = ROUTES[route](mp, x0)
    except MPCCSolveError as err:          # refused answers are fine; returned ones must hold
        assert err.status
        return
    method = result.method
    assert result.stationarity.at_least(PROMISES[method])
    again = classify(mp, result.x, 1e-5, active_tol=1e-6)    # independent re-classification
    assert again.kind == result.stationarity.kind
    assert again.at_least(PROMISES[method])


def test_non_stationary_point_is_polished_or_refused(monkeypatch):
    """A route whose NLP stops at the feasible, non-stationary (0.5, 0) of scholtes3 is
    polished to the S-stationary (1, 0); with the polish failing too, it is refused."""
    real = Stages.solve

    def stuck(self, prog, guess, label="", **kw):
        x, text = real(self, prog, guess, label, **kw)
        if not label:                                  # the method's own stage
            x = np.array([0.5, 0.0])
            self.solutions[-1] = x
        return x, text

    monkeypatch.setattr(Stages, "solve", stuck)
    result = solve_penalty(scholtes3(), [0.5, 0.0])
    assert result.polished and result.stationarity.kind == "S"
    np.testing.assert_allclose(result.x, [1.0, 0.0], atol=1e-6)

    def stuck_polish(self, prog, guess, label="", **kw):
        x, text = stuck(self, prog, guess, label, **kw)
        return (None, "forced") if label else (x, text)

    monkeypatch.setattr(Stages, "solve", stuck_polish)
    with pytest.raises(MPCCSolveError, match=r"not stationary \(none\)") as err:
        solve_penalty(scholtes3(), [0.5, 0.0])
    assert err.value.status == "not stationary (none)"


def _fail_from(k: int, monkeypatch) -> None:
    """Every stage solve from the ``k``-th on fails (an SNOPT info 41 stand-in); polishes run."""
    real = Stages.solve

    def solve(self, prog, guess, label="", **kw):
        if not label and len(self.statuses) >= k:
            self.statuses.append("kSolverSpecificError (forced)")
            self.solutions.append(None)
            return None, "kSolverSpecificError (forced)"
        return real(self, prog, guess, label, **kw)

    monkeypatch.setattr(Stages, "solve", solve)


def test_late_stage_failure_keeps_the_previous_stage(monkeypatch):
    build, x0, optimum = PROBLEMS["gauvin"]
    full = solve_scholtes(build(), x0)
    k = full.iterations - 1                       # the last stage fails, retries too
    assert k >= 2
    _fail_from(k, monkeypatch)
    result = solve_scholtes(build(), x0)
    assert result.stage < k and result.stationarity.kind == "S"
    assert result.objective == pytest.approx(optimum, abs=1e-5)
    assert any("forced" in s for s in result.statuses)
    # a first-stage failure has nothing to keep: raised
    _fail_from(0, monkeypatch)
    with pytest.raises(MPCCSolveError, match="forced"):
        solve_scholtes(build(), x0)


def test_late_penalty_failure_without_an_accepted_stage_raises(monkeypatch):
    # rho0 = 1e-3 leaves the first penalised point non-complementary, the second stage fails:
    # nothing met the tolerances, so the stage's error is raised.
    _fail_from(1, monkeypatch)
    with pytest.raises(MPCCSolveError, match="forced") as err:
        solve_penalty(scholtes3(), [0.9, 0.9], rho0=1e-3)
    assert err.value.stage == 1


@pytest.mark.parametrize("solve", [solve_scholtes, solve_penalty, solve_snopt_lcc, solve_mpcc])
def test_time_limit_raises_fast(solve):
    t = time.perf_counter()
    with pytest.raises(MPCCSolveError, match="time limit") as err:
        solve(gauvin(), [7.5, 0.0, 1.0], time_limit=1e-9)
    assert err.value.status == "time limit"
    assert time.perf_counter() - t < 2.0


# -- the default cascade -------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(PROBLEMS))
def test_default_route_reaches_known_optimum_strongly_stationary(name):
    build, x0, optimum = PROBLEMS[name]
    result = solve_mpcc(build(), x0)
    assert result.objective == pytest.approx(optimum, abs=1e-5)
    assert result.stationarity.kind == "S" and result.stationarity.b_stationary


def test_default_route_falls_back_to_the_penalty(monkeypatch):
    import ftcbook.mpcc.solve as solve_module

    def broken(*args, **kwargs):
        raise MPCCSolveError("scholtes", 0, "forced", 1.0, "test")

    monkeypatch.setattr(solve_module, "solve_scholtes", broken)
    result = solve_mpcc(kth(3), [0.0, 0.0])
    assert result.method == "penalty" and result.objective == pytest.approx(0.5, abs=1e-5)


def test_named_routes_and_bad_arguments():
    assert solve_mpcc(kth(1), [0.0, 0.0], "penalty").method == "penalty"
    with pytest.raises(ValueError, match="method"):
        solve_mpcc(kth(1), [0.0, 0.0], "knitro")
    with pytest.raises(ValueError, match="unknown keyword"):
        solve_mpcc(kth(1), [0.0, 0.0], sigma0=1.0)
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="time_limit"):
            solve_mpcc(kth(1), [0.0, 0.0], time_limit=bad)
        with pytest.raises(ValueError, match="tol"):
            classify(kth(1), [0.0, 0.0], tol=bad)
    with pytest.raises(ValueError, match="max_biactive_enumeration"):
        classify(kth(1), [0.0, 0.0], max_biactive_enumeration=-1)
    with pytest.raises(ValueError, match="problem"):
        classify("kth1", [0.0, 0.0])
    with pytest.raises(ValueError, match="level"):
        classify(kth(1), [0.0, 0.0]).at_least("Q")
