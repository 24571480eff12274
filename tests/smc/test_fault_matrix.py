"""Disturbance observer, fault-matrix observer and the guarded fault-tolerant input."""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from ftcbook.smc.fault_matrix import (
    DisturbanceObserver,
    FaultMatrixObserver,
    SingularFaultMatrixError,
    ThesisExample,
    Variant,
    fault_tolerant_input,
    simulate_example,
)

EX = ThesisExample()


def test_disturbance_observer_error_obeys_its_linear_dynamics():
    """With Theta_hat = Theta the error zeta - zeta_hat follows (A_o - K D) exactly."""
    do = EX.disturbance_observer()
    rng = np.random.default_rng(3)

    def rhs(t, y):
        x, zeta, sigma = y[0:2], y[2:4], y[4:6]
        u = np.sin(t)
        f = EX.A[1] @ x
        gx = EX.g(x[0])
        dx = EX.A @ x + EX.E[:, 0] * (gx * 1.3 * u + EX.D[0] @ zeta)
        return np.concatenate([dx, EX.Ao @ zeta, do.derivative(sigma, x[1:2], f[None],
                                                              np.array([gx * 1.3 * u]))])

    y0 = np.concatenate([rng.normal(size=2), [1.0, 0.0], rng.normal(size=2)])
    sol = solve_ivp(rhs, (0, 10), y0, rtol=1e-10, atol=1e-12, dense_output=True)
    err0 = y0[2:4] - do.estimate(y0[4:6], y0[1:2])[0]
    for t in (2.0, 6.0, 10.0):
        y = sol.sol(t)
        err = y[2:4] - do.estimate(y[4:6], y[1:2])[0]
        assert np.allclose(err, expm(do.error_matrix * t) @ err0, atol=1e-7)
    assert np.allclose(do.l, [[0, 5], [0, 0.5]])  # eq. (4.36)


def test_fault_estimate_converges_on_a_constant_fault():
    """No disturbance, so no disturbance observer: the adaptive law (4.20) alone finds Theta."""
    ex = dataclasses.replace(EX, zeta0=(0.0, 0.0), theta=(1.2, 1.2), reference=(1.0, 1.0),
                             theta_hat0=1.0, t_final=40.0, t_switch=20.0)
    run = simulate_example(ex, [Variant("ftc", use_do=False)], sample_time=None)["ftc"]
    err = np.abs(run.theta_hat - 1.2)
    assert err[0] > 0.19 and err[-1] < 2e-3
    late = run.t > 20
    assert np.all(np.diff(err[late]) <= 1e-9)   # monotone once the transient is over
    assert np.abs(run.x[-1, 0] - 1.0) < 1e-3   # tracking restored under the fault


def test_fault_observer_batch_equals_single_rows():
    fo = EX.fault_observer()
    rng = np.random.default_rng(0)
    xh, x = rng.normal(size=(4, 2)), rng.normal(size=(4, 2))
    u, th, gh, gx, dh = (rng.normal(size=(4, 1)) for _ in range(5))
    xd, td = fo.derivative(xh, x, u, th, gh, gx, dh)
    for b in range(4):
        xd1, td1 = fo.derivative(xh[b], x[b], u[b], th[b], gh[b], gx[b], dh[b])
        assert np.allclose(xd1, xd[b]) and np.allclose(td1, td[b])
        y = EX.C @ (x[b] - xh[b])
        assert np.allclose(td1, u[b] * gx[b] * y)      # eq. (4.38) with C = [2, 3]


def test_fault_tolerant_input_floor_and_errors():
    u, fl = fault_tolerant_input([1.0, 2.0, 3.0], [2.0, 0.01, -0.01], floor=0.1)
    assert np.allclose(u, [0.5, 20.0, -30.0]) and fl.tolist() == [False, True, True]
    u, fl = fault_tolerant_input([1.0], [0.0], floor=0.1)
    assert np.allclose(u, [10.0]) and fl[0]
    with pytest.raises(SingularFaultMatrixError, match="nearly\\) singular"):
        fault_tolerant_input([1.0], [0.0], strict=True)
    with pytest.raises(ValueError, match="floor on \\|theta_hat\\| must be positive"):
        fault_tolerant_input([1.0], [1.0], floor=0.0)
    with pytest.raises(ValueError, match="same shape"):
        fault_tolerant_input([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match="finite"):
        fault_tolerant_input([np.nan], [1.0])


def test_observer_construction_errors():
    with pytest.raises(ValueError, match="Hurwitz"):
        DisturbanceObserver(EX.Ao, EX.D, -EX.K)
    with pytest.raises(ValueError, match="Hurwitz"):
        FaultMatrixObserver(EX.A, EX.E, EX.C, -EX.L)
    with pytest.raises(ValueError, match="shape"):
        FaultMatrixObserver(EX.A, EX.E, [[1.0, 2.0, 3.0]], EX.L)
    with pytest.raises(ValueError, match="distinct"):
        simulate_example(EX, [Variant("a"), Variant("a")])
    with pytest.raises(ValueError, match="divide"):
        simulate_example(EX, sample_time=0.3)


def test_sampled_data_loop_converges_to_the_continuous_one():
    ex = dataclasses.replace(EX, t_final=4.0, t_switch=2.0)
    cont = simulate_example(ex, sample_time=None)
    key = next(iter(cont))
    errs = []
    for h in (4e-3, 2e-3):
        run = simulate_example(ex, sample_time=h)[key]
        errs.append(np.abs(run.x[-1] - cont[key].x[-1]).max())
    assert errs[1] < errs[0] and errs[1] < 2e-2


def test_sample_time_must_put_the_fault_on_a_sample():
    """The sampled loop needs ``t_switch`` on a sample as well as ``t_final``: a step that divides
    ``t_final`` but puts the switch half-way between two samples is refused; one that puts both
    on samples runs on exactly the grid ``0, h, .., t_final``."""
    with pytest.raises(ValueError, match="divide t_final and t_switch"):
        simulate_example(dataclasses.replace(EX, t_final=0.3, t_switch=0.15), sample_time=0.1)
    with pytest.raises(ValueError, match="divide t_final and t_switch"):
        simulate_example(dataclasses.replace(EX, t_final=0.3, t_switch=0.1 + 1e-4),
                         sample_time=0.1)
    run = next(iter(simulate_example(dataclasses.replace(EX, t_final=0.3, t_switch=0.2),
                                     sample_time=0.1).values()))
    np.testing.assert_allclose(run.t, [0.0, 0.1, 0.2, 0.3], rtol=0, atol=1e-15)
