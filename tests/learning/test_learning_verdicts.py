"""The verdict tests of chapter 7 on learning curves whose answer is known by construction."""

import dataclasses
import math

import numpy as np
import pytest

from ftcbook.learning import feedback_error_learning as fel
from ftcbook.learning import study, verdicts

SETUP = study.Setup()
N = SETUP.n_steps


def result(p_err=0.0, v_err=0.0, x_a=0.0, x_q=0.0, ref=None):
    """A pass whose errors against ``ref`` and inputs are the given arrays (or constants)."""
    ref = SETUP.reference() if ref is None else ref
    y = ref.y.copy()
    y[:, 0] -= np.broadcast_to(p_err, (N + 1,))
    y[:, 1] -= np.broadcast_to(v_err, (N + 1,))
    return fel.PassResult(y, np.broadcast_to(np.asarray(x_a, float), (N,)).copy(),
                          np.broadcast_to(np.asarray(x_q, float), (N,)).copy())


def curve(rms, peak=None, snapshots=None, status="completed"):
    rms = np.asarray(rms, float)
    peak = np.ones_like(rms) if peak is None else np.asarray(peak, float)
    return fel.LearningCurve(rms, peak, np.zeros_like(rms), status, None, snapshots or {})


def test_passes_validate_and_name_their_snapshots():
    n = verdicts.Passes()
    assert (n.fig46, n.fig48, n.fig49, n.fig410, n.fig411, n.last) == (8, 30, 30, 70, 50, 400)
    assert n.snapshots("matched") == frozenset({*range(1, 9), 400})
    assert n.snapshots("step") == frozenset({30, 70, 400}) and n.snapshots("state") == frozenset()
    with pytest.raises(ValueError, match="more passes than fig. 4.9"):
        verdicts.Passes(fig49=7, fig410=7)
    with pytest.raises(ValueError, match="fig48 must be an integer in 1..400"):
        verdicts.Passes(fig48=500)
    with pytest.raises(ValueError, match="must exceed"):
        verdicts.Passes(fig411=400)
    with pytest.raises(ValueError, match="must exceed"):
        verdicts.Passes(fig46=2, fig48=3, fig49=3, fig410=4, fig411=3, last=8)


def test_convergence_by_fig_46_pass():
    n = verdicts.Passes(last=10, fig48=5, fig49=5, fig410=6, fig411=5)
    falling = np.geomspace(1.0, 0.05, 10)  # pass 8 is at 0.05 ** (7/9) = 0.097 of pass 1
    cases = verdicts.Cases(SETUP, {"matched": curve(falling)})
    assert verdicts.by_key("fig. 4.6").test(cases, n)
    slow = verdicts.Cases(SETUP, {"matched": curve(np.linspace(1.0, 0.5, 10))})
    assert not verdicts.by_key("fig. 4.6").test(slow, n)


def test_mismatch_growth_needs_both_error_and_feedforward_to_grow():
    n = verdicts.Passes(last=10, fig48=2, fig49=2, fig410=3, fig411=2)
    e = [1.0, 0.5, 0.4, 0.5, 0.7, 0.9]  # least 0.4, last 0.9 > 1.5 * 0.4
    grows = curve(e + [0.9] * 4, peak=[1, 1] + [2] * 7 + [3.5])
    assert verdicts.by_key("fig. 4.8").test(verdicts.Cases(SETUP, {"mismatch": grows}), n)
    flat_peak = curve(e + [0.9] * 4, peak=[1] * 10)
    assert not verdicts.by_key("fig. 4.8").test(verdicts.Cases(SETUP, {"mismatch": flat_peak}), n)


