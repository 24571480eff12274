"""Corollary 5's fed-back error set: excess of the S~^j, growth of R^{i,H}, worst residuals."""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.fdi.membership import Membership
from ftcbook.fdi.references import setpoint_reference
from ftcbook.fdi.signals import box_noise
from ftcbook.fdi.simulation import simulate_fdi
from ftcbook.fdi.switched_error import (
    containment_margin,
    corollary5_summary,
    error_set_excess,
    fixed_feedback_response,
    support_growth,
    worst_residual_support,
)
from ftcbook.sets.zonotope import Zonotope

H = 120


@pytest.fixture(scope="module")
def design():
    return paper_design(verify=False)


def _at_rest(design, w, eta):
    """simulate_fdi from rest around the origin: no fault, so estimator 1 is fed back."""
    xbar, ubar = setpoint_reference(ex.A, ex.B, [0.0, 0.0], H)
    sim = simulate_fdi(design, xbar, ubar, n_trials=w.shape[0], initial="zero", w=w, eta=eta,
                       eta_fault=np.zeros_like(eta))
    assert np.all(sim.selected == 0)
    return sim.residual[:, H - 1]


@pytest.mark.parametrize("i", [0, 2])
def test_response_matches_the_closed_loop(design, i):
    rng = np.random.default_rng(2)
    w = box_noise(rng, 0.1, (4, H, 1), "uniform")
    eta = box_noise(rng, 0.1, (4, H, 3, 1), "uniform")
    M_w, M_j, M_i = fixed_feedback_response(design, i, 0, horizon=H)
    predicted = (w.reshape(4, -1) @ M_w.T + eta[:, :, 0].reshape(4, -1) @ M_j.T
                 + eta[:, H - ex.TAU:, i].reshape(4, -1) @ M_i.T)
    assert np.abs(predicted - _at_rest(design, w, eta)[:, i]).max() < 1e-12


def test_worst_support_is_attained_by_the_sign_input(design):
    a = np.array([0.6, -0.8])
    M_w, M_j, M_i = fixed_feedback_response(design, 2, 0, horizon=H)
    w = (0.1 * np.sign(a @ M_w)).reshape(1, H, 1)
    eta = np.zeros((1, H, 3, 1))
    eta[0, :, 0, 0] = 0.1 * np.sign(a @ M_j)
    eta[0, H - ex.TAU:, 2, 0] = 0.1 * np.sign(a @ M_i)
    reached = float(a @ _at_rest(design, w, eta)[0, 2])
    worst = worst_residual_support(design, 2, 0, a[None], horizon=H)[0]
    assert reached == pytest.approx(worst, rel=1e-12)
    assert worst == pytest.approx(0.1 * (np.abs(a @ M_w).sum() + np.abs(a @ M_j).sum()
                                         + np.abs(a @ M_i).sum()), rel=1e-12)


def test_excess_agrees_with_the_vertices(design):
    E = error_set_excess(design)
    assert np.all(np.diag(E) <= 1e-15)                   # a set against itself: rounding
    for i, j in [(2, 1), (0, 1), (1, 0)]:
        V = design.estimation[j].Omega.vertices_2d()
        margin = Membership.of(design.estimation[i].Omega).margin(V).max()
        assert E[i, j] == pytest.approx(max(0.0, margin), abs=1e-12)
    assert E[2, 1] > 0.5                      # S~^2 reaches far outside S~^3


def test_support_growth_of_boxes():
    big, small = Zonotope.from_box([2.0, 3.0]), Zonotope.from_box([1.0, 1.0])
    assert support_growth(big, small) == pytest.approx(2.0)
    assert support_growth(small, small) == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError, match="one dimension"):
        support_growth(big, Zonotope.from_box([1.0]))


def test_bad_input_is_refused(design):
    with pytest.raises(ValueError, match="estimator j"):
        fixed_feedback_response(design, 0, 5)
    with pytest.raises(ValueError, match="horizon"):
        fixed_feedback_response(design, 0, 0, horizon=1)
    with pytest.raises(ValueError, match="directions"):
        worst_residual_support(design, 0, 0, [[np.nan, 1.0]], horizon=H)
    with pytest.raises(ValueError, match="non-zero"):
        worst_residual_support(design, 0, 0, [[0.0, 0.0]], horizon=H)


def test_containment_margin_against_a_shrunk_set(design):
    R = design.healthy[1]
    m = containment_margin(design, 1, 0, R, horizon=H)
    assert m > 0                                    # the corrected set holds the residuals
    D = Membership.of(R).H
    worst = worst_residual_support(design, 1, 0, D, horizon=H)
    assert m == pytest.approx(np.min(R.support(D) - worst), rel=1e-12)
    shrunk = Zonotope(R.center, 0.3 * R.generators)        # the realisable residuals do not fit
    assert containment_margin(design, 1, 0, shrunk, horizon=H) < 0
    with pytest.raises(ValueError, match="residual space"):
        containment_margin(design, 1, 0, Zonotope.from_box([1.0]), horizon=H)


def test_corollary5_summary_agrees_with_its_parts(design):
    printed = paper_design(feedback_error_set="own", verify=False)
    c5 = corollary5_summary(design, printed, horizon=H)
    assert np.array_equal(c5["excess"], error_set_excess(design))
    assert c5["growth"][2] == pytest.approx(support_growth(design.healthy[2], printed.healthy[2]))
    assert np.all(c5["growth"] >= -1e-12)              # the union box only adds
    assert c5["margin_printed"] == pytest.approx(
        min(containment_margin(design, i, j, printed.healthy[i], horizon=H)
            for i in range(3) for j in range(3) if j != i))
    assert c5["margin_corrected"] > 0
    with pytest.raises(ValueError, match="union_box"):
        corollary5_summary(printed, design, horizon=H)
