"""The re-planning chapter's figures on small hand-made runs: what each panel draws."""

from __future__ import annotations

from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ftcbook.replanning import figures  # noqa: E402

RNG = np.random.default_rng(0)
N = 25


def _run():
    return SimpleNamespace(e1=RNG.normal(size=(N, 2)), x2=RNG.normal(size=(N, 2)))


def test_figures_5_4_to_5_7_panels():
    """Four panels (e and v, x and y), every sample and one in ten, titled in 9 pt."""
    base = _run()
    fig = figures.figures_5_4_to_5_7(base)
    try:
        k = np.arange(N)
        for ax, y in zip(fig.axes, (base.e1[:, 0], base.e1[:, 1], base.x2[:, 0], base.x2[:, 1]),
                         strict=True):
            assert ax.title.get_fontsize() == 9
            np.testing.assert_array_equal(ax.lines[0].get_xydata(), np.column_stack([k, y]))
            np.testing.assert_array_equal(ax.lines[1].get_xdata(), k[::10])
        assert [ax.get_title() for ax in fig.axes] == [
            f"Fig. 5.{j} of the thesis, reproduced (simulated robot)" for j in (4, 5, 6, 7)]
    finally:
        plt.close(fig)


def test_sweep_histories_count_iterations_from_one():
    """Each history is drawn against iterations 1, 2, ...; the IPOPT optimum is a level."""
    main = {"thesis_update": {"1.0": {"history": [9e3, 2e4], "iterations": 2}},
            "fixed_step": {"h": {"history": [100.0, 50.0, 40.0], "converged": False}},
            "sweep": {"history": [80.0, 20.0, 10.0, 9.5], "iterations": 4},
            "nlp": {"cost": 9.4}}
    fig = figures.sweep_histories(main)
    try:
        lines = fig.axes[0].lines
        np.testing.assert_array_equal(lines[0].get_xydata(), [[1, 9e3], [2, 2e4]])
        np.testing.assert_array_equal(lines[1].get_xdata(), [1, 2, 3])
        np.testing.assert_array_equal(lines[2].get_xydata(),
                                      [[1, 80.0], [2, 20.0], [3, 10.0], [4, 9.5]])
        assert lines[2].get_label() == "quasi-Newton sweep: 4 iterations"
        np.testing.assert_array_equal(lines[3].get_ydata(), [9.4, 9.4])
    finally:
        plt.close(fig)


def test_figures_5_10_to_5_12_accumulate_the_cost():
    """Panels 1-2: each run's position error per axis; panel 3: its accumulated J."""
    runs = [_run() for _ in range(4)]
    fig = figures.figures_5_10_to_5_12(*runs)
    try:
        assert len(fig.axes) == 3
        for j, r in enumerate(runs):
            for i in range(2):
                np.testing.assert_array_equal(fig.axes[i].lines[j].get_ydata(), r.e1[:, i])
            np.testing.assert_allclose(fig.axes[2].lines[j].get_ydata(),
                                       np.cumsum(r.e1[:, 0] ** 2 + r.e1[:, 1] ** 2))
        assert [ln.get_label() for ln in fig.axes[2].lines] == [
            "original", "optimal", "online", "optimal, speed-limited"]
    finally:
        plt.close(fig)
