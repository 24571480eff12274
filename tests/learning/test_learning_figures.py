"""The chapter-7 figures: each draws from results and carries the thesis's figure number."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from ftcbook.learning import figures, study  # noqa: E402


@pytest.fixture(scope="module")
def run():
    s = study.Setup(duration=2.0, period=2.0, levels=60, t_step=1.0)
    ref, step = s.reference(), s.step_reference()
    snaps = (3, 8, 30, 50, 70)
    curves = {name: ctl.learn(70, y0=y0, snapshots=snaps) for name, (ctl, y0) in s.cases().items()}
    return s, ref, step, curves


def titles(fig):
    return [ax.get_title() for ax in fig.axes]


def test_track_figures_carry_the_source_numbers(run):
    s, ref, step, curves = run
    mis, stp = curves["starting mismatch"], curves["reference step"]
    fig = figures.matched_start(curves["y(0) = y_d(0)"], ref, passes=(8, 3))
    assert [t[:9] for t in titles(fig) if t] == ["Fig. 4.6 ", "Fig. 4.7 "]
    # each panel shows the reference (dashed) and the pass's own trajectory
    np.testing.assert_array_equal(fig.axes[0].lines[1].get_ydata(),
                                  curves["y(0) = y_d(0)"].snapshots[8].y[:, 0])
    fig2 = figures.mismatch_points(mis, stp, ref, step, 70)
    assert [t[:9] for t in titles(fig2) if t] == ["Fig. 4.8 ", "Fig. 4.9 ", "Fig. 4.10"]
    # fig. 4.8 names its two passes in a legend over the positions; the panels share time
    legends = [ax.get_legend() for ax in fig2.axes]
    assert [t.get_text() for t in legends[0].get_texts()] == ["30 passes", "70 passes"]
    assert legends[1:] == [None] * 5
    for f in (fig, fig2):
        assert all(ax.get_shared_x_axes().joined(ax, f.axes[0]) for ax in f.axes)
    fig3 = figures.output_limiting(curves["step + mismatch, limiting β = 0.2"], step, 0.2, 50)
    assert titles(fig3)[0].startswith("Fig. 4.11")
    plt.close("all")


def test_other_figures_draw_every_curve(run):
    s, ref, step, curves = run
    mis, stp = curves["starting mismatch"], curves["reference step"]
    fig = figures.feedforward_growth(mis, stp, ref, s.t_step, passes=(30, 70))
    np.testing.assert_array_equal(fig.axes[1].lines[1].get_ydata(), stp.snapshots[70].x_a)
    fig2 = figures.learning_curves(curves)
    assert len(fig2.axes[0].lines) == len(curves)
    ctl = {form: s.controller(ref, inputs=form) for form in ("time", "state")}
    fig3 = figures.arm_inverse(ctl, ctl["time"].target(), {f: c.learn(3) for f, c in ctl.items()})
    assert len(fig3.axes[0].lines) == 4 and len(fig3.axes[1].lines) == 2
    np.testing.assert_array_equal(fig3.axes[0].lines[0].get_ydata(), ctl["time"].target())
    plt.close("all")
