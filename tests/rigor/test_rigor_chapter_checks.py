"""Tests of ftcbook.rigor.chapter_checks: the exact (4.22) matrix against numpy, verdicts against
eigenvalues, and margins below 1e-12 decided correctly."""

import numpy as np
import pytest
from flint import fmpq

from ftcbook.rigor.chapter_checks import (
    exact_observer_matrix,
    impose_output_equality,
    prove_observer_inequality,
)
from ftcbook.smc import lyapunov_sdp as sdp

A = np.array([[0.0, 1.0], [1.0, 0.0]])
E = np.array([[0.0], [1.0]])
C = np.array([[2.0, 3.0]])
L = np.array([[2.0], [0.3]])
P_PRINTED = np.array([[1.0, 2.0], [2.0, 3.0]])


def _as_float(M):
    return np.array([[float(M[i, j].p) / float(M[i, j].q) for j in range(M.ncols())]
                     for i in range(M.nrows())])


def test_exact_matrix_matches_numpy_and_is_exact_on_small_integers():
    M = exact_observer_matrix(P_PRINTED, L, A, E, C, 2.0)
    ref = sdp.observer_matrix(P_PRINTED, L, A, E, C, 2.0)
    assert np.allclose(_as_float(M), ref, atol=1e-14)
    # by hand, with q the exact rational of the float 0.3: (P L C)_11 = 2 (2 + 2 q),
    # (P A)_11 = 2, (P^T P)_11 / 2 = 5/2, c = 2, (P E E^T P)_11 / 2 = 2, so M_11 = 4 q - 9/2
    q = fmpq(*(0.3).as_integer_ratio())
    assert M[0, 0] == 4 * q - fmpq(9, 2) and q != fmpq(3, 10)


def test_printed_condition_agrees_with_eigenvalues():
    v = prove_observer_inequality(P_PRINTED, L, A, E, C, 2.0, sign=-1)
    eig = np.linalg.eigvalsh(-0.5 * (lambda m: m + m.T)(sdp.observer_matrix(
        P_PRINTED, L, A, E, C, 2.0)))
    assert v.proved and v.bounds[0] <= eig.min() <= v.bounds[1]
    assert abs(eig.min() - 0.2867) < 1e-4
    w = prove_observer_inequality(P_PRINTED, L, A, E, C, 2.0, sign=1)
    assert w.refuted and w.witness["quadratic"] <= 0 and w.bounds[1] < 0


def test_margin_below_1e12_is_decided_by_the_shift():
    # sym(M) >= t I exactly at c = c0; raising c by 1e-13 beyond the margin must refute
    cert = sdp.max_certified_c(A, E, C)
    P_bar = impose_output_equality(cert.P, E, C)
    v = prove_observer_inequality(P_bar, cert.L, A, E, C, cert.c)
    assert v.proved and abs(v.bounds[0] - cert.min_eig_M) < 1e-9
    lam = float(v.margin.p) / float(v.margin.q)
    assert prove_observer_inequality(P_bar, cert.L, A, E, C, cert.c + lam * (1 - 1e-9)).proved
    assert prove_observer_inequality(P_bar, cert.L, A, E, C, cert.c + v.bounds[1] + 1e-13
                                     ).refuted


def test_impose_output_equality_is_exact_and_close():
    cert = sdp.assumption1(E, C)
    P_bar = impose_output_equality(cert.P, E, C)
    assert np.array_equal(P_bar @ E, C.T) and np.array_equal(P_bar, P_bar.T)
    assert np.abs(P_bar - cert.P).max() <= 1e-6
    assert P_bar[0, 0] == cert.P[0, 0]


@pytest.mark.parametrize("kwargs, match", [
    ({"P": np.full((2, 2), np.nan)}, "P"),
    ({"L": np.ones((3, 1))}, "L"),
    ({"L": np.ones((2, 2))}, r"L must have 1 columns to match C; got \(2, 2\)"),
    ({"C": np.ones((2, 2))}, "C"),
    ({"sign": 0}, "sign"),
    ({"c": np.inf}, "c"),
])
def test_bad_input_names_the_argument(kwargs, match):
    args = {"P": P_PRINTED, "L": L, "A": A, "E": E, "C": C, "c": 2.0} | kwargs
    with pytest.raises(ValueError, match=match):
        prove_observer_inequality(**args)


def test_impose_refuses_a_non_unit_e_and_a_far_p():
    with pytest.raises(ValueError, match="E"):
        impose_output_equality(P_PRINTED, [[1.0], [1.0]], C)
    with pytest.raises(ValueError, match="P"):
        impose_output_equality(np.eye(2), E, C)
