"""The runs and measures of the fault-matrix chapter (ftcbook.smc.study), on values."""

import numpy as np
import pytest

from ftcbook.smc import study
from ftcbook.smc.fault_matrix import ExampleRun, ThesisExample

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


def test_printed_gains_are_refused_with_a_reason():
    assert "xi1 = 13/7 must be below 1" in study.printed_gains_error(EX.tsm)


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
