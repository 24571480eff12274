"""Delayed static feedback of eq. (7): extended system, LMI design, direct minimisation."""

import numpy as np
import pytest

from ftcbook.fdi import example as ex
from ftcbook.fdi.delayed_feedback import (
    InfeasibleDesign,
    extended_system,
    lmi_delayed_feedback,
    minimise_delayed_loop_radius,
)
from ftcbook.fdi.lifted import delayed_loop_spectral_radius as delayed_loop_radius


def test_extended_system_reproduces_the_delayed_recursion():
    rng = np.random.default_rng(0)
    Ae, Be, Ce = extended_system(ex.A, ex.B, 3)
    z = [rng.normal(size=2) for _ in range(3)]            # z_{k-2}, z_{k-1}, z_k
    zeta = np.concatenate(z[::-1])
    for _ in range(5):
        z.append(ex.A @ z[-1] - ex.B @ ex.K @ z[-3])        # eq. (7) without noise, tau = 3
        zeta = (Ae + Be @ ex.K @ Ce) @ zeta
        np.testing.assert_allclose(zeta, np.concatenate(z[-1:-4:-1]), atol=1e-12)


def test_paper_gain_stabilises_the_delayed_loop():
    assert delayed_loop_radius(ex.A, ex.B, ex.K, ex.TAU) < 1


def test_lmi_certifies_a_gain_where_it_can():
    A = 0.5 * np.eye(2)
    d = lmi_delayed_feedback(A, np.eye(2), 2, rho=0.9)
    assert d.spectral_radius < 0.9
    assert np.isclose(d.spectral_radius, delayed_loop_radius(A, np.eye(2), d.K, 2))


def test_lmi_is_infeasible_for_the_paper_plant():
    # Below the open loop's radius 1 the solver proves infeasibility; at rho = 1 (the boundary
    # of the feasible set) it may fail numerically instead, which is reported, not a certificate.
    with pytest.raises(InfeasibleDesign, match="is infeasible for rho = 0.95"):
        lmi_delayed_feedback(ex.A, ex.B, ex.TAU, rho=0.95)
    with pytest.raises(InfeasibleDesign, match="no K is certified"):
        lmi_delayed_feedback(ex.A, ex.B, ex.TAU, rho=1.0)


def test_direct_minimisation_beats_the_paper_gain():
    K, r = minimise_delayed_loop_radius(ex.A, ex.B, ex.TAU, [ex.K])
    assert r < delayed_loop_radius(ex.A, ex.B, ex.K, ex.TAU)
    assert np.isclose(r, delayed_loop_radius(ex.A, ex.B, K, ex.TAU))


def test_bad_input():
    with pytest.raises(ValueError, match="positive integer"):
        extended_system(ex.A, ex.B, 0)
    with pytest.raises(ValueError, match="start gains"):
        minimise_delayed_loop_radius(ex.A, ex.B, 2, [np.zeros((3, 2))])
    with pytest.raises(ValueError, match="rows"):
        extended_system(ex.A, np.zeros((3, 2)), 2)


def test_lmi_gain_stabilises_an_unstable_scalar_plant_by_hand():
    """``z+ = 1.2 z - K z`` (tau = 1): the loop's pole is ``1.2 - K``; the certified gain must
    put it inside ``rho = 0.5``, i.e. ``0.7 < K < 1.7`` (the LMI's sign of the feedback term
    decides whether it finds ``K`` or ``-K``)."""
    d = lmi_delayed_feedback([[1.2]], [[1.0]], 1, rho=0.5)
    assert 0.7 < d.K[0, 0] < 1.7
    assert np.isclose(d.spectral_radius, abs(1.2 - d.K[0, 0]))


def test_design_record_is_frozen():
    """A design is a result: its fields cannot be reassigned."""
    import dataclasses

    d = lmi_delayed_feedback(0.5 * np.eye(2), np.eye(2), 2, rho=0.9)
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.K = np.zeros((2, 2))
