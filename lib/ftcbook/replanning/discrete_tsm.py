"""Discrete terminal sliding-mode control of a sampled double integrator (thesis eqs 5.8–5.23).

Per axis ``i`` the errors ``e1 = x1 - r*``, ``e2 = x2 - (r*_{k+1} - r*_k)/h`` (eqs 5.2, 5.5) obey
``e1_{k+1} = e1 + h e2``, ``e2_{k+1} = e2 + h (f + g u) - Δ²r*/h`` (eq. 5.7). The manifold is

    s = e2 + β sig(e1)^γ,   γ = q/p > 1, q and p odd                      (eq. 5.8)

(``sig(x)^c = sign(x)|x|^c``, the real power of an odd ratio) and the control (eq. 5.17/5.19)

    u = g⁻¹[-f + (β sig(e1)^γ - β sig(e1 + h e2)^γ)/h + Δ²r*/h² - (α1 sig(s)^a + α2 sig(s)^b)/h]

with ``a = n1/m1 ∈ (0, 1)``, ``b = n2/m2 > 1`` (odd integers). It cancels ``f`` and ``g`` exactly,
so the closed loop (eq. 5.18) is ``e2_{k+1} = e2 + φ(e1, e2)`` with the plant-free increment
``φ = β sig(e1)^γ - β sig(e1 + h e2)^γ - α1 sig(s)^a - α2 sig(s)^b`` and ``s_{k+1} = s_k -
(α1 sig(s)^a + α2 sig(s)^b)`` (eq. 5.22). Every function here broadcasts over leading axes.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite as _finite
from ftcbook.book.checks import positive as _positive
from ftcbook.control.signed_power import odd_ratio, signed_power


@dataclass(frozen=True)
class DiscreteTSM:
    """Gains of the discrete terminal sliding-mode law (eqs 5.8, 5.17), validated on creation.

    Parameters
    ----------
    beta : manifold gain β > 0 (eq. 5.8; the robot uses 2, eq. 5.46).
    q, p : odd integers with γ = q/p > 1 (the robot uses 11/9).
    alpha1, n1, m1 : reaching gain and odd exponent n1/m1 ∈ (0, 1).
    alpha2, n2, m2 : reaching gain and odd exponent n2/m2 > 1.
    h : sampling time (s), > 0.

    Raises
    ------
    ValueError
        On an exponent that is not a ratio of positive odd integers or lies outside its range,
        a non-positive or non-finite gain, or a non-positive sampling time.
    """

    beta: float = 2.0
    q: int = 11
    p: int = 9
    alpha1: float = 0.05
    n1: int = 3
    m1: int = 5
    alpha2: float = 0.05
    n2: int = 5
    m2: int = 3
    h: float = 0.03

    def __post_init__(self) -> None:
        odd_ratio(self.q, self.p, low=1, name="manifold exponent q/p (eq. 5.8)")
        odd_ratio(self.n1, self.m1, low=0, high=1, name="reaching exponent n1/m1 (eq. 5.17)")
        odd_ratio(self.n2, self.m2, low=1, name="reaching exponent n2/m2 (eq. 5.17)")
        for name in ("beta", "alpha1", "alpha2"):
            _positive(getattr(self, name), name)
        _positive(self.h, "sampling time h")

    @property
    def gamma(self) -> float:
        """Manifold exponent γ = q/p."""
        return float(Fraction(self.q, self.p))

    @property
    def a(self) -> float:
        """Fast reaching exponent n1/m1 < 1."""
        return float(Fraction(self.n1, self.m1))

    @property
    def b(self) -> float:
        """Slow reaching exponent n2/m2 > 1."""
        return float(Fraction(self.n2, self.m2))

    def manifold(self, e1: ArrayLike, e2: ArrayLike) -> NDArray[np.float64]:
        """Sliding variable s = e2 + β sig(e1)^γ (eq. 5.8)."""
        return np.asarray(e2, dtype=float) + self.beta * signed_power(e1, self.gamma)

    def reaching(self, s: ArrayLike) -> NDArray[np.float64]:
        """Reaching term α1 sig(s)^a + α2 sig(s)^b, so that s_{k+1} = s_k - it (eq. 5.22)."""
        return self.alpha1 * signed_power(s, self.a) + self.alpha2 * signed_power(s, self.b)

    def increment(self, e1: ArrayLike, e2: ArrayLike) -> NDArray[np.float64]:
        """Closed-loop velocity-error increment φ(e1, e2) = e2_{k+1} - e2_k (eq. 5.18)."""
        e1 = np.asarray(e1, dtype=float)
        e2 = np.asarray(e2, dtype=float)
        p1 = signed_power(e1, self.gamma)
        s = e2 + self.beta * p1
        return self.beta * (p1 - signed_power(e1 + self.h * e2, self.gamma)) - self.reaching(s)

    def control(self, e1: ArrayLike, e2: ArrayLike, f: ArrayLike, g: ArrayLike,
                second_difference: ArrayLike = 0.0) -> NDArray[np.float64]:
        """Control u of eq. (5.17)/(5.19) for errors (e1, e2), drift f and input gain g.

        ``g`` is either per-axis gains (same shape as ``f``; a diagonal input matrix) or an
        ``(n, n)`` matrix; ``second_difference`` is r*_{k+2} - 2 r*_{k+1} + r*_k.

        Raises
        ------
        ValueError
            If ``g`` is singular (a zero gain or a rank-deficient matrix) or not finite.
        """
        e1 = np.asarray(e1, dtype=float)
        e2 = np.asarray(e2, dtype=float)
        h = self.h
        s = self.manifold(e1, e2)
        v = (-np.asarray(f, dtype=float)
             + self.beta * (signed_power(e1, self.gamma)
                            - signed_power(e1 + h * e2, self.gamma)) / h
             + np.asarray(second_difference, dtype=float) / h**2 - self.reaching(s) / h)
        g = np.asarray(g, dtype=float)
        if not np.all(np.isfinite(g)):
            raise ValueError("input gain g must be finite")
        if g.ndim == v.ndim + 1 and v.ndim >= 1 and g.shape[-2:] == (v.shape[-1],) * 2:
            cond = np.linalg.cond(g)
            if np.any(cond > 1e12):
                raise ValueError(f"input matrix g is not invertible (condition number "
                                 f"{np.max(cond):.1e}); eq. (5.1) needs an invertible g")
            return np.linalg.solve(g, v[..., None])[..., 0]
        if np.any(np.abs(g) < 1e-12):
            raise ValueError("input gain g has a zero entry: g must be invertible (eq. 5.1)")
        return v / g

    def jacobian(self, e1: ArrayLike, e2: ArrayLike,
                 tau: float | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Partial derivatives (P, Q) of the increment: ∂φ/∂e1 = P, ∂φ/∂e2 = -Q (eq. 5.33).

        ``P = βγ|e1|^(γ-1) - βγ|e1+he2|^(γ-1) - (α1 a μ|s|^(a-1) + α2 b |s|^(b-1)) βγ|e1|^(γ-1)``
        and ``Q = βγh|e1+he2|^(γ-1) + α1 a μ|s|^(a-1) + α2 b |s|^(b-1)``. With ``tau=None`` the
        exact derivative (μ = 1, infinite at s = 0); otherwise the guard μ of eq. (5.34).
        """
        e1 = np.asarray(e1, dtype=float)
        e2 = np.asarray(e2, dtype=float)
        g, h = self.gamma, self.h
        s = self.manifold(e1, e2)
        d1 = self.beta * g * np.abs(e1) ** (g - 1)
        dplus = self.beta * g * np.abs(e1 + h * e2) ** (g - 1)
        ds = (self.alpha1 * self.a * guarded_inverse_power(s, self.a, tau)
              + self.alpha2 * self.b * np.abs(s) ** (self.b - 1))
        return d1 - dplus - ds * d1, h * dplus + ds


