"""The figure narratives of Sec. 4.5 read off runs (ftcbook.smc.narratives), on hand-made runs."""

import numpy as np
import pytest

from ftcbook.smc import narratives as nar
from ftcbook.smc.fault_matrix import ExampleRun, ThesisExample

EX = ThesisExample()
T = np.round(np.linspace(0, 80, 8001), 2)


def run_with(**histories):
    """A run on t = 0, 0.01, ..., 80: zero histories, the step at 40 s, unless given."""
    zero = np.zeros_like(T)
    base = {"x": np.column_stack([zero, zero]), "x_hat": np.column_stack([zero, zero]),
            "theta": np.where(T < 40, 1.0, 1.2), "theta_hat": np.where(T < 40, 1.0, 1.2),
            "d": zero.copy(), "d_hat": zero.copy(), "u": zero.copy(), "s": zero.copy(),
            "reference": np.where(T < 40, 1.0, 2.0)}
    base.update(histories)
    return ExampleRun(t=T, floored=0, **base)


def test_extrema_and_sign_changes_of_a_sine():
    t = np.linspace(0, 20, 2001)
    peaks, troughs = nar.extrema(t, np.sin(np.pi * t / 5), 1e-3)   # period 10
    assert np.allclose(peaks, [2.5, 12.5]) and np.allclose(troughs, [7.5, 17.5])
    assert nar.sign_changes(np.sin(np.pi * t[1:] / 5)) == 3         # zeros at 5, 10, 15
    assert nar.sign_changes([1.0, 0.0, 2.0, -1.0, 0.0, -3.0]) == 1  # zeros skipped
    with pytest.raises(ValueError, match="finite"):
        nar.extrema(t, np.full_like(t, np.nan), 1e-3)
    with pytest.raises(ValueError, match="prominence"):
        nar.extrema(t, t, 0.0)


def test_fig_4_2_counts_a_swing_that_never_crosses():
    err = 0.2 + 0.1 * np.sin(2 * np.pi * T / 10)   # extrema at 2.5, 7.5, ..., 37.5 before 40 s
    x = np.column_stack([np.ones_like(T), np.zeros_like(T)])
    m = nar.fig_4_2(run_with(x=x, x_hat=x + np.column_stack([err, 0 * T])))
    assert m["sign changes before the step"] == 0 and m["extrema before the step"] == 8
    assert m["|x̂1 − x1| at the step"] == pytest.approx(0.2, abs=1e-12)
    assert m["max |x̂1 − x1| after the step"] == pytest.approx(0.3, abs=1e-12)   # at 42.5 s


def test_fig_4_3_sees_a_dip_and_the_guard():
    rise = (T - 40) * np.exp(-(T - 40)) * (T >= 40)
    dip = 0.05 * np.exp(-((T - 43) / 0.3) ** 2)
    u = np.where(T == 40, 80.0, 0.0)
    x = np.column_stack([np.where(T < 40, 1.0, 1.5), rise])
    smooth = nar.fig_4_3(run_with(x=x, u=u, d=np.full_like(T, -0.5)), EX)
    assert smooth["local minima of x2"] == 0 and smooth["samples with μ < 1"] == 0
    assert smooth["peak x2"] == pytest.approx(np.exp(-1)) and smooth["peak at (s)"] == 41.0
    assert smooth["guard threshold on |e2|"] == pytest.approx(0.01 ** 2.5)
    # dx2/dt at 40 s = x1 + g(x1) Θ u + d, plant (4.29) with A = [[0, 1], [1, 0]]
    x2_dot = 1.5 + (0.5 * np.sin(1.5) + 1) * 1.2 * 80 - 0.5
    assert smooth["guard acts for (s)"] == pytest.approx(1e-5 / x2_dot, rel=1e-9)
    dipped = nar.fig_4_3(run_with(x=np.column_stack([x[:, 0], rise - dip])), EX)
    assert dipped["local minima of x2"] == 1
    flat = nar.fig_4_3(run_with(x=np.column_stack([x[:, 0], np.where(T > 45, 0.0, rise)])), EX)
    assert flat["samples with μ < 1"] == np.count_nonzero((T > 45) & (T <= 50))


def test_fig_4_4_reads_under_and_overshoot():
    theta = np.where(T < 40, 1.0, 1.2)
    theta_hat = np.where(T < 40, 1.0, 1.2 - 0.1 * np.exp(-(T - 40)) + 0.05 * np.sin(T - 40))
    m = nar.fig_4_4(run_with(theta=theta, theta_hat=theta_hat))
    window = (T >= 40) & (T <= 45)
    err = (theta_hat - theta)[window]
    assert m["θ̂ at the step"] == pytest.approx(1.1)
    assert m["min θ̂ − Θ"] == pytest.approx(-0.1) and m["max θ̂ − Θ"] == pytest.approx(err.max())
    assert m["max θ̂ − Θ"] > 0.03                   # the sine lifts it above 1.2
    assert m["rise of θ̂"] == pytest.approx(err.max() + 0.1)
    assert m["max θ̂ − Θ after the step"] == pytest.approx((theta_hat - theta)[T >= 40].max())


def test_fig_4_5_separates_the_two_overshoots():
    d = np.sin(0.1 * T)
    first = 0.4 * np.exp(-((T - 9) / 2) ** 2) * (T < 40)     # the first overshoot, at 9 s
    kick = np.where(T > 40, 0.02 + 0.06 * np.exp(-((T - 40.2) / 0.1) ** 2), 0.02)
    m = nar.fig_4_5(run_with(d=d, d_hat=d + first + kick))
    assert m["initial overshoot"] == pytest.approx(0.42, abs=1e-6) and m["at (s)"] == 9.0
    assert m["|Δ̂d − Δd| at the step"] == pytest.approx(0.02)
    assert m["overshoot at the step"] == pytest.approx(0.06, abs=1e-6)
    calm = nar.fig_4_5(run_with(d=d, d_hat=d + 0.02 * np.exp(-(T - 40) * (T >= 40))))
    assert calm["overshoot at the step"] == 0.0


def test_windows_and_arguments_are_checked():
    run = run_with()
    with pytest.raises(ValueError, match="no sample"):
        nar.fig_4_4(run, t_step=90.0)
    with pytest.raises(ValueError, match="width"):
        nar.fig_4_2(run, width=-1.0)
    with pytest.raises(TypeError):
        nar.fig_4_3(run, EX.tsm)
    assert set(nar.all_figures(run, EX)) == {"4.2", "4.3", "4.4", "4.5"}


def test_extrema_needs_two_1d_histories_of_one_length():
    """``t`` and ``y`` must both be 1-D and of the same length: 2-D arrays of one shape are
    refused as well as 1-D arrays of two lengths."""
    grid = np.linspace(0.0, 1.0, 12)
    for t, y in ((grid.reshape(3, 4), np.sin(grid).reshape(3, 4)), (grid, np.sin(grid[:-1])),
                 (grid, np.sin(grid).reshape(1, -1))):
        with pytest.raises(ValueError, match="t and y must be 1-D of the same length"):
            nar.extrema(t, y, 1e-3)
