"""Exact disjointness: separating hyperplanes of zonotopes, Farkas certificates of points and
segments outside polytopes; hand-worked values, 1e-13 margins, float cross-checks."""

import numpy as np
import pytest
from flint import fmpq, fmpq_mat
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from ftcbook.rigor.polytope import ExactPolytope, prove_point_outside, prove_segment_outside
from ftcbook.rigor.rationals import fmpq_matrix
from ftcbook.rigor.separation import prove_disjoint
from ftcbook.sets.zonotope import Zonotope

SEEDS = st.integers(0, 2**32 - 1)
FAST = settings(max_examples=25, deadline=None)
BOX = Zonotope([0.0, 0.0], np.eye(2))
H_BOX, h_BOX = np.vstack([np.eye(2), -np.eye(2)]), np.ones(4)
DELTA = 2.0 ** -43  # ~1.1e-13


def exact_member(Z, x):
    """Whether the exact point ``x`` lies in the planar zonotope with 2 generators (solve)."""
    G, c = fmpq_matrix(Z.generators, "G"), fmpq_matrix(Z.center[:, None], "c")
    xi = G.solve(fmpq_mat(2, 1, x) - c)
    return all(abs(xi[i, 0]) <= 1 for i in range(2))


def test_hand_worked_gap():
    """``Z2 = (3, 0) + [[1, 1/2], [0, 1/2]] B``: ``min_{Z2} x_1 = 3 - 1 - 1/2 = 3/2``,
    ``max_{box} x_1 = 1``, so the gap along ``a = (1, 0)`` is exactly 1/2."""
    Z2 = Zonotope([3.0, 0.0], [[1.0, 0.5], [0.0, 0.5]])
    v = prove_disjoint(BOX, Z2, [1.0, 0.0])
    assert v.proved and v.margin == fmpq(1, 2) and v.witness["distance"] == 0.5
    lp = prove_disjoint(BOX, Z2)  # normal from HiGHS, gap re-checked exactly
    assert lp.proved and 0 < lp.witness["distance"] <= 0.5  # true distance: 1/2
    bad = prove_disjoint(BOX, Z2, [1.0, 1.0])  # h_box = 2, min_{Z2} = 3 - 2 = 1: gap -1
    assert bad.status == "undecided" and bad.margin == -1


def test_overlap_and_touching_are_refuted_with_an_exact_point():
    over = Zonotope([1.5, 0.3], [[1.0, 0.5], [0.0, 0.5]])
    touch = Zonotope([2.5, 0.0], [[1.0, 0.5], [0.0, 0.5]])  # meets the box on x_1 = 1
    for Z in (over, touch):
        v = prove_disjoint(BOX, Z)
        assert v.refuted
        x = v.witness["point"]
        assert all(abs(xi) <= 1 for xi in x) and exact_member(Z, x)


def test_gap_of_1e13():
    near = Zonotope([2.5 + 2 * DELTA, 0.0], [[1.0, 0.5], [0.0, 0.5]])
    v = prove_disjoint(BOX, near, [1.0, 0.0])
    assert v.proved and v.margin == fmpq(2) * fmpq(*DELTA.as_integer_ratio())
    far = Zonotope([2.5 - 2 * DELTA, 0.0], [[1.0, 0.5], [0.0, 0.5]])
    assert not prove_disjoint(BOX, far, [1.0, 0.0]).proved
    assert prove_disjoint(BOX, far).refuted


@FAST
@given(SEEDS, st.sampled_from([2, 3]))
def test_random_gaps_match_float(seed, n):
    rng = np.random.default_rng(seed)
    Z1 = Zonotope(rng.normal(size=n), rng.normal(size=(n, 5)))
    Z2 = Zonotope(rng.normal(size=n) * 4, rng.normal(size=(n, 7)))
    a = rng.normal(size=n)
    v = prove_disjoint(Z1, Z2, a)
    f = (Z2.center @ a - np.abs(a @ Z2.generators).sum()) - (Z1.center @ a
                                                            + np.abs(a @ Z1.generators).sum())
    assert abs(float(v.margin) - f) <= 1e-13 * (1 + abs(f))
    if abs(f) > 1e-9:
        assert v.proved == (f > 0)
    lp = prove_disjoint(Z1, Z2)
    # disjoint iff the float LP's optimum is positive; when it is clear, the verdicts agree
    if f > 1e-9:
        assert lp.proved and lp.margin > 0