def guarded_inverse_power(s: ArrayLike, a: float, tau: float | None) -> NDArray[np.float64]:
    """μ |s|^(a-1) for 0 < a < 1, with the singularity guard μ of eq. (5.34).

    ``μ = sin(π/2 · |s|^(1-a)/τ)`` where ``|s|^(1-a) ≤ τ``, else 1; the product is then bounded
    by π/(2τ) (its limit at s = 0). ``tau=None`` returns the unguarded |s|^(a-1) (∞ at s = 0).
    """
    if not 0 < a < 1:
        raise ValueError(f"the guard is for exponents in (0, 1); got {a!r}")
    s = np.abs(np.asarray(s, dtype=float))
    if tau is None:
        with np.errstate(divide="ignore"):
            return s ** (a - 1)
    tau = _positive(tau, "guard width tau (eq. 5.34)")
    w = s ** (1 - a)
    inside = w <= tau
    with np.errstate(divide="ignore", invalid="ignore"):
        guarded = np.where(w > 0, np.sin(0.5 * np.pi * w / tau) / w, 0.5 * np.pi / tau)
        return np.where(inside, guarded, 1.0 / np.where(inside, 1.0, w))


def convergence_time_printed(e0: float, beta: float, gamma: float) -> float:
    """Eq. (5.14) as printed: t = -(1/β) e1(0)^(1-γ) / (1-γ)."""
    _positive(beta, "beta")
    _positive(gamma, "gamma")
    if gamma == 1:
        raise ValueError("eq. (5.14) is undefined for γ = 1")
    return -abs(_finite(e0, "e0")) ** (1 - gamma) / (beta * (1 - gamma))


