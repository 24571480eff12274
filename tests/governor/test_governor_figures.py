"""The figures of chapter 2 drawn from a small synthetic ``runs.json``: the data of their lines
and their axes, against the mapped points (20) and fast outputs (19) computed here."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from ftcbook.fdi.design import paper_design
from ftcbook.fdi.separation import reference_outputs
from ftcbook.governor.figures import curvature_zoom, governed_points
from ftcbook.governor.slow_model import slow_model


@pytest.fixture(scope="module")
def setup():
    design = paper_design(verify=False)
    model = slow_model()
    rng = np.random.default_rng(4)
    U = {k: rng.uniform(-3, 3, (10, 2)) for k in ("pointwise", "dual")}
    X = {k: model.simulate([4.0, -2.0], U[k]) for k in U}
    runs = {"runs": {k: {"records": [{"x": list(x), "u": list(u)}
                                     for x, u in zip(X[k][:-1], U[k], strict=True)],
                         "summary": {"corner_cut_steps": [5, 7] if k == "dual" else [0, 3]}}
                     for k in U}}
    xbar, ubar = model.fast_reference([4.0, -2.0], U["dual"])
    runs["runs"]["dual"]["xbar"], runs["runs"]["dual"]["ubar"] = xbar.tolist(), ubar.tolist()
    return design, model, runs, X, U, (xbar, ubar)


def test_governed_points_draws_the_runs_and_the_corner_cuts(setup):
    """Per sensor: obstacle, point-wise and dual points (xi = Theta x + Phi u by hand), one
    thick segment per corner cut k > 0 (points k-1, k), axes 1.6 times the obstacle's hull."""
    design, model, runs, X, U, _ = setup
    fig = governed_points(design, model, runs)
    try:
        for i, ax in enumerate(fig.axes):
            T, P = design.theta[i], design.phi_B[i]
            xi = {k: np.array([T @ x + P @ np.tile(u, design.tau)
                               for x, u in zip(X[k][:-1], U[k], strict=True)]) for k in U}
            assert len(ax.lines) == 4                  # obstacle, two runs, the cut at k = 3
            np.testing.assert_allclose(ax.lines[1].get_xydata(), xi["pointwise"], atol=1e-9)
            np.testing.assert_allclose(ax.lines[2].get_xydata(), xi["dual"], atol=1e-9)
            np.testing.assert_allclose(ax.lines[3].get_xydata(), xi["pointwise"][2:4],
                                       atol=1e-9)
            lo, hi = design.obstacles[i].interval_hull()
            np.testing.assert_allclose(ax.get_xlim(), (1.6 * lo[0], 1.6 * hi[0]))
            np.testing.assert_allclose(ax.get_ylim(), (1.6 * lo[1], 1.6 * hi[1]))
            assert ax.get_title() == (f"cf. Fig. 3: sensor {i + 1}, governed points near the "
                                      "obstacle")
    finally:
        plt.close(fig)


def test_curvature_zoom_shows_three_steps_before_to_four_after(setup):
    """The zoom of the first cut step k (5): fast outputs at N(k - 3) .. N(k + 4) - 1 of the
    sensor in the title, the slow samples among them (k - tau divisible by N)."""
    design, model, runs, _, _, (xbar, ubar) = setup
    fig = curvature_zoom(design, model, runs)
    try:
        ax = fig.axes[0]
        assert ax.get_title().startswith("cf. Fig. 4: step 5, sensor ")
        i = int(ax.get_title().rsplit(" ", 1)[1]) - 1
        yf = reference_outputs(design, xbar, ubar)[:, i]
        ks = np.arange(2 * (5 - 3), 2 * (5 + 4))
        np.testing.assert_allclose(ax.lines[2].get_xydata(), yf[ks], atol=1e-9)
        np.testing.assert_allclose(ax.lines[1].get_xydata(), yf[ks[ks % 2 == 0]], atol=1e-9)
    finally:
        plt.close(fig)
