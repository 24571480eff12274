"""The re-planning problem with one, two and three axes (every other test has two).

The axes of (5.29) do not interact: the loop, J and its costate gradient of an ``m``-axis problem
are those of ``m`` one-axis problems side by side. A problem whose number of axes were read from
the wrong dimension of ``e0`` (its two rows ``e1_0, e2_0``) would agree only for two axes.
"""

import numpy as np
import pytest

from ftcbook.control.signed_power import signed_power
from ftcbook.replanning.discrete_tsm import DiscreteTSM
from ftcbook.replanning.nlp import compiled_oracle
from ftcbook.replanning.problem import ReplanningProblem
from ftcbook.replanning.receding_horizon import receding_horizon
from ftcbook.replanning.sweeps import sweep_quasi_newton

TSM = DiscreteTSM()
N, PERIOD = 24, 5


def problem(m: int, n: int = N) -> tuple[ReplanningProblem, np.ndarray]:
    """An ``m``-axis problem of ``n`` samples with distinct axes and a non-zero offset plan."""
    rng = np.random.default_rng(10 * m + n)
    e0 = np.vstack([-rng.uniform(0.3, 1.0, m), rng.uniform(-0.2, 0.2, m)])
    d1, d2 = 2e-3 * rng.standard_normal((2, n, m))
    pb = ReplanningProblem(TSM, e0, d1, d2, PERIOD)
    return pb, 0.05 * rng.standard_normal((-(-n // PERIOD), m))


def axis(pb: ReplanningProblem, i: int) -> ReplanningProblem:
    """The one-axis problem of axis ``i``."""
    return ReplanningProblem(pb.tsm, pb.e0[:, i:i + 1], pb.d1[:, i:i + 1], pb.d2[:, i:i + 1],
                             pb.period)


@pytest.mark.parametrize("m", [1, 2, 3])
def test_m_axes_are_m_one_axis_problems_side_by_side(m):
    pb, dr = problem(m)
    assert pb.axes == m and pb.n == N and pb.n_slow == 5
    ro = pb.rollout(dr)
    assert ro.e1.shape == (N + 1, m) and ro.eps2.shape == (N, m)
    j, g = pb.cost_and_gradient(dr)
    per_axis = pb.cost(dr, per_axis=True)
    for i in range(m):
        one = axis(pb, i)
        ro1 = one.rollout(dr[:, i:i + 1])
        np.testing.assert_array_equal(ro.e1[:, i], ro1.e1[:, 0])
        np.testing.assert_array_equal(ro.e2[:, i], ro1.e2[:, 0])
        j1, g1 = one.cost_and_gradient(dr[:, i:i + 1])
        assert per_axis[i] == pytest.approx(j1, rel=1e-14)
        np.testing.assert_allclose(g[:, i], g1[:, 0], rtol=1e-12, atol=1e-15)
    assert j == pytest.approx(sum(axis(pb, i).cost(dr[:, i:i + 1]) for i in range(m)), rel=1e-13)
    # the gradient against central differences of J, on every offset of every axis
    fd = np.zeros_like(dr)
    for idx in np.ndindex(dr.shape):
        step = np.zeros_like(dr)
        step[idx] = 1e-6
        fd[idx] = (pb.cost(dr + step) - pb.cost(dr - step)) / 2e-6
    assert np.abs(g - fd).max() <= 1e-6 * np.abs(fd).max()


@pytest.mark.parametrize("m", [1, 3])
def test_one_and_three_axes_worked_by_hand(m):
    """Two samples from rest, no disturbance, no offset: e1_1 = e1_0,
    e2_1 = φ(e1_0, 0) = -(α1 sig(s)^a + α2 sig(s)^b) with s = β sig(e1_0)^γ, and
    e1_2 = e1_0 + h e2_1."""
    e10 = np.array([-1.0, 0.5, -0.25])[:m]
    pb = ReplanningProblem(TSM, np.vstack([e10, np.zeros(m)]), np.zeros((2, m)),
                           np.zeros((2, m)), period=1)
    s = 2.0 * signed_power(e10, 11 / 9)
    e21 = -(0.05 * signed_power(s, 3 / 5) + 0.05 * signed_power(s, 5 / 3))
    e12 = e10 + 0.03 * e21
    ro = pb.rollout(np.zeros((2, m)))
    np.testing.assert_allclose(ro.e1, np.vstack([e10, e10, e12]), rtol=1e-14)
    np.testing.assert_allclose(ro.e2[1], e21, rtol=1e-14)
    assert pb.cost(np.zeros((2, m))) == pytest.approx(float((2 * e10**2 + e12**2).sum()),
                                                      rel=1e-14)


def test_solvers_on_three_axes():
    """The full-horizon quasi-Newton optimum of three axes is each axis's own optimum; the
    online loop and the CasADi oracle run on three axes too (the oracle equal to the costates)."""
    m, n = 3, 10
    pb, dr = problem(m, n)
    best = sweep_quasi_newton(pb, gtol=1e-8)
    assert best.dr.shape == (pb.n_slow, m) == (2, m)
    own = [sweep_quasi_newton(axis(pb, i), gtol=1e-8) for i in range(m)]
    np.testing.assert_allclose(best.dr, np.hstack([o.dr for o in own]), atol=1e-5)
    assert best.cost == pytest.approx(sum(o.cost for o in own), rel=1e-9)
    d_hat = np.array([pb.d1[0], pb.d2[0]])
    flat = ReplanningProblem(TSM, pb.e0, np.tile(d_hat[0], (n, 1)), np.tile(d_hat[1], (n, 1)),
                             PERIOD)
    j, g = compiled_oracle(TSM, n, PERIOD, m)(dr, pb.e0, d_hat)
    j_ref, g_ref = flat.cost_and_gradient(dr)
    assert j == pytest.approx(j_ref, rel=1e-12)
    np.testing.assert_allclose(g, g_ref, rtol=1e-9, atol=1e-12)
    run = receding_horizon(pb, window=2)
    assert run.dr.shape == (pb.n_slow, m) and run.rollout.e1.shape == (n + 1, m)
    assert run.cost == pytest.approx(float((run.rollout.e1 ** 2).sum()), rel=1e-14)
    assert run.cost < pb.cost(np.zeros((pb.n_slow, m)))


def test_disturbances_must_have_one_column_per_axis():
    e0 = np.zeros((2, 3))
    with pytest.raises(ValueError, match=r"d1, d2 must both have shape \(N, 3\)"):
        ReplanningProblem(TSM, e0, np.zeros((4, 2)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"e0 must have shape \(2, axes\)"):
        ReplanningProblem(TSM, np.zeros((3, 2)), np.zeros((4, 2)), np.zeros((4, 2)))
