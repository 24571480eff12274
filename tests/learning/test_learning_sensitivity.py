"""The sensitivity sweep of chapter 7: the readings one lost digit away, shared loops, the
screen, the assessment and its report, each checked against an independent count or run."""

import dataclasses
import itertools

import numpy as np
import pytest

from ftcbook.learning import feedback_error_learning as fel
from ftcbook.learning import sensitivity as sn
from ftcbook.learning import sensitivity_report as report
from ftcbook.learning import study, verdicts

SMALL = study.Setup(duration=8.0, period=8.0, levels=240, state_levels=12, t_step=4.0)
SHORT = verdicts.Passes(fig46=2, fig48=3, fig49=3, fig410=4, fig411=3, last=9)


def brute_neighbours(printed, ours):
    """Every string from ``ours`` by one insertion of 0/3/6, or by dropping or swapping a digit
    that is not in ``printed`` (an independent enumeration through subsequence matching)."""
    def fits(c):
        it = iter(c)
        return all(ch in it for ch in printed)  # printed is a subsequence of c

    cands = {ours[:i] + d + ours[i:] for i in range(len(ours) + 1) for d in "036"}
    cands |= {ours[:i] + ours[i + 1:] for i in range(len(ours))}
    cands |= {ours[:i] + d + ours[i + 1:] for i in range(len(ours)) for d in "036"}
    vals = set()
    for c in cands:
        ok = c and not c.startswith(".") and not (len(c) > 1 and c[0] == "0" and c[1] != ".")
        if ok and fits(c) and all(ch in "0123456789." for ch in c) and c.count(".") <= 1 \
                and not c.endswith(".") and 0 < float(c) != float(ours):
            vals.add(float(c))
    return sorted(vals)


@pytest.mark.parametrize(("printed", "ours"), [(".5", "0.5"), (".1", "0.01"), ("", "300"),
                                               ("7", "70"), ("8", "8"), ("", "6")])
def test_neighbours_match_a_brute_enumeration(printed, ours):
    got = [float(v) for v in sn.neighbours(printed, ours)]
    assert got == brute_neighbours(printed, ours)


def test_neighbours_of_the_rates_and_bad_readings():
    assert sn.neighbours(".5", "0.5") == ("0.05", "0.35", "0.53", "0.56", "0.65", "3.5", "6.5",
                                          "30.5", "60.5")
    with pytest.raises(ValueError, match="put back"):
        sn.neighbours(".5", "0.7")
    with pytest.raises(ValueError, match="put back"):
        sn.neighbours(".5", "1.5")


def test_readings_change_one_quantity_each():
    reads = sn.readings()
    assert reads[0].label == "ours" and reads[-1].quantity == sn.STEP_MODEL
    assert len({rd.label for rd in reads}) == len(reads)
    base, passes = reads[0].setup, reads[0].passes
    for rd in reads[1:]:
        ds = [f.name for f in dataclasses.fields(base) if getattr(rd.setup, f.name)
              != getattr(base, f.name)]
        dp = [f.name for f in dataclasses.fields(passes) if getattr(rd.passes, f.name)
              != getattr(passes, f.name)]
        assert len(ds) + len(dp) == (2 if "4.9/4.10" in rd.quantity else 1), rd.label
    hs = sorted(rd.setup.h for rd in reads if rd.quantity == "h")
    assert hs == [0.016, 0.1]  # whole steps per pass, none finer than 0.01
    assert max(rd.setup.levels for rd in reads) == 3000  # a tile spans two steps at least
    pair = [rd for rd in reads if "4.9/4.10" in rd.quantity]
    assert [(rd.passes.fig49, rd.passes.fig410) for rd in pair] == [(3, 7)]


def test_role_keys_share_what_a_reading_leaves_alone():
    base = study.Setup()
    beta = dataclasses.replace(base, beta=0.32)
    assert sn.role_key(beta, "matched") == sn.role_key(base, "matched")
    assert sn.role_key(beta, "limited") != sn.role_key(base, "limited")
    k = dataclasses.replace(base, k=3.5)
    assert sn.role_key(k, "arm_time") == sn.role_key(base, "arm_time")
    with pytest.raises(ValueError, match="role must be one of"):
        sn.role_key(base, "nobody")