def test_limiting_settles_and_reacquisition_order():
    ref = SETUP.step_reference()
    n = verdicts.Passes(last=9, fig46=2, fig48=1, fig49=1, fig410=2, fig411=2)
    k0 = int(round(SETUP.t_step / SETUP.h))
    late = np.where(np.arange(N + 1) >= k0 + 150, 0.0, 0.3)  # back within 0.1 after 1.5 s
    never = result(p_err=0.3, ref=ref)
    settled = curve([0.5] + [0.3] * 8, peak=[1.0] + [2.0] * 7 + [2.01], snapshots={9: never})
    quick = curve([0.5] + [0.3] * 8, peak=[1.0, 3.0] + [3.5] * 6 + [4.0],
                  snapshots={9: result(p_err=late, ref=ref)})
    cases = verdicts.Cases(SETUP, {"limited": settled, "limited_low": quick})
    assert verdicts.by_key("fig. 4.11").test(cases, n)  # peak +0.5 %, error drift 0
    assert verdicts.by_key("re-acquisition").test(cases, n)  # never > 1.5 s
    swapped = verdicts.Cases(SETUP, {"limited": quick, "limited_low": settled})
    assert not verdicts.by_key("fig. 4.11").test(swapped, n)  # peak +33 %
    assert not verdicts.by_key("re-acquisition").test(swapped, n)


def test_control_moves_from_q_to_a():
    n = verdicts.Passes(last=10, fig46=5, fig48=5, fig49=5, fig410=6, fig411=5)
    snaps = {1: result(x_a=0.0, x_q=1.0), 5: result(x_a=1.0, x_q=0.5),
             10: result(x_a=1.0, x_q=0.05)}
    first = {i: result() for i in range(1, 9)}
    cases = verdicts.Cases(SETUP, {"matched": curve(np.ones(10), snapshots=first | snaps)})
    assert verdicts.by_key("Q to A").test(cases, n)  # shares 1, 1/3, 0.048
    snaps[10] = result(x_a=1.0, x_q=0.2)  # share 0.17: above 10 % of pass 1's
    cases = verdicts.Cases(SETUP, {"matched": curve(np.ones(10), snapshots=first | snaps)})
    assert not verdicts.by_key("Q to A").test(cases, n)


def test_evaluate_reports_missing_and_diverged_loops_as_none():
    n = verdicts.Passes(last=10, fig48=5, fig49=5, fig410=6, fig411=5)
    snaps = {i: result(x_a=1.0, x_q=1.0 / i ** 2) for i in (*range(1, 9), 10)}
    ok = curve(np.geomspace(1.0, 0.05, 10), snapshots=snaps)
    out = verdicts.evaluate(verdicts.Cases(SETUP, {"matched": ok}), n)
    assert out["fig. 4.6"] is True and out["fig. 4.11"] is None and out["nonlinear plant"] is None
    assert out["Q to A"] is True and out["fig. 4.7"] is False  # no front: errors are all zero
    bad = curve(np.geomspace(1.0, 0.05, 10), status="diverged")
    assert verdicts.evaluate(verdicts.Cases(SETUP, {"matched": bad}), n)["fig. 4.6"] is None
    lacking = curve(np.geomspace(1.0, 0.05, 10), snapshots={1: snaps[1]})
    with pytest.raises(ValueError, match="lacks passes"):
        verdicts.evaluate(verdicts.Cases(SETUP, {"matched": lacking}), n)
    assert [v.key for v in verdicts.VERDICTS][:2] == ["fig. 4.6", "fig. 4.7"]
    with pytest.raises(ValueError, match="no verdict"):
        verdicts.by_key("fig. 9")


def test_arm_verdict_reads_pass_200_and_the_affine_yardstick():
    drop = np.concatenate([np.geomspace(1.0, 0.001, verdicts.ARM_PASSES), np.ones(10)])
    curves = {"arm_time": curve(drop), "arm_state": curve(drop)}
    n = verdicts.Passes()
    assert verdicts.by_key("nonlinear plant").test(verdicts.Cases(SETUP, curves, 0.05), n)
    assert not verdicts.by_key("nonlinear plant").test(verdicts.Cases(SETUP, curves, 0.005), n)
    assert math.isnan(verdicts.Cases(SETUP, curves).affine_error)


def test_limiting_window_follows_the_step():
    early = dataclasses.replace(SETUP, t_step=3.0)
    assert SETUP.away() == (2.0, 5.0) and early.away() == (6.0, 10.0)
