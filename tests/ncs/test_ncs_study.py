"""Tests of chapter 3's example, studies, isolation bound and detection summary (on values)."""

import numpy as np
import pytest

from ftcbook.ncs import detection, isolation, lemma2_gaps, study
from ftcbook.ncs import eigenstructure as es
from ftcbook.ncs import example as ex
from ftcbook.ncs import model_matching as mm
from ftcbook.ncs import observer as no


@pytest.fixture(scope="module")
def setup():
    plant = ex.example_plant()
    F = es.decoupled_observer(plant.Phi, plant.C, plant.Gamma_d, 1, [0.3], Q=ex.Q_PAPER).F
    return plant, F, ex.stabilising_feedback(plant)


def test_printed_phi_comes_from_a_of_ones():
    assert np.array_equal(ex.continuous_matrix(ex.PHI_PRINTED), np.ones((2, 2)))
    assert np.allclose(ex.example_plant().Phi, ex.PHI_PRINTED, atol=5e-5)
    with pytest.raises(ValueError, match="square"):
        ex.continuous_matrix(np.ones((2, 3)))


def test_hold_integrals_zoh_and_entrywise_slip():
    hold = ex.hold_integrals(np.ones((2, 2)))
    e2 = np.e ** 2
    # int_0^1 e^{As} ds = I + (e^2 - 3)/4 A for A = ones (A^2 = 2A)
    assert np.allclose(hold["zoh"], np.eye(2) + (e2 - 3) / 4 * np.ones((2, 2)), atol=1e-12)
    assert np.allclose(np.linalg.eigvals(hold["zoh"]), [(e2 - 1) / 2, 1.0])
    assert np.allclose(hold["entrywise"], np.e - 1, atol=1e-8)


def test_stabilising_feedback_places_poles(setup):
    plant, _, Kc = setup
    assert np.allclose(np.sort(np.linalg.eigvals(plant.Phi - plant.Gamma @ Kc).real), [0.5, 0.6])


def test_lemma2_counterexamples_show_both_gaps():
    gaps = lemma2_gaps.lemma2_counterexamples(seed=7)
    a, b = gaps["summed"], gaps["case2"]
    assert a[lemma2_gaps.SUM_KEY] < 1e-8 and a["H L"] < 1e-8
    assert a[lemma2_gaps.TERM_KEY] > 1e-3 and a["max |Markov(G_rd)|"] > 1e-3
    assert max(b["H Gamma_d"], b[lemma2_gaps.TERM_KEY], b["L Gamma_d"]) < 1e-8
    assert b["max |Markov(G_rd)|"] > 1e-3


def test_left_eigenvector_and_plain_placement(setup):
    plant, F, _ = setup
    L = no.observer_matrix(plant.Phi, plant.C, F, 1)
    assert np.allclose(study.left_eigenvector(L, 0.0), [1.0, -1.0], atol=1e-10)
    with pytest.raises(ValueError, match="first entry"):
        study.left_eigenvector(np.diag([0.0, 2.0]), 2.0)
    Fp = study.plain_pole_placement(plant.Phi, plant.C, 1, [0.0, 0.3])
    Lp = no.observer_matrix(plant.Phi, plant.C, Fp, 1)
    assert np.allclose(np.sort(np.linalg.eigvals(Lp).real), [0.0, 0.3], atol=1e-8)
    assert np.linalg.norm(ex.Q_PAPER @ plant.C @ Lp) > 1e-3


def test_transfer_rows_and_markov(setup):
    plant, F, _ = setup
    rows = study.transfer_rows(plant, {"paper": ex.F_PAPER, "ours": F}, ex.Q_PAPER, 1,
                               n_direct=201)
    assert [r["design"] for r in rows] == ["paper", "ours"]
    for r in rows:
        assert max(r["max σ(G_rd), state space"], r["max |(11)|, direct"],
                   r["max σ(G_rd), r_w"]) < 1e-12
        assert np.isclose(r["max σ(G_rf)"], 2.5, atol=1e-4)
    mk = study.grf_markov(plant, F, ex.Q_PAPER, 1)
    assert np.allclose(mk, [[-1, 0], [0, 1], [1, 1], [0, 0]], atol=1e-9)