def small_reads():
    base = sn.Reading("", "", SMALL, SHORT)
    alpha = sn.Reading("α", "0.35", dataclasses.replace(SMALL, alpha=0.35), SHORT)
    beta = sn.Reading("β", "0.02", dataclasses.replace(SMALL, beta=0.02), SHORT)
    late = sn.Reading("passes, fig. 4.11", "4", SMALL, dataclasses.replace(SHORT, fig411=4))
    return [base, alpha, beta, late]


def test_train_shares_loops_and_equals_separate_runs():
    reads = small_reads()
    trained = sn.train(reads, study.Setup.ROLES, SHORT.last)
    roles = len(study.Setup.ROLES)
    assert len(trained.loops) == roles + roles + 2  # α: all anew; β: the two limited loops
    for rd, role in itertools.product(reads[:2], ("mismatch", "limited")):
        ctl, y0 = rd.setup.case(role)
        want = ctl.learn(SHORT.last, y0=y0)
        got = trained.curves(rd, [role])[role]
        np.testing.assert_array_equal(got.rms_error, want.rms_error)
        np.testing.assert_array_equal(trained.controller(rd, role).cmac.weights,
                                      ctl.cmac.weights)
    assert set(trained.curves(reads[0], ["step"])["step"].snapshots) == {3, 4, 9}


def test_screen_sets_aside_a_growing_loop():
    wide = sn.Reading("n_a", "36", dataclasses.replace(study.Setup(), n_a=36), verdicts.Passes())
    ours = sn.Reading("", "", study.Setup(), verdicts.Passes())
    kept, aside = sn.screen([ours, wide], n_passes=5)
    assert [rd.label for rd in kept] == ["ours"] and aside["n_a = 36"] > 1.0
    curve = wide.setup.case("matched")[0].learn(5)
    assert aside["n_a = 36"] == pytest.approx(curve.rms_error[-1] / curve.rms_error[0])


def test_assess_marks_what_each_reading_touches_and_reports_it():
    reads = small_reads()
    trained = sn.train(reads, study.Setup.ROLES, SHORT.last)
    a = sn.assess(reads, [trained])
    assert a.touched["β = 0.02"] == {v.key: set(v.roles) & {"limited", "limited_low"} != set()
                                     for v in verdicts.VERDICTS}
    assert [k for k, t in a.touched["passes, fig. 4.11 = 4"].items() if t] == ["fig. 4.11"]
    assert not any(a.touched["ours"].values())
    direct = verdicts.evaluate(sn.cases_of(reads[1], [trained]), SHORT)
    assert a.outcome["α = 0.35"] == direct
    summary = report.summarise(a)
    s = summary["fig. 4.11"]
    assert s.touched == 3 and set(s.held) | set(s.failed) == {
        "α = 0.35", "β = 0.02", "passes, fig. 4.11 = 4"}
    table = report.verdict_table(a)
    # one column per quantity read, ours (the first reading) not among them
    assert all(list(row) == ["α", "β", "passes"] for row in table.values())
    assert table["fig. 4.6"]["α"] == ("✓ 1" if a.outcome["α = 0.35"]["fig. 4.6"]
                                      else "✗ 0.35 (of 1)")
    assert table["fig. 4.6"]["β"] == "·" and table["fig. 4.6"]["passes"] == "·"
    cell = table["fig. 4.11"]["β"]
    assert cell == ("✓ 1" if a.outcome["β = 0.02"]["fig. 4.11"] else "✗ 0.02 (of 1)")


def test_report_texts():
    q = next(q for q in sn.QUANTITIES if q.field == "h")
    assert report.restored(q) == "[0].[0]1"
    assert report.restored(next(q for q in sn.QUANTITIES if q.field == "fig410")) == "7[0]"
    assert report.compact(["α = 0.05", "α = 3.5", "k_p = k_v = 0.35"]) == \
        "α = 0.05, 3.5; k_p = k_v = 0.35"
    s = report.Summary("x", True, ("α = 0.35",) * 3, ("α = 0.05",), (), False)
    assert s.ours_text() == ("holds under 3 of 4 readings that touch it; fails under "
                             "α = 0.05; impulse step: fails")
    assert s.verdict_text() == ("mostly survives: fails under 1 of 4 readings of the digits; "
                                "does not survive the impulse step")
    worse = report.Summary("x", True, ("a = 1",), ("a = 2", "a = 3"), (), None)
    assert worse.verdict_text().startswith("rests on our reading: fails under 2 of 3")
    clean = report.Summary("x", True, ("a = 1",), (), (), True)
    assert clean.verdict_text() == ("survives every reading of the digits; survives the "
                                    "impulse step")


