"""Fixed-time terminal sliding mode for second-order axes (Sec. 4.2 of the thesis).

Per axis, with tracking errors ``e1 = x1 - x_d`` and ``e2 = de1/dt``, the manifold (4.5) is
``s = e1 + a1 e1^g1 + a2 e2^g2`` with ``g1 in (2, inf)`` and ``g2 in (1, 2)`` ratios of odd
integers, so every power of a signed quantity is the real, sign-keeping one
(``ftcbook.control.signed_power``). Its derivative needs ``d(e^g)/de = g |e|^(g-1)``: an even
numerator (``g - 1 = 12/11`` or ``2/5``) makes those factors non-negative, which is why ``|.|``
appears below.

The control (4.10) is the equivalent control (4.7), which makes ``ds/dt = 0``, plus the reaching
term (4.8) ``-(b1 s^x1 + b2 s^x2)`` with ``x1 in (0, 1)``, ``x2 > 1``, divided by
``a2 g2 |e2|^(g2-1)`` -- singular at ``e2 = 0``. The sinusoidal guard ``mu`` of (4.9) multiplies the
reaching term; ``mu / |e2|^(g2-1)`` stays bounded by ``pi / (2 tau)``, which is how it is computed.
Settling-time bounds: Polyakov's lemma (Lemma 1 of the thesis) for the reaching phase and the
fixed-time integral along the manifold for the sliding phase.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import quad

from ftcbook.book.checks import positive as _positive
from ftcbook.control.signed_power import odd_ratio, signed_power


@dataclass(frozen=True)
class FixedTimeTSM:
    """Parameters of the manifold (4.5), reaching law (4.8) and guard (4.9) of one axis.

    Exponents are ``(p, q)`` pairs of positive odd integers, validated by
    :func:`ftcbook.control.signed_power.odd_ratio`: ``gamma1 > 2``, ``1 < gamma2 < 2``,
    ``0 < xi1 < 1``, ``xi2 > 1``. Gains ``alpha1, alpha2, beta1, beta2`` and the guard threshold
    ``tau`` (on ``|e2|^(gamma2-1)``) must be positive.
    """

    alpha1: float
    alpha2: float
    gamma1: tuple[int, int]
    gamma2: tuple[int, int]
    beta1: float
    beta2: float
    xi1: tuple[int, int]
    xi2: tuple[int, int]
    tau: float = 0.01

    def __post_init__(self) -> None:
        for name in ("alpha1", "alpha2", "beta1", "beta2", "tau"):
            object.__setattr__(self, name, _positive(getattr(self, name), name))
        fr = {"gamma1": odd_ratio(*self.gamma1, low=2, name="gamma1"),
              "gamma2": odd_ratio(*self.gamma2, low=1, high=2, name="gamma2"),
              "xi1": odd_ratio(*self.xi1, low=0, high=1, name="xi1"),
              "xi2": odd_ratio(*self.xi2, low=1, name="xi2")}
        object.__setattr__(self, "_fractions", fr)
        for key, attr in (("gamma1", "_g1"), ("gamma2", "_g2"), ("xi1", "_x1"), ("xi2", "_x2")):
            object.__setattr__(self, attr, float(fr[key]))

    @property
    def exponents(self) -> dict[str, Fraction]:
        """The four exponents as fractions."""
        return dict(self._fractions)

    def manifold(self, e1: ArrayLike, e2: ArrayLike) -> NDArray[np.float64]:
        """``s = e1 + alpha1 e1^gamma1 + alpha2 e2^gamma2``, eq. (4.5) of the thesis."""
        e1 = np.asarray(e1, dtype=float)
        return (e1 + self.alpha1 * signed_power(e1, self._g1)
                + self.alpha2 * signed_power(e2, self._g2))

    def guard(self, e2: ArrayLike) -> NDArray[np.float64]:
        """``mu`` of eq. (4.9): ``sin(pi/2 w/tau)`` for ``w = |e2|^(gamma2-1) < tau``, else 1."""
        w = np.abs(np.asarray(e2, dtype=float)) ** (self._g2 - 1)
        return np.where(w < self.tau, np.sin(0.5 * np.pi * np.minimum(w, self.tau) / self.tau),
                        1.0)

    def guard_ratio(self, e2: ArrayLike) -> NDArray[np.float64]:
        """``mu / |e2|^(gamma2-1)``, bounded by ``pi/(2 tau)`` (the limit at ``e2 = 0``).

        Written with ``np.sinc`` so that ``e2 = 0`` needs no special case:
        ``sin(pi w / (2 tau)) / w = pi/(2 tau) * sinc(w / (2 tau))``.
        """
        w = np.abs(np.asarray(e2, dtype=float)) ** (self._g2 - 1)
        inside = 0.5 * np.pi / self.tau * np.sinc(np.minimum(w, self.tau) / (2.0 * self.tau))
        return np.where(w < self.tau, inside, 1.0 / np.maximum(w, self.tau))

    def reaching(self, s: ArrayLike) -> NDArray[np.float64]:
        """``beta1 s^xi1 + beta2 s^xi2``, the reaching term of eq. (4.8)."""
        return (self.beta1 * signed_power(s, self._x1) + self.beta2 * signed_power(s, self._x2))

    def control(self, e1: ArrayLike, e2: ArrayLike, f: ArrayLike, g: ArrayLike,
                xdd: ArrayLike = 0.0, d_hat: ArrayLike = 0.0) -> NDArray[np.float64]:
        """The guarded TSMC ``u*`` of eq. (4.10) (with ``d_hat``: the chattering-reduced (4.23)).

        For the axis ``de2/dt = f + g u + d - xdd`` (``E_s = I``): the equivalent control makes
        ``ds/dt = 0`` when ``d = d_hat``, and the guarded reaching term then gives
        ``ds/dt = -mu (beta1 s^xi1 + beta2 s^xi2)``, eq. (4.12). ``g`` must be non-zero.
        """
        e1 = np.asarray(e1, dtype=float)
        e2 = np.asarray(e2, dtype=float)
        g = np.asarray(g, dtype=float)
        if np.any(g == 0) or not np.all(np.isfinite(g)):
            raise ValueError("the input gain g must be finite and non-zero")
        a2g2 = self.alpha2 * self._g2
        s = self.manifold(e1, e2)
        drift = (signed_power(e2, 2 - self._g2)
                 * (1.0 + self.alpha1 * self._g1 * np.abs(e1) ** (self._g1 - 1)))
        u_eq = -(drift / a2g2 + np.asarray(f) - np.asarray(xdd) + np.asarray(d_hat)) / g
        u_reach = -self.guard_ratio(e2) * self.reaching(s) / (a2g2 * g)
        return u_eq + u_reach

    def manifold_velocity(self, e1: ArrayLike) -> NDArray[np.float64]:
        """The ``e2`` that puts ``(e1, e2)`` on ``s = 0``: (4.5) solved,
        ``e2 = -((e1 + alpha1 e1^gamma1) / alpha2)^(1/gamma2)`` (sign-keeping powers)."""
        e1 = np.asarray(e1, dtype=float)
        if not np.all(np.isfinite(e1)):
            raise ValueError("e1 must be finite")
        inner = (e1 + self.alpha1 * signed_power(e1, self._g1)) / self.alpha2
        return -signed_power(inner, 1.0 / self._g2)

    def lyapunov_rate(self, e1: ArrayLike, e2: ArrayLike, f: ArrayLike, g: ArrayLike,
                      xdd: ArrayLike = 0.0, d: ArrayLike = 0.0,
                      d_hat: ArrayLike = 0.0) -> NDArray[np.float64]:
        """``dV/dt = s ds/dt`` for ``V = s^2/2`` (4.11) under the law (4.10), by the chain rule.

        ``ds/dt = (1 + alpha1 gamma1 |e1|^(gamma1-1)) e2 + alpha2 gamma2 |e2|^(gamma2-1) de2/dt``
        with ``de2/dt = f + g u + d - xdd`` and ``u`` = :meth:`control` -- computed from the loop,
        not from the closed form (4.12), which it reproduces when ``d = d_hat``.
        """
        args = {"e1": e1, "e2": e2, "f": f, "g": g, "xdd": xdd, "d": d, "d_hat": d_hat}
        a = {k: np.asarray(v, dtype=float) for k, v in args.items()}
        for k, v in a.items():
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{k} must be finite")
        u = self.control(a["e1"], a["e2"], a["f"], a["g"], a["xdd"], a["d_hat"])
        e2_dot = a["f"] + a["g"] * u + a["d"] - a["xdd"]
        s_dot = ((1.0 + self.alpha1 * self._g1 * np.abs(a["e1"]) ** (self._g1 - 1)) * a["e2"]
                 + self.alpha2 * self._g2 * np.abs(a["e2"]) ** (self._g2 - 1) * e2_dot)
        return self.manifold(a["e1"], a["e2"]) * s_dot

    def reaching_time_bound(self) -> float:
        """Polyakov's bound on the time to reach ``s = 0`` from anywhere (``mu = 1``).

        With ``V = s^2/2``, (4.12) reads ``dV/dt = -(a V^p + b V^q)`` for
        ``a = beta1 2^p``, ``p = (xi1+1)/2 < 1``, ``b = beta2 2^q``, ``q = (xi2+1)/2 > 1``,
        ``k = 1``.
        """
        p, q = (self._x1 + 1) / 2, (self._x2 + 1) / 2
        return polyakov_bound(self.beta1 * 2 ** p, self.beta2 * 2 ** q, p, q, 1.0)

    def reaching_time(self, s0: float) -> float:
        """Exact time for ``ds/dt = -(beta1 s^xi1 + beta2 s^xi2)`` to bring ``s0`` to zero."""
        s0 = abs(float(s0))
        if s0 == 0:
            return 0.0
        x1, x2 = self._x1, self._x2
        lo, _ = quad(lambda s: 1.0 / (self.beta1 * s ** x1 + self.beta2 * s ** x2), 0.0,
                     min(s0, 1.0), limit=200)
        hi = 0.0
        if s0 > 1.0:  # s = exp(v) keeps the tail well scaled for quad
            hi, _ = quad(lambda v: 1.0 / (self.beta1 * np.exp((x1 - 1) * v)
                                          + self.beta2 * np.exp((x2 - 1) * v)),
                         0.0, np.log(s0), limit=200)
        return float(lo + hi)

    def sliding_time(self, e1_0: float = np.inf) -> float:
        """Time to go from ``e1_0`` to 0 on ``s = 0`` (``np.inf``: the fixed-time bound).

        On the manifold ``de1/dt = -((|e1| + alpha1 |e1|^gamma1)/alpha2)^(1/gamma2)`` sign(e1);
        since ``gamma1/gamma2 > 1`` the integral converges even from infinity.
        """
        g1, ig2 = self._g1, 1.0 / self._g2
        e = abs(float(e1_0))

        def rate(x: float) -> float:
            return ((x + self.alpha1 * x ** g1) / self.alpha2) ** ig2

        lo, _ = quad(lambda x: 1.0 / rate(x), 0.0, min(e, 1.0), limit=200)
        hi = 0.0
        if e > 1.0:
            hi, _ = quad(lambda x: 1.0 / rate(x), 1.0, e, limit=200)
        return float(lo + hi)


def polyakov_bound(alpha: float, beta: float, p: float, q: float, k: float) -> float:
    """``1/(alpha k (1 - p k)) + 1/(beta k (q k - 1))``, Lemma 1 of the thesis (Polyakov 2012).

    Bounds the settling time of ``dV/dt <= -(alpha V^p + beta V^q)^k`` from any initial value.

    Raises
    ------
    ValueError
        Unless all arguments are positive, ``p k < 1`` and ``q k > 1``.
    """
    alpha, beta, p, q, k = (_positive(v, n) for v, n in
                            ((alpha, "alpha"), (beta, "beta"), (p, "p"), (q, "q"), (k, "k")))
    if not p * k < 1:
        raise ValueError(f"Polyakov's lemma needs p k < 1; got p k = {p * k}")
    if not q * k > 1:
        raise ValueError(f"Polyakov's lemma needs q k > 1; got q k = {q * k}")
    return 1.0 / (alpha * k * (1 - p * k)) + 1.0 / (beta * k * (q * k - 1))