def test_growth_and_joint_spectral_bound():
    assert np.isclose(study.growth_per_step(np.c_[2.0 ** np.arange(10), np.zeros(10)]), 2.0)
    with pytest.raises(ValueError, match="more than 5"):
        study.growth_per_step(np.ones((5, 2)))
    v = np.array([[1.0], [1.0]])
    Ls = [v @ np.array([[0.2, 0.1]]), v @ np.array([[0.5, -0.1]])]   # w.v = 0.3 and 0.4
    assert np.isclose(study.joint_spectral_bound(Ls, 3), 0.4)


def test_unstable_mode_doubles_and_residual_stays_zero(setup):
    plant, F, Kc = setup
    d = np.random.default_rng(0).uniform(-1, 1, (25, 1))
    runs = study.unstable_mode(plant, {"paper": ex.F_PAPER, "ours": F}, ex.Q_PAPER, 1, Kc, d)
    assert abs(study.growth_per_step(runs["paper"].e) - 2.0) < 0.05
    assert np.linalg.norm(runs["ours"].e, axis=1).max() < 100
    assert np.abs(runs["ours"].r).max() < 1e-9


def test_switched_delay_keeps_decoupling(setup):
    plant, _, Kc = setup
    tv = study.switched_delay(plant, ex.Q_PAPER, Kc, np.random.default_rng(3))
    assert set(tv["gains"]) == {0, 1, 2} and tv["sim"].tau.max() <= 2
    assert tv["mismatch"] < 1e-10 and tv["max |r| fault-free"] < 1e-9
    assert np.isclose(tv["rho6"], 0.3, atol=1e-6)
    assert np.array_equal(tv["f"][:, 1], np.r_[np.zeros(20), np.ones(20)])


def test_fault_responses_values(setup):
    plant, F, Kc = setup
    d = np.random.default_rng(1).uniform(-1, 1, (11, 1))
    resp = study.fault_responses(plant, F, ex.Q_PAPER, 1, Kc, d)
    assert np.abs(resp.r_fault_free).max() < 1e-9
    assert np.allclose(resp.r_faults, resp.parts.sum(axis=0), atol=1e-8)
    # sensor fault: -10 at onset (k = 4), +10 two samples later cancels (QD + ... = -1, 0, +1)
    assert np.allclose(resp.parts[0], [0, 0, 0, 0, -10, -10, 0, 0, 0, 0, 0], atol=1e-8)
    assert np.isclose(resp.parts[1][-1], 20.0) and np.allclose(resp.parts[1][:8], 0, atol=1e-8)


def test_isolation_bound(setup):
    plant, F, _ = setup
    G = no.g_rf(plant, F, ex.Q_PAPER, 1)
    rows = isolation.fir_matching_rows(G, orders=(0, 1), n_freq=500)
    assert [r["FIR order N"] for r in rows] == [0, 1]
    assert all(abs(r["γ from the SDP"] - 1) < 1e-5 and r["max |P_j|"] < 1e-5 for r in rows)
    zero = mm.fir_filter(np.zeros((1, 2, 1)), plant.T)
    assert np.isclose(isolation.matching_error_gain(G, zero), 1.0)
    taps = np.random.default_rng(2).normal(size=(3, 2, 1))
    assert isolation.matching_error_gain(G, mm.fir_filter(taps, plant.T)) >= 1 - 1e-9


def test_quiet_threshold_and_rows():
    case = {"sigma": 0.1, "fault": "sensor", "observer": "decoupled",
            "false_alarm_probability": [0.5, 0.1, 0.0, 0.0], "detection_probability":
                [1.0, 0.9, 0.8, 0.5], "mean_delay": [1.0, 1.5, 2.0, 3.0]}
    det = {"thresholds": [0.1, 0.2, 0.4, 0.8], "cases": [case]}
    assert detection.quiet_threshold(case, det["thresholds"]) == (0.4, 0.8, 2.0)
    rows = detection.quiet_rows(det)
    assert rows == [{"σ": 0.1, "fault": "sensor", "observer": "decoupled",
                     "smallest J with no false alarm": 0.4, "detection prob.": 0.8,
                     "mean delay": 2.0}]
    with pytest.raises(ValueError, match="free of false alarms"):
        detection.quiet_threshold({**case, "false_alarm_probability": [0.1] * 4},
                                  det["thresholds"])


