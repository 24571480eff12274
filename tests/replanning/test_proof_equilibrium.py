"""The equilibrium step of Theorem 5.2.1's proof (eqs 5.38–5.44), ftcbook.replanning.study."""

import numpy as np
import pytest

from ftcbook.replanning import study
from ftcbook.replanning.discrete_tsm import DiscreteTSM
from ftcbook.replanning.problem import case_study


@pytest.mark.parametrize("a, b", [(0.7, -1.3), (33.0, 0.23), (-2.0, 5.0)])
def test_fixed_points_of_538_are_542_and_those_of_544_are_not(a, b):
    h = 0.03
    ranks = study.equilibrium_ranks(a, b, h)
    assert ranks == {"5.42": 2, "5.38": 2, "5.38 with 5.42": 2, "5.44": 1, "5.44 with 5.42": 2}
    # independently, the two recursions as maps λ_{ζ+1} ↦ λ_ζ, written out by hand
    def map_538(lam):                   # λ1 = λ1' + Aλ2',  λ2 = λ2' + hλ1' − Bλ2'
        return np.array([lam[0] + a * lam[1], lam[1] + h * lam[0] - b * lam[1]])

    def map_544(lam):                   # λ1 = λ1',  λ2 = hλ1'
        return np.array([lam[0], h * lam[0]])

    line = np.array([1.0, h])
    assert np.allclose(map_544(line), line)                      # a fixed point of (5.44) ...
    assert abs(a * line[1]) > 1e-6                               # ... that violates (5.42)
    rng = np.random.default_rng(0)
    for lam in rng.standard_normal((10, 2)):                     # (5.38): only λ = 0 is fixed
        assert np.abs(map_538(lam) - lam).max() > 1e-9 * np.abs(lam).max()


def test_with_a_zero_both_keep_the_same_line():
    ranks = study.equilibrium_ranks(0.0, 0.4, 0.03)
    assert ranks["5.38"] == ranks["5.42"] == ranks["5.38 with 5.42"] == 1


def test_proof_coefficients_by_hand():
    tsm = DiscreteTSM()
    a, b, h = study.proof_coefficients(case_study())
    g = tsm.gamma
    s = -tsm.beta                         # e1 = −1, e2 = 0: s = 2·sig(−1)^γ = −2
    ds = tsm.alpha1 * tsm.a * abs(s) ** (tsm.a - 1) + tsm.alpha2 * tsm.b * abs(s) ** (tsm.b - 1)
    p = -ds * tsm.beta * g                # the first two terms of P cancel at e2 = 0
    assert np.isclose(a, 1 / h + p) and np.isclose(b, tsm.beta * g * h + ds) and h == tsm.h


def test_equilibrium_ranks_refuse_bad_input():
    with pytest.raises(ValueError, match="A"):
        study.equilibrium_ranks(float("nan"), 1.0, 0.03)
    with pytest.raises(ValueError, match="h"):
        study.equilibrium_ranks(1.0, 1.0, 0.0)
