"""The measures the chapter reads off a run (tracking error over a window, the control's total
variation), on a hand-made run whose answers are worked out by hand."""

import numpy as np
import pytest

from ftcbook.smc.fault_matrix import ExampleRun

T = np.array([0.0, 1.0, 2.0, 3.0])
X1 = np.array([0.0, 1.0, 3.0, 2.0])
REF = np.array([0.0, 0.5, 1.0, 3.0])     # |x1 - x_d| = 0, 0.5, 2, 1
U = np.array([0.0, 1.0, -1.0, 2.0])      # |du| = 1, 2, 3


def run() -> ExampleRun:
    z = np.zeros(4)
    return ExampleRun(t=T, x=np.column_stack([X1, -X1]), x_hat=np.zeros((4, 2)), theta=z,
                      theta_hat=z, d=z, d_hat=z, u=U, s=z, reference=REF, floored=0)


@pytest.mark.parametrize("t0, t1, want", [(0.0, 3.0, 2.0), (2.5, 3.0, 1.0), (0.0, 1.0, 0.5),
                                          (0.0, 0.5, 0.0), (3.0, np.inf, 1.0)])
def test_tracking_error_is_the_largest_gap_in_the_window(t0, t1, want):
    assert run().tracking_error(t0, t1) == want


@pytest.mark.parametrize("t0, t1, want", [(0.0, np.inf, 6.0), (1.0, 2.0, 2.0), (1.5, 3.0, 3.0),
                                          (2.5, 3.0, 0.0)])
def test_total_variation_sums_the_steps_in_the_window(t0, t1, want):
    assert run().total_variation(t0, t1) == want


def test_windows_are_checked():
    with pytest.raises(ValueError, match=r"no sample lies in \[t0, t1\] = \[0.2, 0.8\]"):
        run().tracking_error(0.2, 0.8)
    with pytest.raises(ValueError, match="t0 <= t1"):
        run().tracking_error(2.0, 1.0)
