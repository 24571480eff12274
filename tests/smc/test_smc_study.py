"""The runs and measures of the fault-matrix chapter (ftcbook.smc.study), on values."""

import dataclasses

import numpy as np
import pytest

from ftcbook.smc import study
from ftcbook.smc.fault_matrix import ExampleRun, ThesisExample, Variant, simulate_example

EX = ThesisExample()


def synthetic_run():
    """A run on t = 0, 0.01, ..., 80 with histories whose measures are known by hand."""
    t = np.linspace(0, 80, 8001)
    reference = np.where(t < 40, 1.0, 2.0)
    e = np.where(t < 40, np.exp(-0.2 * t), np.exp(-0.2 * (t - 40)))   # |x1 - r| after a step
    x = np.column_stack([reference - e, np.zeros_like(t)])
    s = np.where(t < 40, np.exp(-5 * t), np.exp(-5 * (t - 40)))
    theta = np.where(t < 40, 1.0, 1.2)
    theta_hat = np.where(t < 40, 1.0 + 0.3 * np.exp(-0.01 * t), 1.2 + 0.1 * np.exp(-(t - 40) / 40))
    u = np.where(t < 30, 0.0, np.sin(2 * np.pi * t))
    d, d_hat = np.sin(0.1 * t), np.sin(0.1 * t) + 0.01
    return ExampleRun(t, x, x.copy(), theta, theta_hat, d, d_hat, u, s, reference, 0)


def test_printed_gains_are_refused_slot_by_slot():
    refused = study.printed_gains_errors(EX.tsm)
    assert isinstance(refused["xi1"], ValueError) and isinstance(refused["xi2"], ValueError)
    assert str(refused["xi1"]) == "xi1 = 13/7 must be below 1"
    assert str(refused["xi2"]) == "xi2 = 11/15 must exceed 1"
    # the example's TSM is the relabelled pair (beta1 = 11 with 11/15, beta2 = 0.7 with 13/7)
    assert (EX.tsm.beta1, EX.tsm.xi1, EX.tsm.beta2, EX.tsm.xi2) == (11.0, (11, 15), 0.7, (13, 7))


def test_lyapunov_at_the_three_kinds_of_point():
    e2_on = float(EX.tsm.manifold_velocity(1.0))
    out = study.lyapunov_at(EX, {"on": (1.0, e2_on), "axis": (1.0, 0.0), "other": (1.0, 0.3)})
    assert abs(out["on"]["s"]) < 1e-12 and abs(out["on"]["dV/dt"]) < 1e-12
    assert out["axis"]["s"] == pytest.approx(1.2) and out["axis"]["dV/dt"] == 0.0
    # at e2 = 0 the equivalent control cancels f exactly and the guard's limit pi/(2 tau) is left:
    # de2/dt = -(pi / (2 tau)) (b1 s^x1 + b2 s^x2) / (a2 g2) with s = 1.2
    reach = 11 * 1.2 ** (11 / 15) + 0.7 * 1.2 ** (13 / 7)
    assert out["axis"]["de2/dt"] == pytest.approx(-(np.pi / 0.02) * reach / 14, rel=1e-9)
    s = out["other"]["s"]
    assert out["other"]["dV/dt"] == pytest.approx(-s * (11 * s ** (11 / 15) + 0.7 * s ** (13 / 7)))
    with pytest.raises(ValueError, match="e2 of 'bad'"):
        study.lyapunov_at(EX, {"bad": (1.0, np.nan)})


def test_sliding_rate_on_a_run_along_the_manifold():
    t = np.round(np.linspace(0, 80, 8001), 2)
    reference = np.where(t < 40, 1.0, 2.0)
    e1 = 0.8 * np.exp(-t / 5)
    e2 = EX.tsm.manifold_velocity(e1)
    x = np.column_stack([reference + e1, e2])
    s = EX.tsm.manifold(e1, e2)
    run = ExampleRun(t, x, x.copy(), np.ones_like(t), np.ones_like(t), 0 * t, 0 * t, 0 * t, s,
                     reference, 0)
    out = study.sliding_rate(EX, run, t1=40.0)
    n = np.count_nonzero(0.8 * np.exp(-t[t < 40] / 5) > 1e-2)     # t < 5 ln 80 = 21.9 s
    assert out["sliding time (s)"] == pytest.approx(n * 0.01) and n == 2192
    assert out["max |e1|"] == pytest.approx(0.8) and out["max |dV/dt|"] < 1e-20
    with pytest.raises(ValueError, match="no sample"):
        study.sliding_rate(EX, run, t1=40.0, e_tol=1.0)


