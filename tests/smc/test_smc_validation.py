"""Bad input to the sliding-mode chapter's entry points is refused clearly (issue 15).

Each probe replaces one argument of a good call by a bad value
(:func:`ftcbook.book.probes.bad_calls`) and must raise ``ValueError``/``TypeError`` from the
library or a named ``ftcbook`` error.
"""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.book.probes import bad_calls, validation_tests
from ftcbook.smc import fault_matrix as fm
from ftcbook.smc import lyapunov_sdp as ls
from ftcbook.smc.fixed_time_smc import FixedTimeTSM, polyakov_bound

EX = fm.ThesisExample()
TSM_ARGS = {"alpha1": 0.2, "alpha2": 10.0, "gamma1": (23, 11), "gamma2": (7, 5), "beta1": 11.0,
            "beta2": 0.7, "xi1": (11, 15), "xi2": (13, 7), "tau": 0.01}
TSM = FixedTimeTSM(**TSM_ARGS)
E, C = np.array([[0.0], [1.0]]), np.array([[2.0, 3.0]])
A = np.array([[0.0, 1.0], [1.0, 0.0]])
CERT = ls.observer_design(A, E, C, 0.0)
DOB = EX.disturbance_observer()
FMO = EX.fault_observer()
RUN = fm.simulate_example(fm.ThesisExample(t_final=0.2, t_switch=0.1), sample_time=1e-2)[
    fm.Variant().name]
ROW2, ROW1 = np.zeros((1, 2)), np.ones((1, 1))

