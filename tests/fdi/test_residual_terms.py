"""Lemma 2's healthy residual (10) rebuilt term by term from closed-loop runs."""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.fdi.references import circle_reference
from ftcbook.fdi.residual_terms import lemma2_gap, lemma2_readings, lemma2_terms
from ftcbook.fdi.signals import box_noise
from ftcbook.fdi.simulation import simulate_fdi

T = 200


@pytest.fixture(scope="module")
def design():
    return paper_design(verify=False)


def _run(design, faults, seed=7, trials=6):
    xbar, ubar = circle_reference(ex.A, ex.B, 25.0, 200, T)
    rng = np.random.default_rng(seed)
    w = box_noise(rng, ex.W_BOUND, (trials, T, 1), "vertex")
    eta = box_noise(rng, ex.ETA_BOUND, (trials, T, 3, 1), "vertex")
    sim = simulate_fdi(design, xbar, ubar, faults=faults, rng=1, n_trials=trials, dwell=60,
                       w=w, eta=eta)
    return sim, xbar, w, eta


@pytest.fixture(scope="module")
def switched_run(design):
    return _run(design, [(0, 40, 70)])


def test_proof_window_reproduces_the_residual_under_switching(design, switched_run):
    sim, xbar, w, eta = switched_run
    assert set(np.unique(sim.selected)) >= {0, 1}          # the switch did feed back another
    assert lemma2_gap(design, sim, xbar, w, eta) < 1e-11


def test_printed_window_misses_exactly_the_dropped_sample(design, switched_run):
    sim, xbar, w, eta = switched_run
    # Independent: the dropped w_{k-tau} enters y_{k-1}, y_k through C E and C A E.
    lost = max(max(abs((c @ ex.E).item()), abs((c @ ex.A @ ex.E).item())) for c in ex.C)
    gap = lemma2_gap(design, sim, xbar, w, eta, window="printed")
    assert gap == pytest.approx(ex.W_BOUND * lost, rel=1e-9)    # vertex w: the bound is hit
    assert gap > 1e-3


def test_own_estimator_reading_holds_only_for_the_fed_back_sensor(design):
    sim, xbar, w, eta = _run(design, [], seed=3)
    assert np.all(sim.selected == 0)                       # no fault: estimator 1 throughout
    k = slice(2 * ex.TAU - 1, T)
    own0 = lemma2_terms(design, sim, 0, xbar, w, eta, estimator="own")
    own1 = lemma2_terms(design, sim, 1, xbar, w, eta, estimator="own")
    assert np.abs(own0[:, k] - sim.residual[:, k, 0]).max() < 1e-11
    assert np.abs(own1[:, k] - sim.residual[:, k, 1]).max() > 1e-3
    assert np.isnan(own0[:, :2 * ex.TAU - 1]).all()


def test_bad_input_is_refused(design, switched_run):
    sim, xbar, w, eta = switched_run
    with pytest.raises(ValueError, match="window"):
        lemma2_terms(design, sim, 0, xbar, w, eta, window="shifted")
    with pytest.raises(ValueError, match="estimator"):
        lemma2_terms(design, sim, 0, xbar, w, eta, estimator="best")
    with pytest.raises(ValueError, match="w must have shape"):
        lemma2_terms(design, sim, 0, xbar, w[:, :-1], eta)
    bad = eta.copy()
    bad[0, 0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="eta must be finite"):
        lemma2_gap(design, sim, xbar, w, bad)
    with pytest.raises(ValueError, match="sensor i"):
        lemma2_terms(design, sim, 3, xbar, w, eta)


def test_readings_on_a_recorded_run(design):
    xbar, ubar = circle_reference(ex.A, ex.B, 25.0, 200, 150)
    gaps = lemma2_readings(design, xbar, ubar, [(0, 40, 70)], n_trials=4, seed=5)
    lost = max(max(abs((c @ ex.E).item()), abs((c @ ex.A @ ex.E).item())) for c in ex.C)
    assert gaps["proof", "switched"] < 1e-11
    assert gaps["printed", "switched"] == pytest.approx(ex.W_BOUND * lost, rel=1e-9)
    assert gaps["proof", "own"] > 1e-2
    with pytest.raises(ValueError, match="n_trials"):
        lemma2_readings(design, xbar, ubar, [], n_trials=0)
