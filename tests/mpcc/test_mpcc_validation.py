"""Bad input to the MPCC solvers is refused with a clear error (issue 15).

Each probe replaces one argument of a good call by a bad value
(:func:`ftcbook.book.probes.bad_calls`) and must raise ``ValueError``/``TypeError`` from the
library or a named ``ftcbook`` error, before IPOPT or SNOPT sees the data.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from ftcbook.book.probes import bad_calls, validation_tests
from ftcbook.mpcc.penalty import penalty_program, solve_penalty
from ftcbook.mpcc.polish import polish_point, polish_program
from ftcbook.mpcc.program import MPCC
from ftcbook.mpcc.scholtes import scholtes_program, solve_scholtes
from ftcbook.mpcc.snopt_lcc import solve_snopt_lcc
from ftcbook.mpcc.solve import solve_mpcc
from ftcbook.mpcc.stages import Stages, make_solver, positive
from ftcbook.mpcc.stationarity import classify


def jr1() -> MPCC:
    """jr1 of MacMPEC: min (z1 - 1)^2 + z2^2 s.t. 0 <= z2 - z1 _|_ z2 >= 0."""
    mp = MPCC()
    z = mp.prog.NewContinuousVariables(2, "z")
    mp.prog.AddQuadraticCost((z[0] - 1) ** 2 + z[1] ** 2)
    mp.add_complementarity(z[1] - z[0], z[1])
    return mp


MP = jr1()
Z = MP.prog.decision_variables()
X0 = np.array([0.2, 0.3])
RESULT = solve_scholtes(MP, X0)
STAGES = Stages.start(MP, "scholtes", "ipopt", None, 1e-6, 1e-6, time.perf_counter(),
                      time_limit=None)   # probes run minutes after import in a full suite
CASES = [
    (solve_scholtes, {"problem": MP, "x0": X0, "sigma0": 1.0, "shrink": 0.1,
                      "sigma_min": 1e-9, "solver": "ipopt"},
     {"x0": "array", "sigma0": "positive", "shrink": "positive", "sigma_min": "positive",
      "solver": "name"}),
    (solve_penalty, {"problem": MP, "x0": X0, "rho0": 1.0, "growth": 10.0, "rho_max": 1e8,
                     "complementarity_tol": 1e-6},
     {"x0": "array", "rho0": "positive", "growth": "positive", "rho_max": "positive",
      "complementarity_tol": "positive"}),
    (solve_snopt_lcc, {"problem": MP, "x0": X0, "complementarity_tol": 1e-6,
                       "feasibility_tol": 1e-6},
     {"x0": "array", "complementarity_tol": "positive", "feasibility_tol": "positive"}),
    (MP.check_x, {"x": X0}, {"x": "array"}),
    (MP.complementarity_residual, {"x": X0}, {"x": "array"}),
    (MP.constraint_violation, {"x": X0}, {"x": "array"}),
    (MP.objective, {"x": X0}, {"x": "array"}),
    (make_solver, {"solver": "ipopt"}, {"solver": "name"}),
    (solve_scholtes, {"problem": MP, "x0": X0, "complementarity_tol": 1e-6,
                      "feasibility_tol": 1e-6, "max_retries": 2, "polish": True},
     {"complementarity_tol": "positive", "feasibility_tol": "positive", "max_retries": "index"}),
    (solve_penalty, {"problem": MP, "x0": X0, "solver": "ipopt", "feasibility_tol": 1e-6},
     {"solver": "name", "feasibility_tol": "positive"}),
    (scholtes_program, {"problem": MP, "sigma": 0.1}, {"sigma": "positive"}),
    (penalty_program, {"problem": MP, "rho": 10.0}, {"rho": "positive"}),
    (polish_program, {"problem": MP, "x": X0}, {"x": "array"}),
    (polish_point, {"stages": STAGES, "x": X0}, {"x": "array"}),
    (positive, {"value": 1.0, "name": "v"}, {"value": "positive"}),
    (Stages.start, {"problem": MP, "method": "scholtes", "solver": "ipopt", "user_options": None,
                    "complementarity_tol": 1e-6, "feasibility_tol": 1e-6, "t0": 0.0},
     {"solver": "name", "complementarity_tol": "positive", "feasibility_tol": "positive",
      "t0": "real"}),
    (STAGES.solve, {"prog": MP.prog, "guess": X0}, {"guess": "array"}),
    # sigma / penalty / parameter may be NaN by design (the method has none), so only x
    (STAGES.finish, {"x": RESULT.x, "sigma": 0.0, "penalty": 0.0, "parameter": 0.0},
     {"x": "array"}),
    (RESULT.value, {"v": Z}, {"v": "values-empty"}),
    (classify, {"problem": MP, "x": RESULT.x, "tol": 1e-6, "max_biactive_enumeration": 8,
                "active_tol": 1e-6},
     {"x": "array", "tol": "positive", "max_biactive_enumeration": "index",
      "active_tol": "positive"}),
    (solve_scholtes, {"problem": MP, "x0": X0, "time_limit": 10.0}, {"time_limit": "positive"}),
    (solve_penalty, {"problem": MP, "x0": X0, "time_limit": 10.0}, {"time_limit": "positive"}),
    (solve_snopt_lcc, {"problem": MP, "x0": X0, "time_limit": 10.0}, {"time_limit": "positive"}),
    (solve_mpcc, {"problem": MP, "x0": X0, "method": "default", "time_limit": 10.0},
     {"x0": "array", "method": "name", "time_limit": "positive"}),
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]

GAPS: dict[str, str] = {}
"""Probes the library still fails (issue 15), as strict xfails: none are left."""



test_the_good_calls_work, test_bad_input_is_refused_clearly = validation_tests(CASES, PROBES, GAPS)


def test_nan_pair_data_never_stops_the_process():
    """A complementarity pair with a NaN coefficient is refused, not passed to Drake."""
    mp = MPCC()
    z = mp.prog.NewContinuousVariables(2, "z")
    with pytest.raises((ValueError, TypeError)):
        mp.add_complementarity(np.nan * z[0], z[1])