def test_point_outside():
    v = prove_point_outside(H_BOX, h_BOX, [2.0, 0.5])
    assert v.proved and v.margin == 1 and v.witness["y"][0] == 1
    inside = prove_point_outside(H_BOX, h_BOX, [1.0, -1.0])  # a vertex: in P
    assert inside.refuted and inside.witness["point"] == [1, -1]
    off = prove_point_outside(H_BOX, h_BOX, [1.0 + DELTA, 0.0])
    assert off.proved and off.margin == fmpq(*DELTA.as_integer_ratio())


def test_segment_hand_worked():
    """``p = (2, -3)``, ``q = (3, 2)``: rows ``x_1 <= 1`` and ``-x_2 <= 1`` combine with
    ``y = (5, 0, 0, 1)`` into ``f = 7`` at both ends; ``||H^T y||_1 = 6``: distance >= 7/6, which
    is the true inf-distance (at ``t = 1/6``, ``x = (13/6, -13/6)``)."""
    v = prove_segment_outside(H_BOX, h_BOX, [2.0, -3.0], [3.0, 2.0])
    assert v.proved and v.margin == fmpq(7, 6)
    assert v.witness["y"] == [5, 0, 0, 1] and v.witness["f0"] == v.witness["f1"] == 7
    cross = prove_segment_outside(H_BOX, h_BOX, [2.0, -3.0], [-3.0, 2.0])
    assert cross.refuted and cross.witness["t"] == fmpq(2, 5)
    assert cross.witness["point"] == [0, -1]


def test_segment_past_a_corner_by_1e13():
    """``x_1 + x_2 = 2 + d`` misses the box iff ``d > 0``; the certificate needs both rows."""
    for d, proved in ((DELTA, True), (0.0, False), (-DELTA, False)):
        p, q = [3.0, -1.0 + d], [-1.0 + d, 3.0]
        v = prove_segment_outside(H_BOX, h_BOX, p, q)
        assert v.proved == proved
        if proved:
            assert v.margin == fmpq(*DELTA.as_integer_ratio()) / 2
            y = v.witness["y"]
            assert y[0] == y[1] > 0 and y[2] == y[3] == 0


