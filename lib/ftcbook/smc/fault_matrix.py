"""Fault-matrix estimation and fault-tolerant control (Secs. 4.3–4.5 of the thesis).

The plant is ``dx/dt = A x + E (g(x) Theta u + Delta_d)`` with ``x = (x1, x2)`` and a diagonal
*fault matrix* ``Theta`` (healthy: ``I``). Three pieces sit around the terminal sliding mode of
:mod:`ftcbook.smc.fixed_time_smc`:

- a disturbance observer (4.13)–(4.15) for an exosystem ``dzeta/dt = A_o zeta``,
  ``Delta_d = D zeta``, with ``p(x) = K x2`` and ``l = dp/dx = [0, K]``;
- a fault-matrix observer (4.16) with the update law (4.20), fed the disturbance estimate (4.21);
- the fault-tolerant input ``u = Theta_hat^{-1} u*`` (4.24)–(4.25), with a floor on ``|Theta_hat|``.

Conventions fixed here, where the thesis is loose (see the chapter): observers run in the plant's
coordinates ``x`` (the reference terms of (4.13) and (4.16) cancel), the observer injects the
disturbance estimate as an input ``E Delta_d_hat`` (the error equation its proof (4.19) uses), and
both observers use ``Theta_hat`` in place of the unknown ``Theta``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from ftcbook.book.checks import choice, finite, finite_array, finite_vector, instance, positive
from ftcbook.smc.fixed_time_smc import FixedTimeTSM

IVP_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
"""Integrators of ``scipy.integrate.solve_ivp`` that :func:`simulate_example` accepts."""

DEFAULT_FLOOR = 0.05
"""Smallest ``|theta_hat_i|`` the fault-tolerant law divides by; below it, ``±floor`` is used."""


class SingularFaultMatrixError(ValueError):
    """``Theta_hat`` has an entry below the floor and the caller asked for no guarding."""


def _matrix(a: ArrayLike, shape: tuple[int, int], name: str) -> NDArray[np.float64]:
    m = np.asarray(a, dtype=float)
    if m.ndim == 1 and shape[1] == 1:
        m = m[:, None]
    if m.ndim == 1 and shape[0] == 1:
        m = m[None, :]
    if m.shape != shape:
        raise ValueError(f"{name} must have shape {shape}; got {np.shape(a)}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name} must be finite")
    return m


def fault_tolerant_input(u_star: ArrayLike, theta_hat: ArrayLike, *, floor: float = DEFAULT_FLOOR,
                         strict: bool = False) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """``u = Theta_hat^{-1} u*`` for a diagonal ``Theta_hat``, eq. (4.24), guarded.

    An entry with ``|theta_hat_i| < floor`` would make the input blow up (the estimate can pass
    through zero in a transient); it is replaced by ``floor`` with its sign (``+floor`` at 0).

    Returns
    -------
    u, floored
        The input and a mask of the entries that were floored.

    Raises
    ------
    SingularFaultMatrixError
        If ``strict`` and some entry is below the floor.
    ValueError
        If ``floor`` is not positive, or the shapes differ, or a value is not finite.
    """
    if not np.isfinite(floor) or floor <= 0:
        raise ValueError(f"the floor on |theta_hat| must be positive; got {floor!r}")
    u_star = np.asarray(u_star, dtype=float)
    th = np.asarray(theta_hat, dtype=float)
    if u_star.shape != th.shape:
        raise ValueError(f"u* and theta_hat must have the same shape; got {u_star.shape} and "
                         f"{th.shape}")
    if not (np.all(np.isfinite(u_star)) and np.all(np.isfinite(th))):
        raise ValueError("u* and theta_hat must be finite")
    floored = np.abs(th) < floor
    if strict and np.any(floored):
        raise SingularFaultMatrixError(
            f"theta_hat = {th} has an entry with |theta_hat| < {floor}: Theta_hat is (nearly) "
            "singular; pass strict=False to use the floor")
    safe = np.where(floored, np.where(th < 0, -floor, floor), th)
    return u_star / safe, floored


@dataclass(frozen=True)
class DisturbanceObserver:
    """Nonlinear disturbance observer (4.13)–(4.15) for ``Delta_d = D zeta``, ``zeta' = A_o zeta``.

    ``p(x) = K x2`` (relative degree 1 from the disturbance to the velocity) and ``l = [0, K]``.
    With ``zeta_hat = sigma + K x2`` the error obeys
    ``zeta_err' = (A_o - K D) zeta_err + K g (Theta - Theta_hat) u``; ``A_o - K D`` must be Hurwitz.
    """

    Ao: NDArray[np.float64]
    D: NDArray[np.float64]
    K: NDArray[np.float64]

    def __post_init__(self) -> None:
        Ao = np.asarray(self.Ao, dtype=float)
        nz = Ao.shape[0] if Ao.ndim == 2 else -1
        Ao = _matrix(Ao, (nz, nz), "A_o")
        D = np.asarray(self.D, dtype=float)
        n = D.shape[0] if D.ndim == 2 else 1
        D = _matrix(D, (n, nz), "D")
        K = _matrix(self.K, (nz, n), "K")
        object.__setattr__(self, "Ao", Ao)
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "_Ae", Ao - K @ D)
        eig = np.linalg.eigvals(self.error_matrix)
        if not np.all(eig.real < 0):
            raise ValueError(f"A_o - K D must be Hurwitz for the observer to converge; its "
                             f"eigenvalues are {np.round(eig, 4)}")

    @property
    def error_matrix(self) -> NDArray[np.float64]:
        """``A_o - l E D = A_o - K D``, the estimation-error dynamics."""
        return self._Ae.copy()

    @property
    def l(self) -> NDArray[np.float64]:  # noqa: E743 - the thesis's name
        """``l = dp/dx = [0, K]`` of eq. (4.15) (``nz x 2n``)."""
        return np.hstack([np.zeros_like(self.K), self.K])

    def estimate(self, sigma: ArrayLike, x2: ArrayLike) -> tuple[NDArray, NDArray]:
        """``(zeta_hat, Delta_d_hat) = (sigma + K x2, D zeta_hat)``, eq. (4.13); rows: batches."""
        zeta_hat = np.asarray(sigma, dtype=float) + np.asarray(x2, dtype=float) @ self.K.T
        return zeta_hat, zeta_hat @ self.D.T

    def derivative(self, sigma: ArrayLike, x2: ArrayLike, f: ArrayLike,
                   g_theta_u: ArrayLike) -> NDArray[np.float64]:
        """``sigma'`` of eq. (4.13); ``f + g_theta_u`` is the modelled part of ``x2'``.

        Arguments are ``(nz,)``/``(n,)`` vectors or ``(B, nz)``/``(B, n)`` batches of rows.
        """
        p = np.asarray(x2, dtype=float) @ self.K.T
        return (np.asarray(sigma, dtype=float) @ self._Ae.T + p @ self.Ao.T
                - (p @ self.D.T + np.asarray(f) + np.asarray(g_theta_u)) @ self.K.T)


def fault_observer_rhs(A: NDArray, E: NDArray, C: NDArray, L: NDArray, x_hat: NDArray,
                       x: NDArray, u: NDArray, theta_hat: NDArray, g_hat: NDArray, g_x: NDArray,
                       d_hat: NDArray) -> tuple[NDArray, NDArray]:
    """``(x_hat', theta_hat')`` of eqs. (4.16), (4.20) for rows of a batch (diagonal ``g``).

    ``x_hat, x``: ``(B, 2n)``; ``u, theta_hat, g_hat, g_x, d_hat``: ``(B, n)``; ``L``: ``(2n, n)``
    or one per row, ``(B, 2n, n)``.
    """
    y_err = (x - x_hat) @ C.T
    inj = np.einsum("bij,bj->bi", L, y_err) if L.ndim == 3 else y_err @ L.T
    x_hat_dot = x_hat @ A.T + (g_hat * theta_hat * u + d_hat) @ E.T + inj
    return x_hat_dot, u * g_x * y_err


@dataclass(frozen=True)
class FaultMatrixObserver:
    """Luenberger-like observer (4.16) with the fault-matrix update law (4.20).

    ``x_hat' = A x_hat + E (g(x_hat) theta_hat u + Delta_d_hat) + L C (x - x_hat)`` and, for a
    diagonal input gain ``g``, ``theta_hat_j' = u_j g_j(x) (C (x - x_hat))_j``. Assumption 1 of the
    thesis (``P E = C^T``, ``P > 0``) makes this the gradient law of ``V`` (4.18); ``A - L C`` is
    checked Hurwitz.
    """

    A: NDArray[np.float64]
    E: NDArray[np.float64]
    C: NDArray[np.float64]
    L: NDArray[np.float64]

    def __post_init__(self) -> None:
        A = np.asarray(self.A, dtype=float)
        nx = A.shape[0] if A.ndim == 2 else -1
        A = _matrix(A, (nx, nx), "A")
        E = np.asarray(self.E, dtype=float)
        m = E.shape[1] if E.ndim == 2 else 1
        E = _matrix(E, (nx, m), "E")
        C = _matrix(self.C, (m, nx), "C")
        L = _matrix(self.L, (nx, m), "L")
        for name, v in (("A", A), ("E", E), ("C", C), ("L", L)):
            object.__setattr__(self, name, v)
        eig = np.linalg.eigvals(A - L @ C)
        if not np.all(eig.real < 0):
            raise ValueError(f"A - L C must be Hurwitz; its eigenvalues are {np.round(eig, 4)}")

    def derivative(self, x_hat: ArrayLike, x: ArrayLike, u: ArrayLike, theta_hat: ArrayLike,
                   g_hat: ArrayLike, g_x: ArrayLike, d_hat: ArrayLike) -> tuple[NDArray, NDArray]:
        """``(x_hat', theta_hat')`` of eqs. (4.16), (4.20); ``g_hat = g(x_hat)``, ``g_x = g(x)``.

        Vectors, or ``(B, .)`` batches of rows (see :func:`fault_observer_rhs`).
        """
        args = [np.asarray(a, dtype=float) for a in (x_hat, x, u, theta_hat, g_hat, g_x, d_hat)]
        single = args[0].ndim == 1
        args = [np.atleast_2d(a) for a in args]
        xd, th = fault_observer_rhs(self.A, self.E, self.C, self.L, *args)
        return (xd[0], th[0]) if single else (xd, th)


def _g_example(x1: float) -> float:
    return 0.5 * np.sin(x1) + 1.0


@dataclass(frozen=True)
class ThesisExample:
    """The simulation of Sec. 4.5, eqs. (4.29)–(4.38), with the choices the thesis leaves open.

    Printed: ``A = [[0, 1], [1, 0]]``, ``E = [0, 1]^T``, ``g = 0.5 sin x1 + 1`` (4.30),
    ``A_o``, ``D`` (4.32), the manifold (4.33), ``beta``, ``xi`` (4.34), ``tau`` (4.35),
    ``K`` (4.36), ``P``, ``L`` (4.37) and ``C = [2, 3]`` implied by (4.38). Chosen (not printed):
    initial states, ``theta_hat(0)``, ``zeta(0)``, and which ``beta`` goes with which ``xi``.
    """

    A: NDArray[np.float64] = field(default_factory=lambda: np.array([[0.0, 1.0], [1.0, 0.0]]))
    E: NDArray[np.float64] = field(default_factory=lambda: np.array([[0.0], [1.0]]))
    g: Callable[[float], float] = _g_example
    Ao: NDArray[np.float64] = field(default_factory=lambda: np.array([[0.0, -0.1], [0.1, 0.0]]))
    D: NDArray[np.float64] = field(default_factory=lambda: np.array([[0.5, 0.5]]))
    K: NDArray[np.float64] = field(default_factory=lambda: np.array([[5.0], [0.5]]))
    C: NDArray[np.float64] = field(default_factory=lambda: np.array([[2.0, 3.0]]))
    L: NDArray[np.float64] = field(default_factory=lambda: np.array([[2.0], [0.3]]))
    tsm: FixedTimeTSM = field(default_factory=lambda: FixedTimeTSM(
        alpha1=0.2, alpha2=10.0, gamma1=(23, 11), gamma2=(7, 5),
        beta1=11.0, beta2=0.7, xi1=(11, 15), xi2=(13, 7), tau=0.01))
    x0: tuple[float, float] = (0.0, 0.0)
    x_hat0: tuple[float, float] = (0.5, 0.0)
    zeta0: tuple[float, float] = (1.0, 0.0)
    theta_hat0: float = 1.5
    t_final: float = 80.0
    t_switch: float = 40.0
    theta: tuple[float, float] = (1.0, 1.2)
    reference: tuple[float, float] = (1.0, 2.0)

    def __post_init__(self) -> None:
        for name in ("x0", "x_hat0", "zeta0", "theta", "reference"):
            finite_array(getattr(self, name), name, (2,))
        finite(self.theta_hat0, "theta_hat0")
        if not 0 < positive(self.t_switch, "t_switch") < positive(self.t_final, "t_final"):
            raise ValueError(f"need 0 < t_switch < t_final; got {self.t_switch}, {self.t_final}")

    def disturbance_observer(self) -> DisturbanceObserver:
        return DisturbanceObserver(self.Ao, self.D, self.K)

    def fault_observer(self) -> FaultMatrixObserver:
        return FaultMatrixObserver(self.A, self.E, self.C, self.L)


@dataclass(frozen=True)
class ExampleRun:
    """Time histories of one run of :class:`ThesisExample` (state columns: x1, x2)."""

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    x_hat: NDArray[np.float64]
    theta: NDArray[np.float64]
    theta_hat: NDArray[np.float64]
    d: NDArray[np.float64]
    d_hat: NDArray[np.float64]
    u: NDArray[np.float64]
    s: NDArray[np.float64]
    reference: NDArray[np.float64]
    floored: int

    @staticmethod
    def _window(t0: float, t1: float) -> tuple[float, float]:
        """``(t0, t1)`` checked: ``t0`` finite, ``t1`` finite or ``inf``, ``t0 <= t1``."""
        t0 = finite(t0, "t0")
        t1 = np.inf if isinstance(t1, (float, np.floating)) and t1 == np.inf else finite(t1, "t1")
        if t1 < t0:
            raise ValueError(f"need t0 <= t1; got t0 = {t0}, t1 = {t1}")
        return t0, t1

    def total_variation(self, t0: float = 0.0, t1: float = np.inf) -> float:
        """``sum |u_{k+1} - u_k|`` over samples in ``[t0, t1]``: the chattering measure."""
        t0, t1 = self._window(t0, t1)
        m = (self.t >= t0) & (self.t <= t1)
        return float(np.abs(np.diff(self.u[m])).sum())

    def tracking_error(self, t0: float, t1: float) -> float:
        """Largest ``|x1 - x_d|`` over ``[t0, t1]``."""
        t0, t1 = self._window(t0, t1)
        m = (self.t >= t0) & (self.t <= t1)
        if not m.any():
            raise ValueError(f"no sample lies in [t0, t1] = [{t0}, {t1}]")
        return float(np.abs(self.x[m, 0] - self.reference[m]).max())


@dataclass(frozen=True)
class Variant:
    """One closed loop run of the example: which parts are on, and the observer gain ``L``."""

    name: str = "fault-tolerant (thesis)"
    use_do: bool = True
    compensate: bool = True
    L: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise TypeError(f"name must be a string; got {type(self.name).__name__}")
        if self.L is not None:
            finite_vector(self.L, "L", 2)


class _Loop:
    """Rows of a batch of closed loops; a row's state is (x, zeta, x_hat, sigma, theta_hat)."""

    def __init__(self, ex: ThesisExample, variants: list[Variant], floor: float) -> None:
        self.ex, self.floor = ex, floor
        self.do = ex.disturbance_observer()
        Ls = [ex.L if v.L is None else np.asarray(v.L, dtype=float).reshape(2, 1)
              for v in variants]
        for L in Ls:  # validates shapes and that A - L C is Hurwitz
            FaultMatrixObserver(ex.A, ex.E, ex.C, L)
        self.L = np.stack(Ls)
        self.do_on = np.array([v.use_do for v in variants], dtype=float)
        self.comp = np.array([v.compensate for v in variants])
        self.floored = np.zeros(len(variants), dtype=int)
        self.dk = float((ex.D @ ex.K)[0, 0])

    def schedule(self, t: float) -> tuple[float, float]:
        ex = self.ex
        k = 0 if t < ex.t_switch else 1
        return ex.theta[k], ex.reference[k]

    def d_hat(self, X: NDArray) -> NDArray:
        return self.do.estimate(X[:, 6:8], X[:, 1:2])[1][:, 0] * self.do_on

    def control(self, t: float, X: NDArray, count: bool = False) -> tuple[NDArray, NDArray]:
        ex = self.ex
        _, xd = self.schedule(t)
        x1, x2 = X[:, 0], X[:, 1]
        f = ex.A[1, 0] * x1 + ex.A[1, 1] * x2
        u_star = ex.tsm.control(x1 - xd, x2, f, ex.g(x1), 0.0, self.d_hat(X))
        s = ex.tsm.manifold(x1 - xd, x2)
        u_ft, floored = fault_tolerant_input(u_star, X[:, 8], floor=self.floor)
        if count:
            self.floored += floored & self.comp
        return np.where(self.comp, u_ft, u_star), s

    def rhs(self, t: float, X: NDArray, u: NDArray) -> NDArray:
        ex = self.ex
        theta, _ = self.schedule(t)
        x, zeta, x_hat, sigma, th = X[:, 0:2], X[:, 2:4], X[:, 4:6], X[:, 6:8], X[:, 8:9]
        u = u[:, None]
        gx = ex.g(x[:, 0:1])
        d = zeta @ ex.D.T
        f = x @ ex.A[1:2].T
        dx = x @ ex.A.T + (gx * theta * u + d) @ ex.E.T
        dz = zeta @ ex.Ao.T
        d_hat = self.d_hat(X)[:, None]
        dxh, dth = fault_observer_rhs(ex.A, ex.E, ex.C, self.L, x_hat, x, u, th,
                                      ex.g(x_hat[:, 0:1]), gx, d_hat)
        ds = self.do.derivative(sigma, x[:, 1:2], f, gx * th * u) * self.do_on[:, None]
        return np.concatenate([dx, dz, dxh, ds, dth], axis=1)

    def initial(self, n: int) -> NDArray:
        ex = self.ex
        row = np.array([*ex.x0, *ex.zeta0, *ex.x_hat0, 0.0, 0.0, ex.theta_hat0], dtype=float)
        return np.tile(row, (n, 1))


