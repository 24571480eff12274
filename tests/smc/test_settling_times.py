"""Settling-time formulas against closed forms worked out here (not against the quadrature or the
simulation they are computed with).

The thesis's axis (``ThesisExample().tsm``): alpha1 = 0.2, alpha2 = 10, gamma1 = 23/11,
gamma2 = 7/5, beta1 = 11, beta2 = 0.7, xi1 = a = 11/15, xi2 = b = 13/7; r = beta2/beta1.

* Reaching: ``ds/dt = -(beta1 s^a + beta2 s^b)``, so ``T(s0) = int_0^s0 ds/(beta1 s^a +
  beta2 s^b) = s0^(1-a)/(beta1 (1-a)) 2F1(1, mu; 1+mu; -r s0^(b-a))`` with
  ``mu = (1-a)/(b-a)``, and from infinity ``r^-mu pi / (beta1 (b-a) sin(pi mu))``
  (``int_0^inf x^(k-1)/(1+x^n) dx = pi/(n sin(pi k/n))``).
* Polyakov: ``V = s^2/2`` gives ``dV/dt = -(beta1 2^p V^p + beta2 2^q V^q)``, p = 13/15,
  q = 10/7, and the bound ``1/(beta1 2^p (1-p)) + 1/(beta2 2^q (q-1))``.
* Sliding: on s = 0, ``T(e) = alpha2^c int_0^e x^-c (1 + alpha1 x^m)^-c dx`` with c = 1/gamma2,
  m = gamma1 - 1, i.e. ``alpha2^c e^(1-c)/(1-c) 2F1(c, beta; 1+beta; -alpha1 e^m)``,
  beta = (1-c)/m, and from infinity ``alpha2^c alpha1^-beta B(beta, c - beta)/m``.
"""

import numpy as np
import pytest
from scipy.special import beta as beta_fn
from scipy.special import hyp2f1

from ftcbook.smc.fault_matrix import ThesisExample
from ftcbook.smc.fixed_time_smc import polyakov_bound

TSM = ThesisExample().tsm
A, B = 11 / 15, 13 / 7           # reaching exponents
B1, B2 = 11.0, 0.7               # reaching gains
MU = (1 - A) / (B - A)           # = 14/59
C, M = 5 / 7, 12 / 11            # 1/gamma2, gamma1 - 1
BETA = (1 - C) / M               # = 11/42


def test_polyakov_bound_of_the_thesis_axis_by_hand():
    p, q = 13 / 15, 10 / 7
    assert (TSM.beta1, TSM.beta2) == (B1, B2)
    assert TSM.reaching_time_bound() == pytest.approx(
        1 / (B1 * 2**p * (1 - p)) + 1 / (B2 * 2**q * (q - 1)), rel=1e-14)
    assert TSM.reaching_time_bound() == pytest.approx(1.612, abs=1e-3)   # 0.374 + 1.238


def test_polyakov_bound_with_k_other_than_one():
    """alpha = 2, beta = 3, p = 1/4, q = 3/2, k = 2: 1/(2*2*(1/2)) + 1/(3*2*2) = 7/12."""
    assert polyakov_bound(2.0, 3.0, 0.25, 1.5, 2.0) == pytest.approx(7 / 12, rel=1e-15)
    assert polyakov_bound(1.0, 1.0, 0.5, 2.0, 1.0) == pytest.approx(3.0, rel=1e-15)


@pytest.mark.parametrize("s0", [0.5, 1.0, 3.0, -40.0])
def test_reaching_time_against_the_hypergeometric_closed_form(s0):
    s = abs(s0)
    want = s ** (1 - A) / (B1 * (1 - A)) * hyp2f1(1.0, MU, 1 + MU, -B2 / B1 * s ** (B - A))
    assert TSM.reaching_time(s0) == pytest.approx(want, rel=1e-8)


def test_reaching_time_from_far_away_tends_to_the_closed_form_limit():
    limit = (B2 / B1) ** -MU * np.pi / (B1 * (B - A) * np.sin(np.pi * MU))
    # the tail beyond s0 is below s0^(1-b)/(beta2 (b-1)) = 1.7e-11 at s0 = 1e12
    assert TSM.reaching_time(1e12) == pytest.approx(limit, rel=1e-9)
    assert TSM.reaching_time(0.0) == 0.0
    assert limit < TSM.reaching_time_bound()


@pytest.mark.parametrize("e1_0", [0.3, 1.0, 2.5, -7.0])
def test_sliding_time_against_the_hypergeometric_closed_form(e1_0):
    e = abs(e1_0)
    want = 10**C * e ** (1 - C) / (1 - C) * hyp2f1(C, BETA, 1 + BETA, -0.2 * e**M)
    assert TSM.sliding_time(e1_0) == pytest.approx(want, rel=1e-8)


def test_fixed_time_bound_of_the_sliding_phase_by_the_beta_function():
    want = 10**C * 0.2 ** (-BETA) * beta_fn(BETA, C - BETA) / M
    assert TSM.sliding_time() == pytest.approx(want, rel=1e-7)
    assert TSM.sliding_time(np.inf) == TSM.sliding_time()
