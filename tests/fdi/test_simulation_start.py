"""How the closed-loop FDI simulation starts: ``initial='zero'`` is the run from an explicitly
zero lifted error, estimation errors and pre-history, and the pre-history enters the first
feedback (tau = 2: u_0 = u_bar_0 + K (d_{-1} - z_{-1}))."""

import numpy as np
import pytest

from ftcbook.fdi import example as ex
from ftcbook.fdi import references
from ftcbook.fdi.design import paper_design
from ftcbook.fdi.simulation import simulate_fdi

B, T = 2, 8


@pytest.fixture(scope="module")
def setting():
    design = paper_design(verify=False)
    xbar, ubar = references.circle_reference(ex.A, ex.B, 25.0, 200, T)
    rng = np.random.default_rng(1)
    w = 0.01 * rng.uniform(-1, 1, (B, T, 1))
    eta = 0.01 * rng.uniform(-1, 1, (B, T, design.n_sensors, design.p))
    return design, xbar, ubar, {"w": w, "eta": eta, "eta_fault": np.zeros_like(eta)}


def run(setting, **kw):
    design, xbar, ubar, noise = setting
    return simulate_fdi(design, xbar, ubar, n_trials=B, **noise, **kw)


def explicit(design, pre):
    return {"initial": "random", "z0": np.zeros((B, design.n * design.tau)),
            "xtilde0": np.zeros((B, design.n_sensors, design.n)), "prehistory": pre}


def test_zero_start_is_the_explicit_zero_state(setting):
    design = setting[0]
    assert design.tau == 2
    zero = run(setting, initial="zero")
    given = run(setting, **explicit(design, np.zeros((B, design.tau - 1, design.n))))
    for name in ("x", "xhat", "u", "y", "flagged", "selected", "window", "no_healthy"):
        np.testing.assert_array_equal(getattr(zero, name), getattr(given, name), err_msg=name)
    np.testing.assert_array_equal(zero.residual[:, design.tau:], given.residual[:, design.tau:])
    np.testing.assert_array_equal(zero.x[:, 0], np.broadcast_to(setting[1][0], (B, design.n)))


def test_the_prehistory_enters_the_first_feedback(setting):
    design = setting[0]
    d = np.array([0.02, -0.01])
    zero = run(setting, initial="zero")
    shifted = run(setting, **explicit(design, np.broadcast_to(d, (B, 1, design.n))))
    np.testing.assert_allclose(shifted.u[:, 0] - zero.u[:, 0], np.tile(design.K @ d, (B, 1)),
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(shifted.x[:, 0], zero.x[:, 0])
    assert np.abs(shifted.x[:, 1] - zero.x[:, 1]).max() > 1e-6
    # an older tracking error z_{-1} (second block of zeta_0, newest first) is subtracted
    z_old = np.array([0.005, 0.03])
    start = explicit(design, np.broadcast_to(d, (B, 1, design.n)))
    start["z0"] = np.tile(np.concatenate([np.zeros(design.n), z_old]), (B, 1))
    both = run(setting, **start)
    np.testing.assert_allclose(both.u[:, 0] - zero.u[:, 0],
                               np.tile(design.K @ (d - z_old), (B, 1)), rtol=1e-12, atol=1e-15)
