"""The SDPs of Assumption 1 and of (4.22): statuses, numpy re-verification, infeasibility."""

import numpy as np
import pytest

from ftcbook.smc import lyapunov_sdp as ls
from ftcbook.smc.fault_matrix import ThesisExample

EX = ThesisExample()
A, E, C, L = EX.A, EX.E, EX.C, EX.L


def test_printed_matrices_give_the_printed_eigenvalues():
    P = np.array([[1.0, 2.0], [2.0, 3.0]])
    M = ls.observer_matrix(P, L, A, E, C, 2.0)
    assert np.allclose(np.sort(np.linalg.eigvals(M).real), [-3.3133, -0.2867], atol=1e-4)
    chk = ls.verify(P, E, C, L=L, A=A, c=2.0)
    assert chk["min_eig_P"] < 0 and chk["residual_PE_C"] == 0.0


def test_verify_reports_the_largest_residual_and_the_symmetric_part():
    """P E - C^T = (0.5, 0.1): the residual is the larger entry; min eig of [[1, 2.5],
    [2.5, 3.1]] is (4.1 - sqrt(4.1^2 - 4 (3.1 - 2.5^2)))/2. An asymmetric P counts by its
    symmetric part ([[1, 2.15], [2.15, 2.8]] below), its residual (0.3, -0.2) by the larger."""
    chk = ls.verify([[1.0, 2.5], [2.5, 3.1]], E, C)
    assert chk["residual_PE_C"] == pytest.approx(0.5, rel=1e-12)
    assert chk["min_eig_P"] == pytest.approx((4.1 - np.sqrt(4.1**2 - 4 * (3.1 - 6.25))) / 2,
                                             rel=1e-12)
    assert "min_eig_M" not in chk
    skew = ls.verify([[1.0, 2.3], [2.0, 2.8]], E, C)
    assert skew["residual_PE_C"] == pytest.approx(0.3, rel=1e-12)
    assert skew["min_eig_P"] == pytest.approx((3.8 - np.sqrt(3.8**2 - 4 * (2.8 - 2.15**2))) / 2,
                                              rel=1e-12)


def test_assumption1_certificate_is_reverified():
    cert = ls.assumption1(E, C)
    eig = np.linalg.eigvalsh(cert.P)
    assert cert.status == "optimal" and eig.min() > 0
    assert np.isclose(eig.min(), cert.margin, rtol=1e-6)
    assert np.allclose(cert.P @ E, C.T, atol=1e-8)
    # with P E = [2, 3]^T fixed, P > 0 iff p11 > 4/3: brute force over p11 agrees
    best = max(np.linalg.eigvalsh([[p, 2.0], [2.0, 3.0]]).min() for p in np.linspace(0, 1e3, 4001))
    assert np.isclose(cert.margin, best, rtol=1e-4)


def test_observer_design_certificate_is_reverified():
    cert = ls.observer_design(A, E, C, 0.05)
    M = ls.observer_matrix(cert.P, cert.L, A, E, C, 0.05)
    assert np.linalg.eigvalsh(0.5 * (M + M.T)).min() > 0
    assert np.isclose(np.linalg.eigvalsh(0.5 * (M + M.T)).min(), cert.margin, rtol=1e-4)
    assert np.all(np.linalg.eigvals(A - cert.L @ C).real < 0)
    cmax = ls.max_certified_c(A, E, C)
    assert 0.05 < cmax.c
    with pytest.raises(ls.InfeasibleProgramError, match="infeasible"):
        ls.observer_design(A, E, C, cmax.c * 1.05)
    # the best margin decreases by exactly the increase of c (c enters as -c I)
    m1 = ls.observer_design(A, E, C, 0.0, require_positive=False).margin
    m2 = ls.observer_design(A, E, C, 1.0, require_positive=False).margin
    assert np.isclose(m1 - m2, 1.0, atol=1e-5)


def test_infeasible_programs_report_the_solver_status():
    with pytest.raises(ls.InfeasibleProgramError) as info:
        ls.assumption1(E, [[1.0, 0.0]])   # a position sensor: P E = C^T forces p22 = 0
    assert info.value.status == "infeasible" and "solver status: infeasible" in str(info.value)
    with pytest.raises(ls.InfeasibleProgramError, match="infeasible"):
        ls.observer_design(A, E, C, 2.0)
    with pytest.raises(ValueError, match="must be >= 0"):
        ls.observer_design(A, E, C, -1.0)
    with pytest.raises(ValueError, match="must have 3 rows"):
        ls.assumption1(E, [[1.0, 0.0, 0.0]])
