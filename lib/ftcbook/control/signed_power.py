"""Sign-keeping fractional powers, the building block of terminal sliding modes.

Terminal sliding manifolds (thesis eqs 4.5 and 5.8) raise errors to powers ``p/q`` with ``p`` and
``q`` odd, so that the real root of a negative number is meant. That real power equals
``sign(x) |x|^(p/q)``; numpy's ``x ** (p/q)`` returns NaN for negative ``x``, hence this module.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from numpy.typing import ArrayLike, NDArray


def odd_ratio(p: int, q: int, *, low: float | None = None, high: float | None = None,
              name: str = "exponent") -> Fraction:
    """Validate ``p/q`` as a ratio of positive odd integers in the open range ``(low, high)``.

    Raises
    ------
    ValueError
        If ``p`` or ``q`` is not a positive odd integer, or ``p/q`` is outside ``(low, high)``.
    """
    for v, label in ((p, "numerator"), (q, "denominator")):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v <= 0 or v % 2 == 0:
            raise ValueError(f"{name}: {label} must be a positive odd integer; got {v!r}")
    r = Fraction(int(p), int(q))
    if low is not None and not r > low:
        raise ValueError(f"{name} = {p}/{q} must exceed {low}")
    if high is not None and not r < high:
        raise ValueError(f"{name} = {p}/{q} must be below {high}")
    return r


def signed_power(x: ArrayLike, a: float) -> NDArray[np.float64]:
    """``sign(x) |x|^a`` elementwise (the real power for an odd ratio ``a``); ``a`` must be > 0."""
    if not np.isfinite(a) or a <= 0:
        raise ValueError(f"the power must be a positive finite number; got {a!r}")
    x = np.asarray(x, dtype=float)
    return np.sign(x) * np.abs(x) ** float(a)
