"""Input validation shared by the library: shapes, finiteness, signs, integer ranges and names.

Every public entry point checks its arguments here before any solver sees them; each error names
the argument and what was expected. Finiteness is checked first, since NaN passes ``x <= 0``.
:func:`no_system_exit` turns the ``SystemExit`` by which a solver may stop the process into a
:class:`SolverExit`.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager

import numpy as np
from numpy.typing import ArrayLike, NDArray


class SolverExit(RuntimeError):
    """A solver tried to stop the process (``SystemExit``); raised instead of letting it pass."""


def as_batch(x: ArrayLike, width: int, name: str) -> tuple[NDArray[np.float64], bool]:
    """Return ``x`` as a finite ``(B, width)`` float array and whether it was a single row.

    Raises
    ------
    ValueError
        If ``x`` is not of shape ``(width,)`` or ``(B, width)``, or holds NaN or infinity.
    """
    a = _float_array(x, name)
    single = a.ndim == 1
    if single:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != width:
        raise ValueError(
            f"{name} must have shape ({width},) or (B, {width}); got {np.shape(x)}"
        )
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite; it holds NaN or infinity")
    return a, single


def same_batch(*arrays: NDArray[np.float64], names: tuple[str, ...]) -> None:
    """Raise ``ValueError`` unless every array has the same number of rows."""
    sizes = {a.shape[0] for a in arrays}
    if len(sizes) > 1:
        shown = ", ".join(f"{n}: {a.shape[0]}" for n, a in zip(names, arrays, strict=True))
        raise ValueError(f"batch sizes differ ({shown}); expected the same number of rows")


def _float_array(x: ArrayLike, name: str) -> NDArray[np.float64]:
    """``x`` as a float array; ``TypeError`` if it is not numeric."""
    if isinstance(x, (str, bytes)) or x is None:
        raise TypeError(f"{name} must be numeric; got {type(x).__name__}")
    try:
        return np.asarray(x, dtype=float)
    except (TypeError, ValueError) as err:
        raise TypeError(f"{name} must be an array of real numbers; got {x!r:.80}") from err


def finite_array(x: ArrayLike, name: str, shape: Sequence[int | None] | None = None,
                 nonempty: bool = True) -> NDArray[np.float64]:
    """``x`` as a finite float array (a copy is not made when not needed).

    Parameters
    ----------
    x : array_like
        The values.
    name : str
        Argument name used in the messages.
    shape : sequence of int or None, optional
        Required shape; ``None`` entries take any size.
    nonempty : bool
        Whether an array with no entries is refused.

    Raises
    ------
    TypeError
        If ``x`` is not numeric.
    ValueError
        If ``x`` has the wrong shape, is empty, or holds NaN or infinity.
    """
    a = _float_array(x, name)
    if shape is not None:
        want = tuple(shape)
        if a.ndim != len(want) or any(w is not None and w != s for w, s in zip(want, a.shape,
                                                                             strict=True)):
            shown = "(" + ", ".join("n" if w is None else str(w) for w in want) + \
                ("," if len(want) == 1 else "") + ")"
            raise ValueError(f"{name} must have shape {shown}; got {a.shape}")
    if nonempty and a.size == 0:
        raise ValueError(f"{name} must not be empty; got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite; it holds NaN or infinity")
    return a


def finite_matrix(x: ArrayLike, shape: tuple[int | None, int | None] | None,
                  name: str) -> NDArray[np.float64]:
    """``x`` as a finite 2-D float array of ``shape`` (``None``: any rows or columns)."""
    return finite_array(x, name, (None, None) if shape is None else shape)


def finite_vector(x: ArrayLike, name: str, size: int | None = None) -> NDArray[np.float64]:
    """``x`` as a finite non-empty 1-D float array (of length ``size`` when given)."""
    return finite_array(x, name, (size,))


def _real(value: object, name: str) -> float:
    """``value`` as a float; ``TypeError`` unless it is a real number (not a bool or string)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.ndarray)):
        raise TypeError(f"{name} must be a real number; got {type(value).__name__} {value!r:.60}")
    if isinstance(value, np.ndarray) and (value.size != 1 or value.dtype.kind not in "iuf"):
        raise TypeError(f"{name} must be a real number; got an array of shape {value.shape}")
    return float(value)


