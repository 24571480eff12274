"""Set-membership FDI of the governor paper (Sec. 2): sets, residuals, decisions, closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.fdi import example as ex
from ftcbook.fdi.design import FDIDesign, design_fdi, paper_design
from ftcbook.fdi.gains import match_printed_gains, paper_observer_gains
from ftcbook.fdi.lifted import ThetaNotInvertible, UnobservablePair, UnstableDelayedLoop, theta
from ftcbook.fdi.membership import Membership
from ftcbook.fdi.recovery import fault_error_bound, recovery_steps
from ftcbook.fdi.references import (
    circle_reference,
    reference_from_inputs,
    require_nominal_reference,
    setpoint_reference,
)
from ftcbook.fdi.residuals import (
    fault_flags,
    faulty_residual_set,
    reference_output,
    residual,
    select_estimator,
)
from ftcbook.fdi.scoring import score_simulation
from ftcbook.fdi.separation import (
    obstacle_halfspaces,
    obstacle_in_state_plane,
    separation_holds,
    separation_margins,
    state_plane_point,
)
from ftcbook.fdi.signals import box_noise, fault_mask
from ftcbook.fdi.simulation import simulate_fdi
from ftcbook.sets.zonotope import Zonotope

TAU = ex.TAU


@pytest.fixture(scope="module")
def design() -> FDIDesign:
    return paper_design()


@pytest.fixture(scope="module")
def circle() -> tuple[np.ndarray, np.ndarray]:
    return circle_reference(ex.A, ex.B, 25.0, 80, 90)


def test_printed_gains_match_sensors_by_poles() -> None:
    m = match_printed_gains()
    assert [g.sensor for g in m] == [0, 1, 2]
    assert [g.printed_index for g in m] == [2, 0, 1]  # 0.100 -> C^1, 0.148 -> C^2, 0.078 -> C^3
    np.testing.assert_allclose(m[0].reproducing_poles, [0.9, 0.95])
    np.testing.assert_allclose(m[1].reproducing_poles, [0.94, 0.945])
    np.testing.assert_allclose(m[2].reproducing_poles, [0.9, 0.95])
    np.testing.assert_allclose(m[1].poles.real, [0.94, 0.945], atol=1e-12)
    for g in m:
        np.testing.assert_array_equal(np.round(g.redesigned_gain, 3), np.round(g.gain, 3))
        assert g.range_violation < 2e-3
    with pytest.raises(ValueError, match="one gain per sensor"):
        match_printed_gains(gains=ex.PRINTED_OBSERVER_GAINS[:2])
    with pytest.raises(ValueError, match="'printed' or 'redesigned'"):
        paper_observer_gains("other")


def test_sets_are_invariant_and_nested(design: FDIDesign) -> None:
    for e, margin in zip(design.estimation, design.estimation_margins, strict=True):
        assert margin > -1e-12
        assert e.eps <= 1e-3
        H = np.vstack([np.eye(2), -np.eye(2)])
        assert np.all(e.Omega.support(H) <= design.estimation_box.support(H) + 1e-12)
    assert design.spectral_radius < 1
    H, h = design.tracking_star.halfspaces()
    for P in design.tracking_projections:
        assert np.all(P.support(H) <= h + 1e-9)
    assert design.tracking_star_method.startswith("exact")
    # a coarse design, cheap enough to verify the lifted set S^tau_z by facet enumeration
    coarse = paper_design(eps=5e-2, verify_tracking=True)
    assert coarse.tracking_margin > -1e-10
    assert coarse.tracking.eps <= 5e-2


def test_variants_of_the_healthy_set(design: FDIDesign) -> None:
    tight = paper_design(coupling="lifted")
    own = paper_design(feedback_error_set="own")
    D = np.random.default_rng(0).normal(size=(200, 2))
    for i in range(3):
        assert np.all(tight.healthy[i].support(D) <= design.healthy[i].support(D) + 1e-12)
        assert np.all(own.healthy[i].support(D) <= design.healthy[i].support(D) + 1e-12)


def test_membership_agrees_with_halfspaces(design: FDIDesign) -> None:
    rng = np.random.default_rng(1)
    for test in design.healthy_test + design.obstacle_test:
        lo, hi = test.zonotope.interval_hull()
        P = rng.uniform(1.2 * lo, 1.2 * hi, size=(4000, 2))
        np.testing.assert_array_equal(test.contains(P), test.margin(P) <= 1e-9)
    square = Membership.of(Zonotope.from_box([1.0, 2.0]))
    assert square.contains(np.array([[0.99, -1.99], [1.01, 0.0], [0.0, 2.01]])).tolist() == [
        True, False, False]


def _lemma2(design: FDIDesign, sim, xbar, ubar, w, eta, eta_fault, b, k, i) -> np.ndarray:
    """Residual of Lemma 2, eqs. (10)-(11), from the simulated signals."""
    tau, n = design.tau, design.n
    if sim.faulty[b, k - tau + 1:k + 1, i].all():
        ybar = reference_output(design, i, xbar[k - tau], ubar[k - tau:k])
        return eta_fault[b, k - tau + 1:k + 1, i].ravel() - ybar
    z = sim.x[b] - xbar
    e = []
    for j in range(k - tau, k):  # control instants; feedback uses time j - tau + 1
        s = sim.selected[b, j]
        t = j - tau + 1
        e.append((sim.x[b, t] - sim.xhat[b, t, s]) - z[t])
    e = np.concatenate(e).reshape(tau * n)
    return (design.theta[i] @ z[k - tau] + design.phi_BK[i] @ e
            + design.phi_E[i] @ w[b, k - tau:k].ravel() + eta[b, k - tau + 1:k + 1, i].ravel())


def test_residual_matches_lemma_2(design: FDIDesign, circle) -> None:
    xbar, ubar = circle
    T, B = ubar.shape[0], 3
    rng = np.random.default_rng(2)
    w = box_noise(rng, 0.1, (B, T, 1), "vertex")
    eta = box_noise(rng, 0.1, (B, T, 3, 1), "uniform")
    eta_fault = box_noise(rng, 0.1, (B, T, 3, 1), "vertex")
    sim = simulate_fdi(design, xbar, ubar, [(0, 30, None), (2, 50, 70)], rng=3, n_trials=B,
                       w=w, eta=eta, eta_fault=eta_fault)
    checked = 0
    for b in range(B):
        for k in range(2 * TAU - 1, T):
            for i in range(3):
                if sim.window[b, k, i] == 1:
                    continue  # mixed window: Lemma 2 says nothing
                expect = _lemma2(design, sim, xbar, ubar, w, eta, eta_fault, b, k, i)
                np.testing.assert_allclose(sim.residual[b, k, i], expect, atol=1e-9)
                checked += 1
    assert checked > 600
    # and the residual function itself, on one window
    y = sim.y[0, 10 - TAU + 1:11, 1]
    np.testing.assert_allclose(residual(design, 1, y, xbar[10 - TAU], ubar[10 - TAU:10]),
                               sim.residual[0, 10, 1])


@pytest.mark.parametrize("noise", ["vertex", "uniform"])
def test_healthy_residuals_stay_in_healthy_set(design: FDIDesign, circle, noise: str) -> None:
    xbar, ubar = circle
    sim = simulate_fdi(design, xbar, ubar, [], rng=4, n_trials=1500, noise=noise)
    assert not sim.flagged.any()
    r = sim.residual[:, TAU:]
    for i in range(3):
        assert design.healthy_test[i].contains(r[:, :, i]).all()
    assert (sim.selected == 0).all()


def test_faulty_residuals_and_detection_delay(design: FDIDesign, circle) -> None:
    xbar, ubar = circle
    assert separation_holds(design, xbar, ubar)
    for faults in ([(0, 12, 40), (2, 25, 25 + TAU)], [(0, 12, None), (1, 30, None)]):
        sim = simulate_fdi(design, xbar, ubar, faults, rng=5, n_trials=1000, noise="mixed",
                           dwell=400)
        full = sim.window == 2
        assert sim.in_faulty_set[full].all()
        assert sim.flagged[full].all()  # no missed detection once the window is all faulty
        assert not sim.flagged[sim.window == 0].any()  # no false alarm
        for s, onset, _ in faults:
            assert sim.flagged[:, onset:onset + TAU, s].any(axis=1).all()  # delay <= tau - 1
        assert (sim.selected[:, 12 + TAU - 1:] != 0).all()  # left sensor 1 in time
        assert not sim.no_healthy.any()
        score = score_simulation(design, sim, xbar, separation_margins(design, xbar, ubar) > 0)
        assert score["faults"] == 1000 * len(faults) and score["undetected_faults"] == 0
        assert score["false_alarms"] == score["missed_detections"] == 0
        assert score["max_delay"] <= TAU - 1
        assert score["feedback_outside_S"] == score["tracking_outside_Sstar"] == 0
        assert score["healthy_tests"] == int((sim.window == 0).sum())
    assert (sim.selected[:, 30 + TAU - 1:] == 2).all()  # sensor 3 once 1 and 2 were lost
    # R^{i,F}_k of (15) as a zonotope agrees with the vectorised test
    k = 30
    RF = faulty_residual_set(design, 0, xbar[k - TAU], ubar[k - TAU:k])
    assert RF.contains(sim.residual[:50, k, 0]).all()


def test_reusing_a_recovering_estimator_breaks_the_guarantee(design: FDIDesign) -> None:
    xbar, ubar = circle_reference(ex.A, ex.B, 25.0, 80, 330)
    onset, end = 20, 40
    d = recovery_steps(design, 0, fault_error_bound(design, 0, xbar[onset:end]))
    assert 100 < d < 400
    dwell = d + TAU - 1
    faults = [(0, onset, end)]
    safe = simulate_fdi(design, xbar, ubar, faults, rng=6, n_trials=300, dwell=dwell)
    assert not safe.flagged[safe.window == 0].any()
    assert (safe.selected[:, end + dwell + 1:] == 0).all()  # estimator 1 trusted again
    naive = simulate_fdi(design, xbar, ubar, faults, rng=6, n_trials=300, dwell=0)
    assert naive.flagged[naive.window == 0].any()  # paper's switch alone: false alarms


def test_hand_built_decisions(design: FDIDesign, circle) -> None:
    xbar, ubar = circle
    k = 20
    ybar = reference_output(design, 0, xbar[k - TAU], ubar[k - TAU:k])
    r = np.zeros((3, 2))
    r[1] = design.healthy[1].center + 0.99 * design.healthy[1].generators[:, :1].ravel()
    r[2] = -reference_output(design, 2, xbar[k - TAU], ubar[k - TAU:k])  # lost sensor, eta = 0
    assert fault_flags(design, r).tolist() == [False, False, True]
    assert fault_flags(design, np.array([-ybar, [0, 0], [50, 50]])).tolist() == [True, False,
                                                                                   True]
    assert select_estimator([False, False, False]) == 0
    assert select_estimator([True, False, False]) == 1
    assert select_estimator([True, True, False]) == 2
    assert select_estimator([True, True, True]) == -1
    assert select_estimator([[True, True, True], [True, False, True]], [2, 0]).tolist() == [2, 1]
    with pytest.raises(ValueError, match="residuals must end with shape"):
        fault_flags(design, np.zeros((3, 3)))


def test_references_and_separation(design: FDIDesign, circle) -> None:
    xbar, ubar = circle
    require_nominal_reference(ex.A, ex.B, xbar, ubar)
    np.testing.assert_allclose(reference_from_inputs(ex.A, ex.B, xbar[0], ubar), xbar,
                               atol=1e-9)
    m = separation_margins(design, xbar, ubar)
    assert np.isnan(m[:TAU]).all() and (m[TAU:] > 1.0).all()
    X, U = setpoint_reference(ex.A, ex.B, [3.0, 3.0], 10)
    np.testing.assert_allclose(X[1:], X[:-1] @ ex.A.T + U @ ex.B.T)
    assert not separation_holds(design, X, U)
    assert (separation_margins(design, X, U)[TAU:, 1] < 0).all()  # C^2 x = 0: sensor 2 blind
    bad = xbar.copy()
    bad[5] += 0.1
    with pytest.raises(ValueError, match="nominal dynamics"):
        require_nominal_reference(ex.A, ex.B, bad, ubar)
    # (17) in output space <=> the state-plane point outside the mapped obstacle (Fig. 3)
    k = 40
    p = state_plane_point(design, 0, xbar[k - TAU], ubar[k - TAU:k])
    obstacle = obstacle_in_state_plane(design, 0)
    assert not obstacle.contains(p)
    np.testing.assert_allclose(theta(ex.C[0], ex.A, TAU) @ p,
                               reference_output(design, 0, xbar[k - TAU], ubar[k - TAU:k]))


def test_bad_inputs_raise(design: FDIDesign, circle) -> None:
    xbar, ubar = circle
    L = paper_observer_gains()
    args = dict(W=0.1, V=[0.1] * 3, V_fault=[0.1] * 3, verify=False)
    with pytest.raises(UnobservablePair):
        design_fdi(ex.A, ex.B, ex.E, (np.array([[0.0, 1.0]]),) + ex.C[1:], L, ex.K, 2, **args)
    with pytest.raises(UnstableDelayedLoop):
        design_fdi(ex.A, ex.B, ex.E, ex.C, L, -ex.K, 2, **args)
    with pytest.raises(ValueError, match="observer 0 is unstable"):
        design_fdi(ex.A, ex.B, ex.E, ex.C, (-L[0],) + L[1:], ex.K, 2, **args)
    with pytest.raises(ValueError, match=r"L\[1\] must have shape"):
        design_fdi(ex.A, ex.B, ex.E, ex.C, (L[0], np.ones((3, 1)), L[2]), ex.K, 2, **args)
    short = design_fdi(ex.A, ex.B, ex.E, ex.C, L, ex.K, 1, **args)
    with pytest.raises(ThetaNotInvertible, match="tau = 1"):
        obstacle_in_state_plane(short, 0)
    with pytest.raises(ValueError, match="must end with shape"):
        residual(design, 0, np.zeros((3, 1)), xbar[0], ubar[:2])
    with pytest.raises(ValueError, match="tau inputs"):
        reference_output(design, 0, xbar[0], ubar[:3])
    with pytest.raises(ValueError, match="fault onset"):
        fault_mask([(0, 5, 3)], 1, 10, 3)
    with pytest.raises(ValueError, match="out of range"):
        fault_mask([(3, 5, None)], 1, 10, 3)
    with pytest.raises(ValueError, match="noise mode"):
        box_noise(np.random.default_rng(0), 0.1, (2, 3), "gaussian")
    with pytest.raises(ValueError, match="w must have shape"):
        simulate_fdi(design, xbar, ubar, w=np.zeros((1, 3, 1)))
    with pytest.raises(ValueError, match="nominal dynamics"):
        simulate_fdi(design, xbar + 1.0 * (np.arange(xbar.shape[0]) % 2)[:, None], ubar)


def test_obstacle_halfspaces(design: FDIDesign) -> None:
    H, h = obstacle_halfspaces(design, 0)
    np.testing.assert_allclose(H, design.obstacle_test[0].H)
    Hs, hs = obstacle_halfspaces(design, 0, n_directions=32)
    assert Hs.shape == (32, 2)
    P = design.obstacles[0].vertices_2d()
    assert np.all(P @ Hs.T <= hs + 1e-9)  # circumscribed: contains the exact obstacle
    with pytest.raises(ValueError, match=">= 3"):
        obstacle_halfspaces(design, 0, n_directions=2)


def test_score_counts_per_sensor_on_edited_decisions(design: FDIDesign, circle) -> None:
    """Decisions edited by hand (some faulty windows of sensor 1 unflagged in trial 2, some
    healthy windows of sensor 3 flagged): the per-sensor counts are the counts over trials and
    samples of each sensor, the totals their sums."""
    import dataclasses

    xbar, ubar = circle
    sim = simulate_fdi(design, xbar, ubar, [(0, 12, 40)], rng=5, n_trials=2, dwell=400)
    flagged = sim.flagged.copy()
    missed = np.flatnonzero(sim.window[1, :, 0] == 2)[:4]
    flagged[1, missed, 0] = False
    alarms = np.flatnonzero(sim.window[0, :, 2] == 0)[:3]
    flagged[0, alarms, 2] = True
    score = score_simulation(design, dataclasses.replace(sim, flagged=flagged), xbar)
    assert len(missed) == 4 and len(alarms) == 3
    assert score["missed_detections_per_sensor"] == [4, 0, 0]
    assert score["false_alarms_per_sensor"] == [0, 0, 3]
    assert score["missed_detections"] == 4 and score["false_alarms"] == 3
