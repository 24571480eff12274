"""MPCC solvers on textbook problems with known optima.

Formulations and optima are those of Leyffer's MacMPEC collection (AMPL models; known solutions
from its table, as mirrored in MacMPEC.jl ``data/collection.csv``). Start points are the AMPL
models' (0 where the model gives none). Each problem is solved by Scholtes/IPOPT, the exact
penalty under IPOPT, and the exact complementarity form under SNOPT; where a method does not
reach the optimum, the test pins down what it does instead (an error or a named stationary point).
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions

from ftcbook.mpcc.penalty import solve_penalty
from ftcbook.mpcc.program import MPCC
from ftcbook.mpcc.result import MPCCSolveError
from ftcbook.mpcc.scholtes import solve_scholtes
from ftcbook.mpcc.snopt_lcc import build_lcc_program, solve_snopt_lcc

OBJ_TOL = 1e-5
COMP_TOL = 1e-6


# -- MacMPEC problems -------------------------------------------------------------------------


def jr(which: int) -> MPCC:
    """jr1 / jr2 (MacMPEC, after Jiang & Ralph): 0 <= z2 - z1 _|_ z2 >= 0.

    jr1: min (z1 - 1)^2 + z2^2; jr2: min (z2 - 1)^2 + z1^2. Known optimum 0.5 at (0.5, 0.5)
    for both (MacMPEC).
    """
    mp = MPCC()
    z = mp.prog.NewContinuousVariables(2, "z")
    mp.prog.AddBoundingBoxConstraint(0, np.inf, z[1])
    if which == 1:
        mp.prog.AddQuadraticCost((z[0] - 1) ** 2 + z[1] ** 2)
    else:
        mp.prog.AddQuadraticCost((z[1] - 1) ** 2 + z[0] ** 2)
    mp.add_complementarity(z[1] - z[0], z[1])
    return mp


def scholtes3() -> MPCC:
    """scholtes3: min ((x1 - 1)^2 + (x2 - 1)^2) / 2, 0 <= x1 _|_ x2 >= 0.

    Known optimum 0.5 at (1, 0) or (0, 1) (MacMPEC); (0, 0) is C-stationary only, objective 1.
    MacMPEC start (1e-4, 1e-4), close to that spurious point.
    """
    mp = MPCC()
    x = mp.prog.NewContinuousVariables(2, "x")
    mp.prog.AddBoundingBoxConstraint(0, np.inf, x)
    mp.prog.AddQuadraticCost(0.5 * ((x[0] - 1) ** 2 + (x[1] - 1) ** 2))
    mp.add_complementarity(x[0], x[1])
    return mp


def kth(which: int) -> MPCC:
    """kth1-3 (MacMPEC): 0 <= z1 _|_ z2 >= 0.

    kth1: min z1 + z2, optimum 0 at (0, 0); kth2: min z1 + (z2 - 1)^2, optimum 0 at (0, 1);
    kth3: min (z1 - 1)^2 / 2 + (z2 - 1)^2, optimum 0.5 at (0, 1), local minimiser (1, 0) with
    objective 1 (MacMPEC).
    """
    mp = MPCC()
    z = mp.prog.NewContinuousVariables(2, "z")
    mp.prog.AddBoundingBoxConstraint(0, np.inf, z)
    if which == 1:
        mp.prog.AddLinearCost(z[0] + z[1])
    elif which == 2:
        mp.prog.AddQuadraticCost(z[0] + (z[1] - 1) ** 2)
    else:
        mp.prog.AddQuadraticCost(0.5 * (z[0] - 1) ** 2 + (z[1] - 1) ** 2)
    mp.add_complementarity(z[0], z[1])
    return mp


def gauvin() -> MPCC:
    """gauvin (Gauvin & Savard): min x^2 + (y - 10)^2, 0 <= x <= 15,

    0 <= 4 (x + 2 y - 30) + u _|_ y >= 0, 0 <= 20 - x - y _|_ u >= 0.
    Known optimum 20 at (x, y, u) = (2, 14, 0) (MacMPEC); start (7.5, 0, 1).
    """
    mp = MPCC()
    x, y, u = mp.prog.NewContinuousVariables(3, "v")
    mp.prog.AddBoundingBoxConstraint(0, 15, x)
    mp.prog.AddBoundingBoxConstraint(0, np.inf, [y, u])
    mp.prog.AddQuadraticCost(x**2 + (y - 10) ** 2)
    mp.add_complementarity(4 * (x + 2 * y - 30) + u, y)
    mp.add_complementarity(20 - x - y, u)
    return mp


def bard1() -> MPCC:
    """bard1 (Bard 1988), KKT form of a bilevel QP: min (x - 5)^2 + (2 y + 1)^2, x, y, l >= 0,

    2 (y - 1) - 1.5 x + l1 - l2 / 2 + l3 = 0,
    0 <= 3x - y - 3 _|_ l1, 0 <= -x + y/2 + 4 _|_ l2, 0 <= -x - y + 7 _|_ l3 >= 0.
    Known optimum 17 at x = 1, y = 0, l = (3.5, 0, 0) (MacMPEC).
    """
    mp = MPCC()
    v = mp.prog.NewContinuousVariables(5, "v")
    x, y, lam = v[0], v[1], v[2:]
    mp.prog.AddBoundingBoxConstraint(0, np.inf, v)
    mp.prog.AddLinearEqualityConstraint(2 * (y - 1) - 1.5 * x + lam[0] - 0.5 * lam[1] + lam[2] == 0)
    mp.prog.AddQuadraticCost((x - 5) ** 2 + (2 * y + 1) ** 2)
    mp.add_complementarity([3 * x - y - 3, -x + 0.5 * y + 4, -x - y + 7], lam)
    return mp


# name: (builder, start, known optimum)
PROBLEMS = {
    "jr1": (lambda: jr(1), [0.0, 0.0], 0.5),
    "jr2": (lambda: jr(2), [0.0, 0.0], 0.5),
    "scholtes3": (scholtes3, [1e-4, 1e-4], 0.5),
    "kth1": (lambda: kth(1), [0.0, 0.0], 0.0),
    "kth2": (lambda: kth(2), [0.0, 0.0], 0.0),
    "kth3": (lambda: kth(3), [0.0, 0.0], 0.5),
    "gauvin": (gauvin, [7.5, 0.0, 1.0], 20.0),
    "bard1": (bard1, [0.0] * 5, 17.0),
}


def assert_solved(result, optimum: float) -> None:
    assert result.objective == pytest.approx(optimum, abs=OBJ_TOL)
    assert result.complementarity_residual < COMP_TOL
    assert result.constraint_violation < 1e-6
    assert result.iterations == len(result.statuses) >= 1
    assert all(s.startswith("kSolutionFound") for s in result.statuses)
    assert result.wall_time > 0


# -- the three methods on the collection ------------------------------------------------------


@pytest.mark.parametrize("name", list(PROBLEMS))
def test_scholtes_ipopt_reaches_known_optimum(name):
    build, x0, optimum = PROBLEMS[name]
    result = solve_scholtes(build(), x0)
    assert_solved(result, optimum)
    assert result.method == "scholtes"
    assert 1e-9 <= result.sigma <= 1.0


@pytest.mark.parametrize("name", ["jr1", "jr2", "scholtes3", "kth3", "gauvin", "bard1"])
def test_scholtes_snopt_reaches_known_optimum(name):
    build, x0, optimum = PROBLEMS[name]
    assert_solved(solve_scholtes(build(), x0, solver="snopt"), optimum)


@pytest.mark.parametrize("name", [n for n in PROBLEMS if n != "scholtes3"])
def test_snopt_lcc_reaches_known_optimum(name):
    build, x0, optimum = PROBLEMS[name]
    result = solve_snopt_lcc(build(), x0)
    assert_solved(result, optimum)
    assert result.sigma == 0.0 and result.iterations == 1


def test_snopt_lcc_scholtes3_from_macmpec_start_is_rejected():
    # From (1e-4, 1e-4) SNOPT stops where the single row 2 s t = 2e-8 is within its feasibility
    # tolerance (1e-6) and the gradient (-1, -1) is matched by a huge multiplier on that row
    # (the MFCQ failure at work): it reports success, our residual check (1e-4) rejects it.
    with pytest.raises(MPCCSolveError, match="complementarity check failed") as err:
        solve_snopt_lcc(scholtes3(), [1e-4, 1e-4])
    assert err.value.method == "snopt_lcc" and err.value.stage == 0
    # With SNOPT's feasibility tolerance tightened the same start reaches the optimum.
    opts = SolverOptions()
    opts.SetOption(SnoptSolver.id(), "Major feasibility tolerance", 1e-10)
    assert_solved(solve_snopt_lcc(scholtes3(), [1e-4, 1e-4], solver_options=opts), 0.5)


@pytest.mark.parametrize("name", [n for n in PROBLEMS if n != "scholtes3"])
def test_penalty_reaches_known_optimum(name):
    build, x0, optimum = PROBLEMS[name]
    result = solve_penalty(build(), x0)
    assert_solved(result, optimum)
    assert result.penalty >= 1.0 and np.isnan(result.sigma)


def test_penalty_scholtes3_origin_is_polished_to_the_optimum():
    # The symmetric start keeps the penalised iterates on x1 = x2, where they sit at the saddle
    # x1 = x2 = 1 / rho; the limit (0, 0) is C-stationary (multipliers -1, -1), not M-stationary,
    # objective 1. The penalty promises S-stationarity, so the certification polishes it on the
    # branch a multiplier points to and returns the S-stationary optimum (objective 0.5).
    result = solve_penalty(scholtes3(), [1e-4, 1e-4])
    assert result.polished and result.stationarity.kind == "S"
    assert result.statuses[-1].startswith("polish: kSolutionFound")
    assert result.objective == pytest.approx(0.5, abs=OBJ_TOL)
    assert result.complementarity_residual < COMP_TOL
    assert sorted(np.round(result.x, 6)) == [0.0, 1.0]


def test_snopt_lcc_kth3_stays_at_local_minimiser():
    # From (1, 0) the exact form stays at the strongly stationary local minimiser (1, 0)
    # (objective 1); the relaxation and the penalty, being interior, reach the optimum (0, 1).
    local = solve_snopt_lcc(kth(3), [1.0, 0.0])
    np.testing.assert_allclose(local.x, [1.0, 0.0], atol=1e-6)
    assert local.objective == pytest.approx(1.0, abs=OBJ_TOL)
    assert_solved(solve_scholtes(kth(3), [1.0, 0.0]), 0.5)
    assert_solved(solve_penalty(kth(3), [1.0, 0.0]), 0.5)


def test_nonlinear_pair():
    # 0 <= x _|_ y - x^2 >= 0, min (x - 2)^2 + (y - 2)^2. Branch x = 0 gives 4 at y = 2; branch
    # y = x^2 gives the stationary cubic 4 x^3 - 6 x - 4 = 0, whose real root is optimal.
    def build():
        mp = MPCC()
        x, y = mp.prog.NewContinuousVariables(2, "v")
        mp.prog.AddQuadraticCost((x - 2) ** 2 + (y - 2) ** 2)
        mp.add_complementarity(x, y - x**2)
        return mp, x, y

    roots = np.roots([4.0, 0.0, -6.0, -4.0])
    xs = float(roots[np.abs(roots.imag) < 1e-12].real[0])
    optimum = (xs - 2) ** 2 + (xs**2 - 2) ** 2
    for solve in (solve_scholtes, solve_penalty, solve_snopt_lcc):
        mp, x, y = build()
        result = solve(mp, [1.0, 1.0])
        assert_solved(result, optimum)
        assert result.value(x) == pytest.approx(xs, abs=1e-5)
        np.testing.assert_allclose(result.value(np.array([x, y])), [xs, xs**2], atol=1e-5)


# -- behaviour ------------------------------------------------------------------------------


def test_problem_is_not_modified():
    mp = gauvin()
    n_con, n_var = len(mp.prog.GetAllConstraints()), mp.prog.num_vars()
    for solve in (solve_scholtes, solve_penalty, solve_snopt_lcc):
        solve(mp, [7.5, 0.0, 1.0])
    assert len(mp.prog.GetAllConstraints()) == n_con and mp.prog.num_vars() == n_var


def test_solver_options_reach_the_solver():
    opts = SolverOptions()
    opts.SetOption(IpoptSolver.id(), "max_iter", 1)
    with pytest.raises(MPCCSolveError, match="kIterationLimit") as err:
        solve_scholtes(gauvin(), [7.5, 0.0, 1.0], solver_options=opts)
    assert err.value.stage == 0 and err.value.parameter == 1.0


def test_value_of_foreign_variable_is_rejected():
    result = solve_scholtes(kth(1), [0.0, 0.0])
    foreign = MPCC().prog.NewContinuousVariables(1, "w")[0]
    with pytest.raises(ValueError, match="not a decision variable"):
        result.value(foreign)


def test_ipopt_refuses_drake_complementarity_constraint():
    prog, slacks = build_lcc_program(bard1())
    assert slacks.shape == (3, 2)
    assert len(prog.linear_complementarity_constraints()) == 3
    assert not IpoptSolver().AreProgramAttributesSatisfied(prog)
    assert SnoptSolver().AreProgramAttributesSatisfied(prog)
    with pytest.raises(ValueError, match="LinearComplementarityConstraint"):
        IpoptSolver().Solve(prog)


def test_residual_and_violation_helpers():
    mp = gauvin()
    G, H = mp.evaluate_pairs([2.0, 14.0, 0.0])
    np.testing.assert_allclose(G, [0.0, 4.0])
    np.testing.assert_allclose(H, [14.0, 0.0])
    assert mp.complementarity_residual([2.0, 14.0, 0.0]) == 0.0
    assert mp.complementarity_residual([2.0, 14.0, 1.0]) == pytest.approx(1.0)
    assert mp.constraint_violation([16.0, 0.0, 0.0]) == pytest.approx(1.0)
    assert mp.objective([2.0, 14.0, 0.0]) == pytest.approx(20.0)
    assert mp.num_pairs == 2 and len(mp.pairs) == 2


# -- failure paths --------------------------------------------------------------------------


def _separated() -> MPCC:
    """z >= 1 componentwise with 0 <= z1 _|_ z2 >= 0: the smooth part is feasible, the MPCC not."""
    mp = MPCC()
    z = mp.prog.NewContinuousVariables(2, "z")
    mp.prog.AddBoundingBoxConstraint(1, np.inf, z)
    mp.prog.AddQuadraticCost(z[0] ** 2 + z[1] ** 2)
    mp.add_complementarity(z[0], z[1])
    return mp


def _infeasible_smooth() -> MPCC:
    mp = MPCC()
    z = mp.prog.NewContinuousVariables(2, "z")
    mp.prog.AddLinearConstraint(z[0] + z[1] <= -1)
    mp.prog.AddQuadraticCost(z[0] ** 2 + z[1] ** 2)
    mp.add_complementarity(z[0], z[1])
    return mp


def test_infeasible_smooth_part_raises_at_first_stage():
    for solve in (solve_scholtes, solve_penalty, solve_snopt_lcc):
        with pytest.raises(MPCCSolveError, match="Infeasible") as err:
            solve(_infeasible_smooth(), [2.0, 2.0])
        assert err.value.stage == 0


def test_infeasible_complementarity_raises():
    # sigma = 1 admits z = (1, 1); every smaller sigma is infeasible, retries included.
    with pytest.raises(MPCCSolveError, match="retries") as err:
        solve_scholtes(_separated(), [2.0, 2.0])
    assert err.value.stage == 3 and err.value.parameter < 1.0
    with pytest.raises(MPCCSolveError, match="Infeasible"):
        solve_snopt_lcc(_separated(), [2.0, 2.0])
    # The penalised NLPs stay solvable; the residual never drops, up to rho_max.
    with pytest.raises(MPCCSolveError, match="complementarity check failed"):
        solve_penalty(_separated(), [2.0, 2.0], rho_max=1e3)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"sigma0": 0.0},
        {"sigma0": np.nan},
        {"shrink": 1.0},
        {"shrink": 0.0},
        {"sigma_min": -1.0},
        {"sigma0": 1e-3, "sigma_min": 1e-2},
        {"solver": "cplex"},
        {"max_retries": -1},
        {"complementarity_tol": 0.0},
        {"solver_options": {"tol": 1e-9}},
    ],
)
def test_scholtes_bad_arguments(kwargs):
    with pytest.raises(ValueError):
        solve_scholtes(kth(1), [0.0, 0.0], **kwargs)


@pytest.mark.parametrize(
    "kwargs", [{"growth": 1.0}, {"rho0": -1.0}, {"rho0": 10.0, "rho_max": 1.0}]
)
def test_penalty_bad_arguments(kwargs):
    with pytest.raises(ValueError):
        solve_penalty(kth(1), [0.0, 0.0], **kwargs)


@pytest.mark.parametrize("x0", [[0.0], [0.0, np.inf], [[0.0, 0.0]]])
def test_bad_start(x0):
    for solve in (solve_scholtes, solve_penalty, solve_snopt_lcc):
        with pytest.raises(ValueError):
            solve(kth(1), x0)


def test_no_pairs_is_rejected():
    mp = MPCC()
    z = mp.prog.NewContinuousVariables(1, "z")
    mp.prog.AddQuadraticCost(z[0] ** 2)
    for solve in (solve_scholtes, solve_penalty, solve_snopt_lcc):
        with pytest.raises(ValueError, match="no complementarity pairs"):
            solve(mp, [0.0])


def test_add_complementarity_validation():
    mp = MPCC()
    z = mp.prog.NewContinuousVariables(2, "z")
    foreign = MPCC().prog.NewContinuousVariables(1, "w")[0]
    with pytest.raises(ValueError, match="same length"):
        mp.add_complementarity(z, z[0])
    with pytest.raises(ValueError, match="empty"):
        mp.add_complementarity([], [])
    with pytest.raises(ValueError, match="constant"):
        mp.add_complementarity(z[0] - z[0] + 1.0, z[1])
    with pytest.raises(ValueError, match="not a decision variable"):
        mp.add_complementarity(z[0], foreign)
    with pytest.raises(ValueError, match="Expression or Variable"):
        mp.add_complementarity("z0", z[1])
    with pytest.raises(ValueError, match="1-D"):
        mp.add_complementarity(np.array([[z[0]]]), np.array([[z[1]]]))
    with pytest.raises(ValueError, match="MathematicalProgram"):
        MPCC(prog="not a program")
    assert mp.num_pairs == 0


@pytest.mark.parametrize("name", ["jr2", "bard1", "gauvin"])
def test_polish_rescues_a_coarse_relaxation(name):
    """Stopped at sigma = 1e-2 the relaxed point misses the tolerance; the active-set polish
    (one NLP with the smaller member of each pair fixed to zero) lands on the known optimum."""
    build, x0, optimum = PROBLEMS[name]
    coarse = {"sigma0": 1e-2, "sigma_min": 1e-2}
    with pytest.raises(MPCCSolveError, match="complementarity check failed"):
        solve_scholtes(build(), x0, polish=False, **coarse)
    result = solve_scholtes(build(), x0, **coarse)
    assert result.polished
    assert result.statuses[-1].startswith("polish: kSolutionFound")
    assert result.objective == pytest.approx(optimum, abs=OBJ_TOL)
    assert result.complementarity_residual < 1e-9


def test_polish_is_not_used_when_the_relaxation_suffices():
    build, x0, optimum = PROBLEMS["jr1"]
    result = solve_scholtes(build(), x0)
    assert not result.polished and not any(s.startswith("polish") for s in result.statuses)
