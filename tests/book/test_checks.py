"""The shared validation layer (issue 15, item 3): each helper refuses NaN, infinity, wrong
shapes, bools and unknown names with a message that names the argument."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftcbook.book import checks, probes


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_positive_and_nonnegative_follow_their_definitions(x):
    ok = math.isfinite(x)
    if ok and x > 0:
        assert checks.positive(x, "x") == x
    else:
        with pytest.raises(ValueError, match="x must be a positive finite number"):
            checks.positive(x, "x")
    if ok and x >= 0:
        assert checks.nonnegative(x, "x") == x
    else:
        with pytest.raises(ValueError, match="x must be a non-negative finite number"):
            checks.nonnegative(x, "x")


@given(st.one_of(st.integers(-5, 5), st.floats(-5, 5),
                 st.sampled_from([math.nan, math.inf, -math.inf])))
def test_integer_accepts_integral_values_in_range_only(x):
    integral = isinstance(x, int) or (math.isfinite(x) and x == int(x))
    if integral and 0 <= x <= 3:
        assert checks.integer(x, "n", 0, 3) == int(x)
    else:
        with pytest.raises(ValueError, match="n must be an integer"):
            checks.integer(x, "n", 0, 3)


@pytest.mark.parametrize("bad", [True, np.bool_(False), "3", None, [1], np.ones(2)])
def test_integer_and_scalars_refuse_other_types(bad):
    with pytest.raises(TypeError, match="n must be an integer"):
        checks.integer(bad, "n")
    with pytest.raises(TypeError, match="v must be a real number"):
        checks.positive(bad, "v")
    assert checks.integer(np.int64(4), "n", 1) == 4 and checks.integer(2.0, "n") == 2


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=1, max_size=6))
def test_finite_vector_refuses_any_non_finite_entry(values):
    if all(math.isfinite(v) for v in values):
        np.testing.assert_array_equal(checks.finite_vector(values, "v"), values)
    else:
        with pytest.raises(ValueError, match="v must be finite"):
            checks.finite_vector(values, "v")


def test_shapes_and_emptiness():
    assert checks.finite_matrix(np.eye(3), (3, None), "M").shape == (3, 3)
    with pytest.raises(ValueError, match=r"M must have shape \(2, n\); got \(3, 3\)"):
        checks.finite_matrix(np.eye(3), (2, None), "M")
    with pytest.raises(ValueError, match=r"v must have shape \(3,\)"):
        checks.finite_vector([1.0, 2.0], "v", 3)
    with pytest.raises(ValueError, match="v must not be empty"):
        checks.finite_vector([], "v")
    assert checks.finite_array([], "v", nonempty=False).size == 0
    with pytest.raises(TypeError, match="v must be numeric"):
        checks.finite_array("abc", "v")
    with pytest.raises(TypeError, match="v must be an array of real numbers"):
        checks.finite_array([1.0, "a"], "v")


def test_choice_lists_the_choices():
    assert checks.choice("lp", ("lp", "qp"), "method") == "lp"
    with pytest.raises(ValueError, match="method must be one of 'lp', 'qp'; got 'sdp'"):
        checks.choice("sdp", ("lp", "qp"), "method")
    with pytest.raises(TypeError, match="method must be one of"):
        checks.choice(3, ("lp", "qp"), "method")


def test_interval_ends():
    assert checks.in_interval(0.5, "s", 0, 1, (False, False)) == 0.5
    for bad in (0.0, 1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match=r"s must be a finite number in \(0, 1\)"):
            checks.in_interval(bad, "s", 0, 1, (False, False))
    assert checks.in_interval(1.0, "s", 0, 1) == 1.0


def test_system_exit_becomes_a_named_error():
    with pytest.raises(checks.SolverExit, match="IPOPT tried to stop the process"), \
            checks.no_system_exit("IPOPT"):
        raise SystemExit("assertion failed")
    with checks.no_system_exit("IPOPT"):
        pass


def test_probe_classifies_outcomes():
    """The harness of the validation tests can fail: it tells clear from poor and accepted."""
    assert probes.probe(lambda: checks.positive(math.nan, "x")) == "clear"
    assert probes.probe(lambda: 1.0) == "accepted"
    assert probes.probe(lambda: np.linalg.inv(np.zeros((2, 2)))).startswith("poor: LinAlgError")
    assert probes.probe(lambda: [][1]).startswith("poor: IndexError")
    assert probes.probe(lambda: np.zeros(0).max()).startswith("poor: ValueError from numpy")

    def leaks():
        raise SystemExit(1)

    assert probes.probe(leaks).startswith("poor: SystemExit")


def test_bad_calls_replace_one_argument_at_a_time():
    seen = []
    calls = probes.bad_calls(lambda a, n: seen.append((a, n)), {"a": [1.0, 2.0], "n": 3},
                             {"a": "array-text", "n": "count"})
    labels = [label.rsplit(".", 1)[-1] for label, _ in calls]
    assert "<lambda>(a=nan)" in labels and "<lambda>(a=text)" not in labels
    assert len(labels) == 4 + len(probes.BAD_INPUTS["count"](3))
    for _, call in calls:
        call()
    assert all(n == 3 for a, n in seen[:4]) and all(a == [1.0, 2.0] for a, n in seen[4:])
    assert np.shape(seen[3][0]) == (3,)  # one entry too many


def test_instance_names_the_expected_type():
    assert checks.instance(3, int, "n") == 3
    assert checks.instance(2.0, (int, float), "x") == 2.0
    with pytest.raises(TypeError, match="plant must be a dict; got list"):
        checks.instance([], dict, "plant")
    with pytest.raises(TypeError, match="x must be a int or float; got str"):
        checks.instance("a", (int, float), "x")


def test_marked_turns_recorded_gaps_into_strict_xfails():
    calls = [("a", lambda: 1), ("b", lambda: 2)]
    params = probes.marked(calls, {"b": "argued"})
    assert [p.id for p in params] == ["a", "b"] and not params[0].marks
    (mark,) = params[1].marks
    assert mark.name == "xfail" and mark.kwargs == {"strict": True, "reason": "argued"}
    with pytest.raises(ValueError, match=r"gaps name no probe: \['c'\]"):
        probes.marked(calls, {"c": "stale"})


def test_interval_includes_both_ends_by_default():
    assert [probes.probe(lambda v=v: checks.in_interval(v, "s", 0, 1)) for v in (0.0, 1.0)] == \
        ["accepted", "accepted"]
    assert checks.in_interval(0.0, "s", 0, 1) == 0.0 and checks.in_interval(1.0, "s", 0, 1) == 1.0
    with pytest.raises(ValueError, match=r"s must be a finite number in \[0, 1\]"):
        checks.in_interval(-1e-12, "s", 0, 1)


def test_bad_positive_values_tell_positive_from_nonnegative():
    """The probes of a positive argument include the boundary zero, so a check that accepts 0
    (``nonnegative`` in the place of ``positive``) is found; ``positive`` refuses them all."""
    bad = probes.BAD_INPUTS["positive"](2.0)
    assert all(probes.probe(lambda v=v: checks.positive(v, "x")) == "clear" for v in bad.values())
    accepted = [k for k, v in bad.items()
                if probes.probe(lambda v=v: checks.nonnegative(v, "x")) == "accepted"]
    assert accepted == ["zero"]