CASES = [
    (FixedTimeTSM, TSM_ARGS, {"alpha1": "positive", "alpha2": "positive", "beta1": "positive",
                              "beta2": "positive", "tau": "positive", "gamma1": "array"}),
    # an elementwise kernel of the control law: NaN propagates as in numpy (callers check)
    (TSM.manifold, {"e1": [0.1, -0.2], "e2": [0.0, 0.3]},
     {"e1": "values-nan-inf-empty", "e2": "values-nan-inf-empty"}),
    (polyakov_bound, {"alpha": 1.0, "beta": 1.0, "p": 0.5, "q": 1.5, "k": 1.0},
     {"alpha": "positive", "beta": "positive", "p": "positive", "q": "positive",
      "k": "positive"}),
    (fm.fault_tolerant_input, {"u_star": [1.0, 2.0], "theta_hat": [0.9, 1.1], "floor": 0.05},
     {"u_star": "array", "theta_hat": "array", "floor": "positive"}),
    (fm.DisturbanceObserver, {"Ao": EX.Ao, "D": EX.D, "K": EX.K},
     {"Ao": "array", "D": "array", "K": "array"}),
    (fm.FaultMatrixObserver, {"A": EX.A, "E": EX.E, "C": EX.C, "L": EX.L},
     {"A": "array", "E": "array", "C": "array", "L": "array"}),
    (fm.ThesisExample, {"t_final": 2.0, "t_switch": 1.0, "theta_hat0": 1.5, "x0": (0.0, 0.0)},
     {"t_final": "positive", "t_switch": "positive", "theta_hat0": "real", "x0": "array"}),
    (fm.simulate_example, {"ex": fm.ThesisExample(t_final=0.2, t_switch=0.1),
                           "sample_time": 1e-2, "floor": 0.05},
     {"sample_time": "positive", "floor": "positive"}),
    (fm.simulate_example, {"ex": fm.ThesisExample(t_final=0.2, t_switch=0.1),
                           "sample_time": None, "method": "LSODA", "rtol": 1e-6, "atol": 1e-8},
     {"method": "name", "rtol": "positive", "atol": "positive"}),
    (ls.verify, {"P": np.diag([1.0, 3.0]), "E": E, "C": C},
     {"P": "array", "E": "array", "C": "array"}),
    (ls.assumption1, {"E": E, "C": C, "p_max": 1e3, "tol": 1e-7},
     {"E": "array", "C": "array", "p_max": "positive", "tol": "positive"}),
    (ls.observer_design, {"A": A, "E": E, "C": C, "c": 0.0},
     {"A": "array", "E": "array", "C": "array", "c": "real"}),
    (ls.observer_design, {"A": A, "E": E, "C": C, "c": 0.0, "L": CERT.L, "eps": 1e-6,
                          "bound": 1e3, "tol": 1e-7},
     {"L": "array", "eps": "positive", "bound": "positive", "tol": "positive"}),
    (ls.verify, {"P": CERT.P, "E": E, "C": C, "L": CERT.L, "A": A, "c": 0.0},
     {"L": "array", "A": "array", "c": "real"}),
    (ls.observer_matrix, {"P": CERT.P, "L": CERT.L, "A": A, "E": E, "C": C, "c": 0.0},
     {"P": "array", "L": "array", "A": "array", "E": "array", "C": "array", "c": "real"}),
    (ls.max_certified_c, {"A": A, "E": E, "C": C, "L": CERT.L, "margin": 1e-4, "eps": 1e-6,
                          "bound": 1e3},
     {"A": "array", "E": "array", "C": "array", "L": "array", "margin": "positive",
      "eps": "positive", "bound": "positive"}),
    # batched kernels of the closed loop's right-hand side (their callers check)
    (DOB.estimate, {"sigma": ROW2, "x2": ROW1}, {"sigma": "array-nan-inf", "x2": "array-nan-inf"}),
    (DOB.derivative, {"sigma": ROW2, "x2": ROW1, "f": ROW1, "g_theta_u": ROW1},
     {"sigma": "array-nan-inf", "x2": "array-nan-inf", "f": "array-nan-inf",
      "g_theta_u": "array-nan-inf"}),
    (fm.fault_observer_rhs, {"A": EX.A, "E": EX.E, "C": EX.C, "L": EX.L, "x_hat": ROW2,
                             "x": ROW2, "u": ROW1, "theta_hat": ROW1, "g_hat": ROW1,
                             "g_x": ROW1, "d_hat": ROW1},
     {"x_hat": "array-nan-inf", "x": "array-nan-inf", "u": "array-nan-inf"}),
    (FMO.derivative, {"x_hat": np.zeros(2), "x": np.zeros(2), "u": [1.0], "theta_hat": [1.0],
                      "g_hat": [1.0], "g_x": [1.0], "d_hat": [0.0]},
     {"x_hat": "array-nan-inf", "x": "array-nan-inf", "u": "array-nan-inf",
      "theta_hat": "array-nan-inf", "d_hat": "array-nan-inf"}),
    (fm.ThesisExample.g, {"x1": 0.3}, {"x1": "real"}),
    (fm.Variant, {"name": "given L", "L": (2.0, 1.0)}, {"L": "array"}),
    (fm.simulate_example, {"ex": fm.ThesisExample(t_final=0.2, t_switch=0.1),
                           "variants": [fm.Variant()], "sample_time": 1e-2},
     {"ex": "name", "variants": "name"}),
    (RUN.total_variation, {"t0": 0.0, "t1": 0.1}, {"t0": "real", "t1": "real-inf"}),
    (RUN.tracking_error, {"t0": 0.0, "t1": 0.1}, {"t0": "real", "t1": "real-inf"}),
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]
GAPS = {  # probe -> why it is still accepted: argued not to be a defect (issue 15)
    **dict.fromkeys([
        '_g_example(x1=nan)', '_g_example(x1=inf)',
    ], 'not a defect: ThesisExample.g is the elementwise model function of the hot RK4/LSODA '
       'loop (called on state arrays at every stage); its callers check: ThesisExample checks '
       'the initial states and simulate_example refuses a non-finite state history'),
}



test_the_good_calls_work, test_bad_input_is_refused_clearly = validation_tests(CASES, PROBES, GAPS)


def test_every_recorded_gap_is_a_probe():
    """A gap names a probe that exists (a stale entry would hide nothing and mislead)."""
    assert set(GAPS) <= {label for label, _ in PROBES}


def test_unknown_integrator_is_refused():
    """Regression: an unknown integrator name reached solve_ivp."""
    with pytest.raises(ValueError, match="method must be one of 'RK45'"):
        fm.simulate_example(sample_time=None, method="Euler")
