"""A harness for the validation tests: bad inputs by kind of argument and a verdict on how a call
treats them (issue 15: every public entry point refuses non-finite values, empty arrays, zero or
negative counts, wrong types and unknown names with a clear error).

Machinery for ``tests/*/test_*_validation.py``, not used by the methods.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray


def probe(call: Callable[[], object]) -> str:
    """How ``call()`` treats a bad input: ``'clear'``, ``'accepted'`` or ``'poor: <error>'``.

    ``'clear'``: it raised a named ``ftcbook`` exception, or a ``ValueError``/``TypeError``
    from ``ftcbook`` code (the innermost Python frame is in the package). ``'accepted'``: it
    returned. Anything else (an error from numpy, scipy, Drake or CasADi internals, an
    ``IndexError``, ``ZeroDivisionError``, ``AttributeError``, a ``SystemExit``) is poor.
    """
    try:
        call()
    except KeyboardInterrupt:
        raise
    except BaseException as err:  # noqa: BLE001 - classifying every outcome is the point
        if type(err).__module__.startswith("ftcbook."):
            return "clear"
        tb = err.__traceback__
        while tb is not None and tb.tb_next is not None:
            tb = tb.tb_next
        where = tb.tb_frame.f_globals.get("__name__", "") if tb is not None else ""
        if isinstance(err, (ValueError, TypeError)) and where.startswith("ftcbook"):
            return "clear"
        return f"poor: {type(err).__name__} from {where or '?'}: {str(err)[:120]}"
    return "accepted"


def _filled(v: object, x: float) -> object:
    """``v`` with every entry replaced by ``x`` (a float for a scalar)."""
    a = np.asarray(v)
    return float(x) if a.ndim == 0 else np.full(a.shape, x)


def _grown(v: object) -> NDArray:
    """``v`` with one more entry along its last axis (a wrong shape)."""
    a = np.atleast_1d(np.asarray(v))
    return np.concatenate([a, np.zeros(a.shape[:-1] + (1,), dtype=a.dtype)], axis=-1)


BAD_INPUTS: dict[str, Callable[[object], dict[str, object]]] = {
    "array": lambda v: {"nan": _filled(v, np.nan), "inf": _filled(v, np.inf),
                        "empty": np.empty((0,) * max(np.ndim(v), 1)), "shape": _grown(v),
                        "text": "x"},
    "values": lambda v: {"nan": _filled(v, np.nan), "inf": _filled(v, np.inf),
                         "empty": np.empty((0,) * max(np.ndim(v), 1)), "text": "x"},
    "real": lambda v: {"nan": np.nan, "inf": np.inf, "text": "x", "none": None},
    "positive": lambda v: {"nan": np.nan, "inf": np.inf, "zero": 0.0, "negative": -1.0,
                           "text": "x"},
    "nonnegative": lambda v: {"nan": np.nan, "inf": np.inf, "negative": -1.0, "text": "x"},
    "count": lambda v: {"zero": 0, "negative": -1, "fraction": 2.5, "nan": np.nan,
                        "bool": True, "text": "x"},
    "index": lambda v: {"negative": -1, "fraction": 1.5, "nan": np.nan, "bool": True,
                        "text": "x"},
    "name": lambda v: {"unknown": "no-such-name", "number": 3},
}
"""Bad values per kind of argument, for :func:`bad_calls`: ``'array'`` (NaN, infinity, empty,
one entry too many, text), ``'values'`` (the same but any shape), ``'real'``, ``'positive'``,
``'nonnegative'`` scalars, ``'count'`` (an integer >= 1), ``'index'`` (an integer >= 0) and
``'name'`` (one of a set of names)."""


def bad_calls(fn: Callable[..., object], good: dict[str, object],
              kinds: dict[str, str]) -> list[tuple[str, Callable[[], object]]]:
    """Calls of ``fn(**good)`` with one argument of ``kinds`` replaced by each of its bad values
    (:data:`BAD_INPUTS`), as ``(label, call)``; see :func:`probe`. A kind ``'array-empty'``
    leaves out the bad values labelled ``'empty'`` (a value the argument may take)."""
    out = []
    for arg, spec in kinds.items():
        kind, *allowed = spec.split("-")
        for label, bad in BAD_INPUTS[kind](good[arg]).items():
            if label in allowed:
                continue
            kwargs = {**good, arg: bad}
            out.append((f"{getattr(fn, '__qualname__', fn)}({arg}={label})",
                        lambda kwargs=kwargs: fn(**kwargs)))
    return out


def marked(probes: list[tuple[str, Callable[[], object]]], gaps: dict[str, str]) -> list:
    """The probes as ``pytest.param``s, those named in ``gaps`` (label -> reason) marked as
    strict xfails with their reason, so a recorded gap is visible and a closed one turns red.

    Raises
    ------
    ValueError
        If ``gaps`` names a label that is not a probe (a stale entry would hide nothing).
    """
    import pytest

    labels = {label for label, _ in probes}
    stale = sorted(set(gaps) - labels)
    if stale:
        raise ValueError(f"gaps name no probe: {stale}")
    return [pytest.param(label, call, id=label,
                         marks=[pytest.mark.xfail(strict=True, reason=gaps[label])]
                         if label in gaps else [])
            for label, call in probes]


def validation_tests(cases: list[tuple[Callable[..., object], dict, dict]],
                     probes: list[tuple[str, Callable[[], object]]],
                     gaps: dict[str, str] | None = None) -> tuple[Callable, Callable]:
    """The two tests every validation file runs on its table ``cases`` of
    ``(callable, good kwargs, kinds)``: each good call succeeds (so a refusal is due to the bad
    argument), and each probe is refused clearly (gaps as strict xfails, :func:`marked`).
    Bind them to ``test_*`` names at module level for pytest to collect."""
    import pytest

    @pytest.mark.parametrize(("fn", "good"), [(fn, good) for fn, good, _ in cases],
                             ids=[f"{getattr(fn, '__qualname__', fn)}-{i}"
                                  for i, (fn, _, _) in enumerate(cases)])
    def test_the_good_calls_work(fn: Callable[..., object], good: dict) -> None:
        assert probe(lambda: fn(**good)) == "accepted"

    @pytest.mark.parametrize(("label", "call"), marked(probes, gaps or {}))
    def test_bad_input_is_refused_clearly(label: str, call: Callable[[], object]) -> None:
        assert probe(call) == "clear"

    return test_the_good_calls_work, test_bad_input_is_refused_clearly
