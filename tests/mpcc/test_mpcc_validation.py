"""Bad input to the MPCC solvers is refused with a clear error (issue 15).

Each probe replaces one argument of a good call by a bad value
(:func:`ftcbook.book.probes.bad_calls`) and must raise ``ValueError``/``TypeError`` from the
library or a named ``ftcbook`` error, before IPOPT or SNOPT sees the data.
"""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.book.probes import bad_calls, probe
from ftcbook.mpcc.penalty import solve_penalty
from ftcbook.mpcc.program import MPCC
from ftcbook.mpcc.scholtes import solve_scholtes
from ftcbook.mpcc.snopt_lcc import solve_snopt_lcc
from ftcbook.mpcc.stages import make_solver


def jr1() -> MPCC:
    """jr1 of MacMPEC: min (z1 - 1)^2 + z2^2 s.t. 0 <= z2 - z1 _|_ z2 >= 0."""
    mp = MPCC()
    z = mp.prog.NewContinuousVariables(2, "z")
    mp.prog.AddQuadraticCost((z[0] - 1) ** 2 + z[1] ** 2)
    mp.add_complementarity(z[1] - z[0], z[1])
    return mp


MP = jr1()
X0 = np.array([0.2, 0.3])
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
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]


@pytest.mark.parametrize(("fn", "good"), [(fn, good) for fn, good, _ in CASES],
                         ids=[fn.__qualname__ for fn, _, _ in CASES])
def test_the_good_calls_work(fn, good):
    """Each probe starts from a call that succeeds, so a refusal is due to the bad argument."""
    assert probe(lambda: fn(**good)) == "accepted"


@pytest.mark.parametrize(("label", "call"), PROBES, ids=[label for label, _ in PROBES])
def test_bad_input_is_refused_clearly(label, call):
    assert probe(call) == "clear"


def test_nan_pair_data_never_stops_the_process():
    """A complementarity pair with a NaN coefficient is refused, not passed to Drake."""
    mp = MPCC()
    z = mp.prog.NewContinuousVariables(2, "z")
    with pytest.raises((ValueError, TypeError)):
        mp.add_complementarity(np.nan * z[0], z[1])
