"""Which estimation-error set belongs in the healthy residual set (14) of Corollary 5.

Stoican, Petzke, Prodan & Streif (IFAC SAFEPROCESS 2018). Corollary 5 bounds the fed-back
estimation error in (14) by ``S~^{i,[tau]}``, sensor ``i``'s own set. The control (6) feeds back
the estimator the switch picks, whose error lies in its own ``S~^j``; the book's design therefore
uses the box around ``U_j S~^j`` (:mod:`ftcbook.fdi.design`, ``feedback_error_set``). This
module measures what the difference amounts to:

* :func:`error_set_excess` -- how far each ``S~^j`` reaches outside ``S~^i`` (the step of the
  proof that fails when ``j != i`` is fed back);
* :func:`support_growth` -- how much the corrected ``R^{i,H}`` exceeds the printed one;
* :func:`fixed_feedback_response` and :func:`worst_residual_support` -- the exact largest
  residual of sensor ``i``, direction by direction, that the loop can produce from rest while
  one estimator ``j`` is fed back (a finite sum over the impulse responses, attained by the
  vertex input with the signs of the coefficients, hence realisable).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, integer
from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.membership import Membership
from ftcbook.sets.zonotope import Zonotope


def _unit_rows(D: ArrayLike, dim: int) -> NDArray[np.float64]:
    D = finite_array(D, "directions", (None, dim))
    norms = np.linalg.norm(D, axis=1)
    if np.any(norms == 0):
        raise ValueError("directions must be non-zero")
    return D / norms[:, None]


def error_set_excess(design: FDIDesign) -> NDArray[np.float64]:
    """``E[i, j] = max_a (h_{S~^j}(a) - h_{S~^i}(a))`` over the unit facet normals ``a`` of
    ``S~^i``: the distance by which ``S~^j`` leaves ``S~^i`` along them (0 when inside)."""
    S = design.n_sensors
    out = np.zeros((S, S))
    for i in range(S):
        H, h = design.estimation[i].Omega.halfspaces()
        for j in range(S):
            out[i, j] = max(0.0, float(np.max(design.estimation[j].Omega.support(H) - h)))
    return out


def support_growth(corrected: Zonotope, printed: Zonotope) -> float:
    """``max_a (h_corrected(a) - h_printed(a))`` over the unit facet normals of both sets."""
    if corrected.dim != printed.dim:
        raise ValueError(f"the sets must have one dimension; got {corrected.dim} and "
                         f"{printed.dim}")
    D = np.vstack([Membership.of(corrected).H, Membership.of(printed).H])
    D = _unit_rows(D, corrected.dim)
    return float(np.max(corrected.support(D) - printed.support(D)))


def fixed_feedback_response(design: FDIDesign, i: int, j: int,
                            horizon: int = 600) -> tuple[NDArray, NDArray, NDArray]:
    """Maps from the signals to sensor ``i``'s residual (9) at ``k = horizon - 1``, the loop
    started at rest and estimator ``j`` fed back throughout.

    With ``x_bar = 0`` the residual is the output window; the loop is (5) for estimator ``j``
    and (7) with ``x~^{i_k} = x~^j``. Returns ``(M_w, M_j, M_i)``: the residual is
    ``M_w w + M_j eta^j + M_i eta^i_{[k-tau+1,k]}`` with ``w`` and ``eta^j`` stacked over
    ``t = 0..horizon-1`` (``M_i`` is zero when ``i == j``: that noise is then in ``M_j``).
    """
    S = design.n_sensors
    i, j = integer(i, "sensor i", 0, S - 1), integer(j, "estimator j", 0, S - 1)
    H = integer(horizon, "horizon", 2 * design.tau)
    A, BK, E, tau, n, p = design.A, design.B @ design.K, design.E, design.tau, design.n, design.p
    r = E.shape[1]
    # One impulse per channel (w first, then eta^j) at t = 0; the loop is time invariant, so
    # the output at lag m is the response of y_s to an input at s - m.
    n_ch = r + p
    w0 = np.vstack([np.eye(r), np.zeros((p, r))])
    e0 = np.vstack([np.zeros((r, p)), np.eye(p)])
    F, L, Ci = A - design.L[j] @ design.C[j], design.L[j], design.C[i]
    z, xt = np.zeros((n_ch, n)), np.zeros((n_ch, n))
    zs, xts, lag = [], [], np.empty((H, n_ch, p))
    for t in range(H):
        zs.append(z)
        xts.append(xt)
        lag[t] = z @ Ci.T
        td = t - tau + 1
        fb = xts[td] - zs[td] if td >= 0 else np.zeros((n_ch, n))
        w_t, e_t = (w0, e0) if t == 0 else (np.zeros_like(w0), np.zeros_like(e0))
        z, xt = z @ A.T + fb @ BK.T + w_t @ E.T, xt @ F.T - e_t @ L.T + w_t @ E.T
    M = np.zeros((tau * p, H * n_ch))
    for row, s in enumerate(range(H - tau, H)):
        for t in range(s + 1):
            M[row * p:(row + 1) * p, t * n_ch:(t + 1) * n_ch] = lag[s - t].T
    M = M.reshape(tau * p, H, n_ch)
    M_w, M_j = M[:, :, :r].reshape(tau * p, -1), M[:, :, r:].reshape(tau * p, -1).copy()
    M_i = np.zeros((tau * p, tau * p))
    direct = np.eye(tau * p)
    if i == j:                                          # eta^i is eta^j: y_s = C z_s + eta_s
        M_j[:, (H - tau) * p:] += direct
    else:
        M_i = direct
    return M_w, M_j, M_i


def worst_residual_support(design: FDIDesign, i: int, j: int, directions: ArrayLike,
                           horizon: int = 600) -> NDArray[np.float64]:
    """``max a^T r^i_k`` over every disturbance in ``W`` and noise in ``V^j``, ``V^i`` of a run
    from rest with estimator ``j`` fed back (:func:`fixed_feedback_response`), per direction.

    The sets enter through their generators, ``w = c + G xi`` with ``|xi| <= 1``, so the maximum
    is ``a^T M c + ||a^T M G||_1``, attained by a vertex input."""
    M_w, M_j, M_i = fixed_feedback_response(design, i, j, horizon)
    D = _unit_rows(directions, design.p * design.tau)
    H = M_w.shape[1] // design.E.shape[1]
    total = np.zeros(D.shape[0])
    for M, Z, reps in ((M_w, design.W, H), (M_j, design.V[j], H), (M_i, design.V[i], design.tau)):
        DM = (D @ M).reshape(D.shape[0], reps, Z.dim)   # one block per sample
        total += DM @ Z.center @ np.ones(reps) + np.abs(DM @ Z.generators).sum(axis=(1, 2))
    return total


def containment_margin(design: FDIDesign, i: int, j: int, Z: Zonotope,
                       horizon: int = 600) -> float:
    """``min_a (h_Z(a) - worst(a))`` over the unit facet normals ``a`` of ``Z``, with ``worst``
    from :func:`worst_residual_support`: ``>= 0`` exactly when every residual of sensor ``i``
    that the loop can produce from rest with estimator ``j`` fed back lies in the polytope ``Z``
    (both sets are convex, so the facet normals of ``Z`` decide)."""
    if Z.dim != design.p * design.tau:
        raise ValueError(f"Z must live in the residual space R^{design.p * design.tau}; got "
                         f"dimension {Z.dim}")
    D = _unit_rows(Membership.of(Z).H, Z.dim)
    return float(np.min(Z.support(D) - worst_residual_support(design, i, j, D, horizon)))


def corollary5_summary(design: FDIDesign, printed: FDIDesign,
                       horizon: int = 600) -> dict[str, object]:
    """The numbers of the Corollary 5 check: ``excess`` (:func:`error_set_excess`), ``growth``
    (:func:`support_growth` of each corrected ``R^{i,H}`` over ``printed``'s), and the smallest
    :func:`containment_margin` over sensors ``i`` and fed-back estimators ``j != i`` of the
    printed sets (``margin_printed``) and of the corrected ones (``margin_corrected``).

    ``design`` must use the union box and ``printed`` sensor ``i``'s own set
    (``feedback_error_set``), both for the same plant.
    """
    if (design.feedback_error_set, printed.feedback_error_set) != ("union_box", "own"):
        raise ValueError("design must use feedback_error_set='union_box' and printed 'own'; got "
                         f"{design.feedback_error_set!r} and {printed.feedback_error_set!r}")
    S = design.n_sensors
    pairs = [(i, j) for i in range(S) for j in range(S) if j != i]
    return {"excess": error_set_excess(design),
            "growth": np.array([support_growth(design.healthy[i], printed.healthy[i])
                                for i in range(S)]),
            "margin_printed": min(containment_margin(design, i, j, printed.healthy[i], horizon)
                                  for i, j in pairs),
            "margin_corrected": min(containment_margin(design, i, j, design.healthy[i], horizon)
                                    for i, j in pairs)}
