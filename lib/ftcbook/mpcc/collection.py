"""MacMPEC test problems from a JSON file, built as :class:`~ftcbook.mpcc.program.MPCC` objects.

The file (``data/mpcc/macmpec.json``) transcribes problems of Leyffer's MacMPEC collection (AMPL
models; Leyffer 2000, "MacMPEC: AMPL collection of MPECs"; the JuMP transcription and the table of
known optimal values of the MacMPEC.jl repository). Each problem gives its variables (name,
bounds, the collection's start), objective and constraints as expression strings, and the
complementarity pairs ``0 <= G_i _|_ H_i >= 0`` as pairs of expression strings.

Drake's symbolic module parses no strings and ``eval`` would run arbitrary code, so
:func:`parse_expression` walks the Python syntax tree by hand and admits only numbers, the
problem's variable names, ``+ - * / **`` and the functions ``exp, log, sqrt, sin, cos``.
"""

from __future__ import annotations

import ast
import json
import math
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from pydrake import symbolic as sym
from pydrake.symbolic import Expression, Variable

from ftcbook.book.checks import finite, integer
from ftcbook.mpcc.program import MPCC

__all__ = ["ProblemSpec", "VariableSpec", "build", "load_collection", "parse_constraint",
           "parse_expression", "starts"]

FUNCTIONS: dict[str, Callable] = {"exp": sym.exp, "log": sym.log, "sqrt": sym.sqrt,
                                  "sin": sym.sin, "cos": sym.cos}
"""The functions an expression string may call (Drake's symbolic versions)."""
_NUMERIC: dict[str, Callable[[float], float]] = {"exp": math.exp, "log": math.log,
                                                 "sqrt": math.sqrt, "sin": math.sin,
                                                 "cos": math.cos}
_BINARY = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
           ast.Mult: lambda a, b: a * b, ast.Div: lambda a, b: a / b,
           ast.Pow: lambda a, b: a ** b}
_SENSES = ("min", "max")
_FIELDS = ("name", "variables", "sense", "objective", "constraints", "pairs", "optimum",
           "optimum_source", "source")


@dataclass(frozen=True)
class VariableSpec:
    """One decision variable: name, bounds (``-inf``/``inf`` when absent) and start value."""

    name: str
    lower: float
    upper: float
    start: float


@dataclass(frozen=True)
class ProblemSpec:
    """One transcribed problem (see the module docstring and ``data/mpcc/macmpec.json``).

    ``optimum`` is the published optimal value in the model's own sense (``sense`` ``"max"``
    for AMPL ``maximize``); the built :class:`MPCC` minimises ``-f`` then, and
    :attr:`min_optimum` is the published value in that minimisation form. ``solution`` is a
    point whose objective is the published value (None when none is recorded).
    """

    name: str
    variables: tuple[VariableSpec, ...]
    sense: str
    objective: str
    constraints: tuple[str, ...]
    pairs: tuple[tuple[str, str], ...]
    optimum: float
    optimum_source: str
    source: str
    notes: str = ""
    solution: tuple[float, ...] | None = None
    solution_source: str = ""
    in_unit_tests: bool = False

    @property
    def min_optimum(self) -> float:
        """The published optimum of the minimised objective (``-optimum`` for a maximum)."""
        return self.optimum if self.sense == "min" else -self.optimum

    @property
    def start(self) -> NDArray[np.float64]:
        """The collection's start point, one value per variable."""
        return np.array([v.start for v in self.variables])


# -- the expression parser -------------------------------------------------------------------


def parse_expression(text: str, variables: Mapping[str, Variable | Expression | float]
                     ) -> Expression | float:
    """The Drake expression (or the float, for a constant) written in ``text``.

    Parameters
    ----------
    text : str
        Python syntax restricted to numbers, names of ``variables``, ``+ - * / **``, unary
        ``-``/``+``, parentheses and calls of ``exp, log, sqrt, sin, cos`` with one argument.
    variables : mapping
        Name -> Drake variable (or any value to substitute).

    Raises
    ------
    ValueError
        On a syntax error or any other construct (attribute access, subscripts, strings,
        lambdas, comparisons, calls of other names, keywords, unknown names), naming it.
    """
    return _walk(_parsed(text, "an expression"), variables, text)


