"""The exact layer under every proof: floats as rationals, outward rounding, the Verdict."""

import math

import numpy as np
import pytest
from flint import arb, ctx, fmpq, fmpq_mat
from hypothesis import given, settings
from hypothesis import strategies as st

from ftcbook.rigor import NotProved, Verdict, all_of
from ftcbook.rigor.rationals import dyadic, fmpq_matrix, primitive
from ftcbook.rigor.verdict import arb_bounds, enclose, exact_fraction, float_down, float_up

FLOATS = st.floats(allow_nan=False, allow_infinity=False, width=64)


@given(st.lists(FLOATS, min_size=1, max_size=12))
def test_dyadic_holds_each_float_exactly(xs):
    d = dyadic(np.array(xs), "x")
    assert d.to_fmpq() == [fmpq(*x.as_integer_ratio()) for x in xs]


@settings(max_examples=30)
@given(st.integers(0, 2**32 - 1))
def test_dyadic_products_and_sums_are_exact(seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(3, 4)) * 10.0 ** rng.integers(-30, 30, size=(3, 4))
    B = rng.normal(size=(4, 2)) * 10.0 ** rng.integers(-30, 30, size=(4, 2))
    C = rng.normal(size=(3, 2))
    exact = fmpq_matrix(A, "A") * fmpq_matrix(B, "B") - fmpq_matrix(C, "C")
    assert (dyadic(A, "A") @ dyadic(B, "B") - dyadic(C, "C")).to_fmpq() == exact


def test_outward_rounding_brackets_the_rational():
    q = fmpq(1, 3)
    lo, hi = enclose(q)
    assert exact_fraction(lo) < q < exact_fraction(hi)
    assert math.nextafter(lo, math.inf) == hi
    assert enclose(fmpq(3, 4)) == (0.75, 0.75)
    assert float_down(fmpq(-1, 3)) == -float_up(fmpq(1, 3))
    huge = fmpq(10) ** 400
    assert float_up(huge) == math.inf and float_down(huge) == float(np.finfo(float).max)
    assert float_down(-huge) == -math.inf and float_up(-huge) == -float(np.finfo(float).max)


def test_arb_bounds_enclose_sqrt2():
    old = ctx.prec
    try:
        ctx.prec = 200
        lo, hi = arb_bounds(arb(2).sqrt())
    finally:
        ctx.prec = old
    assert exact_fraction(lo) ** 2 < 2 < exact_fraction(hi) ** 2
    assert math.nextafter(lo, math.inf) == hi


def test_primitive_directions():
    assert primitive([6, -9, 0]) == (2, -3, 0)
    assert primitive([-6, 9]) == (2, -3)
    assert primitive([0, 0]) is None


def test_fmpq_matrix_refuses_nan_and_shapes():
    with pytest.raises(ValueError, match="A must be finite"):
        fmpq_matrix([[1.0, np.nan]], "A")
    with pytest.raises(ValueError, match="A must have shape"):
        fmpq_matrix([1.0, 2.0], "A")
    assert fmpq_matrix([[0.1]], "A") == fmpq_mat(1, 1, [fmpq(3602879701896397,
                                                                 36028797018963968)])


def test_verdict_rules():
    with pytest.raises(ValueError, match="status"):
        Verdict("maybe", "x")
    with pytest.raises(ValueError, match="undecided verdict must say why"):
        Verdict("undecided", "x")
    with pytest.raises(ValueError, match="lo <= hi"):
        Verdict("proved", "x", bounds=(1.0, 0.0))
    with pytest.raises(ValueError, match="margin must be an fmpq"):
        Verdict("proved", "x", margin=0.5)
    v = Verdict("proved", "x", witness={"a": 1})
    with pytest.raises(TypeError):
        v.witness["a"] = 2
    assert v.require() is v
    with pytest.raises(NotProved, match="refuted: y"):
        Verdict("refuted", "y").require()


def test_all_of_is_a_conjunction():
    p = Verdict("proved", "a", margin=fmpq(1), bounds=(1.0, 1.0), seconds=1.0)
    q = Verdict("proved", "b", margin=fmpq(1, 2), bounds=(0.5, 0.5), seconds=2.0)
    u = Verdict("undecided", "c", precision_bits=53, needed_bits=120, note="ball too wide")
    r = Verdict("refuted", "d")
    both = all_of("a and b", [p, q])
    assert both.proved and both.margin == fmpq(1, 2) and both.seconds == 3.0
    assert all_of("x", [p, u]).status == "undecided"
    assert all_of("x", [p, u]).needed_bits == 120
    assert all_of("x", [p, u, r]).refuted
    with pytest.raises(ValueError, match="must not be empty"):
        all_of("x", [])
