"""The tail construction of mrpi_outer proved exactly (ftcbook.rigor.tail)."""

import dataclasses

import numpy as np
import pytest

from ftcbook.rigor.invariance import prove_rpi
from ftcbook.rigor.tail import prove_tail_construction
from ftcbook.sets.invariance import AUX_ALPHA, mrpi_outer
from ftcbook.sets.zonotope import Zonotope

A3 = np.array([[0.6, 0.2, 0.0], [-0.1, 0.5, 0.3], [0.0, 0.1, 0.4]])
B3 = np.array([[1.0], [0.5], [0.0]])                    # rank 1 in R^3: the tail method


def system(center=0.0):
    W = Zonotope(np.array([center]), np.array([[0.2]]))
    return A3, W, B3, mrpi_outer(A3, W, 1e-4, B=B3)


def test_small_system_is_proved_and_the_float_set_is_within_delta():
    A, W, B, res = system()
    assert res.method == "rkkm2005+tail"
    v = prove_tail_construction(A, W, B, res)
    assert v.proved and v.margin > 0 and float(v.witness["a"]) <= AUX_ALPHA
    assert float(v.witness["delta"]) < 1e-12            # rounding and merging only
    assert float(v.witness["eps_exact"]) == pytest.approx(res.eps, rel=1e-12)
    # independent check, feasible here (few generators in R^3): the float set itself is RPI up
    # to an inflation of the order of delta
    rpi = prove_rpi(A, W, Zonotope(res.Omega.center, res.Omega.generators * (1 + 1e-9)), B=B)
    assert rpi.proved


def test_reachable_errors_lie_in_the_enlarged_float_set():
    """F_inf is inside Omega (+) box(delta): trajectories driven by the disturbance's extreme
    values from 0 stay in it (support-function membership on many directions is necessary;
    here the exact facets of the 3-D set decide it)."""
    A, W, B, res = system()
    v = prove_tail_construction(A, W, B, res)
    d = float(v.witness["delta"])
    H, h = res.Omega.halfspaces()
    slack = h + np.abs(H).sum(axis=1) * d + 1e-12
    rng = np.random.default_rng(4)
    x = np.zeros((300, 3))
    for _ in range(60):
        x = x @ A.T + (rng.choice([-0.2, 0.2], size=(300, 1)) @ B.T)
        assert (x @ H.T <= slack).all()


def test_a_shrunk_result_is_caught_by_delta():
    """A set 1 % too small cannot contain the construction: delta grows to the 1 % it lost."""
    A, W, B, res = system()
    small = dataclasses.replace(res, Omega=Zonotope(res.Omega.center,
                                                    0.99 * res.Omega.generators))
    v = prove_tail_construction(A, W, B, small)
    lost = 0.01 * np.abs(res.Omega.generators).sum(axis=1).max()
    assert float(v.witness["delta"]) >= 0.9 * lost


def test_shifted_disturbance_moves_the_centre_exactly():
    A, W, B, res = system(center=0.05)
    v = prove_tail_construction(A, W, B, res)
    assert v.proved and float(v.witness["delta"]) < 1e-12
    moved = dataclasses.replace(res, Omega=res.Omega + np.array([1e-6, 0.0, 0.0]))
    assert float(prove_tail_construction(A, W, B, moved).witness["delta"]) >= 1e-6 - 1e-12


def test_a_float_alpha_below_the_exact_one_is_replaced_by_the_exact_one():
    A, W, B, res = system()
    low = dataclasses.replace(res, alpha=res.alpha * (1 - 1e-9))
    v = prove_tail_construction(A, W, B, low)
    assert v.proved and v.witness["a"] == v.witness["alpha_exact"]
    assert float(v.witness["a"]) > low.alpha


def test_refuses_results_of_the_other_method():
    A = np.array([[0.5, 0.1], [0.0, 0.4]])
    W = Zonotope.from_box([0.1, 0.1])
    res = mrpi_outer(A, W, 1e-3)
    with pytest.raises(ValueError, match="rkkm2005\\+tail"):
        prove_tail_construction(A, W, np.eye(2), res)
    _, W3, B, tail = system()
    with pytest.raises(ValueError, match="no s_x <= 0"):
        prove_tail_construction(A3, W3, B, tail, max_sx=0)
