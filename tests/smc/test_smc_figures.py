"""Figs 4.2-4.5 of :mod:`ftcbook.smc.figures` drawn from a run whose histories are known."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ftcbook.smc.fault_matrix import ExampleRun  # noqa: E402
from ftcbook.smc.figures import figures_4_2_to_4_5  # noqa: E402


def test_figures_4_2_to_4_5_draw_each_history_with_its_estimate():
    """Each panel draws a state, the fault or the disturbance beside its estimate (fig. 4.2 also
    the reference), labelled in a legend; the panels share the time axis; fig. 4.3 keeps the
    printed range -0.3 to 1.2 m/s."""
    t = np.linspace(0.0, 80.0, 81)
    x = np.column_stack([np.sin(t), np.cos(t)])
    x_hat = 0.9 * x
    run = ExampleRun(t=t, x=x, x_hat=x_hat, theta=np.where(t < 40, 1.0, 1.2),
                     theta_hat=np.full_like(t, 1.1), d=0.1 * t, d_hat=0.2 * t, u=np.zeros_like(t),
                     s=np.zeros_like(t), reference=np.where(t < 40, 1.0, 2.0), floored=0)
    fig = figures_4_2_to_4_5(run)
    a, b, c, d = fig.axes
    drawn = {ax.get_title().split(" ")[1]: [line.get_ydata() for line in ax.lines]
             for ax in fig.axes}
    want = {"4.2": [x[:, 0], x_hat[:, 0], run.reference], "4.3": [x[:, 1], x_hat[:, 1]],
            "4.4": [run.theta, run.theta_hat], "4.5": [run.d, run.d_hat]}
    assert set(drawn) == set(want)
    for key, curves in want.items():
        assert len(drawn[key]) == len(curves), key
        for got, ref in zip(drawn[key], curves, strict=True):
            np.testing.assert_array_equal(got, ref)
    for ax in fig.axes:
        np.testing.assert_array_equal(ax.lines[0].get_xdata(), t)
        assert ax.get_shared_x_axes().joined(ax, a)
        assert [txt.get_text() for txt in ax.get_legend().get_texts()] == \
            [line.get_label() for line in ax.lines]
    assert b.get_ylim() == (-0.3, 1.2)
    assert (c.get_xlabel(), d.get_xlabel()) == ("time (s)", "time (s)")
    plt.close(fig)