def test_supplied_certificates():
    P = ExactPolytope(H_BOX, h_BOX)
    p, q = [2.0, 0.5], [0.5, 2.0]
    good = P.segment_outside(p, q, y=[1.0, 1.0, 0.0, 0.0])
    assert good.proved and good.witness["y"] == [1, 1, 0, 0] and good.margin == fmpq(1, 4)
    half = P.segment_outside(p, q, y=[0.5, 0.5, 0.0, 0.0])  # same certificate, f halved
    assert half.witness["f0"] == half.witness["f1"] == fmpq(1, 4) and half.margin == fmpq(1, 4)
    bad = P.segment_outside(p, q, y=[1.0, 0.0, 0.0, 0.0])  # f(1) = -1/2 < 0
    assert bad.proved and bad.witness["supplied_failed"]
    with pytest.raises(ValueError, match="y must be >= 0"):
        P.segment_outside(p, q, y=[1.0, -1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="y must have shape"):
        P.segment_outside(p, q, y=[1.0, 1.0])


@FAST
@given(SEEDS)
def test_random_segments_match_an_lp(seed):
    """Exact verdicts against HiGHS: the LP ``max s : H x(t) + s 1 <= h, t in [0, 1]`` has
    ``s* < 0`` iff the segment misses P; a dual certificate from the LP is accepted."""
    rng = np.random.default_rng(seed)
    H = rng.normal(size=(8, 2))
    h = rng.uniform(0.5, 1.5, 8)
    p, q = rng.normal(size=2) * 2, rng.normal(size=2) * 2
    v = prove_segment_outside(H, h, p, q)
    res = linprog([0, -1], A_ub=np.column_stack([H @ (q - p), np.ones(8)]), b_ub=h - H @ p,
                  bounds=[(0, 1), (None, None)], method="highs")
    assert res.status == 0
    s = -res.fun
    if abs(s) > 1e-9:
        assert v.proved == (s < 0)
    if v.proved:
        dual = linprog(np.ones(8), A_ub=-np.vstack([H @ p - h, H @ q - h]), b_ub=[-1, -1],
                       bounds=[(0, None)] * 8, method="highs")
        assert dual.status == 0
        w = prove_segment_outside(H, h, p, q, y=dual.x)
        assert w.proved and not w.witness.get("supplied_failed", False)
        # the margin bounds the inf-distance from below: LP over (t, x, r), min r
        d = q - p
        A_ub = np.block([[d[:, None], -np.eye(2), -np.ones((2, 1))],
                         [-d[:, None], np.eye(2), -np.ones((2, 1))],
                         [np.zeros((8, 1)), H, np.zeros((8, 1))]])
        dist = linprog([0, 0, 0, 1], A_ub=A_ub, b_ub=np.r_[-p, p, h],
                       bounds=[(0, 1), (None, None), (None, None), (0, None)], method="highs")
        assert dist.status == 0
        assert float(v.margin) <= dist.fun + 1e-12 and float(w.margin) <= dist.fun + 1e-12


def test_separation_bad_input():
    with pytest.raises(ValueError, match="Z1 must be a Zonotope"):
        prove_disjoint("box", BOX)
    with pytest.raises(ValueError, match="same dimension"):
        prove_disjoint(BOX, Zonotope.from_box([1.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="normal must have shape"):
        prove_disjoint(BOX, BOX, [1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="normal must be finite"):
        prove_disjoint(BOX, BOX, [np.nan, 0.0])
    with pytest.raises(ValueError, match="H must be finite"):
        ExactPolytope([[np.nan, 0.0]], [1.0])
    with pytest.raises(ValueError, match="h must have shape"):
        ExactPolytope(H_BOX, [1.0, 1.0])
    with pytest.raises(ValueError, match="p must have shape"):
        prove_point_outside(H_BOX, h_BOX, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="q must be finite"):
        prove_segment_outside(H_BOX, h_BOX, [1.0, 2.0], [np.inf, 0.0])


def _exact_segment_misses(H, h, p, q):
    """Whether ``{t in [0, 1] : H (p + t (q - p)) <= h}`` is empty, in Fractions of the floats."""
    from fractions import Fraction as Fr

    lo, hi = Fr(0), Fr(1)
    for row, hi_i in zip(H, h, strict=True):
        a = sum(Fr(x) * Fr(y) for x, y in zip(row, p, strict=True)) - Fr(hi_i)   # value at 0
        b = sum(Fr(x) * (Fr(y1) - Fr(y0)) for x, y0, y1 in zip(row, p, q, strict=True))
        if b == 0:
            if a > 0:
                return True
        elif b > 0:
            hi = min(hi, -a / b)
        else:
            lo = max(lo, -a / b)
    return lo > hi


def test_exact_interval_decides_random_segments_without_a_certificate():
    """No multipliers supplied: the exact ``t``-interval alone decides, as the interval computed
    here in Fractions does; a proof's certificate is positive at both ends."""
    rng = np.random.default_rng(11)
    verdicts = []
    for _ in range(60):
        H = rng.normal(size=(6, 2))
        h = rng.uniform(0.5, 1.5, 6)
        p, q = rng.normal(size=2) * 2, rng.normal(size=2) * 2
        v = ExactPolytope(H, h).segment_outside(p, q)
        assert v.proved == _exact_segment_misses(H, h, p, q)
        if v.proved:
            assert v.witness["f0"] > 0 and v.witness["f1"] > 0
        verdicts.append(v.proved)
    assert 10 < sum(verdicts) < 50                    # both outcomes are exercised


def test_row_violated_along_the_segment_gives_a_unit_certificate():
    """``p = (2, -1/2)``, ``q = (2, 1/2)`` violate ``x_1 <= 1`` by 1 all along: ``y = e_1``,
    ``f = 1`` at both ends, margin 1; the point ``(3, 2)`` violates ``x_1 <= 1`` by 2 and
    ``x_2 <= 1`` by 1: the larger (normalised) violation is the certificate, ``f = 2``."""
    P = ExactPolytope(H_BOX, h_BOX)
    v = P.segment_outside([2.0, -0.5], [2.0, 0.5])
    assert v.proved and v.witness["y"] == [1, 0, 0, 0]
    assert v.witness["f0"] == v.witness["f1"] == 1 and v.margin == 1
    pt = P.segment_outside([3.0, 2.0], [3.0, 2.0])
    assert pt.witness["y"] == [1, 0, 0, 0] and pt.witness["f0"] == 2 and pt.margin == 2
