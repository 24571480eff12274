"""The figures of chapter 1 on a short reference: what each panel draws, against the library's
values computed here again."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from ftcbook.fdi import example as ex  # noqa: E402
from ftcbook.fdi import figures  # noqa: E402
from ftcbook.fdi.design import FDIDesign, paper_design  # noqa: E402
from ftcbook.fdi.references import circle_reference  # noqa: E402
from ftcbook.fdi.residuals import reference_output  # noqa: E402
from ftcbook.fdi.separation import separation_margins, state_plane_point  # noqa: E402


@pytest.fixture(scope="module")
def design() -> FDIDesign:
    return paper_design()


@pytest.fixture(scope="module")
def short() -> tuple[np.ndarray, np.ndarray]:
    return circle_reference(ex.A, ex.B, 25.0, 80, 12)


def test_residual_sets_panels(design: FDIDesign, short) -> None:
    """One panel per sensor, 5 x 4.5 in each; the axes span twice the obstacle's box; the
    path of centres is ``-ybar`` at every ``k = tau .. T``."""
    xbar, ubar = short
    tau, T = design.tau, len(ubar)
    fig = figures.residual_sets(design, xbar, ubar, separation_margins(design, xbar, ubar))
    try:
        assert np.allclose(fig.get_size_inches(), [5 * design.n_sensors, 4.5])
        assert len(fig.axes) == design.n_sensors
        for i, ax in enumerate(fig.axes):
            lo, hi = design.obstacles[i].interval_hull()
            assert np.allclose(ax.get_xlim(), [2 * lo[0], 2 * hi[0]])
            assert np.allclose(ax.get_ylim(), [2 * lo[1], 2 * hi[1]])
            centres = -np.array([reference_output(design, i, xbar[j - tau], ubar[j - tau:j])
                                 for j in range(tau, T + 1)])
            (path,) = [ln for ln in ax.lines if ln.get_label().startswith("centre")]
            np.testing.assert_allclose(path.get_xydata(), centres)
    finally:
        plt.close(fig)


def test_state_plane_obstacles_lines(design: FDIDesign, short) -> None:
    """Each sensor's view of the reference has one point per ``k = tau .. T``; the last line is
    the reference itself."""
    xbar, ubar = short
    tau, T = design.tau, len(ubar)
    fig = figures.state_plane_obstacles(design, xbar, ubar)
    try:
        ax = fig.axes[0]
        for i in range(design.n_sensors):
            label = f"reference seen by sensor {i + 1}"
            (seen,) = [ln for ln in ax.lines if ln.get_label() == label]
            pts = [state_plane_point(design, i, xbar[k - tau], ubar[k - tau:k])
                   for k in range(tau, T + 1)]
            np.testing.assert_allclose(seen.get_xydata(), pts)
        np.testing.assert_allclose(ax.lines[-1].get_xydata(), xbar)
    finally:
        plt.close(fig)
