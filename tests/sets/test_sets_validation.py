"""Bad input to zonotopes and invariant sets is refused with a clear error (issue 15).

Each probe replaces one argument of a good call by a bad value
(:func:`ftcbook.book.probes.bad_calls`) and must raise ``ValueError``/``TypeError`` from the
library or a named ``ftcbook`` error.
"""

from __future__ import annotations

import numpy as np

from ftcbook.book.probes import bad_calls, validation_tests
from ftcbook.sets import invariance as inv
from ftcbook.sets.zonotope import Zonotope

Z = Zonotope([1.0, 0.0], [[1.0, 0.5, 0.0], [0.0, 0.5, 1.0]])
W = Zonotope.from_box([0.1, 0.1])
A = np.array([[0.5, 0.1], [0.0, 0.4]])
B = np.array([[1.0], [0.5]])
W1 = Zonotope.from_box([0.1])
OMEGA = inv.mrpi_outer(A, W, 1e-2).Omega

CASES = [
    (Zonotope, {"center": [1.0, 0.0], "generators": np.eye(2)},
     {"center": "array", "generators": "values"}),
    (Zonotope.box, {"lower": [0.0, -1.0], "upper": [1.0, 1.0]},
     {"lower": "array", "upper": "array"}),
    (Zonotope.from_box, {"half_widths": [1.0, 2.0], "center": [0.0, 0.0]},
     {"half_widths": "array", "center": "array"}),
    (Z.linear_map, {"M": A}, {"M": "values"}),
    (Z.scale, {"factor": 2.0}, {"factor": "real"}),
    (Z.translate, {"v": [1.0, 2.0]}, {"v": "array"}),
    (Z.power, {"k": 2}, {"k": "count"}),
    (Z.support, {"directions": [1.0, 0.0]}, {"directions": "array"}),
    (Z.sample, {"k": 3, "rng": 0}, {"k": "index"}),
    (Z.reduce_parallel, {"tol": 1e-9}, {"tol": "positive"}),
    (Z.rank, {"tol": 1e-9}, {"tol": "positive"}),
    (Z.halfspaces, {"max_subsets": 1000}, {"max_subsets": "count"}),
    (Z.contains, {"points": [1.0, 0.0], "tol": 1e-9, "method": "auto"},
     {"points": "array", "tol": "nonnegative", "method": "name"}),
    (inv.spectral_radius, {"A": A}, {"A": "array"}),
    (inv.mrpi_outer, {"A": A, "W": W, "eps": 1e-2}, {"A": "array", "eps": "positive"}),
    (inv.verify_rpi, {"A": A, "W": W, "Omega": inv.mrpi_outer(A, W, 1e-2).Omega},
     {"A": "array"}),
    (inv.homothetic_rpi, {"A": A, "W": W, "P": Zonotope.from_box([1.0, 1.0])}, {"A": "array"}),
    (inv.mrpi_outer, {"A": A, "W": W1, "eps": 1e-2, "B": B, "max_s": 1000},
     {"W": "name", "B": "array", "max_s": "count"}),
    (inv.verify_rpi, {"A": A, "W": W1, "Omega": inv.mrpi_outer(A, W1, 1e-2, B=B).Omega, "B": B,
                      "max_subsets": 10_000},
     {"W": "name", "Omega": "name", "B": "array", "max_subsets": "count"}),
    (inv.homothetic_rpi, {"A": A, "W": W1, "P": Zonotope.from_box([1.0, 1.0]), "B": B},
     {"W": "name", "P": "name", "B": "array"}),
    (inv.facet_subsets, {"Omega": OMEGA}, {"Omega": "name"}),
]
PROBES = [p for fn, good, kinds in CASES for p in bad_calls(fn, good, kinds)]
GAPS: dict[str, str] = {}  # probe -> why it is not refused clearly yet (issue 15): none left



test_the_good_calls_work, test_bad_input_is_refused_clearly = validation_tests(CASES, PROBES, GAPS)


def test_every_recorded_gap_is_a_probe():
    """A gap names a probe that exists (a stale entry would hide nothing and mislead)."""
    assert set(GAPS) <= {label for label, _ in PROBES}
