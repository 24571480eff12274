"""Set-membership fault detection and isolation of the governor paper (Sec. 2, eqs. (1)-(17)).

Stoican, Petzke, Prodan & Streif (IFAC SAFEPROCESS 2018). One Luenberger observer per sensor
(eq. (4)), a delayed feedback from the estimator that a switch picks among the sensors judged
healthy (eq. (6)), and for each sensor the residual (9) over a window of ``tau`` outputs,

    r^i_k = y^i_{[k-tau+1,k]} - Theta^tau_{C^i,A} x_bar_{k-tau}
            - Phi^tau_{C^i,A,B} u_bar_{[k-tau,k-1]}.

Healthy, ``r^i_k`` lies in the time-invariant set ``R^{i,H}`` of Corollary 5 (eq. (14)); after a
total loss of sensor ``i`` (eq. (8)) it lies in ``R^{i,F}_k`` (eq. (15)), which moves with the
reference. When they are disjoint -- equivalently (17), the reference output
``Theta x_bar_{k-tau} + Phi u_bar`` lies outside the "obstacle" ``-V^{i,F,[tau]} (+) R^{i,H}`` --
the test ``r^i_k not in R^{i,H}`` is an exact fault signal.

What this module computes, and where it departs from a literal reading of the paper:

* ``S~^i`` (eq. (5)) and ``S^tau_z`` (eq. (12)) are eps-outer approximations of the minimal RPI
  sets by :func:`ftcbook.sets.invariance.mrpi_outer` (Rakovic et al. 2005, Algorithm 1; the paper
  cites Rakovic & Fiacchini 2008 for the same purpose). The disturbance of (12) ranges over
  ``box(U_i S~^i) x W``, the smallest box enclosing the union of the ``S~^i``, as in the paper.
* ``S^{tau,*}_z`` (eq. (13)) is the convex hull of the projections of ``S^tau_z`` on its ``tau``
  delayed blocks. The convex hull of zonotopes is not a zonotope in general; we test (exactly,
  on facet normals) whether one projection contains all the others -- then the hull *is* that
  projection -- and otherwise fall back to the interval hull of the union, an outer bound
  (:attr:`FDIDesign.tracking_star_method` says which).
* In (14) the term ``Phi_{C^i,A,BK} S~^{i,[tau]}`` bounds the estimation errors of the estimator
  *used in the feedback* during the window, which the switch may take from any healthy sensor,
  not only sensor ``i``. ``feedback_error_set='union_box'`` (default) uses the box enclosing
  ``U_j S~^j`` there, which is valid under switching; ``'own'`` uses ``S~^i`` as printed, valid
  only while the feedback uses estimator ``i``.
* ``coupling='paper'`` (default) bounds ``z_{k-tau}`` and ``z_{[k-2tau+1,k-tau]}`` separately as
  in (14); ``'lifted'`` uses that both are blocks of the same lifted state ``zeta_{k-tau}`` in
  ``S^tau_z`` and maps ``S^tau_z`` once (a subset of the paper's set, still valid).
* In (10) the disturbance window is printed as ``w_{[k-tau+1,k-1]}``; the proof of Lemma 2 and a
  direct expansion give ``w_{[k-tau,k-1]}`` (``tau`` samples, matching ``Phi^tau_{C,A,E}``),
  which is what we use.

Sensors are indexed from 0 in code (the paper's sensor ``i`` is index ``i - 1``). Windows are
stacked oldest first, as in the paper's notation ``x_{[k-N1,k-N2]}``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from itertools import permutations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.control.linear_design import observer_gain
from ftcbook.fdi import example as ex
from ftcbook.fdi.lifted import (
    delayed_loop_matrices,
    phi,
    require_invertible_theta,
    require_observable,
    require_stable_delayed_loop,
    reverse_blocks,
    theta,
)
from ftcbook.sets.invariance import MRPIOuter, mrpi_outer, verify_rpi
from ftcbook.sets.zonotope import Zonotope

NOISE_MODES = ("vertex", "uniform", "mixed", "zero")
"""How :func:`box_noise` draws a bounded signal: at random box vertices, uniformly inside, each
trial one of the two (``'mixed'``), or identically zero."""
MEMBERSHIP_TOL = 1e-9
"""A residual counts as inside a set when no facet is exceeded by more than this."""


# ----------------------------------------------------------------------------- observer gains
@dataclass(frozen=True)
class GainMatch:
    """A printed observer gain matched to the sensor whose error poles it places in range.

    Attributes
    ----------
    printed_index : int
        Position of the gain in :data:`ftcbook.fdi.example.PRINTED_OBSERVER_GAINS`.
    sensor : int
        Sensor index (0-based; the paper's sensor ``sensor + 1``).
    gain : ndarray, shape (n, p)
        The printed gain ``L``.
    poles : ndarray of complex, shape (n,)
        Eigenvalues of ``A - L C^sensor`` with the printed gain (sorted).
    range_violation : float
        Largest distance of a pole outside the stated range (0 inside, inf if complex).
    reproducing_poles : ndarray, shape (n,)
        ``poles`` rounded to the fewest decimals whose pole-placement gain
        (:func:`ftcbook.control.linear_design.observer_gain`) rounds back to the printed gain.
    redesigned_gain : ndarray, shape (n, p)
        That pole-placement gain, unrounded.
    """

    printed_index: int
    sensor: int
    gain: NDArray[np.float64]
    poles: NDArray[np.complex128]
    range_violation: float
    reproducing_poles: NDArray[np.float64]
    redesigned_gain: NDArray[np.float64]


def observer_error_poles(A: ArrayLike, L: ArrayLike, C: ArrayLike) -> NDArray[np.complex128]:
    """Eigenvalues of ``A - L C``, the poles of the estimation error (5), sorted by real part."""
    A = np.asarray(A, dtype=float)
    L = np.atleast_2d(np.asarray(L, dtype=float))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    n = A.shape[0]
    if A.shape != (n, n) or L.shape[0] != n or C.shape != (L.shape[1], n):
        raise ValueError(f"expected A (n, n), L (n, p), C (p, n); got {A.shape}, {L.shape}, "
                         f"{C.shape}")
    return np.sort_complex(np.linalg.eigvals(A - L @ C))


def pole_range_violation(poles: ArrayLike, pole_range: tuple[float, float]) -> float:
    """How far real poles fall outside ``[lo, hi]`` (0 if inside; inf if any pole is complex)."""
    p = np.asarray(poles, dtype=complex)
    lo, hi = pole_range
    if np.any(np.abs(p.imag) > 1e-9):
        return float("inf")
    r = p.real
    return float(max(0.0, np.max(lo - r), np.max(r - hi)))


def match_printed_gains(A: ArrayLike = ex.A, C: Sequence[ArrayLike] = ex.C,
                        gains: Sequence[ArrayLike] = ex.PRINTED_OBSERVER_GAINS,
                        pole_range: tuple[float, float] = ex.OBSERVER_POLE_RANGE,
                        gain_decimals: int = 3) -> tuple[GainMatch, ...]:
    """Assign each printed gain to a sensor by the poles it places (Sec. 4, eq. (31)).

    The paper prints three gains "with poles assigned between 0.9 and 0.95" but the OCR of the
    sensor labels is scrambled. For every pairing of gains with sensors (all permutations) the
    total :func:`pole_range_violation` is computed; the pairing with the smallest total wins and
    must be unique. For each match, the poles are rounded to 1, 2, ... decimals until
    pole placement by :func:`ftcbook.control.linear_design.observer_gain` gives a gain that rounds
    (to ``gain_decimals``) to the printed one: those are the poles the authors placed.

    Returns
    -------
    tuple of GainMatch
        Ordered by sensor.

    Raises
    ------
    ValueError
        If the numbers of gains and sensors differ, no pairing keeps every gain finite-violation
        (real poles), or two pairings tie.
    """
    A = np.asarray(A, dtype=float)
    gains = [np.atleast_2d(np.asarray(g, dtype=float)) for g in gains]
    C = [np.atleast_2d(np.asarray(c, dtype=float)) for c in C]
    if len(gains) != len(C):
        raise ValueError(f"expected one gain per sensor; got {len(gains)} gains, {len(C)} sensors")
    cost = np.array([[pole_range_violation(observer_error_poles(A, g, c), pole_range)
                      for c in C] for g in gains])
    totals = {perm: sum(cost[j, perm[j]] for j in range(len(gains)))
              for perm in permutations(range(len(C)))}
    best = min(totals.values())
    winners = [p for p, v in totals.items() if v == best]
    if not np.isfinite(best):
        raise ValueError("no assignment of the printed gains gives real error poles for every "
                         "sensor; the gains do not come from real pole placement")
    if len(winners) > 1:
        raise ValueError(f"the assignment of printed gains to sensors is ambiguous: {winners}")
    perm = winners[0]
    out = []
    for j, g in enumerate(gains):
        i = perm[j]
        poles = observer_error_poles(A, g, C[i])
        for d in range(1, 7):
            cand = np.round(poles.real, d)
            try:
                L = observer_gain(A, C[i], cand)
            except ValueError:
                continue
            if np.array_equal(np.round(L, gain_decimals), np.round(g, gain_decimals)):
                break
        else:
            cand, L = poles.real, observer_gain(A, C[i], poles.real)
        out.append(GainMatch(j, i, g, poles, float(cost[j, i]), cand, L))
    return tuple(sorted(out, key=lambda m: m.sensor))


def paper_observer_gains(source: str = "printed") -> tuple[NDArray[np.float64], ...]:
    """Observer gains of the example in sensor order.

    ``source='printed'`` gives the printed gains as matched by :func:`match_printed_gains`;
    ``'redesigned'`` the unrounded pole-placement gains for the reproducing poles.
    """
    matches = match_printed_gains()
    if source == "printed":
        return tuple(m.gain for m in matches)
    if source == "redesigned":
        return tuple(m.redesigned_gain for m in matches)
    raise ValueError(f"source must be 'printed' or 'redesigned'; got {source!r}")


# ----------------------------------------------------------------------------- membership
@dataclass(frozen=True)
class Membership:
    """Exact point-in-zonotope test for a full-dimensional zonotope, vectorised.

    In the plane (residuals of the example live in ``R^{p tau} = R^2``) the polygon's vertices
    are sorted by angle about the centre and each point is tested only against the edge of its
    angular sector (one ``searchsorted``), which is exact for convex polygons and needs no loop
    over facets. Elsewhere all halfspaces are tested.
    """

    zonotope: Zonotope
    H: NDArray[np.float64]
    h: NDArray[np.float64]
    _angles: NDArray[np.float64] | None = field(default=None, repr=False)
    _edge_H: NDArray[np.float64] | None = field(default=None, repr=False)
    _edge_h: NDArray[np.float64] | None = field(default=None, repr=False)

    @classmethod
    def of(cls, Z: Zonotope) -> Membership:
        """Precompute the H-representation (and, in 2-D, the angular edge table) of ``Z``."""
        H, h = Z.halfspaces()
        if Z.dim != 2:
            return cls(Z, H, h)
        V = Z.vertices_2d()
        c = Z.center
        gap = np.linalg.norm(np.roll(V, -1, axis=0) - V, axis=1)
        V = V[gap > 1e-12 * max(1.0, float(np.abs(V).max()))]
        ang = np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0])
        order = np.argsort(ang)
        V, ang = V[order], ang[order]
        nxt = np.roll(V, -1, axis=0)
        edge = nxt - V
        normal = np.column_stack([edge[:, 1], -edge[:, 0]])
        normal /= np.linalg.norm(normal, axis=1)[:, None]
        off = np.einsum("ij,ij->i", normal, V)
        flip = normal @ c > off  # make the normals point outward
        normal[flip] *= -1
        off[flip] *= -1
        return cls(Z, H, h, ang, normal, off)

    def margin(self, points: ArrayLike) -> NDArray[np.float64]:
        """``max_j (H_j r - h_j)`` over all facets, shape (B,): ``<= 0`` inside; for unit
        normals a positive value is a lower bound on the Euclidean distance to the set."""
        P = np.asarray(points, dtype=float).reshape(-1, self.zonotope.dim)
        return np.max(P @ self.H.T - self.h, axis=1)

    def contains(self, points: ArrayLike, tol: float = MEMBERSHIP_TOL) -> NDArray[np.bool_]:
        """Whether each point (last axis of ``points``) lies in the set up to ``tol``."""
        P = np.asarray(points, dtype=float)
        shape = P.shape[:-1]
        if P.shape[-1] != self.zonotope.dim:
            raise ValueError(f"points must have last axis {self.zonotope.dim}; got {P.shape}")
        P = P.reshape(-1, self.zonotope.dim)
        if self._angles is None:
            return (self.margin(P) <= tol).reshape(shape)
        d = P - self.zonotope.center
        a = np.arctan2(d[:, 1], d[:, 0])
        k = (np.searchsorted(self._angles, a, side="right") - 1) % self._angles.shape[0]
        val = np.einsum("ij,ij->i", self._edge_H[k], P) - self._edge_h[k]
        return (val <= tol).reshape(shape)


# ----------------------------------------------------------------------------- design
@dataclass(frozen=True)
class FDIDesign:
    """All matrices and sets of Sec. 2 for one plant, gain set and window ``tau``.

    Built by :func:`design_fdi` (or :func:`paper_design` for the example of Sec. 4). Lists are
    indexed by sensor (0-based).

    Attributes
    ----------
    A, B, E, K : ndarray
        Plant (1), delayed feedback (6).
    C, L : tuple of ndarray
        Sensor matrices ``C^i`` and observer gains ``L^i``.
    tau : int
        Feedback delay and residual window.
    W, V, V_fault : Zonotope, tuple of Zonotope
        Disturbance set, healthy and faulty noise sets.
    estimation : tuple of MRPIOuter
        ``S~^i`` of eq. (5): RPI outer approximations (``.Omega``, ``.s``, ``.alpha``, ``.eps``).
    estimation_margins : tuple of float
        :func:`ftcbook.sets.invariance.verify_rpi` margins of the ``S~^i`` (``>= 0`` up to rounding).
    estimation_box : Zonotope
        Smallest box enclosing ``U_i S~^i`` (dashed red in Fig. 2a).
    Gamma, Psi : ndarray
        Lifted delayed loop (12), state ``[z_k; ...; z_{k-tau+1}]``, input ``(x~, w)``.
    spectral_radius : float
        ``rho(Gamma)``.
    tracking : MRPIOuter
        ``S^tau_z``: RPI outer approximation for (12) with ``(x~, w)`` in
        ``estimation_box x W``.
    tracking_margin : float
        Its :func:`ftcbook.sets.invariance.verify_rpi` margin (NaN unless ``verify_tracking``).
    tracking_projections : tuple of Zonotope
        Projections of ``S^tau_z`` on the blocks ``z_k, ..., z_{k-tau+1}`` (Fig. 2b).
    tracking_star : Zonotope
        ``S^{tau,*}_z`` of eq. (13) (see :attr:`tracking_star_method`).
    tracking_star_method : str
        ``'exact: projection l contains the others'`` or ``'interval hull of the union'``.
    feedback_error_set, coupling : str
        Options used for ``R^{i,H}`` (see the module docstring).
    theta, phi_B, phi_BK, phi_E : tuple of ndarray
        ``Theta^tau_{C^i,A}``, ``Phi^tau_{C^i,A,B}``, ``Phi^tau_{C^i,A,BK}``,
        ``Phi^tau_{C^i,A,E}``.
    healthy : tuple of Zonotope
        ``R^{i,H}`` of eq. (14).
    obstacles : tuple of Zonotope
        ``R^{i,H} (+) (-V^{i,F,[tau]})``, the right-hand side of (17).
    healthy_test, obstacle_test : tuple of Membership
        Exact membership tests (and H-representations ``.H``, ``.h``) of those sets.
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    E: NDArray[np.float64]
    K: NDArray[np.float64]
    C: tuple[NDArray[np.float64], ...]
    L: tuple[NDArray[np.float64], ...]
    tau: int
    W: Zonotope
    V: tuple[Zonotope, ...]
    V_fault: tuple[Zonotope, ...]
    estimation: tuple[MRPIOuter, ...]
    estimation_margins: tuple[float, ...]
    estimation_box: Zonotope
    Gamma: NDArray[np.float64]
    Psi: NDArray[np.float64]
    spectral_radius: float
    tracking: MRPIOuter
    tracking_margin: float
    tracking_projections: tuple[Zonotope, ...]
    tracking_star: Zonotope
    tracking_star_method: str
    feedback_error_set: str
    coupling: str
    theta: tuple[NDArray[np.float64], ...]
    phi_B: tuple[NDArray[np.float64], ...]
    phi_BK: tuple[NDArray[np.float64], ...]
    phi_E: tuple[NDArray[np.float64], ...]
    healthy: tuple[Zonotope, ...]
    obstacles: tuple[Zonotope, ...]
    healthy_test: tuple[Membership, ...] = field(repr=False)
    obstacle_test: tuple[Membership, ...] = field(repr=False)

    @property
    def n_sensors(self) -> int:
        """Number of sensors."""
        return len(self.C)

    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[0]

    @property
    def p(self) -> int:
        """Output dimension of each sensor."""
        return self.C[0].shape[0]


def _box_set(bound: float | ArrayLike | Zonotope, dim: int, name: str) -> Zonotope:
    if isinstance(bound, Zonotope):
        if bound.dim != dim:
            raise ValueError(f"{name} must have dimension {dim}; got {bound.dim}")
        return bound
    r = np.broadcast_to(np.asarray(bound, dtype=float), (dim,))
    return Zonotope.from_box(r)


def _star(S: Zonotope, n: int, tau: int) -> tuple[tuple[Zonotope, ...], Zonotope, str]:
    """Projections of the lifted set on its blocks and the bound ``S^{tau,*}_z`` of (13)."""
    projections = tuple(S.linear_map(np.eye(n, n * tau, j * n)).reduce_parallel()
                        for j in range(tau))
    for j, P in enumerate(projections):
        if not P.is_full_dimensional():
            continue
        H, h = P.halfspaces()
        if all(np.all(Q.support(H) <= h + 1e-12) for Q in projections):
            return projections, P, f"exact: projection {j} contains the others"
    lo = np.min([P.interval_hull()[0] for P in projections], axis=0)
    hi = np.max([P.interval_hull()[1] for P in projections], axis=0)
    return projections, Zonotope.box(lo, hi), "interval hull of the union"


def design_fdi(A: ArrayLike, B: ArrayLike, E: ArrayLike, C: Sequence[ArrayLike],
               L: Sequence[ArrayLike], K: ArrayLike, tau: int,
               W: float | ArrayLike | Zonotope, V: Sequence[float | ArrayLike | Zonotope],
               V_fault: Sequence[float | ArrayLike | Zonotope], eps: float = 1e-3,
               feedback_error_set: str = "union_box", coupling: str = "paper",
               verify: bool = True, verify_tracking: bool = False) -> FDIDesign:
    """Build the sets of Sec. 2.3 and the residual sets (14) of Corollary 5.

    Parameters
    ----------
    A, B, E : array_like
        Plant (1a): ``x+ = A x + B u + E w``.
    C, L : sequence of array_like
        One sensor matrix ``C^i`` (1b) and observer gain ``L^i`` (4a) per sensor.
    K : array_like, shape (m, n)
        Delayed feedback of (6).
    tau : int
        Delay and residual window; ``Theta^tau_{C^i,A}`` need not be invertible here (only the
        state-plane picture of Fig. 3 needs it).
    W, V, V_fault : float, array_like or Zonotope
        Bounds of ``w``, ``eta^i``, ``eta^{i,F}``: a half-width (scalar or per component) gives a
        centred box.
    eps : float
        Accuracy of the RPI outer approximations (infinity norm).
    feedback_error_set : {'union_box', 'own'}
        Set bounding the feedback estimator's error in (14) (module docstring).
    coupling : {'paper', 'lifted'}
        Bound ``z_{k-tau}`` and ``z_{[k-2tau+1,k-tau]}`` separately (14) or jointly.
    verify : bool
        Compute the RPI margins of the ``S~^i`` with :func:`ftcbook.sets.invariance.verify_rpi`.
    verify_tracking : bool
        Also verify ``S^tau_z`` (facet enumeration in ``R^{n tau}``: ~30 s for the example at
        ``eps = 1e-3``, hence off by default; :attr:`FDIDesign.tracking_margin` is NaN then).

    Raises
    ------
    ValueError
        On shape mismatches, an unobservable ``(A, C^i)``
        (:class:`ftcbook.fdi.lifted.UnobservablePair`), an unstable observer ``A - L^i C^i``, or a
        ``K`` that does not stabilise the lifted loop (:class:`ftcbook.fdi.lifted.UnstableDelayedLoop`).
    """
    if feedback_error_set not in ("union_box", "own"):
        raise ValueError(f"feedback_error_set must be 'union_box' or 'own'; "
                         f"got {feedback_error_set!r}")
    if coupling not in ("paper", "lifted"):
        raise ValueError(f"coupling must be 'paper' or 'lifted'; got {coupling!r}")
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be square; got shape {A.shape}")
    n = A.shape[0]

    def column(M: ArrayLike) -> NDArray[np.float64]:
        M = np.asarray(M, dtype=float)
        return M[:, None] if M.ndim == 1 else M

    B, E, K = column(B), column(E), np.atleast_2d(np.asarray(K, dtype=float))
    if B.shape[0] != n or E.shape[0] != n:
        raise ValueError(f"B and E must have {n} rows to match A; got {B.shape} and {E.shape}")
    C = tuple(np.atleast_2d(np.asarray(c, dtype=float)) for c in C)
    L = tuple(column(g) for g in L)
    S = len(C)
    if S == 0 or len(L) != S or len(V) != S or len(V_fault) != S:
        raise ValueError(f"expected one gain and noise bound per sensor: {len(C)} sensors, "
                         f"{len(L)} gains, {len(V)} noise sets, {len(V_fault)} fault sets")
    p = C[0].shape[0]
    for i, (c, g) in enumerate(zip(C, L, strict=True)):
        if c.shape != (p, n):
            raise ValueError(f"C[{i}] must have shape ({p}, {n}); got {c.shape}")
        if g.shape != (n, p):
            raise ValueError(f"L[{i}] must have shape ({n}, {p}); got {g.shape}")
        require_observable(A, c)
        rho = float(np.max(np.abs(np.linalg.eigvals(A - g @ c))))
        if rho >= 1:
            raise ValueError(f"observer {i} is unstable: spectral radius of A - L C is "
                             f"{rho:.6g}, expected < 1")
    rho = require_stable_delayed_loop(A, B, K, tau)
    Wz = _box_set(W, E.shape[1], "W")
    Vz = tuple(_box_set(v, p, f"V[{i}]") for i, v in enumerate(V))
    VFz = tuple(_box_set(v, p, f"V_fault[{i}]") for i, v in enumerate(V_fault))

    # S~^i, eq. (5): x~+ = (A - L C) x~ + [-L, E] (eta, w).
    est, margins = [], []
    for i in range(S):
        F = A - L[i] @ C[i]
        Bd = np.hstack([-L[i], E])
        D = Vz[i].cartesian_product(Wz)
        res = mrpi_outer(F, D, eps, B=Bd)
        est.append(res)
        margins.append(verify_rpi(F, D, res.Omega, B=Bd) if verify else float("nan"))
    lo = np.min([r.Omega.interval_hull()[0] for r in est], axis=0)
    hi = np.max([r.Omega.interval_hull()[1] for r in est], axis=0)
    box = Zonotope.box(lo, hi)

    # S^tau_z, eq. (12), and S^{tau,*}_z, eq. (13).
    Gamma, Psi = delayed_loop_matrices(A, B, K, E, tau)
    D = box.cartesian_product(Wz)
    tracking = mrpi_outer(Gamma, D, eps, B=Psi)
    tracking_margin = (verify_rpi(Gamma, D, tracking.Omega, B=Psi, max_subsets=10**8)
                       if verify_tracking else float("nan"))
    projections, star, method = _star(tracking.Omega, n, tau)

    th, pB, pBK, pE, healthy, obstacles = [], [], [], [], [], []
    for i in range(S):
        T = theta(C[i], A, tau)
        PB, PBK, PE = phi(C[i], A, B, tau), phi(C[i], A, B @ K, tau), phi(C[i], A, E, tau)
        own = est[i].Omega if feedback_error_set == "own" else box
        R = Vz[i].power(tau) + PBK @ own.power(tau) + PE @ Wz.power(tau)
        if coupling == "paper":
            R = R + T @ star + PBK @ (-star).power(tau)
        else:
            M = T @ np.eye(n, n * tau) - PBK @ reverse_blocks(n, tau)
            R = R + M @ tracking.Omega
        R = R.reduce_parallel()
        th.append(T)
        pB.append(PB)
        pBK.append(PBK)
        pE.append(PE)
        healthy.append(R)
        obstacles.append((R + (-VFz[i].power(tau))).reduce_parallel())
    return FDIDesign(
        A=A, B=B, E=E, K=K, C=C, L=L, tau=int(tau), W=Wz, V=Vz, V_fault=VFz,
        estimation=tuple(est), estimation_margins=tuple(margins), estimation_box=box,
        Gamma=Gamma, Psi=Psi, spectral_radius=rho, tracking=tracking,
        tracking_margin=tracking_margin,
        tracking_projections=projections, tracking_star=star, tracking_star_method=method,
        feedback_error_set=feedback_error_set, coupling=coupling, theta=tuple(th),
        phi_B=tuple(pB), phi_BK=tuple(pBK), phi_E=tuple(pE), healthy=tuple(healthy),
        obstacles=tuple(obstacles), healthy_test=tuple(Membership.of(R) for R in healthy),
        obstacle_test=tuple(Membership.of(Ob) for Ob in obstacles))


def paper_design(eps: float = 1e-3, gains: str = "printed", tau: int = ex.TAU,
                 **options: str | bool) -> FDIDesign:
    """:func:`design_fdi` for the example of Sec. 4 (eqs. (28)-(32)).

    ``gains`` is passed to :func:`paper_observer_gains`; ``options`` to :func:`design_fdi`.
    """
    S = len(ex.C)
    return design_fdi(ex.A, ex.B, ex.E, ex.C, paper_observer_gains(gains), ex.K, tau,
                      ex.W_BOUND, [ex.ETA_BOUND] * S, [ex.ETA_FAULT_BOUND] * S, eps=eps,
                      **options)


# ----------------------------------------------------------------------------- residuals
def _windows(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike) -> tuple[NDArray, NDArray]:
    xbar = np.asarray(xbar, dtype=float)
    ubar = np.asarray(ubar, dtype=float)
    n, m, tau = design.n, design.B.shape[1], design.tau
    if xbar.shape[-1] != n:
        raise ValueError(f"x_bar_(k-tau) must have last axis {n}; got shape {xbar.shape}")
    if ubar.shape[-2:] != (tau, m):
        raise ValueError(f"u_bar_[k-tau,k-1] must end with shape ({tau}, {m}) (tau inputs, "
                         f"oldest first); got {ubar.shape}")
    return xbar, ubar.reshape(*ubar.shape[:-2], tau * m)


def reference_output(design: FDIDesign, i: int, xbar_past: ArrayLike,
                     ubar_window: ArrayLike) -> NDArray[np.float64]:
    """``y_bar^i = Theta^tau_{C^i,A} x_bar_{k-tau} + Phi^tau_{C^i,A,B} u_bar_{[k-tau,k-1]}``.

    The left-hand side of (17): the outputs of sensor ``i`` over ``[k-tau+1, k]`` that the
    reference predicts. ``xbar_past`` has shape (..., n), ``ubar_window`` (..., tau, m).
    """
    x, u = _windows(design, xbar_past, ubar_window)
    return x @ design.theta[i].T + u @ design.phi_B[i].T


def residual(design: FDIDesign, i: int, y_window: ArrayLike, xbar_past: ArrayLike,
             ubar_window: ArrayLike) -> NDArray[np.float64]:
    """Residual (9): ``r^i_k = y^i_{[k-tau+1,k]} - y_bar^i``.

    ``y_window`` has shape (..., tau, p) (oldest first), the others as in
    :func:`reference_output`; the result has shape (..., p tau).
    """
    y = np.asarray(y_window, dtype=float)
    if y.shape[-2:] != (design.tau, design.p):
        raise ValueError(f"y^i_[k-tau+1,k] must end with shape ({design.tau}, {design.p}); "
                         f"got {y.shape}")
    return y.reshape(*y.shape[:-2], -1) - reference_output(design, i, xbar_past, ubar_window)


def faulty_residual_set(design: FDIDesign, i: int, xbar_past: ArrayLike,
                        ubar_window: ArrayLike) -> Zonotope:
    """``R^{i,F}_k = V^{i,F,[tau]} (+) {-y_bar^i}`` of eq. (15), for one time instant."""
    ybar = reference_output(design, i, xbar_past, ubar_window)
    if ybar.ndim != 1:
        raise ValueError("faulty_residual_set takes one time instant: x_bar_(k-tau) of shape "
                         f"(n,) and u_bar of shape (tau, m); got y_bar of shape {ybar.shape}")
    return design.V_fault[i].power(design.tau) - ybar


def fault_flags(design: FDIDesign, residuals: ArrayLike,
                tol: float = MEMBERSHIP_TOL) -> NDArray[np.bool_]:
    """The FDI decision ``r^i_k not in R^{i,H}`` (Sec. 3): True means sensor ``i`` is faulty.

    ``residuals`` has shape (..., n_sensors, p tau); the result (..., n_sensors).
    """
    r = np.asarray(residuals, dtype=float)
    if r.shape[-2:] != (design.n_sensors, design.p * design.tau):
        raise ValueError(f"residuals must end with shape ({design.n_sensors}, "
                         f"{design.p * design.tau}); got {r.shape}")
    return np.stack([~design.healthy_test[i].contains(r[..., i, :], tol)
                     for i in range(design.n_sensors)], axis=-1)


def select_estimator(excluded: ArrayLike, previous: ArrayLike | None = None) -> NDArray[np.intp]:
    """The switch SW of Fig. 1: the lowest-index estimator not excluded.

    ``excluded`` has shape (..., n_sensors). Where every estimator is excluded the result is
    ``previous`` (or -1 without it): the paper assumes at least one healthy sensor.
    """
    ex_ = np.asarray(excluded, dtype=bool)
    ok = ~ex_
    first = np.argmax(ok, axis=-1)
    none = ~ok.any(axis=-1)
    fallback = -1 if previous is None else np.asarray(previous)
    return np.where(none, fallback, first).astype(np.intp)


# ----------------------------------------------------------------------------- references
def require_nominal_reference(A: ArrayLike, B: ArrayLike, xbar: ArrayLike, ubar: ArrayLike,
                              tol: float = 1e-9) -> None:
    """Raise ``ValueError`` unless ``x_bar_{k+1} = A x_bar_k + B u_bar_k`` (eq. (2)) holds.

    ``xbar`` has shape (T + 1, n), ``ubar`` (T, m).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    xbar = np.asarray(xbar, dtype=float)
    ubar = np.asarray(ubar, dtype=float)
    n, m = A.shape[0], B.shape[1]
    if xbar.ndim != 2 or xbar.shape[1] != n or ubar.shape != (xbar.shape[0] - 1, m):
        raise ValueError(f"expected x_bar of shape (T+1, {n}) and u_bar of shape (T, {m}); got "
                         f"{xbar.shape} and {ubar.shape}")
    err = np.abs(xbar[1:] - xbar[:-1] @ A.T - ubar @ B.T)
    worst = float(err.max()) if err.size else 0.0
    if worst > tol * max(1.0, float(np.abs(xbar).max())):
        k = int(np.unravel_index(np.argmax(err), err.shape)[0])
        raise ValueError(f"the reference violates the nominal dynamics (2) at k = {k} by "
                         f"{worst:.3g}")


def reference_from_inputs(A: ArrayLike, B: ArrayLike, x0: ArrayLike,
                          ubar: ArrayLike) -> NDArray[np.float64]:
    """States ``x_bar_0..T`` of (2) from ``x_bar_0`` and ``u_bar_0..T-1``; shape (T + 1, n)."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    ubar = np.asarray(ubar, dtype=float)
    x = [np.asarray(x0, dtype=float)]
    for u in ubar:
        x.append(A @ x[-1] + B @ u)
    return np.array(x)


def reference_through(A: ArrayLike, B: ArrayLike,
                      states: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Inputs that make (2) pass exactly through the given states (``B`` must have full row
    rank). Returns ``(x_bar, u_bar)`` with ``u_bar_k = B^+ (x_bar_{k+1} - A x_bar_k)``.

    Raises
    ------
    ValueError
        If some step cannot be reached exactly.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    X = np.asarray(states, dtype=float)
    U = np.linalg.lstsq(B, (X[1:] - X[:-1] @ A.T).T, rcond=None)[0].T
    require_nominal_reference(A, B, X, U, tol=1e-9)
    return X, U


def circle_reference(A: ArrayLike, B: ArrayLike, radius: float, steps_per_turn: float,
                     T: int, phase: float = 0.0,
                     center: ArrayLike = (0.0, 0.0)) -> tuple[NDArray, NDArray]:
    """Points on a circle, ``x_bar_k = c + radius (cos, sin)(phase + 2 pi k / steps_per_turn)``,
    made a nominal reference by :func:`reference_through`."""
    k = np.arange(T + 1)
    ang = phase + 2 * np.pi * k / steps_per_turn
    X = np.asarray(center, dtype=float) + radius * np.column_stack([np.cos(ang), np.sin(ang)])
    return reference_through(A, B, X)


def setpoint_reference(A: ArrayLike, B: ArrayLike, x_set: ArrayLike,
                       T: int) -> tuple[NDArray, NDArray]:
    """A constant reference ``x_bar_k = x_set`` with ``(I - A) x_set = B u_set`` (eq. (2))."""
    X = np.tile(np.asarray(x_set, dtype=float), (T + 1, 1))
    return reference_through(A, B, X)


def reference_outputs(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike) -> NDArray[np.float64]:
    """``y_bar^i_k`` for every ``k`` and sensor; shape (T + 1, n_sensors, p tau), NaN for
    ``k < tau`` (no full window)."""
    xbar = np.asarray(xbar, dtype=float)
    ubar = np.asarray(ubar, dtype=float)
    require_nominal_reference(design.A, design.B, xbar, ubar)
    T1, tau = xbar.shape[0], design.tau
    out = np.full((T1, design.n_sensors, design.p * tau), np.nan)
    if T1 <= tau:
        return out
    Uw = np.stack([ubar[k - tau:k] for k in range(tau, T1)])
    for i in range(design.n_sensors):
        out[tau:, i] = reference_output(design, i, xbar[:T1 - tau], Uw)
    return out


def separation_margins(design: FDIDesign, xbar: ArrayLike,
                       ubar: ArrayLike) -> NDArray[np.float64]:
    """How far the reference output lies outside each obstacle of (17); shape (T + 1, S).

    ``max_j (H^i_j y_bar^i_k - h^i_j)`` over the facets of ``-V^{i,F,[tau]} (+) R^{i,H}`` (unit
    normals): positive means (17) -- hence the separation (16) -- holds at ``k``, and the value
    is a lower bound on the Euclidean distance to the obstacle. NaN for ``k < tau``.
    """
    Y = reference_outputs(design, xbar, ubar)
    out = np.full(Y.shape[:2], np.nan)
    ok = ~np.isnan(Y[:, 0, 0])
    for i in range(design.n_sensors):
        out[ok, i] = design.obstacle_test[i].margin(Y[ok, i])
    return out


def separation_holds(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike,
                     margin: float = 0.0) -> bool:
    """Whether (17) holds with at least ``margin`` for every sensor and every ``k >= tau``."""
    m = separation_margins(design, xbar, ubar)
    return bool(np.all(m[design.tau:] > margin))


def obstacle_in_state_plane(design: FDIDesign, i: int) -> Zonotope:
    """``(Theta^tau_{C^i,A})^{-1} (-V^{i,F,[tau]} (+) R^{i,H})``: the obstacle as Fig. 3 draws it.

    The reference avoids it when ``x_bar_{k-tau} + Theta^{-1} Phi u_bar`` stays outside
    (:func:`state_plane_point`). Raises :class:`ftcbook.fdi.lifted.ThetaNotInvertible` if
    ``Theta`` is not square and invertible.
    """
    T = require_invertible_theta(design.C[i], design.A, design.tau)
    return np.linalg.inv(T) @ design.obstacles[i]


def state_plane_point(design: FDIDesign, i: int, xbar_past: ArrayLike,
                      ubar_window: ArrayLike) -> NDArray[np.float64]:
    """``x_bar_{k-tau} + (Theta^tau_{C^i,A})^{-1} Phi^tau_{C^i,A,B} u_bar_{[k-tau,k-1]}``."""
    T = require_invertible_theta(design.C[i], design.A, design.tau)
    return np.linalg.solve(T, reference_output(design, i, xbar_past, ubar_window).T).T


# ----------------------------------------------------------------------------- recovery
def fault_error_bound(design: FDIDesign, i: int, xbar_fault: ArrayLike) -> Zonotope:
    """Bound on observer ``i``'s error when its sensor recovers after a total loss (8).

    During the fault ``y^i = eta^{i,F}``, so (4) gives
    ``x~+ = (A - L C) x~ + L C (x_bar + z) - L eta^F + E w``. Starting from ``S~^i`` at the onset
    and bounding ``z`` by the interval hull of ``S^{tau,*}_z`` (valid while the feedback uses
    healthy estimators), this propagates the zonotope over the reference states ``xbar_fault``
    (shape (D, n), the reference at the ``D`` faulty samples) and returns the set at recovery.
    """
    F = design.A - design.L[i] @ design.C[i]
    LC = design.L[i] @ design.C[i]
    lo, hi = design.tracking_star.interval_hull()
    Zbox = Zonotope.box(lo, hi)
    drive = (LC @ Zbox) + (-design.L[i] @ design.V_fault[i]) + (design.E @ design.W)
    X = design.estimation[i].Omega
    for xb in np.asarray(xbar_fault, dtype=float).reshape(-1, design.n):
        X = (F @ X + drive + LC @ xb).reduce_parallel()
    return X


def recovery_steps(design: FDIDesign, i: int, X0: Zonotope, max_steps: int = 10_000) -> int:
    """Healthy steps after which observer ``i``'s error, starting anywhere in ``X0``, is
    guaranteed back in ``S~^i``.

    After ``d`` steps of (5) the error lies in ``(A - L C)^d X0 (+) F_d`` with
    ``F_d = (+)_{j<d} (A - L C)^j (-L V (+) E W)``; containment in ``S~^i`` is tested exactly on
    the facet normals of ``S~^i``.

    Raises
    ------
    ValueError
        If it does not happen within ``max_steps``.
    """
    F = design.A - design.L[i] @ design.C[i]
    S = design.estimation[i].Omega
    H, h = S.halfspaces()
    D = (-design.L[i] @ design.V[i]) + (design.E @ design.W)
    hF = np.zeros(H.shape[0])
    HP = H.copy()  # H (A - L C)^d
    for d in range(max_steps + 1):
        hX = X0.support(HP)
        if np.all(hX + hF <= h + 1e-12):
            return d
        hF = hF + HP @ D.center + np.abs(HP @ D.generators).sum(axis=1)
        HP = HP @ F
    raise ValueError(f"observer {i} error does not re-enter S~^{i} within {max_steps} steps")


# ----------------------------------------------------------------------------- simulation
def box_noise(rng: np.random.Generator, bound: float | ArrayLike, shape: tuple[int, ...],
              mode: str | NDArray = "mixed") -> NDArray[np.float64]:
    """A bounded signal of shape ``shape`` (first axis: trials; last axis: components).

    ``mode`` is one of :data:`NOISE_MODES` or a boolean array over trials (True = vertices);
    ``'mixed'`` draws, for each trial, whether it uses vertices or uniform interior points.
    """
    b = np.asarray(bound, dtype=float)
    if isinstance(mode, str):
        if mode not in NOISE_MODES:
            raise ValueError(f"noise mode must be one of {NOISE_MODES}; got {mode!r}")
        if mode == "zero":
            return np.zeros(shape)
        if mode == "vertex":
            return b * rng.choice([-1.0, 1.0], size=shape)
        if mode == "uniform":
            return b * rng.uniform(-1.0, 1.0, size=shape)
        mode = rng.random(shape[0]) < 0.5
    vert = np.asarray(mode, dtype=bool).reshape((shape[0],) + (1,) * (len(shape) - 1))
    sign = rng.choice([-1.0, 1.0], size=shape)
    return b * np.where(vert, sign, rng.uniform(-1.0, 1.0, size=shape))


def zonotope_points(rng: np.random.Generator, Z: Zonotope, k: int,
                    mode: str | NDArray = "mixed") -> NDArray[np.float64]:
    """``k`` points ``c + G xi`` of ``Z`` with ``xi`` drawn by :func:`box_noise` (vertices of the
    generator cube reach the boundary of ``Z``)."""
    xi = box_noise(rng, 1.0, (k, Z.n_generators), mode)
    return Z.center + xi @ Z.generators.T


def fault_mask(faults: Sequence[tuple[int, int, int | None]] | ArrayLike, n_trials: int, T: int,
               n_sensors: int) -> NDArray[np.bool_]:
    """Boolean mask (n_trials, T, n_sensors): True where ``y^i_t = eta^{i,F}_t`` (eq. (8)).

    ``faults`` is a list of ``(sensor, onset, end)`` applied to every trial (``end`` exclusive,
    ``None`` = permanent), or already a mask of shape (T, S) or (n_trials, T, S).
    """
    if isinstance(faults, np.ndarray) and faults.dtype == bool:
        m = np.broadcast_to(faults, (n_trials, T, n_sensors))
        return np.array(m)
    mask = np.zeros((n_trials, T, n_sensors), dtype=bool)
    for f in faults:
        if len(f) != 3:
            raise ValueError(f"a fault is (sensor, onset, end); got {f!r}")
        s, on, end = f
        if not 0 <= s < n_sensors:
            raise ValueError(f"fault sensor {s} out of range 0..{n_sensors - 1}")
        if not 0 <= on < T or (end is not None and end <= on):
            raise ValueError(f"fault onset must lie in [0, {T}) and end after onset; got "
                             f"onset {on}, end {end}")
        mask[:, on:end if end is not None else T, s] = True
    return mask


@dataclass(frozen=True)
class FDISimulation:
    """Closed-loop run of :func:`simulate_fdi`; arrays have the trials on the first axis.

    Attributes
    ----------
    x : (B, T+1, n)
        Plant states.
    xhat : (B, T+1, S, n)
        Observer estimates.
    u : (B, T, m)
        Applied inputs (6).
    y : (B, T, S, p)
        Measurements (1b), or ``eta^{i,F}`` while faulty (8).
    residual : (B, T, S, p tau)
        Residuals (9); NaN for ``t < tau``.
    flagged : (B, T, S)
        Decision ``r^i_t not in R^{i,H}`` (False for ``t < tau``).
    selected : (B, T)
        Estimator used by the feedback at ``t`` (the switch).
    faulty : (B, T, S)
        Fault mask (True where the sample is faulty).
    window : (B, T, S) int8
        Status of the residual window ``[t-tau+1, t]``: 0 healthy, 1 mixed, 2 entirely faulty,
        -1 no residual (``t < tau``).
    in_faulty_set : (B, T, S)
        Whether ``r^i_t in R^{i,F}_t`` (15) (False for ``t < tau``).
    no_healthy : (B, T)
        Every estimator was excluded; the switch kept the previous one.
    """

    x: NDArray[np.float64]
    xhat: NDArray[np.float64]
    u: NDArray[np.float64]
    y: NDArray[np.float64]
    residual: NDArray[np.float64]
    flagged: NDArray[np.bool_]
    selected: NDArray[np.intp]
    faulty: NDArray[np.bool_]
    window: NDArray[np.int8]
    in_faulty_set: NDArray[np.bool_]
    no_healthy: NDArray[np.bool_]


@dataclass(frozen=True)
class FaultEvents:
    """The fault events of a simulation (one per maximal run of faulty samples of a sensor).

    Attributes
    ----------
    trial, onset, sensor : ndarray of int
        Where each event is: trial index, first faulty sample, sensor.
    last : ndarray of int
        Last faulty sample of the event.
    first_flag : ndarray of int
        First sample at or after the onset where that sensor is flagged (``T`` if never).
    detected : ndarray of bool
        Flagged before ``last + tau - 1`` (the last window that still holds a faulty sample).
    """

    trial: NDArray[np.intp]
    onset: NDArray[np.intp]
    sensor: NDArray[np.intp]
    last: NDArray[np.intp]
    first_flag: NDArray[np.intp]
    detected: NDArray[np.bool_]

    @property
    def delay(self) -> NDArray[np.intp]:
        """Samples from the onset to the first flag."""
        return self.first_flag - self.onset


def fault_events(sim: FDISimulation, tau: int) -> FaultEvents:
    """Extract the fault events of ``sim`` and whether and when each was flagged (vectorised)."""
    Bt, T, S = sim.flagged.shape
    t_idx = np.arange(T)
    flag_t = np.where(sim.flagged, t_idx[None, :, None], T)
    next_flag = np.minimum.accumulate(flag_t[:, ::-1], axis=1)[:, ::-1]
    f = sim.faulty
    onset = f & ~np.concatenate([np.zeros((Bt, 1, S), bool), f[:, :-1]], axis=1)
    ending = f & ~np.concatenate([f[:, 1:], np.zeros((Bt, 1, S), bool)], axis=1)
    b, t0, s = np.nonzero(onset)
    # the matching end: first ending at or after the onset
    end_t = np.where(ending, t_idx[None, :, None], T)
    last = np.minimum.accumulate(end_t[:, ::-1], axis=1)[:, ::-1][b, t0, s]
    first = next_flag[b, t0, s]
    return FaultEvents(b, t0, s, last, first, first <= np.minimum(last + tau - 1, T - 1))


def simulate_fdi(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike,
                 faults: Sequence[tuple[int, int, int | None]] | ArrayLike = (),
                 rng: np.random.Generator | int | None = None, n_trials: int = 1,
                 noise: str | NDArray = "mixed", initial: str = "random", dwell: int = 0,
                 w: ArrayLike | None = None, eta: ArrayLike | None = None,
                 eta_fault: ArrayLike | None = None, z0: ArrayLike | None = None,
                 xtilde0: ArrayLike | None = None,
                 prehistory: ArrayLike | None = None) -> FDISimulation:
    """Simulate plant (1), observers (4), residuals (9), decisions, switch and feedback (6).

    At each ``t``: measure (faulty sensors output ``eta^{i,F}``, eq. (8)); for ``t >= tau``
    form the residuals (9) and flag ``r^i_t not in R^{i,H}``; the switch picks the lowest-index
    estimator not flagged at any of the last ``dwell + 1`` steps (``dwell=0``: the paper's rule,
    only the current decision); apply ``u_t = u_bar_t + K (x_bar_{t-tau+1} -
    x_hat^{i_t}_{t-tau+1})``; update the observers and the plant.

    The run starts from the lifted tracking error ``zeta_0 = [z_0; ...; z_{-tau+1}]`` and the
    estimation errors ``x~^i_0``; for ``t - tau + 1 < 0`` the feedback term uses
    ``K (d_{t-tau+1} - z_{t-tau+1})`` with the pre-history ``d`` of feedback estimation errors.
    Together this is a state of the lifted loop (12), so the sets apply from ``t = 0`` when
    ``zeta_0 in S^tau_z``, ``x~^i_0 in S~^i`` and ``d`` in the box of the ``S~^i``.

    Parameters
    ----------
    design : FDIDesign
    xbar, ubar : array_like, shapes (T + 1, n), (T, m)
        A reference obeying (2) (checked).
    faults : list of (sensor, onset, end) or bool array
        See :func:`fault_mask`.
    rng : numpy Generator or seed
    n_trials : int
        Independent trials run together (vectorised).
    noise : str or bool array over trials
        :func:`box_noise` mode for ``w``, ``eta``, ``eta^F`` not given explicitly.
    initial : {'random', 'zero'}
        ``'random'``: ``zeta_0``, ``x~^i_0`` and ``d`` drawn in ``S^tau_z``, ``S~^i``, the box
        (:func:`zonotope_points`, mode ``noise``); ``'zero'``: all zero.
    dwell : int
        Extra steps an estimator stays excluded after its last flag (see
        :func:`recovery_steps`: ``dwell >= d + tau - 1`` guarantees a recovered observer).
    w, eta, eta_fault : array_like, optional
        Shapes (B, T, r), (B, T, S, p), (B, T, S, p).
    z0, xtilde0, prehistory : array_like, optional
        Shapes (B, n tau) (newest first), (B, S, n), (B, tau - 1, n) (times ``-tau+1..-1``).

    Returns
    -------
    FDISimulation
    """
    rng = np.random.default_rng(rng)
    xbar = np.asarray(xbar, dtype=float)
    ubar = np.asarray(ubar, dtype=float)
    require_nominal_reference(design.A, design.B, xbar, ubar)
    A, B, E, K, tau = design.A, design.B, design.E, design.K, design.tau
    n, m, r, p, S = design.n, B.shape[1], E.shape[1], design.p, design.n_sensors
    T, Bt = ubar.shape[0], int(n_trials)
    if Bt < 1:
        raise ValueError(f"n_trials must be >= 1; got {n_trials}")
    if not isinstance(dwell, (int, np.integer)) or dwell < 0:
        raise ValueError(f"dwell must be an integer >= 0; got {dwell!r}")
    if initial not in ("random", "zero"):
        raise ValueError(f"initial must be 'random' or 'zero'; got {initial!r}")
    mask = fault_mask(faults, Bt, T, S)

    def given(a: ArrayLike | None, shape: tuple[int, ...], name: str,
              make: Callable[[], NDArray[np.float64]]) -> NDArray[np.float64]:
        if a is None:
            return make()
        a = np.asarray(a, dtype=float)
        if a.shape != shape:
            raise ValueError(f"{name} must have shape {shape}; got {a.shape}")
        return a

    wb = np.abs(design.W.generators).sum(axis=1)
    w = given(w, (Bt, T, r), "w", lambda: box_noise(rng, wb, (Bt, T, r), noise))
    vb = np.stack([np.abs(v.generators).sum(1) for v in design.V])  # (S, p)
    vfb = np.stack([np.abs(v.generators).sum(1) for v in design.V_fault])
    eta = given(eta, (Bt, T, S, p), "eta", lambda: box_noise(rng, vb, (Bt, T, S, p), noise))
    eta_fault = given(eta_fault, (Bt, T, S, p), "eta_fault",
                      lambda: box_noise(rng, vfb, (Bt, T, S, p), noise))
    zero = initial == "zero"

    def initial_lifted() -> NDArray[np.float64]:
        if zero:
            return np.zeros((Bt, n * tau))
        return zonotope_points(rng, design.tracking.Omega, Bt, noise)

    def initial_errors() -> NDArray[np.float64]:
        if zero:
            return np.zeros((Bt, S, n))
        return np.stack([zonotope_points(rng, e.Omega, Bt, noise) for e in design.estimation],
                        axis=1)

    def initial_prehistory() -> NDArray[np.float64]:
        if zero:
            return np.zeros((Bt, tau - 1, n))
        pts = zonotope_points(rng, design.estimation_box, Bt * (tau - 1), noise)
        return pts.reshape(Bt, tau - 1, n)

    zeta0 = given(z0, (Bt, n * tau), "z0", initial_lifted)
    xt0 = given(xtilde0, (Bt, S, n), "xtilde0", initial_errors)
    pre = given(prehistory, (Bt, tau - 1, n), "prehistory", initial_prehistory)

    Cs = np.stack(design.C)  # (S, p, n)
    Ls = np.stack(design.L)  # (S, n, p)
    x = np.empty((Bt, T + 1, n))
    xhat = np.empty((Bt, T + 1, S, n))
    u = np.empty((Bt, T, m))
    y = np.empty((Bt, T, S, p))
    res = np.full((Bt, T, S, p * tau), np.nan)
    flagged = np.zeros((Bt, T, S), dtype=bool)
    in_F = np.zeros((Bt, T, S), dtype=bool)
    selected = np.zeros((Bt, T), dtype=np.intp)
    no_healthy = np.zeros((Bt, T), dtype=bool)
    window = np.full((Bt, T, S), -1, dtype=np.int8)
    x[:, 0] = xbar[0] + zeta0[:, :n]
    xhat[:, 0] = x[:, 0, None, :] - xt0
    # Feedback errors x~ - z at times -tau+1..-1 (index j -> time j - tau + 1).
    z_pre = zeta0.reshape(Bt, tau, n)[:, ::-1][:, :-1]  # z_{-tau+1..-1}
    e_pre = pre - z_pre
    last_flag = np.full((Bt, S), -np.inf)
    prev = np.zeros(Bt, dtype=np.intp)
    rows = np.arange(Bt)
    VF = [design.V_fault[i].power(tau) for i in range(S)]
    VF_test = [Membership.of(Z) for Z in VF]
    for t in range(T):
        healthy_y = np.einsum("spn,bn->bsp", Cs, x[:, t]) + eta[:, t]
        y[:, t] = np.where(mask[:, t, :, None], eta_fault[:, t], healthy_y)
        if t >= tau:
            yw = y[:, t - tau + 1:t + 1].transpose(0, 2, 1, 3)  # (B, S, tau, p)
            for i in range(S):
                res[:, t, i] = residual(design, i, yw[:, i], xbar[t - tau], ubar[t - tau:t])
                ybar = reference_output(design, i, xbar[t - tau], ubar[t - tau:t])
                in_F[:, t, i] = VF_test[i].contains(res[:, t, i] + ybar)
            flagged[:, t] = fault_flags(design, res[:, t])
            nf = mask[:, t - tau + 1:t + 1].sum(axis=1)
            window[:, t] = np.where(nf == 0, 0, np.where(nf == tau, 2, 1))
        last_flag = np.where(flagged[:, t], t, last_flag)
        excluded = last_flag >= t - dwell
        sel = select_estimator(excluded, prev)
        no_healthy[:, t] = excluded.all(axis=1)
        selected[:, t] = sel
        prev = sel
        td = t - tau + 1
        if td >= 0:
            corr = xbar[td] - xhat[rows, td, sel]
        else:
            corr = e_pre[:, td + tau - 1]
        u[:, t] = ubar[t] + corr @ K.T
        innov = y[:, t] - np.einsum("spn,bsn->bsp", Cs, xhat[:, t])
        xhat[:, t + 1] = (xhat[:, t] @ A.T + (u[:, t] @ B.T)[:, None, :]
                          + np.einsum("snp,bsp->bsn", Ls, innov))
        x[:, t + 1] = x[:, t] @ A.T + u[:, t] @ B.T + w[:, t] @ E.T
    return FDISimulation(x=x, xhat=xhat, u=u, y=y, residual=res, flagged=flagged,
                         selected=selected, faulty=mask, window=window, in_faulty_set=in_F,
                         no_healthy=no_healthy)


def score_simulation(design: FDIDesign, sim: FDISimulation, xbar: ArrayLike,
                     separated: ArrayLike | None = None) -> dict[str, object]:
    """Count what the guarantee of Sec. 3 promises and what happened in a run.

    Parameters
    ----------
    design : FDIDesign
    sim : FDISimulation
    xbar : array_like, shape (T + 1, n)
        The reference of the run.
    separated : array_like of bool, shape (T + 1, S), optional
        Where (17) holds (from :func:`separation_margins` ``> 0``); missed detections are then
        split by it.

    Returns
    -------
    dict
        ``false_alarms`` (flag with an entirely healthy window) and ``healthy_tests``;
        ``missed_detections`` (no flag with an entirely faulty window) and ``faulty_tests``;
        ``faulty_outside_RF`` (residual of an entirely faulty window outside ``R^{i,F}_k``);
        per fault event (an onset of ``y^i = eta^{i,F}``): ``faults``, ``undetected_faults``
        (no flag while the window holds faulty samples), ``delay_histogram`` (first flag minus
        onset, samples) and ``max_delay``; ``feedback_outside_S`` (the delayed estimate used in
        (6) has its error outside its ``S~^i``), ``tracking_outside_Sstar`` (``z_t`` outside
        ``S^{tau,*}_z``), ``no_healthy_steps``; with ``separated`` also
        ``missed_where_separated`` / ``missed_where_not_separated``, ``faulty_tests_separated``;
        the same keys ``..._per_sensor`` as lists.
    """
    xbar = np.asarray(xbar, dtype=float)
    tau, S = design.tau, design.n_sensors
    Bt, T, _ = sim.flagged.shape
    healthy_w, faulty_w = sim.window == 0, sim.window == 2
    fa = sim.flagged & healthy_w
    md = ~sim.flagged & faulty_w
    out: dict[str, object] = {
        "trials": Bt, "steps": T,
        "healthy_tests": int(healthy_w.sum()), "false_alarms": int(fa.sum()),
        "false_alarms_per_sensor": fa.sum(axis=(0, 1)).tolist(),
        "faulty_tests": int(faulty_w.sum()), "missed_detections": int(md.sum()),
        "missed_detections_per_sensor": md.sum(axis=(0, 1)).tolist(),
        "faulty_outside_RF": int((faulty_w & ~sim.in_faulty_set).sum()),
        "no_healthy_steps": int(sim.no_healthy.sum()),
    }
    if separated is not None:
        sep = np.broadcast_to(np.asarray(separated, dtype=bool)[:T], (Bt, T, S))
        out["faulty_tests_separated"] = int((faulty_w & sep).sum())
        out["missed_where_separated"] = int((md & sep).sum())
        out["missed_where_not_separated"] = int((md & ~sep).sum())
    # fault events and detection delays
    ev = fault_events(sim, tau)
    b, s, detected = ev.trial, ev.sensor, ev.detected
    delays = ev.delay[detected]
    hist = np.bincount(delays) if delays.size else np.zeros(0, int)
    out.update({
        "faults": int(b.size), "undetected_faults": int((~detected).sum()),
        "delay_histogram": {int(k): int(v) for k, v in enumerate(hist) if v},
        "max_delay": int(delays.max()) if delays.size else None,
        "faults_per_sensor": np.bincount(s, minlength=S).tolist(),
    })
    # the chain of the guarantee: feedback estimates in S~, tracking error in S^{tau,*}
    rows = np.arange(Bt)
    tests = [Membership.of(e.Omega) for e in design.estimation]
    outside_fb = 0
    for t in range(tau - 1, T):
        td = t - tau + 1
        sel = sim.selected[:, t]
        err = sim.x[:, td] - sim.xhat[rows, td, sel]
        for i in range(S):
            on = sel == i
            if on.any():
                outside_fb += int((~tests[i].contains(err[on])).sum())
    z = sim.x - xbar[None, :, :]
    star = Membership.of(design.tracking_star)
    out["feedback_outside_S"] = outside_fb
    out["tracking_outside_Sstar"] = int((~star.contains(z)).sum())
    out["max_abs_tracking_error"] = float(np.abs(z).max())
    return out



def obstacle_halfspaces(design: FDIDesign, i: int,
                        n_directions: int | None = None) -> tuple[NDArray, NDArray]:
    """``(H^i, h^i)``: ``-V^{i,F,[tau]} (+) R^{i,H} subset {zeta : H^i zeta <= h^i}`` (Sec. 3.2).

    Exact by default (the zonotope's facets: about 1400 for the example at ``eps = 1e-3``).
    With ``n_directions`` the obstacle is replaced by the circumscribed polygon whose facet
    normals are ``n_directions`` unit vectors evenly spaced in angle, ``h = h_O(H)`` (support
    function, so each facet touches the obstacle): a superset, hence (17) stays sufficient --
    the small H-representation a governor with the inner LP (25) wants. Planar obstacles only
    in that case.
    """
    Ob = design.obstacles[i]
    if n_directions is None:
        return Ob.halfspaces()
    if Ob.dim != 2:
        raise ValueError(f"n_directions needs a planar obstacle; this one has dim {Ob.dim}")
    if n_directions < 3:
        raise ValueError(f"n_directions must be >= 3 for a bounded polygon; got {n_directions}")
    ang = 2 * np.pi * np.arange(n_directions) / n_directions
    H = np.column_stack([np.cos(ang), np.sin(ang)])
    return H, Ob.support(H)