def test_batch_check_error_reads_either_key():
    assert detection.batch_check_error({"batch_check_error_decade": 1e-12}) == 1e-12
    assert detection.batch_check_error({"batch_check_max_error": 3.2e-13}) == 3.2e-13
    both = {"batch_check_error_decade": 1e-12, "batch_check_max_error": 3.2e-13}
    assert detection.batch_check_error(both) == 1e-12   # the current pipeline's key first
    with pytest.raises(ValueError, match="no batch cross-check"):
        detection.batch_check_error({"thresholds": [0.1]})


def test_figures_keep_the_paper_numbers(setup):
    import matplotlib.pyplot as plt

    from ftcbook.ncs import figures

    plant, F, Kc = setup
    resp = study.fault_responses(plant, F, ex.Q_PAPER, 1, Kc, np.zeros((11, 1)))
    fig = figures.paper_figures_2_3(resp)
    assert [ax.get_title() for ax in fig.axes] == ["Fig. 2 of the paper, reproduced",
                                                   "Fig. 3 of the paper, reproduced (amplitude 10)"]
    case = {"sigma": 0.1, "fault": "actuator", "observer": "decoupled",
            "false_alarm_rate": [0.1, 0.0], "detection_probability": [1.0, 0.9],
            "mean_delay": [1.0, 2.0]}
    assert len(figures.detection_figure({"thresholds": [0.1, 0.2], "cases": [case]}).axes) == 3
    plt.close("all")


def test_isolation_rows_default_to_orders_0_1_2_4(setup):
    """Without ``orders`` the table has the FIR orders the chapter discusses, 0, 1, 2 and 4,
    each at the bound gamma = 1 of the exact case."""
    plant, F, _ = setup
    rows = isolation.fir_matching_rows(no.g_rf(plant, F, ex.Q_PAPER, 1), n_freq=100)
    assert [r["FIR order N"] for r in rows] == [0, 1, 2, 4]
    assert all(abs(r["γ from the SDP"] - 1) < 1e-5 for r in rows)


def test_figure_panels_draw_the_runs_and_the_detection_curves(setup):
    """The estimation-error figure: two panels (error norm, residual), markers of size 3, on
    the runs' values; the detection figure: 13 x 3.6 in, three panels, each curve the case's
    column against the thresholds."""
    import matplotlib.pyplot as plt

    from ftcbook.ncs import figures

    plant, F, Kc = setup
    K = 6
    rng = np.random.default_rng(1)
    sim = no.simulate(plant, F, ex.Q_PAPER, 1, np.zeros((K, 1)), rng.normal(size=(K, 1)),
                      np.zeros((K, 2)), xhat0=[1.0, -1.0], feedback=Kc)
    fig = figures.estimation_error_figure({"run": sim})
    assert len(fig.axes) == 2
    err, res = fig.axes[0].lines[0], fig.axes[1].lines[0]
    assert err.get_markersize() == res.get_markersize() == 3
    np.testing.assert_allclose(err.get_ydata(), np.linalg.norm(sim.e, axis=1) + 1e-16)
    np.testing.assert_allclose(res.get_xydata(), np.column_stack([np.arange(K), sim.r[:, 0]]))
    J = [0.1, 0.2, 0.4]
    case = {"sigma": 0.1, "fault": "actuator", "observer": "decoupled",
            "false_alarm_rate": [0.1, 1e-9, 0.0], "detection_probability": [1.0, 0.9, 0.5],
            "mean_delay": [1.0, 2.0, None]}
    det = figures.detection_figure({"thresholds": J, "cases": [case]})
    assert np.allclose(det.get_size_inches(), [13, 3.6])
    fa, dp, delay = (ax.lines[0] for ax in det.axes)
    np.testing.assert_allclose(fa.get_xydata(), np.column_stack([J, [0.1, 1e-6, 1e-6]]))
    np.testing.assert_allclose(dp.get_ydata(), [1.0, 0.9, 0.5])
    np.testing.assert_allclose(delay.get_ydata(), [1.0, 2.0, np.nan])
    plt.close("all")