def finite(value: object, name: str) -> float:
    """``value`` as a float; ``ValueError`` unless it is a finite real number."""
    v = _real(value, name)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be a finite number; got {value!r}")
    return v


def positive(value: object, name: str) -> float:
    """``value`` as a float; ``ValueError`` unless it is a positive finite number."""
    v = _real(value, name)
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a positive finite number; got {value!r}")
    return v


def nonnegative(value: object, name: str) -> float:
    """``value`` as a float; ``ValueError`` unless it is a finite number ``>= 0``."""
    v = _real(value, name)
    if not np.isfinite(v) or v < 0:
        raise ValueError(f"{name} must be a non-negative finite number; got {value!r}")
    return v


def in_interval(value: object, name: str, low: float, high: float,
                closed: tuple[bool, bool] = (True, True)) -> float:
    """``value`` as a float; ``ValueError`` unless it is finite and within ``low``..``high``
    (each end included when its ``closed`` flag is true)."""
    v = _real(value, name)
    lo_ok = v >= low if closed[0] else v > low
    hi_ok = v <= high if closed[1] else v < high
    if not (np.isfinite(v) and lo_ok and hi_ok):
        span = ("[" if closed[0] else "(") + f"{low}, {high}" + ("]" if closed[1] else ")")
        raise ValueError(f"{name} must be a finite number in {span}; got {value!r}")
    return v


def integer(value: object, name: str, low: int | None = None, high: int | None = None) -> int:
    """``value`` as an int; ``TypeError`` for bools, strings and non-numbers, ``ValueError`` for a
    non-integral or non-finite number or one outside ``low``..``high`` (inclusive)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.ndarray)):
        raise TypeError(f"{name} must be an integer; got {type(value).__name__} {value!r:.60}")
    if isinstance(value, np.ndarray):
        if value.size != 1 or value.dtype.kind not in "iuf":
            raise TypeError(f"{name} must be an integer; got an array of shape {value.shape}")
        value = value.item()
    if not isinstance(value, numbers.Integral):
        v = float(value)
        if not np.isfinite(v) or v != int(v):
            raise ValueError(f"{name} must be an integer; got {value!r}")
    n = int(value)
    if (low is not None and n < low) or (high is not None and n > high):
        span = f">= {low}" if high is None else (f"<= {high}" if low is None
                                                  else f"in {low}..{high}")
        raise ValueError(f"{name} must be an integer {span}; got {value!r}")
    return n


def choice(value: object, choices: Iterable[str], name: str) -> str:
    """``value`` unchanged; ``ValueError`` (``TypeError`` if not a string) unless it is one of
    ``choices``, with the choices listed."""
    options = tuple(choices)
    if not isinstance(value, str):
        raise TypeError(f"{name} must be one of {', '.join(map(repr, options))}; "
                        f"got {type(value).__name__} {value!r:.60}")
    if value not in options:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, options))}; got {value!r}")
    return value


def instance(value: object, cls: type | tuple[type, ...], name: str) -> object:
    """``value`` unchanged; ``TypeError`` naming ``name`` and the expected type(s) unless it is an
    instance of ``cls`` (so a wrong object fails at the entry point, not deep inside)."""
    if not isinstance(value, cls):
        names = " or ".join(c.__name__ for c in (cls if isinstance(cls, tuple) else (cls,)))
        raise TypeError(f"{name} must be a {names}; got {type(value).__name__}")
    return value


@contextmanager
def no_system_exit(solver: str) -> Iterator[None]:
    """Run a solver call; a ``SystemExit`` it raises becomes :class:`SolverExit` naming it."""
    try:
        yield
    except SystemExit as err:
        raise SolverExit(f"{solver} tried to stop the process (SystemExit {err.code!r}); "
                         "check its inputs for NaN or infinity") from err
