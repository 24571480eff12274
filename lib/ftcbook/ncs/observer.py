"""A networked control system with output delay and its delay-compensated FDI observer.

Source: Zheng Ying, Fang Hua-jing, Wang Hua, Li Li, an FDI observer for NCS with output transfer
delay (equation numbers are the paper's). The continuous plant (1)
``x' = A x + B u + B_d d + B_f f``, ``y = C x + D f`` is sampled with a zero-order hold (2)–(3);
the network delivers ``w(k) = y(k - tau_k)`` with ``tau_k`` whole periods. The observer (6)
predicts the delayed output backwards through the model and corrects with ``F_tau``; its error
``e = x - xhat`` obeys (7) with ``L_tau = Phi - F_tau C Phi^{-tau}``.

Residuals: ``r(k) = Q (y(k) - C xhat(k)) = Q C e(k) + Q D f(k)`` (eq. (9); computable once
``y(k)`` has arrived, i.e. at time ``k + tau_k``) and the immediately available
``r_w(k) = Q (w(k) - what(k))``. :func:`error_system` realises both, with the disturbance and
fault inputs, as one python-control state space; ``G_rd`` and ``G_rf`` (eqs. (11), (12)) are its
input blocks.

Before time 0 the plant is taken to be unforced and on its own trajectory
``x(-j) = Phi^{-j} x(0)`` (so eq. (7) holds from ``k = 0`` on, with zero inputs before 0).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.signal import cont2discrete

from ftcbook.book.checks import finite_array, finite_matrix, instance, integer, positive
from ftcbook.ncs.eigenstructure import check_system


@dataclass(frozen=True)
class SampledPlant:
    """Sampled plant (2): ``x+ = Phi x + Gamma u + Gamma_d d + Gamma_f f``, ``y = C x + D f``."""

    Phi: NDArray[np.float64]
    Gamma: NDArray[np.float64]
    Gamma_d: NDArray[np.float64]
    Gamma_f: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    T: float

    def __post_init__(self) -> None:
        """Check shapes, finiteness and ``T > 0`` (a plant built directly, not by
        :func:`make_plant`, is refused clearly too); the fields become float arrays."""
        Phi = finite_matrix(self.Phi, None, "Phi")
        n = Phi.shape[0]
        if Phi.shape != (n, n):
            raise ValueError(f"Phi must be square; got shape {Phi.shape}")
        fields = {"Phi": Phi}
        for name in ("Gamma", "Gamma_d", "Gamma_f"):
            fields[name] = finite_array(getattr(self, name), name, (n, None), nonempty=False)
        fields["C"] = finite_matrix(self.C, (None, n), "C")
        fields["D"] = finite_array(self.D, "D", (fields["C"].shape[0],
                                                 fields["Gamma_f"].shape[1]), nonempty=False)
        fields["T"] = positive(self.T, "T")
        for name, value in fields.items():
            object.__setattr__(self, name, value)

    @property
    def n(self) -> int:
        """State dimension."""
        return self.Phi.shape[0]


def _mat(x: ArrayLike, name: str, rows: int | None = None) -> NDArray[np.float64]:
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise ValueError(f"{name} must be a matrix; got shape {np.shape(x)}")
    if rows is not None and a.shape[0] != rows:
        raise ValueError(f"{name} must have {rows} rows; got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite; it holds NaN or infinity")
    return a


def make_plant(Phi: ArrayLike, Gamma: ArrayLike, Gamma_d: ArrayLike, Gamma_f: ArrayLike,
               C: ArrayLike, D: ArrayLike, T: float) -> SampledPlant:
    """Build and validate a :class:`SampledPlant` (shapes, finiteness, T > 0, Phi invertible)."""
    Phi = _mat(Phi, "Phi")
    n = Phi.shape[0]
    C = np.atleast_2d(np.asarray(C, dtype=float))
    if C.ndim != 2 or C.shape[1] != n:
        raise ValueError(f"C must have {n} columns (the state dimension); got {np.shape(C)}")
    Gf = _mat(Gamma_f, "Gamma_f", n)
    D = _mat(D, "D", C.shape[0])
    if D.shape[1] != Gf.shape[1]:
        raise ValueError(f"D must have one column per fault ({Gf.shape[1]}); got {D.shape}")
    if not (math.isfinite(T) and T > 0):
        raise ValueError(f"the sampling period T must be positive; got {T}")
    check_system(Phi, C)
    return SampledPlant(Phi, _mat(Gamma, "Gamma", n), _mat(Gamma_d, "Gamma_d", n), Gf, C, D,
                        float(T))


def sample_plant(A: ArrayLike, B: ArrayLike, B_d: ArrayLike, B_f: ArrayLike, C: ArrayLike,
                 D: ArrayLike, T: float) -> SampledPlant:
    """Zero-order-hold sampling (3) of plant (1) with :func:`scipy.signal.cont2discrete`.

    ``Phi = e^{AT}`` and ``Gamma_* = int_0^T e^{A(T-s)} B_* ds``; the three input matrices are
    sampled together (one call on ``[B, B_d, B_f]``).
    """
    A = _mat(A, "A")
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square; got {A.shape}")
    B, Bd, Bf = _mat(B, "B", n), _mat(B_d, "B_d", n), _mat(B_f, "B_f", n)
    C = np.atleast_2d(np.asarray(C, dtype=float))
    if C.shape[1] != n:
        raise ValueError(f"C must have {n} columns; got {C.shape}")
    if not (math.isfinite(T) and T > 0):
        raise ValueError(f"the sampling period T must be positive; got {T}")
    Ball = np.hstack([B, Bd, Bf])
    Phi, G, *_ = cont2discrete((A, Ball, C, np.zeros((C.shape[0], Ball.shape[1]))), T, "zoh")
    k1, k2 = B.shape[1], B.shape[1] + Bd.shape[1]
    return make_plant(Phi, G[:, :k1], G[:, k1:k2], G[:, k2:], C, D, T)


def delay_steps(delay: float, T: float) -> int:
    """Number of whole sampling periods a transfer delay occupies: ``ceil(delay / T)``."""
    if not (math.isfinite(delay) and delay >= 0 and math.isfinite(T) and T > 0):
        raise ValueError(f"need delay >= 0 and T > 0; got delay {delay}, T {T}")
    return int(math.ceil(delay / T - 1e-12))


def observer_matrix(Phi: ArrayLike, C: ArrayLike, F: ArrayLike, tau: int) -> NDArray[np.float64]:
    """``L_tau = Phi - F C Phi^{-tau}`` of eq. (7)."""
    Phi, C, _ = check_system(Phi, C, None, tau)
    F = _mat(F, "F", Phi.shape[0])
    if F.shape[1] != C.shape[0]:
        raise ValueError(f"F must have one column per output ({C.shape[0]}); got {F.shape}")
    return Phi - F @ C @ np.linalg.matrix_power(np.linalg.inv(Phi), tau)


def _delay_weights(Phi: NDArray[np.float64], tau: int) -> list[NDArray[np.float64]]:
    """``[Phi^{i - tau - 1} for i = 1..tau]`` (the weights of eqs. (4)–(7))."""
    Pinv = np.linalg.inv(Phi)
    return [np.linalg.matrix_power(Pinv, tau + 1 - i) for i in range(1, tau + 1)]


def error_system(plant: SampledPlant, F: ArrayLike, Q: ArrayLike, tau: int,
                 residual: str = "paper") -> ct.StateSpace:
    """State space from ``[d; f]`` to ``[r; e]`` for a constant delay (eqs. (7), (9)–(12)).

    The state stacks ``e(k)`` and the past inputs ``d(k-1..k-tau)``, ``f(k-1..k-tau)``.
    ``residual="paper"`` gives ``r = Q C e + Q D f`` (eq. (9)); ``residual="delayed"`` gives
    ``r_w = Q (w - what)``. Use :func:`g_rd` and :func:`g_rf` for the blocks of eqs. (11), (12).
    """
    instance(plant, SampledPlant, "plant")
    if residual not in ("paper", "delayed"):
        raise ValueError(f"residual must be 'paper' or 'delayed'; got {residual!r}")
    Phi, C, D = plant.Phi, plant.C, plant.D
    L = observer_matrix(Phi, C, F, tau)
    F = np.asarray(F, dtype=float)
    Q = np.atleast_2d(finite_array(Q, "Q"))
    if Q.shape[1] != C.shape[0]:
        raise ValueError(f"Q must have {C.shape[0]} columns; got {Q.shape}")
    n, q, nf = plant.n, plant.Gamma_d.shape[1], plant.Gamma_f.shape[1]
    nu = q + nf
    W = _delay_weights(Phi, tau)
    N = n + tau * nu
    A = np.zeros((N, N))
    B = np.zeros((N, nu))
    A[:n, :n] = L
    Gin = np.hstack([plant.Gamma_d, plant.Gamma_f])
    B[:n] = Gin
    Dz = np.hstack([np.zeros((D.shape[0], q)), D])  # output feedthrough of [d; f]
    if tau == 0:
        B[:n] -= F @ Dz
    for i in range(1, tau + 1):
        cols = slice(n + (i - 1) * nu, n + i * nu)
        A[:n, cols] = F @ C @ W[i - 1] @ Gin
        if i == tau:
            A[:n, cols] -= F @ Dz
        if i == 1:
            B[cols] = np.eye(nu)
        else:
            A[cols, n + (i - 2) * nu:n + (i - 1) * nu] = np.eye(nu)
    Ce = np.zeros((n, N))
    Ce[:, :n] = np.eye(n)
    if residual == "paper":
        Cr = np.zeros((Q.shape[0], N))
        Cr[:, :n] = Q @ C
        Dr = Q @ Dz
    else:
        Cr = np.zeros((Q.shape[0], N))
        Cr[:, :n] = Q @ C @ np.linalg.matrix_power(np.linalg.inv(Phi), tau)
        for i in range(1, tau + 1):
            cols = slice(n + (i - 1) * nu, n + i * nu)
            Cr[:, cols] = -Q @ C @ W[i - 1] @ Gin
            if i == tau:
                Cr[:, cols] += Q @ Dz
        Dr = np.zeros((Q.shape[0], nu))
        if tau == 0:
            Dr = Q @ Dz
    Cout = np.vstack([Cr, Ce])
    Dout = np.vstack([Dr, np.zeros((n, nu))])
    return ct.ss(A, B, Cout, Dout, dt=plant.T)


def g_rd(plant: SampledPlant, F: ArrayLike, Q: ArrayLike, tau: int,
         residual: str = "paper") -> ct.StateSpace:
    """``G_rd(z)`` of eq. (11) (disturbance to residual)."""
    sys = error_system(plant, F, Q, tau, residual)
    p, q = np.atleast_2d(Q).shape[0], plant.Gamma_d.shape[1]
    return sys[:p, :q]


def g_rf(plant: SampledPlant, F: ArrayLike, Q: ArrayLike, tau: int,
         residual: str = "paper") -> ct.StateSpace:
    """``G_rf(z)`` of eq. (12) (fault to residual)."""
    sys = error_system(plant, F, Q, tau, residual)
    p, q = np.atleast_2d(Q).shape[0], plant.Gamma_d.shape[1]
    return sys[:p, q:]


def eq11_response(plant: SampledPlant, F: ArrayLike, Q: ArrayLike, tau: int,
                  z: ArrayLike) -> NDArray[np.complex128]:
    """``G_rd(z) = Q C (zI - L)^{-1} (Gamma_d + F C sum_i Phi^{i-tau-1} Gamma_d z^{-i})`` (11),
    evaluated directly at the points ``z`` (an independent route to :func:`g_rd`)."""
    L = observer_matrix(plant.Phi, plant.C, F, tau)
    F = np.asarray(F, dtype=float)
    H = np.atleast_2d(Q) @ plant.C
    W = _delay_weights(plant.Phi, tau)
    out = []
    if isinstance(z, (str, bytes)):
        raise TypeError(f"z must be numbers; got {z!r}")
    zs = np.atleast_1d(np.asarray(z, dtype=complex))
    if zs.ndim != 1 or zs.size == 0 or not np.all(np.isfinite(zs)):
        raise ValueError(f"z must be a non-empty finite vector of points; got {z!r:.80}")
    for zk in zs:
        E = plant.Gamma_d + sum((F @ plant.C @ W[i - 1] @ plant.Gamma_d * zk ** (-i)
                                 for i in range(1, tau + 1)), np.zeros_like(plant.Gamma_d))
        out.append(H @ np.linalg.solve(zk * np.eye(plant.n) - L, E))
    return np.array(out)


def frequency_gain(sys: ct.StateSpace, n_freq: int = 2000) -> tuple[NDArray[np.float64],
                                                                    NDArray[np.float64]]:
    """Largest singular value of ``sys(e^{j w T})`` on ``n_freq`` frequencies in ``[0, pi/T]``."""
    _discrete(sys, "sys")
    w = np.linspace(0.0, np.pi / sys.dt, integer(n_freq, "n_freq", 1))
    resp = sys(np.exp(1j * w * sys.dt))
    resp = np.asarray(resp).reshape(sys.noutputs, sys.ninputs, -1)
    sig = np.array([np.linalg.norm(resp[:, :, k], 2) for k in range(resp.shape[2])])
    return w, sig


def _discrete(sys: object, name: str) -> None:
    """``TypeError`` unless ``sys`` is a ``control.StateSpace``; ``ValueError`` unless it is
    discrete-time with a finite positive period and finite matrices."""
    if not isinstance(sys, ct.StateSpace):
        raise TypeError(f"{name} must be a control.StateSpace; got {type(sys).__name__}")
    if not sys.isdtime(strict=True) or sys.dt is True:
        raise ValueError(f"{name} must be discrete-time with a numeric period; got dt={sys.dt!r}")
    positive(sys.dt, f"{name}.dt")
    for part in ("A", "B", "C", "D"):
        finite_array(getattr(sys, part), f"{name}.{part}", nonempty=False)


def markov_parameters(sys: ct.StateSpace, count: int) -> NDArray[np.float64]:
    """``[D, C B, C A B, ...]`` (``count`` terms): the impulse response of a discrete system."""
    _discrete(sys, "sys")
    count = integer(count, "count", 1)
    A, B, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    out, M = [D], B
    for _ in range(count - 1):
        out.append(C @ M)
        M = A @ M
    return np.array(out)


@dataclass
class Simulation:
    """Trajectories of :func:`simulate` (row ``k`` = time ``k T``)."""

    x: NDArray[np.float64]
    xhat: NDArray[np.float64]
    y: NDArray[np.float64]
    w: NDArray[np.float64]
    what: NDArray[np.float64]
    r: NDArray[np.float64]
    r_w: NDArray[np.float64]
    tau: NDArray[np.int64]
    u: NDArray[np.float64]

    @property
    def e(self) -> NDArray[np.float64]:
        """Estimation error ``x - xhat``."""
        return self.x - self.xhat


def _check_tau(tau: int | ArrayLike, steps: int, tau_max: int | None) -> NDArray[np.int64]:
    t = np.asarray(tau)
    if t.dtype.kind not in "iuf":
        raise TypeError(f"tau must be an integer or a sequence of integers; got {tau!r:.80}")
    if t.ndim == 0:
        t = np.full(steps, t)
    if t.shape != (steps,):
        raise ValueError(f"tau must be an integer or a sequence of {steps} integers; "
                         f"got shape {t.shape}")
    if not np.all(np.equal(np.mod(t, 1), 0)):
        raise ValueError("tau_k must be whole numbers of sampling periods")
    t = t.astype(np.int64)
    if np.any(t < 0):
        raise ValueError(f"tau_k must be >= 0; got min {t.min()}")
    if tau_max is not None and np.any(t > tau_max):
        raise ValueError(f"tau_k out of range: max {t.max()} exceeds the bound tau_max = "
                         f"{tau_max} the gains were designed for")
    return t


def simulate(plant: SampledPlant, F: ArrayLike | Mapping[int, ArrayLike], Q: ArrayLike,
             tau: int | Sequence[int], u: ArrayLike, d: ArrayLike, f: ArrayLike,
             x0: ArrayLike | None = None, xhat0: ArrayLike | None = None,
             noise: ArrayLike | None = None, feedback: ArrayLike | None = None) -> Simulation:
    """Run plant (2), network ``w(k) = y(k - tau_k)`` and observer (6) for ``K`` steps.

    ``F`` is one gain or a mapping ``tau -> F_tau`` (time-varying delay: the gain of the current
    delay is used, eq. (6) with ``F_{tau_k}``); ``tau`` a constant or a length-``K`` sequence
    bounded by the largest key of ``F``. ``u``, ``d``, ``f`` are ``(K, .)`` input sequences;
    ``noise`` (optional, ``(K, m)``) is added to the measured output ``y`` before transmission;
    ``feedback`` (optional gain ``K_c``) closes the loop with ``u(k) = u_ext(k) - K_c xhat(k)``
    (the plant of the paper's example is open-loop unstable). The applied input is ``sim.u``.
    Returns :class:`Simulation` with residuals ``r`` (eq. (9)) and ``r_w = Q (w - what)``.
    """
    n, m = plant.n, plant.C.shape[0]
    u = _mat(u, "u")
    K = u.shape[0]
    d, f = _mat(d, "d", K), _mat(f, "f", K)
    if u.shape[1] != plant.Gamma.shape[1] or d.shape[1] != plant.Gamma_d.shape[1] \
            or f.shape[1] != plant.Gamma_f.shape[1]:
        raise ValueError(f"inputs must have widths {plant.Gamma.shape[1]}, "
                         f"{plant.Gamma_d.shape[1]}, {plant.Gamma_f.shape[1]} (u, d, f); got "
                         f"{u.shape[1]}, {d.shape[1]}, {f.shape[1]}")
    gains = dict(F) if isinstance(F, Mapping) else None
    if gains is not None:
        taus = _check_tau(tau, K, max(gains))
        missing = set(taus.tolist()) - set(gains)
        if missing:
            raise ValueError(f"no gain F_tau for delays {sorted(missing)}")
    else:
        taus = _check_tau(tau, K, None)
        gains = {int(t): F for t in set(taus.tolist())}
    gains = {k: _mat(v, f"F_{k}", n) for k, v in gains.items()}
    Q = np.atleast_2d(finite_array(Q, "Q"))
    v = np.zeros((K, m)) if noise is None else _mat(noise, "noise", K)
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(n)
    xh = np.zeros(n) if xhat0 is None else np.asarray(xhat0, dtype=float).reshape(n)
    Pinv = np.linalg.inv(plant.Phi)
    P, Gu, Gd, Gf, C, D = plant.Phi, plant.Gamma, plant.Gamma_d, plant.Gamma_f, plant.C, plant.D
    Kfb = np.zeros((u.shape[1], n)) if feedback is None else _mat(feedback, "feedback",
                                                                    u.shape[1])
    if Kfb.shape[1] != n:
        raise ValueError(f"feedback must be ({u.shape[1]}, {n}); got {Kfb.shape}")
    x = np.zeros((K + 1, n))
    x[0] = x0
    y = np.zeros((K, m))
    xhat = np.zeros((K + 1, n))
    xhat[0] = xh
    w = np.zeros((K, m))
    what = np.zeros((K, m))
    ua = np.zeros_like(u)
    for k in range(K):
        t = int(taus[k])
        y[k] = C @ x[k] + D @ f[k] + v[k]
        if k - t >= 0:
            w[k] = y[k - t]
        else:  # unforced history before time 0
            w[k] = C @ np.linalg.matrix_power(Pinv, t - k) @ x0
        pred = C @ np.linalg.matrix_power(Pinv, t) @ xhat[k]
        for i in range(1, t + 1):
            if k - i >= 0:
                pred -= C @ np.linalg.matrix_power(Pinv, t + 1 - i) @ Gu @ ua[k - i]
        what[k] = pred
        ua[k] = u[k] - Kfb @ xhat[k]
        x[k + 1] = P @ x[k] + Gu @ ua[k] + Gd @ d[k] + Gf @ f[k]
        xhat[k + 1] = P @ xhat[k] + Gu @ ua[k] + gains[t] @ (w[k] - what[k])
    r = (y - xhat[:K] @ C.T) @ Q.T
    r_w = (w - what) @ Q.T
    return Simulation(x[:K], xhat[:K], y, w, what, r, r_w, taus, ua)


def propagate_error(plant: SampledPlant, F: ArrayLike | Mapping[int, ArrayLike],
                    tau: int | Sequence[int], d: ArrayLike, f: ArrayLike, e0: ArrayLike,
                    noise: ArrayLike | None = None) -> NDArray[np.float64]:
    """Iterate the error dynamics (7) directly (time-varying ``tau_k`` allowed)::

        e(k+1) = L_tau e + Gamma_d d(k) + F C sum_i Phi^{i-tau-1} (Gamma_d d + Gamma_f f)(k-i)
                 + Gamma_f f(k) - F D f(k - tau) - F v(k - tau)

    (inputs before time 0 are zero). An independent route to the ``e`` of :func:`simulate`.
    """
    d = _mat(d, "d")
    K = d.shape[0]
    f = _mat(f, "f", K)
    gains = dict(F) if isinstance(F, Mapping) else None
    taus = _check_tau(tau, K, max(gains) if gains else None)
    if gains is None:
        gains = {int(t): np.asarray(F, dtype=float) for t in set(taus.tolist())}
    v = np.zeros((K, plant.C.shape[0])) if noise is None else _mat(noise, "noise", K)
    e = np.zeros((K, plant.n))
    e[0] = finite_array(e0, "e0").reshape(plant.n)
    C, Phi = plant.C, plant.Phi
    for k in range(K - 1):
        t = int(taus[k])
        Ft = gains[t]
        L = observer_matrix(Phi, C, Ft, t)
        W = _delay_weights(Phi, t)
        acc = L @ e[k] + plant.Gamma_d @ d[k] + plant.Gamma_f @ f[k]
        for i in range(1, t + 1):
            if k - i >= 0:
                acc += Ft @ C @ W[i - 1] @ (plant.Gamma_d @ d[k - i] + plant.Gamma_f @ f[k - i])
        if k - t >= 0:
            acc -= Ft @ (plant.D @ f[k - t] + v[k - t])
        e[k + 1] = acc
    return e