def test_start_run_only_changes_the_initial_fault_estimate():
    short = dataclasses.replace(EX, t_final=1.0, t_switch=0.5)
    run = study.start_run(short, 1.0)
    ref = simulate_example(dataclasses.replace(short, theta_hat0=1.0), [Variant("x")],
                           **study.CONTINUOUS)["x"]
    assert run.theta_hat[0] == 1.0 and np.array_equal(run.theta_hat, ref.theta_hat)
    assert np.array_equal(run.x, ref.x) and run.t[-1] == 1.0


def test_run_summary_reads_the_windows():
    run = synthetic_run()
    sm = study.run_summary(run)
    assert sm["track 30–40 s"] == pytest.approx(np.exp(-6), rel=1e-9)
    assert sm["track 70–80 s"] == pytest.approx(np.exp(-6), rel=1e-9)
    assert sm["|θ̂−Θ| at 40 s"] == pytest.approx(0.3 * np.exp(-0.3999), rel=1e-9)
    assert sm["|θ̂−Θ| at 80 s"] == pytest.approx(0.1 * np.exp(-1), rel=1e-9)
    assert sm["max |Δd−Δd̂| 70–80 s"] == pytest.approx(0.01)
    assert sm["max |u|"] == pytest.approx(1.0, abs=1e-3)
    assert sm["TV(u) 20–40 s"] == pytest.approx(4 * 10, rel=1e-2)   # ten periods of sin
    assert sm["TV(u) 60–80 s"] == pytest.approx(4 * 20, rel=1e-2)


def test_run_summary_windows_leave_out_what_lies_outside():
    """Chattering just before 20 s or 60 s adds nothing to the total variations of the windows
    20-40 s and 60-80 s, nor does tracking error just before 30 s or 70 s to theirs."""
    run = synthetic_run()
    t = run.t
    before = ((t >= 19) & (t < 20)) | ((t >= 59) & (t < 60))
    u = np.where(before, 0.9 * np.sin(2 * np.pi * t), run.u)   # max |u| stays 1
    off = np.where(((t >= 29) & (t < 30)) | ((t >= 69) & (t < 70)), 3.0, 0.0)
    x = run.x.copy()
    x[:, 0] += off
    sm = study.run_summary(dataclasses.replace(run, u=u, x=x, x_hat=x.copy()))
    assert sm == pytest.approx(study.run_summary(run), rel=1e-12)


def test_settling_times_after_each_step():
    out = study.settling_times(synthetic_run())
    # |s| = exp(-5 t) < 1e-6 first at t > ln(1e6)/5; |e1| = exp(-t/5) < 1e-3 at t > 5 ln(1e3)
    for a in (0.0, 40.0):
        t_s, t_e = out[a]
        assert t_s == pytest.approx(np.log(1e6) / 5, abs=0.01)
        assert t_e == pytest.approx(5 * np.log(1e3), abs=0.01)
    assert list(out) == [0.0, 40.0]


def test_sampled_loop_needs_the_disturbance_observer_at_50_hz():
    chat = study.chattering(EX, sample_times=(0.02,))
    assert list(chat) == [(0.02, "with DO"), (0.02, "without DO")]
    with_do, without = chat[(0.02, "with DO")], chat[(0.02, "without DO")]
    assert with_do["sampling"] == "50 Hz" and without["observer"] == "without DO"
    assert without["max |x1 − r| 70–80 s"] > 1.0 > 1e-3 > with_do["max |x1 − r| 70–80 s"]
    assert without["TV(u) 60–80 s"] > 10 * with_do["TV(u) 60–80 s"]
