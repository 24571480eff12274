"""Bad input to the networked-control chapter's entry points is refused clearly (issue 15).

Each probe replaces one argument of a good call by a bad value
(:func:`ftcbook.book.probes.bad_calls`) and must raise ``ValueError``/``TypeError`` from the
library or a named ``ftcbook`` error.
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from scipy.linalg import expm

from ftcbook.book.probes import bad_calls, validation_tests
from ftcbook.ncs import detection, isolation, lemma2_gaps
from ftcbook.ncs import eigenstructure as es
from ftcbook.ncs import example as nex
from ftcbook.ncs import model_matching as mm
from ftcbook.ncs import observer as no

PLANT = no.sample_plant(np.ones((2, 2)), [[1.0], [0.0]], [[1.0], [1.0]],
                        [[0.0, 1.0], [0.0, 0.0]], np.eye(2), [[0.0, 0.0], [1.0, 0.0]], 1.0)
F = 0.3 * np.eye(2)
Q = np.array([[1.0, -1.0]])
G = ct.ss([[0.5]], [[1.0, 0.5]], [[1.0]], [[0.2, -0.3]], dt=1.0)
G2 = ct.ss([[0.5, 0.0], [0.0, 0.2]], np.eye(2), [[0.6, 0.0], [0.1, 0.5]], np.eye(2), dt=1.0)
K = 8
SAMPLE = {"A": np.ones((2, 2)), "B": [[1.0], [0.0]], "B_d": [[1.0], [1.0]],
          "B_f": [[0.0, 1.0], [0.0, 0.0]], "C": np.eye(2), "D": [[0.0, 0.0], [1.0, 0.0]],
          "T": 1.0}
RS = np.random.default_rng(7)
PHI3, GD3 = expm(0.6 * RS.normal(size=(3, 3))), RS.normal(size=(3, 1))
QS = np.linalg.svd(np.hstack([GD3, PHI3 @ GD3 + PHI3 @ PHI3 @ GD3]).T)[2][-1:]
G3 = es.effective_output(PHI3, np.eye(3), 2)
LEFT = es.assign_left_eigenvectors(PHI3, G3, QS, [0.2, 0.1])
G3R = es.effective_output(PHI3, np.eye(3), 1)
MAKE = {"Phi": PLANT.Phi, "Gamma": PLANT.Gamma, "Gamma_d": PLANT.Gamma_d,
        "Gamma_f": PLANT.Gamma_f, "C": PLANT.C, "D": PLANT.D, "T": 1.0}
DET_CASE = {"false_alarm_probability": [0.5, 0.0, 0.0], "detection_probability": [1.0, 0.9, 0.5],
            "mean_delay": [0.0, 1.0, 2.0]}
G_SQUARE = ct.ss([[0.5]], [[1.0]], [[1.0]], [[1.0]], dt=1.0)

CASES = [
    (no.sample_plant, SAMPLE, {"A": "array", "B": "values", "B_d": "values", "B_f": "values",
                               "C": "array", "D": "values", "T": "positive"}),
    (no.delay_steps, {"delay": 0.5, "T": 1.0}, {"delay": "nonnegative", "T": "positive"}),
    (no.observer_matrix, {"Phi": PLANT.Phi, "C": PLANT.C, "F": F, "tau": 1},
     {"Phi": "array", "C": "array", "F": "array", "tau": "index"}),
    (no.error_system, {"plant": PLANT, "F": F, "Q": Q, "tau": 1, "residual": "paper"},
     {"F": "array", "Q": "array", "tau": "index", "residual": "name"}),
    (no.g_rf, {"plant": PLANT, "F": F, "Q": Q, "tau": 1}, {"F": "array", "tau": "index"}),
    (no.eq11_response, {"plant": PLANT, "F": F, "Q": Q, "tau": 1, "z": [2.0, 3.0j]},
     {"F": "array", "tau": "index", "z": "values"}),
    (no.frequency_gain, {"sys": G, "n_freq": 50}, {"sys": "name", "n_freq": "count"}),
    (no.markov_parameters, {"sys": G, "count": 4}, {"sys": "name", "count": "count"}),
    (no.simulate, {"plant": PLANT, "F": F, "Q": Q, "tau": 1, "u": np.zeros((K, 1)),
                   "d": np.zeros((K, 1)), "f": np.zeros((K, 2))},
     {"F": "array", "Q": "array", "tau": "index", "u": "array", "d": "array", "f": "array"}),
    (no.propagate_error, {"plant": PLANT, "F": F, "tau": 1, "d": np.zeros((K, 1)),
                          "f": np.zeros((K, 2)), "e0": np.zeros(2)},
     {"F": "array", "tau": "index", "d": "array", "f": "array", "e0": "array"}),
    (es.check_system, {"Phi": PLANT.Phi, "C": PLANT.C, "Gamma_d": PLANT.Gamma_d, "tau": 1},
     {"Phi": "array", "C": "array", "Gamma_d": "values", "tau": "index"}),
    (es.decoupled_observer, {"Phi": PLANT.Phi, "C": PLANT.C, "Gamma_d": PLANT.Gamma_d,
                             "tau": 1, "poles": [0.2], "mode": "left"},
     {"Phi": "array", "C": "array", "Gamma_d": "values", "tau": "index", "poles": "array",
      "mode": "name"}),
    (nex.continuous_matrix, {"Phi": PLANT.Phi, "T": 1.0, "decimals": 3},
     {"Phi": "array", "T": "positive", "decimals": "index"}),
    (nex.hold_integrals, {"A": np.ones((2, 2)), "T": 1.0, "n_points": 101},
     {"A": "array", "T": "positive", "n_points": "count"}),
    (nex.stabilising_feedback, {"plant": PLANT, "poles": (0.5, 0.6)}, {"poles": "array"}),
    (mm.minimal, {"G": G, "tol": 1e-9}, {"G": "name", "tol": "nonnegative"}),
    (mm.fir_filter, {"taps": np.ones((2, 1, 1)), "dt": 1.0}, {"taps": "values", "dt": "positive"}),
    (mm.fir_model_matching, {"G": G2, "Lambda": np.eye(2), "order": 1},
     {"G": "name", "Lambda": "array", "order": "index"}),
    (mm.column_delays, {"G": G2, "max_steps": 5}, {"G": "name", "max_steps": "count"}),
    (mm.hinf_norm_sdp, {"G": G, "solver": "CLARABEL"}, {"G": "name", "solver": "name"}),
    (isolation.matching_error_gain, {"G": G, "P": ct.ss([], [], [], [[1.0], [0.0]], dt=1.0),
                                     "n_freq": 50},
     {"G": "name", "P": "name", "n_freq": "count"}),
    (no.SampledPlant, MAKE, {"Phi": "array", "Gamma": "values", "Gamma_d": "values",
                             "Gamma_f": "values", "C": "array", "D": "values", "T": "positive"}),
    (no.make_plant, MAKE, {"Phi": "array", "Gamma": "values", "Gamma_d": "values",
                           "Gamma_f": "values", "C": "array", "D": "values", "T": "positive"}),
    (no.g_rd, {"plant": PLANT, "F": F, "Q": Q, "tau": 1, "residual": "paper"},
     {"plant": "name", "F": "array", "Q": "array", "tau": "index", "residual": "name"}),
    (es.require_observable, {"Phi": PLANT.Phi, "C": PLANT.C, "tol": 1e-9},
     {"Phi": "array", "C": "array", "tol": "nonnegative"}),
    (es.effective_output, {"Phi": PHI3, "C": np.eye(3), "tau": 2},
     {"Phi": "array", "C": "array", "tau": "index"}),
    (es.admissible_q, {"Phi": PHI3, "C": np.eye(3), "Gamma_d": GD3, "tau": 1},
     {"Phi": "array", "C": "array", "Gamma_d": "values", "tau": "index"}),
    (es.assign_left_eigenvectors, {"Phi": PHI3, "G": G3, "H": QS, "poles": [0.2, 0.1]},
     {"Phi": "array", "G": "array", "H": "array", "poles": "array"}),
    (es.assign_right_eigenvectors, {"Phi": PHI3, "G": G3R, "V": GD3, "poles": [0.2, -0.3]},
     {"Phi": "array", "G": "array", "V": "values", "poles": "array"}),
    (es.lemma2_residuals, {"Phi": PHI3, "C": np.eye(3), "Gamma_d": GD3, "tau": 2, "F": LEFT.F,
                           "Q": QS},
     {"Phi": "array", "C": "array", "Gamma_d": "values", "tau": "index", "F": "array",
      "Q": "array"}),
    (mm.exact_inverse, {"G": G_SQUARE, "P0": [[1.0]]}, {"G": "name", "P0": "array"}),
    (isolation.fir_matching_rows, {"G": G, "orders": (0,), "n_freq": 50},
     {"G": "name", "orders": "values-empty", "n_freq": "count"}),
    (lemma2_gaps.lemma2_counterexamples, {"seed": 7, "markov_terms": 4},
     {"seed": "index", "markov_terms": "count"}),
    (detection.quiet_threshold, {"case": DET_CASE, "thresholds": [0.1, 0.2, 0.3]},
     {"case": "name", "thresholds": "array"}),
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]
GAPS: dict[str, str] = {}  # probe -> why it is not refused clearly yet (issue 15): none left



test_the_good_calls_work, test_bad_input_is_refused_clearly = validation_tests(CASES, PROBES, GAPS)


def test_every_recorded_gap_is_a_probe():
    """A gap names a probe that exists (a stale entry would hide nothing and mislead)."""
    assert set(GAPS) <= {label for label, _ in PROBES}


def test_zero_frequencies_and_negative_counts_are_refused():
    """Regression: zero frequencies, a negative Markov-parameter count and a negative
    tolerance were accepted."""
    with pytest.raises(ValueError, match="n_freq must be an integer >= 1"):
        no.frequency_gain(G, 0)
    with pytest.raises(ValueError, match="n_freq must be an integer >= 1"):
        isolation.matching_error_gain(G, ct.ss([], [], [], [[1.0], [0.0]], dt=1.0), 0)
    with pytest.raises(ValueError, match="count must be an integer >= 1"):
        no.markov_parameters(G, -1)
    with pytest.raises(ValueError, match="tol must be a non-negative"):
        mm.minimal(G, -1e-3)
    assert no.markov_parameters(G, 3).shape == (3, 1, 2)