def time_to_reach(e0: float, beta: float, gamma: float, tol: float = 0.0) -> float:
    """Exact time for ė1 = -β sig(e1)^γ (eq. 5.12) to bring |e1| from |e0| down to ``tol``.

    ``∫_tol^|e0| de/(β e^γ) = (|e0|^(1-γ) - tol^(1-γ)) / (β (1-γ))``: finite at ``tol = 0`` only
    for γ < 1 (where it is eq. (5.14) without its leading minus sign); infinite for γ ≥ 1.
    """
    _positive(beta, "beta")
    _positive(gamma, "gamma")
    e0, tol = abs(_finite(e0, "e0")), _finite(tol, "tol")
    if not 0 <= tol < e0:
        raise ValueError(f"need 0 <= tol < |e0|; got tol={tol}, |e0|={e0}")
    if gamma == 1:
        return np.inf if tol == 0 else float(np.log(e0 / tol) / beta)
    if tol == 0:
        return e0 ** (1 - gamma) / (beta * (1 - gamma)) if gamma < 1 else np.inf
    return (e0 ** (1 - gamma) - tol ** (1 - gamma)) / (beta * (1 - gamma))


def reaching_band(tsm: DiscreteTSM) -> float:
    """Half-width of the band the discrete reaching law (5.22) keeps s in once it is reached.

    For small s the map ``s ↦ s - α1 sig(s)^a`` (the α2 term is of order |s|^b, negligible
    there) overshoots zero: its most negative value over s > 0 is ``(1/a - 1)(a α1)^(1/(1-a))``,
    reached at ``s = (a α1)^(1/(1-a))``, and it sends no |s| below that bound above it. So s does
    not stay at 0 (eq. 5.20) in discrete time; it stays within this band.
    """
    a = tsm.a
    s_m = (a * tsm.alpha1) ** (1 / (1 - a))
    return float(s_m * (1 / a - 1))


def reaching_limit(tsm: DiscreteTSM) -> float:
    """Largest |s| from which the reaching law (5.22) still shrinks |s| (|s_{k+1}| < |s_k|).

    Contraction needs ``α1|s|^(a-1) + α2|s|^(b-1) < 2``; the left side grows without bound as
    |s| grows (b > 1), so beyond the root returned here |s| grows: the law is not global.
    """
    from scipy.optimize import brentq

    def excess(logs: float) -> float:
        s = np.exp(logs)
        return tsm.alpha1 * s ** (tsm.a - 1) + tsm.alpha2 * s ** (tsm.b - 1) - 2.0

    lo = np.log((tsm.alpha1 / 2) ** (1 / (1 - tsm.a))) + 1.0  # above the band's 2-cycle
    hi = np.log((2 / tsm.alpha2) ** (1 / (tsm.b - 1))) + 1.0
    if excess(lo) >= 0 or excess(hi) <= 0:
        raise ValueError("the reaching law has no contracting range for these gains")
    return float(np.exp(brentq(excess, lo, hi, xtol=1e-14)))
