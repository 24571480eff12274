"""Lower bounds on the support of every RPI set, and their minimum over observer poles."""

from __future__ import annotations

import numpy as np
import pytest

from ftcbook.control.linear_design import observer_gain
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.fdi.figure_scale import (
    PRINTED_AXES,
    fig2_scales,
    smallest_halfwidth_over_poles,
    support_lower_bound,
)
from ftcbook.sets.zonotope import Zonotope


@pytest.fixture(scope="module")
def design():
    return paper_design(verify=False)


def test_scalar_geometric_sum():
    D = Zonotope.from_box([1.0])
    for s in (1, 5, 40):
        got = support_lower_bound([[0.5]], [[1.0]], D, [[1.0], [-1.0]], terms=s)
        assert got == pytest.approx([2 * (1 - 0.5 ** s)] * 2, rel=1e-12)


def test_offset_disturbance_shifts_the_bound():
    D = Zonotope.from_box([1.0], center=[0.5])
    got = support_lower_bound([[0.5]], [[1.0]], D, [[1.0], [-1.0]], terms=60)
    assert got == pytest.approx([2 + 1, 2 - 1], rel=1e-12)     # centre 0.5 / (1 - 0.5) = 1


def test_bound_lies_just_below_the_certified_sets(design):
    D = np.array([[1.0, 0.0], [0.0, 1.0], [0.6, -0.8]])
    for i, S in enumerate(design.estimation):
        F = design.A - design.L[i] @ design.C[i]
        G = np.hstack([-design.L[i], design.E])
        lb = support_lower_bound(F, G, design.V[i].cartesian_product(design.W), D)
        h = S.Omega.support(D)
        assert np.all(lb <= h + 1e-12) and np.all(h - lb <= S.eps + 1e-12)


def test_grid_minimum_over_poles(design):
    C, V, W = ex.C[1], design.V[1], design.W
    best, poles = smallest_halfwidth_over_poles(ex.A, C, ex.E, V, W, [1.0, 0.0], (0.9, 0.95),
                                                n_grid=2)
    corners = {}
    for p in [(0.9, 0.9), (0.9, 0.95), (0.95, 0.95)]:
        L = observer_gain(ex.A, C, p)
        corners[p] = support_lower_bound(ex.A - L @ C, np.hstack([-L, ex.E]),
                                         V.cartesian_product(W), [1.0, 0.0])[0]
    assert best == pytest.approx(min(corners.values()), rel=1e-12)
    assert tuple(poles) == min(corners, key=corners.get)
    finer, _ = smallest_halfwidth_over_poles(ex.A, C, ex.E, V, W, [1.0, 0.0], (0.9, 0.95),
                                             n_grid=6)
    assert finer <= best + 1e-12


def test_bad_input_is_refused():
    D = Zonotope.from_box([1.0])
    with pytest.raises(ValueError, match="stable"):
        support_lower_bound([[1.0]], [[1.0]], D, [[1.0]])
    with pytest.raises(ValueError, match="G must have shape"):
        support_lower_bound([[0.5]], [[1.0, 2.0]], D, [[1.0]])
    with pytest.raises(ValueError, match="directions must be finite"):
        support_lower_bound([[0.5]], [[1.0]], D, [[np.inf]])
    with pytest.raises(ValueError, match="pole_range"):
        smallest_halfwidth_over_poles(ex.A, ex.C[0], ex.E, D, D, [1.0, 0.0], (0.95, 0.9))


def test_fig2_scales_of_the_example(design):
    sc = fig2_scales(design, sensor=1)
    assert sc["lower"] <= sc["halfwidth"] <= sc["lower"] + design.estimation[1].eps
    assert sc["best"] <= sc["lower"] + 1e-12           # the printed gain's poles are in range
    assert sc["best"] > PRINTED_AXES["2a"][0][1]       # no admissible gain fits Fig. 2a
    lo, hi = design.tracking_star.interval_hull()
    assert np.allclose(sc["projections"], hi, atol=1e-12)
    assert np.all(sc["projection_lower"] <= sc["projections"] + 1e-12)
    with pytest.raises(ValueError, match="sensor"):
        fig2_scales(design, sensor=3)
