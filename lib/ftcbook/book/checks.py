"""Input validation shared by the library: shapes and finiteness, with clear messages."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def as_batch(x: ArrayLike, width: int, name: str) -> tuple[NDArray[np.float64], bool]:
    """Return ``x`` as a finite ``(B, width)`` float array and whether it was a single row.

    Raises
    ------
    ValueError
        If ``x`` is not of shape ``(width,)`` or ``(B, width)``, or holds NaN or infinity.
    """
    a = np.asarray(x, dtype=float)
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


def positive(value: float, name: str) -> float:
    """``value`` as a float; ``ValueError`` unless it is a positive finite number."""
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a positive finite number; got {value!r}")
    return v