def _parsed(text: str, what: str) -> ast.expr:
    """The body of ``text`` parsed as one Python expression (ValueError if it is not a string
    or does not parse; ``what`` names it in the message)."""
    if not isinstance(text, str):
        raise ValueError(f"{what} must be a string; got {type(text).__name__}")
    try:
        return ast.parse(text.strip(), mode="eval").body
    except SyntaxError as err:
        raise ValueError(f"cannot parse {text!r}: {err.msg}") from err


def _walk(node: ast.AST, variables: Mapping, text: str) -> Expression | float:
    """Evaluate one node of the allowed grammar (constants folded to floats)."""
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ValueError(f"in {text!r}: constant {node.value!r} is not a number")
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id not in variables:
            raise ValueError(f"in {text!r}: unknown name {node.id!r}")
        return variables[node.id]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = _walk(node.operand, variables, text)
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        a, b = _walk(node.left, variables, text), _walk(node.right, variables, text)
        return _binary(node.op, a, b, text)
    if isinstance(node, ast.Call):
        return _call(node, variables, text)
    raise ValueError(f"in {text!r}: {type(node).__name__} is not allowed (only numbers, "
                     f"variable names, + - * / **, and {', '.join(FUNCTIONS)})")


def _binary(op: ast.operator, a: Expression | float, b: Expression | float,
            text: str) -> Expression | float:
    """``a op b``; a constant result must be finite."""
    if isinstance(a, float) and isinstance(b, float):
        try:
            value = _BINARY[type(op)](a, b)
        except (ZeroDivisionError, OverflowError) as err:
            raise ValueError(f"in {text!r}: constant arithmetic fails ({err})") from err
        if isinstance(value, complex) or not math.isfinite(value):
            raise ValueError(f"in {text!r}: constant arithmetic gives {value!r}")
        return float(value)
    if isinstance(op, ast.Div) and isinstance(b, float) and b == 0.0:
        raise ValueError(f"in {text!r}: division by zero")
    return _BINARY[type(op)](a, b)


def _call(node: ast.Call, variables: Mapping, text: str) -> Expression | float:
    """A call of one of :data:`FUNCTIONS` with exactly one positional argument."""
    if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
        shown = node.func.id if isinstance(node.func, ast.Name) else type(node.func).__name__
        raise ValueError(f"in {text!r}: call of {shown!r} is not allowed; functions: "
                         f"{', '.join(FUNCTIONS)}")
    if len(node.args) != 1 or node.keywords:
        raise ValueError(f"in {text!r}: {node.func.id} takes exactly one positional argument")
    arg = _walk(node.args[0], variables, text)
    if isinstance(arg, float):
        try:
            return float(_NUMERIC[node.func.id](arg))
        except (ValueError, OverflowError) as err:
            raise ValueError(f"in {text!r}: {node.func.id}({arg!r}) fails ({err})") from err
    return FUNCTIONS[node.func.id](arg)


def parse_constraint(text: str, variables: Mapping[str, Variable | Expression | float]
                     ) -> tuple[Expression, float, float]:
    """``(e, lb, ub)`` with ``lb <= e <= ub`` equivalent to the relation ``text``.

    ``text`` is ``A <= B``, ``A >= B`` or ``A == B`` with both sides in the grammar of
    :func:`parse_expression`; ``e = A - B`` and the bounds are ``(-inf, 0)``, ``(0, inf)`` or
    ``(0, 0)``.

    Raises
    ------
    ValueError
        If ``text`` is not one such relation, or ``A - B`` is constant.
    """
    node = _parsed(text, "a constraint")
    if not (isinstance(node, ast.Compare) and len(node.ops) == 1
            and isinstance(node.ops[0], (ast.LtE, ast.GtE, ast.Eq))):
        raise ValueError(f"constraint {text!r} must be one relation A <= B, A >= B or A == B")
    e = _walk(node.left, variables, text) - _walk(node.comparators[0], variables, text)
    e = _as_expression(e)
    if not e.GetVariables().size():
        raise ValueError(f"constraint {text!r} has no variables")
    bounds = {ast.LtE: (-math.inf, 0.0), ast.GtE: (0.0, math.inf), ast.Eq: (0.0, 0.0)}
    return e, *bounds[type(node.ops[0])]


def _as_expression(value: Expression | Variable | float) -> Expression:
    """``value`` as a Drake ``Expression`` (a variable or a constant wrapped)."""
    return value if isinstance(value, Expression) else Expression(value)


# -- loading ---------------------------------------------------------------------------------