def _integrate_continuous(loop: _Loop, X0: NDArray, method: str, rtol: float,
                          atol: float) -> tuple[NDArray, NDArray]:
    """Continuous-time loop by ``solve_ivp`` on each side of ``t_switch``, sampled every 0.01 s.

    Returns ``t`` and the states ``(T, B, 9)``.
    """
    ex, B = loop.ex, X0.shape[0]
    ts, Xs = [], []
    for a, b in ((0.0, ex.t_switch), (ex.t_switch, ex.t_final)):
        t_eval = np.linspace(a, b, int(round((b - a) / 0.01)) + 1)

        def fun(t: float, y: NDArray) -> NDArray:
            X = y.reshape(B, -1)
            return loop.rhs(t, X, loop.control(t, X)[0]).ravel()

        sol = solve_ivp(fun, (a, b), X0.ravel(), method=method, t_eval=t_eval, rtol=rtol,
                        atol=atol)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed on [{a}, {b}]: {sol.message}")
        keep = slice(None) if not ts else slice(1, None)
        ts.append(sol.t[keep])
        Xs.append(sol.y.T[keep].reshape(-1, B, X0.shape[1]))
        X0 = sol.y[:, -1].reshape(B, -1)
    return np.concatenate(ts), np.concatenate(Xs)


