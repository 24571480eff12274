"""The set-membership FDI design of the governor paper (Sec. 2.3, eqs. (1)-(17), Corollary 5).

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
stacked oldest first, as in the paper's notation ``x_{[k-N1,k-N2]}``. The residuals and the
decision are in :mod:`ftcbook.fdi.residuals`, condition (17) in :mod:`ftcbook.fdi.separation`,
the closed loop in :mod:`ftcbook.fdi.simulation` and its counts in :mod:`ftcbook.fdi.scoring`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array
from ftcbook.fdi import example as ex
from ftcbook.fdi.gains import paper_observer_gains
from ftcbook.fdi.lifted import (
    delayed_loop_matrices,
    phi,
    require_observable,
    require_stable_delayed_loop,
    reverse_blocks,
    theta,
)
from ftcbook.fdi.membership import Membership
from ftcbook.sets.invariance import MRPIOuter, mrpi_outer, verify_rpi
from ftcbook.sets.zonotope import Zonotope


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
        :func:`ftcbook.sets.invariance.verify_rpi` margins of the ``S~^i`` (``>= 0`` up to
        rounding).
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
    r = finite_array(bound, name)
    if r.ndim > 1 or r.size not in (1, dim) or np.any(r < 0):
        raise ValueError(f"{name} must be one bound >= 0 or {dim} of them; got {bound!r}")
    return Zonotope.from_box(np.broadcast_to(r, (dim,)))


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


def _column(M: ArrayLike) -> NDArray[np.float64]:
    M = np.asarray(M, dtype=float)
    return M[:, None] if M.ndim == 1 else M


def _plant(A: ArrayLike, B: ArrayLike, E: ArrayLike, C: Sequence[ArrayLike],
           L: Sequence[ArrayLike], K: ArrayLike, n_noise: int, n_fault: int) -> tuple:
    """Checked arrays ``(A, B, E, K, C, L)`` of (1), (4a) and (6); observers must be stable."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be square; got shape {A.shape}")
    n = A.shape[0]
    B, E, K = _column(B), _column(E), np.atleast_2d(np.asarray(K, dtype=float))
    if B.shape[0] != n or E.shape[0] != n:
        raise ValueError(f"B and E must have {n} rows to match A; got {B.shape} and {E.shape}")
    C = tuple(np.atleast_2d(np.asarray(c, dtype=float)) for c in C)
    L = tuple(_column(g) for g in L)
    S = len(C)
    if S == 0 or len(L) != S or n_noise != S or n_fault != S:
        raise ValueError(f"expected one gain and noise bound per sensor: {len(C)} sensors, "
                         f"{len(L)} gains, {n_noise} noise sets, {n_fault} fault sets")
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
    return A, B, E, K, C, L


def _estimation_sets(A: NDArray, E: NDArray, C: tuple, L: tuple, V: tuple[Zonotope, ...],
                     W: Zonotope, eps: float, verify: bool) -> tuple:
    """``S~^i`` of (5) for ``x~+ = (A - L C) x~ + [-L, E] (eta, w)``, their RPI margins and the
    smallest box around their union."""
    est, margins = [], []
    for i in range(len(C)):
        F = A - L[i] @ C[i]
        Bd = np.hstack([-L[i], E])
        D = V[i].cartesian_product(W)
        res = mrpi_outer(F, D, eps, B=Bd)
        est.append(res)
        margins.append(verify_rpi(F, D, res.Omega, B=Bd) if verify else float("nan"))
    lo = np.min([r.Omega.interval_hull()[0] for r in est], axis=0)
    hi = np.max([r.Omega.interval_hull()[1] for r in est], axis=0)
    return tuple(est), tuple(margins), Zonotope.box(lo, hi)


def _tracking_sets(A: NDArray, B: NDArray, K: NDArray, E: NDArray, tau: int, box: Zonotope,
                   W: Zonotope, eps: float, verify: bool) -> dict:
    """``S^tau_z`` of (12) driven by ``box x W``, its margin, and ``S^{tau,*}_z`` of (13)."""
    Gamma, Psi = delayed_loop_matrices(A, B, K, E, tau)
    D = box.cartesian_product(W)
    tracking = mrpi_outer(Gamma, D, eps, B=Psi)
    margin = (verify_rpi(Gamma, D, tracking.Omega, B=Psi, max_subsets=10**8)
              if verify else float("nan"))
    projections, star, method = _star(tracking.Omega, A.shape[0], tau)
    return dict(Gamma=Gamma, Psi=Psi, tracking=tracking, tracking_margin=margin,
                tracking_projections=projections, tracking_star=star,
                tracking_star_method=method)