def load_collection(path: str | Path) -> dict[str, ProblemSpec]:
    """The problems of the JSON file at ``path``, by name, in file order, each validated.

    The file holds ``{"problems": [...]}``; see ``data/mpcc/macmpec.json`` for the fields.

    Raises
    ------
    ValueError
        If the file is not such JSON, a name repeats, or an entry is malformed (the message
        names the problem and the field): missing or mistyped fields, bad bounds or starts,
        an unknown sense, or an expression outside the grammar of :func:`parse_expression`.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ValueError(f"path: cannot read a JSON collection from {path}: {err}") from err
    if not isinstance(data, dict) or not isinstance(data.get("problems"), list):
        raise ValueError(f"path: {path} must hold an object with a list 'problems'")
    out: dict[str, ProblemSpec] = {}
    for k, entry in enumerate(data["problems"]):
        spec = _spec(entry, k)
        if spec.name in out:
            raise ValueError(f"problem {spec.name!r}: the name appears twice")
        out[spec.name] = spec
    return out


def _spec(entry: object, k: int) -> ProblemSpec:
    """One validated :class:`ProblemSpec` from the ``k``-th entry of the file."""
    if not isinstance(entry, dict):
        raise ValueError(f"problem #{k}: an entry must be an object")
    name = entry.get("name", f"#{k}")
    where = f"problem {name!r}"
    missing = [f for f in _FIELDS if f not in entry]
    if missing:
        raise ValueError(f"{where}: missing field(s) {', '.join(missing)}")
    for f in ("name", "objective", "optimum_source", "source", "sense"):
        if not isinstance(entry[f], str) or not entry[f]:
            raise ValueError(f"{where}: field {f!r} must be a non-empty string")
    if entry["sense"] not in _SENSES:
        raise ValueError(f"{where}: field 'sense' must be 'min' or 'max'; got {entry['sense']!r}")
    variables = _variables(entry["variables"], where)
    constraints = entry["constraints"]
    if not isinstance(constraints, list) or not all(isinstance(c, str) for c in constraints):
        raise ValueError(f"{where}: field 'constraints' must be a list of strings")
    pairs = entry["pairs"]
    if (not isinstance(pairs, list) or not pairs
            or not all(isinstance(p, list) and len(p) == 2
                       and all(isinstance(s, str) for s in p) for p in pairs)):
        raise ValueError(f"{where}: field 'pairs' must be a non-empty list of [G, H] strings")
    spec = ProblemSpec(
        name=name, variables=variables, sense=entry["sense"], objective=entry["objective"],
        constraints=tuple(constraints), pairs=tuple((g, h) for g, h in pairs),
        optimum=_number(entry["optimum"], where, "optimum"),
        optimum_source=entry["optimum_source"], source=entry["source"],
        notes=str(entry.get("notes", "")), solution=_solution(entry, where, len(variables)),
        solution_source=str(entry.get("solution_source", "")),
        in_unit_tests=bool(entry.get("in_unit_tests", False)))
    _check_expressions(spec, where)
    return spec


def _number(value: object, where: str, field: str) -> float:
    try:
        return finite(value, field)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{where}: field {field!r}: {err}") from err


def _variables(items: object, where: str) -> tuple[VariableSpec, ...]:
    """The validated variable list: unique identifiers, bounds (None: none), finite starts."""
    if not isinstance(items, list) or not items:
        raise ValueError(f"{where}: field 'variables' must be a non-empty list")
    out, seen = [], set()
    for j, v in enumerate(items):
        if not isinstance(v, dict) or not isinstance(v.get("name"), str):
            raise ValueError(f"{where}: variables[{j}] must be an object with a string 'name'")
        vn = v["name"]
        if not vn.isidentifier() or vn in FUNCTIONS or vn in seen:
            raise ValueError(f"{where}: variables[{j}] name {vn!r} must be a new identifier "
                             "other than a function name")
        seen.add(vn)
        lo = -math.inf if v.get("lower") is None else _number(v["lower"], where,
                                                               f"variables[{vn}].lower")
        hi = math.inf if v.get("upper") is None else _number(v["upper"], where,
                                                              f"variables[{vn}].upper")
        if lo > hi:
            raise ValueError(f"{where}: variables[{vn}] has lower {lo} > upper {hi}")
        start = _number(v.get("start", 0.0), where, f"variables[{vn}].start")
        out.append(VariableSpec(vn, lo, hi, start))
    return tuple(out)


def _solution(entry: dict, where: str, n: int) -> tuple[float, ...] | None:
    sol = entry.get("solution")
    if sol is None:
        return None
    if not isinstance(sol, list) or len(sol) != n:
        raise ValueError(f"{where}: field 'solution' must list {n} numbers (one per variable)")
    return tuple(_number(s, where, "solution") for s in sol)


def _check_expressions(spec: ProblemSpec, where: str) -> None:
    """Parse every expression of ``spec`` with plain placeholder variables."""
    names = {v.name: Variable(v.name) for v in spec.variables}
    fields = [("objective", spec.objective, parse_expression)]
    fields += [(f"constraints[{i}]", c, parse_constraint) for i, c in enumerate(spec.constraints)]
    fields += [(f"pairs[{i}][{j}]", s, parse_expression)
               for i, p in enumerate(spec.pairs) for j, s in enumerate(p)]
    for field, text, parse in fields:
        try:
            parse(text, names)
        except ValueError as err:
            raise ValueError(f"{where}: field {field}: {err}") from err


# -- building --------------------------------------------------------------------------------


def build(spec: ProblemSpec) -> tuple[MPCC, NDArray[np.float64]]:
    """The :class:`MPCC` of ``spec`` and its start point.

    Decision variables are created in the order of ``spec.variables`` (so ``x`` vectors follow
    it); finite bounds become bounding-box constraints, the objective (negated for ``"max"``)
    one cost (Drake detects a linear or quadratic one), each relation one constraint, each pair
    one complementarity pair.

    Raises
    ------
    ValueError
        If ``spec`` is not a :class:`ProblemSpec`, or a pair member is constant.
    """
    if not isinstance(spec, ProblemSpec):
        raise ValueError(f"spec must be a ProblemSpec (from load_collection); got "
                         f"{type(spec).__name__}")
    mp = MPCC()
    x = mp.prog.NewContinuousVariables(len(spec.variables), spec.name)
    names = {v.name: x[j] for j, v in enumerate(spec.variables)}
    for j, v in enumerate(spec.variables):
        if math.isfinite(v.lower) or math.isfinite(v.upper):
            mp.prog.AddBoundingBoxConstraint(v.lower, v.upper, x[j])
    f = parse_expression(spec.objective, names)
    mp.prog.AddCost(_as_expression(f if spec.sense == "min" else -f))
    for i, text in enumerate(spec.constraints):
        e, lb, ub = parse_constraint(text, names)
        mp.prog.AddConstraint(e, lb, ub).evaluator().set_description(f"{spec.name}.c{i}")
    for i, (g, h) in enumerate(spec.pairs):
        mp.add_complementarity(_as_expression(parse_expression(g, names)),
                               _as_expression(parse_expression(h, names)),
                               name=f"{spec.name}.p{i}")
    return mp, spec.start


def starts(spec: ProblemSpec, k: int, seed: int) -> list[NDArray[np.float64]]:
    """The collection's start and ``k`` others, the same for the same ``(spec.name, seed)``.

    The others come from ``numpy.random.default_rng([seed, crc32(name)])``: the first is the
    start perturbed by ``N(0, (0.1 max(1, |s|))^2)`` per entry, the rest are uniform in the box
    ``[max(lower, c - w), min(upper, c + w)]`` with ``c`` the start clipped into the bounds and
    ``w = 10 max(1, |c|)``. Every point is clipped into the variable bounds.

    Raises
    ------
    ValueError
        If ``k`` is not an integer ``>= 0`` or ``seed`` not one ``>= 0``.
    """
    if not isinstance(spec, ProblemSpec):
        raise ValueError(f"spec must be a ProblemSpec; got {type(spec).__name__}")
    k = integer(k, "k", low=0)
    seed = integer(seed, "seed", low=0)
    lo = np.array([v.lower for v in spec.variables])
    hi = np.array([v.upper for v in spec.variables])
    s = spec.start
    c = np.clip(s, lo, hi)
    w = 10.0 * np.maximum(1.0, np.abs(c))
    box_lo, box_hi = np.maximum(lo, c - w), np.minimum(hi, c + w)
    rng = np.random.default_rng([seed, zlib.crc32(spec.name.encode())])
    out = [s.copy()]
    for j in range(k):
        if j == 0:
            p = s + 0.1 * np.maximum(1.0, np.abs(s)) * rng.standard_normal(s.size)
        else:
            p = rng.uniform(box_lo, box_hi)
        out.append(np.clip(p, lo, hi))
    return out