def _integrate_sampled(loop: _Loop, X0: NDArray,
                       sample_time: float) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Sampled-data loop: ``u`` held over each step ``h``, plant and observers by RK4.

    Returns ``t``, the states ``(T, B, 9)``, inputs and sliding variables ``(T, B)``.
    """
    ex, B = loop.ex, X0.shape[0]
    h = float(sample_time)
    if not np.isfinite(h) or h <= 0:
        raise ValueError(f"sample_time must be positive; got {sample_time!r}")
    n = int(round(ex.t_final / h))
    k_switch = ex.t_switch / h
    if abs(n * h - ex.t_final) > 1e-9 * ex.t_final or abs(k_switch - round(k_switch)) > 1e-6:
        raise ValueError("sample_time must divide t_final and t_switch")
    t = np.arange(n + 1) * h
    X = np.empty((n + 1, B, X0.shape[1]))
    U = np.empty((n + 1, B))
    S = np.empty((n + 1, B))
    X[0] = X0
    for k in range(n):
        tk, Xk = t[k], X[k]
        u, S[k] = loop.control(tk, Xk, count=True)
        U[k] = u
        k1 = loop.rhs(tk, Xk, u)
        k2 = loop.rhs(tk + h / 2, Xk + h / 2 * k1, u)
        k3 = loop.rhs(tk + h / 2, Xk + h / 2 * k2, u)
        k4 = loop.rhs(tk + h, Xk + h * k3, u)
        X[k + 1] = Xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    U[n], S[n] = loop.control(t[n], X[n], count=True)
    return t, X, U, S


def _runs(loop: _Loop, variants: list[Variant], t: NDArray, X: NDArray, U: NDArray,
          S: NDArray) -> dict[str, ExampleRun]:
    """One :class:`ExampleRun` per variant from the batched histories."""
    ex = loop.ex
    sched = np.array([loop.schedule(ti) for ti in t])
    runs = {}
    for b, v in enumerate(variants):
        Xb = X[:, b]
        d = Xb[:, 2:4] @ ex.D[0]
        d_hat = (Xb[:, 6:8] @ ex.D[0] + loop.dk * Xb[:, 1]) * float(v.use_do)
        runs[v.name] = ExampleRun(t=t, x=Xb[:, 0:2], x_hat=Xb[:, 4:6], theta=sched[:, 0],
                                  theta_hat=Xb[:, 8], d=d, d_hat=d_hat, u=U[:, b], s=S[:, b],
                                  reference=sched[:, 1], floored=int(loop.floored[b]))
    return runs


def simulate_example(ex: ThesisExample | None = None, variants: list[Variant] | None = None, *,
                     sample_time: float | None = 1e-3, floor: float = DEFAULT_FLOOR,
                     rtol: float = 1e-8, atol: float = 1e-10,
                     method: str = "LSODA") -> dict[str, ExampleRun]:
    """Simulate the example of Sec. 4.5 (fault and reference step at ``t_switch``), batched.

    ``sample_time=h``: sampled-data control -- ``u`` computed every ``h`` and held (zero-order
    hold) while plant and observers are integrated by classical RK4 with step ``h`` (the vector
    field is only Hölder-continuous at ``e2 = 0`` and ``s = 0``, where adaptive step control
    wastes its effort; and chattering, which the chapter measures, is a sampling effect).
    ``sample_time=None``: continuous-time control, ``scipy.integrate.solve_ivp`` (LSODA) on each
    side of ``t_switch`` so the steps of fault and reference are never integrated across.
    A variant with ``use_do=False`` has ``Delta_d_hat = 0`` in law and observer; with
    ``compensate=False`` it applies ``u*`` without dividing by ``Theta_hat``. All variants are
    integrated together, one row each; returns runs keyed by variant name.
    """
    if ex is not None:
        instance(ex, ThesisExample, "ex")
    ex = ThesisExample() if ex is None else ex
    if sample_time is None:
        choice(method, IVP_METHODS, "method")
        positive(rtol, "rtol")
        positive(atol, "atol")
    else:
        positive(sample_time, "sample_time")
    positive(floor, "floor")
    variants = [Variant()] if variants is None else list(variants)
    for v in variants:
        instance(v, Variant, "each of variants")
    names = [v.name for v in variants]
    if len(set(names)) != len(names):
        raise ValueError(f"variant names must be distinct; got {names}")
    loop = _Loop(ex, variants, floor)
    X0 = loop.initial(len(variants))
    if sample_time is None:
        t, X = _integrate_continuous(loop, X0, method, rtol, atol)
        U = np.empty((t.size, len(variants)))
        S = np.empty_like(U)
        for k, tk in enumerate(t):
            U[k], S[k] = loop.control(tk, X[k], count=True)
    else:
        t, X, U, S = _integrate_sampled(loop, X0, sample_time)
    if not np.all(np.isfinite(X)):
        raise RuntimeError("the closed loop diverged (non-finite state)")
    return _runs(loop, variants, t, X, U, S)