def test_impulse_step_is_euler_consistent():
    ref = SMALL.reference()
    step = ref.with_step(4.0, 0.5, impulse=True)
    k = np.arange(ref.n_steps + 2)
    p = np.sin(2 * np.pi * SMALL.h * k / SMALL.period) + 0.5 * (k * SMALL.h >= 4.0 - 1e-12)
    direct = fel.reference_from_positions(p, SMALL.h)
    np.testing.assert_allclose(step.y, direct.y, atol=1e-12)
    np.testing.assert_allclose(step.ydot, direct.ydot, atol=1e-9)
    with pytest.raises(ValueError, match="jump must be finite"):
        ref.with_step(1.0, np.nan)


def test_feedback_ratio_recovers_a_known_slope():
    ref = SMALL.reference()
    xa = np.sin(np.arange(ref.n_steps))
    r = fel.PassResult(ref.y.copy(), xa, 0.4 * xa)
    assert study.feedback_ratio(r, ref, 0.0, 1.0) == pytest.approx(0.4, rel=1e-12)
    with pytest.raises(ValueError, match="no step"):
        study.feedback_ratio(r, ref, 9.0, 10.0)
    with pytest.raises(ValueError, match="role must be one of"):
        SMALL.case("nobody")
    with pytest.raises(ValueError, match="no stretch away"):
        dataclasses.replace(SMALL, duration=4.0, t_step=2.0).away()


def _arm_case():
    """A joint like the chapter's: a pendulum (a cos p term, so no affine inverse is exact)."""
    m22 = 1.5
    return sn.ArmCase(fel.pendulum(m22, 10.0), kp=16 * m22, kv=5.6 * m22, amplitude=np.pi / 3,
                      period=5.0)


def test_build_gives_the_arm_loops_their_joint_and_gains():
    """The arm roles build a PD loop on the arm joint with the arm's gains, reference and input
    form; they are refused without the arm, while the thesis's roles need none."""
    arm, setup = _arm_case(), study.Setup(duration=2.0, period=2.0, levels=40)
    for role, inputs in (("arm_time", "time"), ("arm_state", "state")):
        ctl, y0 = sn.build(setup, role, arm)
        assert y0 is None and ctl.plant is arm.plant and ctl.inputs == inputs
        assert (ctl.kp, ctl.kv) == (arm.kp, arm.kv)
        np.testing.assert_array_equal(ctl.reference.y, arm.reference(setup).y)
        with pytest.raises(ValueError, match="needs the arm joint"):
            sn.build(setup, role)
    ctl, _ = sn.build(setup, "matched")
    assert ctl.plant.name == "unit mass" and ctl.kp == setup.k


def test_affine_errors_use_the_first_readings_setup_at_every_step():
    """One affine-yardstick error per step size among the readings, each on the first reading's
    setup with only ``h`` changed (the other readings' durations play no part)."""
    arm = _arm_case()
    first = study.Setup(h=0.02, duration=2.0, period=2.0, levels=40)
    other = study.Setup(h=0.04, duration=1.0, period=1.0, levels=40)
    reads = [sn.Reading("", "", first, SHORT), sn.Reading("h", "0.04", other, SHORT)]
    errs = sn.affine_errors(reads, arm)
    assert list(errs) == [0.02, 0.04]
    assert errs[0.02] == sn.affine_error(first, arm)
    assert errs[0.04] == sn.affine_error(dataclasses.replace(first, h=0.04), arm)
    assert errs[0.04] != sn.affine_error(other, arm)
    with pytest.raises(ValueError, match="at least one Reading"):
        sn.affine_errors([], arm)
