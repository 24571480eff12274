"""Small decisions of the MPCC methods checked on values: the polish branch, the certificate's
fallback, the error text, the result record, SNOPT's availability and options, and the time
limit of a failed stage."""

from __future__ import annotations

import dataclasses
import math
import time
from types import SimpleNamespace

import numpy as np
import pytest
from pydrake.solvers import IpoptSolver, SnoptSolver

from ftcbook.mpcc import certify as cert
from ftcbook.mpcc import solve as solve_mod
from ftcbook.mpcc.polish import branch_from_multipliers
from ftcbook.mpcc.program import MPCC
from ftcbook.mpcc.result import MPCCResult, MPCCSolveError
from ftcbook.mpcc.stages import Stages, solver_options

_RANK = {"none": 0, "W": 1, "C": 2, "M": 3, "S": 4}


def test_branch_from_multipliers_by_hand():
    """Away from I_0 the smaller member is fixed; on I_0 (both <= tol) G is fixed iff
    nu < gamma. Pairs: G small; H small; biactive with nu < gamma; biactive with nu > gamma;
    G tiny but H above tol (not biactive: smaller member G)."""
    G = [0.0, 2.0, 1e-9, 0.0, 1e-9]
    H = [3.0, 0.0, 0.0, 1e-9, 0.5]
    gamma = [0.0, 0.0, 1.0, -1.0, -5.0]
    nu = [0.0, 0.0, -2.0, 4.0, 5.0]
    got = branch_from_multipliers(G, H, gamma, nu, 1e-6)
    np.testing.assert_array_equal(got, [True, False, True, False, True])


class _Level:
    """A certificate stand-in: its level ``kind`` and the order of the levels."""

    def __init__(self, kind: str):
        self.kind = kind

    def at_least(self, level: str) -> bool:
        return _RANK[self.kind] >= _RANK[level]

    def describe(self) -> str:
        return self.kind


def test_certify_falls_back_to_the_first_polish_that_keeps_the_promise(monkeypatch):
    """Scholtes promises C: from a W point whose polishes are C then M (neither S), the first
    polished point (C) is returned, polished; with no polish reaching C the point is refused."""
    levels = {0.0: "W", 1.0: "C", 2.0: "M"}
    stages = SimpleNamespace(method="scholtes", check=lambda x: None,
                             fail=lambda what, p, d: RuntimeError(what))
    monkeypatch.setattr(cert, "stationarity_of", lambda s, x: _Level(levels[float(x[0])]))
    monkeypatch.setattr(cert, "_branches", lambda s, x, st: ["first", "second"])
    polished = {"first": np.array([1.0]), "second": np.array([2.0])}
    monkeypatch.setattr(cert, "polish_point", lambda s, x, fix: (polished[fix], True))

    def outcome():
        try:
            x, st, was_polished = cert.certify(stages, np.array([0.0]), 0.1)
        except RuntimeError as err:
            return ("refused", str(err))
        return (float(x[0]), st.kind, was_polished)

    assert outcome() == (1.0, "C", True)
    levels.update({1.0: "W", 2.0: "W"})
    assert outcome() == ("refused", "not stationary (W)")


def test_solve_error_names_the_parameter_only_when_there_is_one():
    """The message gives '(parameter sigma)' for a number, nothing for NaN (snopt_lcc)."""
    e = MPCCSolveError("scholtes", 2, "complementarity check failed", 0.0125, "too far")
    assert str(e) == ("scholtes: stage 2 (parameter 0.0125) failed with status "
                      "complementarity check failed: too far")
    e = MPCCSolveError("snopt_lcc", 0, "time limit", math.nan, "spent")
    assert str(e) == "snopt_lcc: stage 0 failed with status time limit: spent"
    assert (e.method, e.stage, e.status) == ("snopt_lcc", 0, "time limit")


def test_result_is_frozen_and_compares_without_its_index():
    """An MPCCResult cannot be changed after the fact, and two results that differ only in the
    variable index (derived from the program) are equal."""
    x, st = np.array([1.0, 0.0]), object()
    r = MPCCResult(x, 0.5, 0.0, math.nan, 0.0, 0.0, 1, ("ok",), 0.01, "snopt_lcc", st,
                   {7: 0, 8: 1})
    other = dataclasses.replace(r, _index={})
    assert r == other
    assert r != dataclasses.replace(r, objective=0.25)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.objective = 0.0


def test_snopt_availability_follows_make_solver(monkeypatch):
    """A Drake build without SNOPT (make_solver raises RuntimeError) means 'not available';
    one that makes the solver means available."""
    def missing(name):
        raise RuntimeError(f"{name} is not available/enabled in this Drake build")

    monkeypatch.setattr(solve_mod, "make_solver", missing)
    assert solve_mod._snopt_available() is False
    monkeypatch.setattr(solve_mod, "make_solver", lambda name: object())
    assert solve_mod._snopt_available() is True


def test_solver_options_defaults_per_form():
    """SNOPT's feasibility tolerance 1e-9 for the relaxed stages only; IPOPT's bound
    relaxation off in both forms."""
    snopt = SnoptSolver()
    assert solver_options(snopt, None, relaxed=True).options == {
        SnoptSolver.id().name(): {"Major feasibility tolerance": 1e-9}}
    assert solver_options(snopt, None, relaxed=False).options == {}
    for relaxed in (True, False):
        assert solver_options(IpoptSolver(), None, relaxed=relaxed).options == {
            IpoptSolver.id().name(): {"bound_relax_factor": 0.0}}


def test_failed_stage_after_the_time_limit_is_a_time_limit_error():
    """A stage whose solve fails having spent the run's time_limit raises 'time limit'; the
    same failure within the limit returns (None, status)."""
    mp = MPCC()
    z = mp.prog.NewContinuousVariables(2, "z")
    mp.add_complementarity(z[0], z[1])

    def stages_with(advance: float) -> Stages:
        def solve(prog, guess, opts):
            st.t0 -= advance                       # the solve takes `advance` seconds
            return SimpleNamespace(get_solution_result=lambda: SimpleNamespace(name="kFailed"),
                                   get_solver_details=lambda: None, is_success=lambda: False)

        solver = SimpleNamespace(solver_id=IpoptSolver.id, Solve=solve)
        st = Stages(mp, "scholtes", solver, solver_options(IpoptSolver(), None), 1e-6, 1e-6,
                    0.0, time_limit=None)
        st.t0, st.time_limit = time.perf_counter(), 50.0
        return st

    with pytest.raises(MPCCSolveError) as err:
        stages_with(100.0).solve(mp.prog, np.zeros(2))
    assert err.value.status == "time limit"
    assert stages_with(0.0).solve(mp.prog, np.zeros(2)) == (None, "kFailed")
