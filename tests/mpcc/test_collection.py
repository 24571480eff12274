"""The MacMPEC collection (``data/mpcc/macmpec.json``) and its loader / builder (issue 16).

The parser must accept its small grammar and refuse everything else; every transcribed problem
must build with the numbers of variables and pairs of its AMPL model (the MacMPEC table's
classification, except where the model as written differs -- listed below with the reason);
where a solution point is recorded it must be feasible and reach the published optimum; and a
few quick problems must be solved to their published optimum by the default route.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.symbolic import Evaluate, Variable

from ftcbook.mpcc.collection import (
    ProblemSpec,
    build,
    load_collection,
    parse_constraint,
    parse_expression,
    starts,
)
from ftcbook.mpcc.solve import solve_mpcc

ROOT = Path(__file__).resolve().parents[2]
COLLECTION = ROOT / "data" / "mpcc" / "macmpec.json"
SPECS = load_collection(COLLECTION)
UNIT_TEST_PROBLEMS = {"jr1", "jr2", "scholtes3", "kth1", "kth2", "kth3", "gauvin", "bard1"}

# (variables, pairs) where the AMPL model as written differs from the table's classification.
DIFFERENT_COUNTS = {
    "scholtes3": (2, 1),   # one 'complements' row; the table counts 2 pairs
    "bard1m": (6, 3),      # sy has no complementarity in the model (see its note)
    "bilevel1m": (10, 6),  # the two mixed pairs split with l = lp - lm (two more variables)
    "bilevel2": (20, 12),  # 12 'complements' rows, 4 + 4 + 12 variables
    "dempe": (3, 1),       # x, z, w and one pair
    "ex9.1.3": (24, 6),    # x[3] appears in no expression
    "ex9.1.10": (15, 5),   # y3 appears in no expression
    "scholtes4": (3, 1),   # one 'complements' row
    "qpec2": (40, 20),     # s[1..10] appear in no expression
    "hakonsen": (7, 4),    # x[1..2], l, p[1..2], t[1..2]
}


def _tol(f_star: float) -> float:
    return max(1e-4, 1e-4 * abs(f_star))


# -- the parser -------------------------------------------------------------------------------


def test_parser_accepts_the_grammar_and_evaluates_it():
    x, y = Variable("x"), Variable("y")
    e = parse_expression("2*x**2 - exp(y)/3 + sqrt(x) - log(y) + sin(x)*cos(y) + -x + +y - 8/3",
                         {"x": x, "y": y})
    xv, yv = 1.7, 0.4
    want = (2 * xv**2 - math.exp(yv) / 3 + math.sqrt(xv) - math.log(yv)
            + math.sin(xv) * math.cos(yv) - xv + yv - 8 / 3)
    assert Evaluate(np.array([[e]]), {x: xv, y: yv})[0, 0] == pytest.approx(want, rel=1e-14)
    assert parse_expression("(1 + 1.2)/1.2 * 5**(-1/1.2)", {}) == pytest.approx(
        2.2 / 1.2 * 5 ** (-1 / 1.2), rel=1e-15)
    assert parse_expression("exp(0) + 2e-3", {}) == pytest.approx(1.002)


@pytest.mark.parametrize("text, match", [
    ("x.real", "Attribute is not allowed"),
    ("foo(x)", "call of 'foo' is not allowed"),
    ("__import__('os')", "call of '__import__'"),
    ("(lambda: x)()", "call of 'Lambda'"),
    ("lambda: x", "Lambda is not allowed"),
    ("x[0]", "Subscript is not allowed"),
    ("'abc'", "is not a number"),
    ("True", "is not a number"),
    ("exp(x, x)", "exactly one positional argument"),
    ("exp(x=1)", "exactly one positional argument"),
    ("z + 1", "unknown name 'z'"),
    ("x if x else 1", "IfExp is not allowed"),
    ("x < 1", "Compare is not allowed"),
    ("x % 2", "BinOp is not allowed"),
    ("1/0", "constant arithmetic fails"),
    ("x/0", "division by zero"),
    ("log(-1)", "log"),
    ("x +", "cannot parse"),
])
def test_parser_refuses_other_constructs(text, match):
    with pytest.raises(ValueError, match=match):
        parse_expression(text, {"x": Variable("x")})


def test_constraint_parser():
    x, y = Variable("x"), Variable("y")
    e, lb, ub = parse_constraint("x + 2*y <= 3", {"x": x, "y": y})
    assert (lb, ub) == (-math.inf, 0.0)
    assert Evaluate(np.array([[e]]), {x: 1.0, y: 2.0})[0, 0] == pytest.approx(2.0)
    e, lb, ub = parse_constraint("0 == y - x**2", {"x": x, "y": y})
    assert (lb, ub) == (0.0, 0.0)
    assert Evaluate(np.array([[e]]), {x: 2.0, y: 1.0})[0, 0] == pytest.approx(3.0)
    assert parse_constraint("x >= 1", {"x": x})[1:] == (0.0, math.inf)
    for bad, match in [("x < 1", "one relation"), ("0 <= x <= 1", "one relation"),
                       ("x", "one relation"), ("1 <= 2", "no variables"),
                       ("x - x <= 1", "no variables"), ("x.y <= 1", "Attribute")]:
        with pytest.raises(ValueError, match=match):
            parse_constraint(bad, {"x": x})


# -- loading ----------------------------------------------------------------------------------


def _entry(**changes) -> dict:
    e = {"name": "t", "variables": [{"name": "a", "lower": 0, "upper": None, "start": 1.0},
                                    {"name": "b", "lower": 0, "upper": None}],
         "sense": "min", "objective": "(a - 1)**2 + b", "constraints": ["a + b <= 3"],
         "pairs": [["a", "b"]], "optimum": 0.0, "optimum_source": "hand", "source": "test"}
    e.update(changes)
    return e


@pytest.mark.parametrize("changes, match", [
    ({"sense": "maximise"}, "'t': field 'sense'"),
    ({"objective": "a.b"}, "'t': field objective: .*Attribute"),
    ({"constraints": ["a < 1"]}, r"'t': field constraints\[0\]"),
    ({"pairs": [["a", "open(b)"]]}, r"'t': field pairs\[0\]\[1\]: .*call of 'open'"),
    ({"pairs": []}, "'t': field 'pairs'"),
    ({"pairs": [["a"]]}, "'t': field 'pairs'"),
    ({"optimum": "17"}, "'t': field 'optimum'"),
    ({"optimum": float("nan")}, "'t': field 'optimum'"),
    ({"variables": [{"name": "a", "lower": 2, "upper": 1}]}, r"'t': variables\[a\] has lower"),
    ({"variables": [{"name": "exp"}]}, "'t': variables.* must be a new identifier"),
    ({"variables": [{"name": "a"}, {"name": "a"}]}, "'t': variables.* must be a new identifier"),
    ({"variables": [{"name": "a b"}]}, "must be a new identifier"),
    ({"variables": [{"name": "a", "start": None}]}, r"'t': field 'variables\[a\].start'"),
    ({"solution": [1.0]}, "'t': field 'solution' must list 2"),
])
def test_malformed_entries_are_refused_naming_problem_and_field(tmp_path, changes, match):
    path = tmp_path / "c.json"
    path.write_text(json.dumps({"problems": [_entry(**changes)]}))
    with pytest.raises(ValueError, match=match):
        load_collection(path)


def test_malformed_files_are_refused(tmp_path):
    path = tmp_path / "c.json"
    entry = _entry()
    del entry["optimum"]
    for content, match in [("{", "cannot read"), ("[]", "list 'problems'"),
                           (json.dumps({"problems": [entry]}), "'t': missing field.*optimum"),
                           (json.dumps({"problems": [_entry(), _entry()]}), "appears twice"),
                           (json.dumps({"problems": [3]}), "#0: an entry must be an object")]:
        path.write_text(content)
        with pytest.raises(ValueError, match=match):
            load_collection(path)
    with pytest.raises(ValueError, match="cannot read"):
        load_collection(tmp_path / "missing.json")
    with pytest.raises(ValueError, match="ProblemSpec"):
        build({"name": "t"})


# -- the transcribed problems -----------------------------------------------------------------


def test_collection_size_and_provenance():
    beyond = [n for n, s in SPECS.items() if not s.in_unit_tests]
    assert {n for n, s in SPECS.items() if s.in_unit_tests} == UNIT_TEST_PROBLEMS
    assert len(beyond) >= 25
    for spec in SPECS.values():
        assert "collection.csv" in spec.optimum_source and "data/ampl/" in spec.source


@pytest.mark.parametrize("name", list(SPECS))
def test_problem_builds_with_the_models_counts(name):
    spec = SPECS[name]
    mp, x0 = build(spec)
    n, m = len(spec.variables), len(spec.pairs)
    assert mp.prog.num_vars() == n and mp.num_pairs == m and x0.shape == (n,)
    want = DIFFERENT_COUNTS.get(name)
    if want is None:
        raw = json.loads(COLLECTION.read_text())["problems"]
        table = next(e["classification"] for e in raw if e["name"] == name).split("-")
        want = (int(table[-3]), int(table[-1]))
    assert (n, m) == want
    assert len(mp.prog.GetAllCosts()) == 1
    assert np.isfinite(mp.objective(x0))


@pytest.mark.parametrize("name", [n for n, s in SPECS.items() if s.solution is not None])
def test_recorded_solution_is_feasible_and_optimal(name):
    spec = SPECS[name]
    mp, _ = build(spec)
    x = np.array(spec.solution)
    sign = 1.0 if spec.sense == "min" else -1.0
    assert sign * mp.objective(x) == pytest.approx(spec.optimum, abs=_tol(spec.optimum))
    assert mp.constraint_violation(x) <= 1e-6
    assert mp.complementarity_residual(x) <= 1e-6
    lo = np.array([v.lower for v in spec.variables])
    hi = np.array([v.upper for v in spec.variables])
    assert np.all(x >= lo - 1e-9) and np.all(x <= hi + 1e-9)


def test_solutions_are_recorded_for_most_problems():
    assert sum(s.solution is not None for s in SPECS.values()) >= 25
    assert "Rubinov" in SPECS["ex9.1.1"].solution_source


def test_hand_checked_values():
    # ex9.1.1 at the model's commented solution (Rubinov): -x - 3 y1 + 2 y2 = -5 - 12 + 4.
    mp, _ = build(SPECS["ex9.1.1"])
    assert mp.objective(SPECS["ex9.1.1"].solution) == pytest.approx(-13.0, abs=1e-12)
    # ex9.2.5 beats its published 6 at (y, x) = (3, 1), s = (0, 7, 7), l = (4, 0, 0): f = 4 + 1.
    mp, _ = build(SPECS["ex9.2.5"])
    x = np.array([3.0, 1.0, 0.0, 7.0, 7.0, 4.0, 0.0, 0.0])
    assert mp.objective(x) == pytest.approx(5.0) and mp.constraint_violation(x) == 0.0
    assert mp.complementarity_residual(x) == 0.0
    # bard2 maximises: the MPCC minimises -f.
    mp, _ = build(SPECS["bard2"])
    assert SPECS["bard2"].min_optimum == -6598.0
    z = np.zeros(mp.prog.num_vars())
    z[4] = 10.0                                   # y11 = 10: f = 190 * 10
    assert mp.objective(z) == pytest.approx(-1900.0)


def test_starts_are_deterministic_and_within_bounds():
    spec = SPECS["hs044-i"]
    a, b = starts(spec, 3, 16), starts(spec, 3, 16)
    assert len(a) == 4
    for p, q in zip(a, b, strict=True):
        np.testing.assert_array_equal(p, q)
    np.testing.assert_array_equal(a[0], spec.start)
    lo = np.array([v.lower for v in spec.variables])
    hi = np.array([v.upper for v in spec.variables])
    for p in a[1:]:
        assert np.all(p >= lo) and np.all(p <= hi)
    assert not np.array_equal(starts(spec, 3, 17)[2], a[2])
    assert not np.array_equal(a[1], a[2])
    with pytest.raises(ValueError, match="k must"):
        starts(spec, -1, 16)
    with pytest.raises(ValueError, match="ProblemSpec"):
        starts("hs044-i", 1, 16)


@pytest.mark.parametrize("name", ["bard3", "outrata31", "scholtes1", "gnash10", "ex9.1.1",
                                  "stackelberg1"])
def test_default_route_reaches_the_published_optimum(name):
    spec = SPECS[name]
    mp, x0 = build(spec)
    result = solve_mpcc(mp, x0)
    sign = 1.0 if spec.sense == "min" else -1.0
    assert sign * result.objective == pytest.approx(spec.optimum, abs=_tol(spec.optimum))
    assert result.complementarity_residual <= 1e-6 and result.constraint_violation <= 1e-6


def test_spec_type():
    assert isinstance(SPECS["jr1"], ProblemSpec) and SPECS["jr1"].min_optimum == 0.5