def _residual_sets(A: NDArray, B: NDArray, E: NDArray, K: NDArray, C: tuple, tau: int,
                   sets: dict, feedback_error_set: str, coupling: str) -> dict:
    """Lifted matrices of (9), ``R^{i,H}`` of (14) and the obstacles of (17), per sensor.

    ``sets`` holds ``W``, ``V``, ``V_fault``, ``estimation``, ``estimation_box`` and the
    tracking sets of :func:`_tracking_sets`.
    """
    n, W, star = A.shape[0], sets["W"], sets["tracking_star"]
    th, pB, pBK, pE, healthy, obstacles = [], [], [], [], [], []
    for i, c in enumerate(C):
        T = theta(c, A, tau)
        PB, PBK, PE = phi(c, A, B, tau), phi(c, A, B @ K, tau), phi(c, A, E, tau)
        own = (sets["estimation"][i].Omega if feedback_error_set == "own"
               else sets["estimation_box"])
        R = sets["V"][i].power(tau) + PBK @ own.power(tau) + PE @ W.power(tau)
        if coupling == "paper":
            R = R + T @ star + PBK @ (-star).power(tau)
        else:
            M = T @ np.eye(n, n * tau) - PBK @ reverse_blocks(n, tau)
            R = R + M @ sets["tracking"].Omega
        R = R.reduce_parallel()
        th.append(T)
        pB.append(PB)
        pBK.append(PBK)
        pE.append(PE)
        healthy.append(R)
        obstacles.append((R + (-sets["V_fault"][i].power(tau))).reduce_parallel())
    return dict(theta=tuple(th), phi_B=tuple(pB), phi_BK=tuple(pBK), phi_E=tuple(pE),
                healthy=tuple(healthy), obstacles=tuple(obstacles))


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
        (:class:`ftcbook.fdi.lifted.UnobservablePair`), an unstable observer ``A - L^i C^i``, or
        a ``K`` that does not stabilise the lifted loop
        (:class:`ftcbook.fdi.lifted.UnstableDelayedLoop`).
    """
    if feedback_error_set not in ("union_box", "own"):
        raise ValueError(f"feedback_error_set must be 'union_box' or 'own'; "
                         f"got {feedback_error_set!r}")
    if coupling not in ("paper", "lifted"):
        raise ValueError(f"coupling must be 'paper' or 'lifted'; got {coupling!r}")
    A, B, E, K, C, L = _plant(A, B, E, C, L, K, len(V), len(V_fault))
    rho = require_stable_delayed_loop(A, B, K, tau)
    p = C[0].shape[0]
    sets: dict = dict(W=_box_set(W, E.shape[1], "W"),
                      V=tuple(_box_set(v, p, f"V[{i}]") for i, v in enumerate(V)),
                      V_fault=tuple(_box_set(v, p, f"V_fault[{i}]") for i, v in enumerate(V_fault)))
    est, margins, box = _estimation_sets(A, E, C, L, sets["V"], sets["W"], eps, verify)
    sets.update(estimation=est, estimation_margins=margins, estimation_box=box)
    sets.update(_tracking_sets(A, B, K, E, tau, box, sets["W"], eps, verify_tracking))
    sets.update(_residual_sets(A, B, E, K, C, tau, sets, feedback_error_set, coupling))
    return FDIDesign(
        A=A, B=B, E=E, K=K, C=C, L=L, tau=int(tau), spectral_radius=rho,
        feedback_error_set=feedback_error_set, coupling=coupling, **sets,
        healthy_test=tuple(Membership.of(R) for R in sets["healthy"]),
        obstacle_test=tuple(Membership.of(Ob) for Ob in sets["obstacles"]))


def paper_design(eps: float = 1e-3, gains: str = "printed", tau: int = ex.TAU,
                 **options: str | bool) -> FDIDesign:
    """:func:`design_fdi` for the example of Sec. 4 (eqs. (28)-(32)).

    ``gains`` is passed to :func:`ftcbook.fdi.gains.paper_observer_gains`; ``options`` to
    :func:`design_fdi`.
    """
    S = len(ex.C)
    return design_fdi(ex.A, ex.B, ex.E, ex.C, paper_observer_gains(gains), ex.K, tau,
                      ex.W_BOUND, [ex.ETA_BOUND] * S, [ex.ETA_FAULT_BOUND] * S, eps=eps,
                      **options)
