"""A solver-independent certificate of governed steps against the exact obstacles (Sec. 3.2).

Independent of the solvers and of the 32-facet polygons: for every governed step (a) the
fast-rate reference outputs (19) of the step are checked against the *exact* obstacles
(``Membership.margin > 0``), (b) ``N_DENSE`` points of the slow segment are checked the same way,
(c) the exact LP (25) against the exact H-representation (~1400 facets) is solved by HiGHS
(``lambda* > 1``). A *corner cut* is a step whose slow endpoints are outside but (a) or (c) fails.
For Remark 6 the certificate also measures the deviation of every step's fast outputs from its
segment and checks the segment against the exact obstacle enlarged by it (``remark6_lambda``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import integer
from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.separation import reference_outputs
from ftcbook.governor.curvature import point_segment_distance
from ftcbook.governor.obstacles import Polytope, require_origin_inside
from ftcbook.governor.segment_lp import segment_lp
from ftcbook.governor.slow_model import SlowModel, mapped_points

N_DENSE = 200
"""Points per segment in the dense check (b) of :func:`certify_run`."""


@dataclass(frozen=True)
class StepCertificate:
    """Solver-independent check of one governed step ``k`` (segment ``[xi_{k-1}, xi_k]``).

    Attributes (per sensor where a tuple)
    ----------
    fast_margin : tuple of float
        min over the step's fast outputs (19) of the exact obstacle margin (> 0: outside).
    dense_margin : tuple of float
        min over ``N_DENSE`` points of the segment of the exact margin (NaN at step 0).
    lp_lambda : tuple of float
        ``lambda*`` of the LP (25) against the exact H-representation (NaN at step 0).
    endpoint_margin : tuple of float
        Exact margin of ``xi_k``.
    deviation : tuple of float
        Largest distance of the step's fast outputs from the segment (Remark 6).
    remark6_lambda : tuple of float
        LP (25) ``lambda*`` against the exact obstacle inflated by ``deviation``.
    certified : bool
        (a), (b) and (c) all hold for every sensor.
    corner_cut : bool
        The slow samples are outside but (a) or (c) fails.
    """

    step: int
    fast_margin: tuple[float, ...]
    dense_margin: tuple[float, ...]
    lp_lambda: tuple[float, ...]
    endpoint_margin: tuple[float, ...]
    deviation: tuple[float, ...]
    remark6_lambda: tuple[float, ...]
    certified: bool
    corner_cut: bool


def certify_run(design: FDIDesign, model: SlowModel, x0: ArrayLike, U: ArrayLike,
                n_dense: int = N_DENSE) -> list[StepCertificate]:
    """Certify every step of a governed slow sequence against the exact obstacles (module doc).

    Parameters
    ----------
    design : FDIDesign
    model : SlowModel
    x0 : array_like, shape (n,)
        Initial slow state.
    U : array_like, shape (T, m)
        Applied slow inputs ``u_0..u_{T-1}``.
    n_dense : int
        Points per segment in check (b).

    Returns
    -------
    list of StepCertificate
        One per slow step ``k = 0..T-1``; step 0 has no previous point (only (a) at ``xi_0``).
    """
    integer(n_dense, "n_dense", low=2)
    U = np.asarray(U, dtype=float).reshape(-1, model.m)
    X = model.simulate(x0, U)
    xbar, ubar = model.fast_reference(x0, U)
    Y = reference_outputs(design, xbar, ubar)  # (TN+1, S, p tau)
    XI = mapped_points(design, model, X[:-1], U)
    exact = [require_origin_inside(t.H, t.h, f"exact obstacle {i}")
             for i, t in enumerate(design.obstacle_test)]
    alpha = np.linspace(0.0, 1.0, n_dense)
    return [_certify_step(design, model.N, k, Y, XI, exact, alpha) for k in range(U.shape[0])]


def _certify_step(design: FDIDesign, N: int, k: int, Y: NDArray, XI: NDArray,
                  exact: list[Polytope], alpha: NDArray) -> StepCertificate:
    """Checks (a)-(c) of step ``k`` for every sensor: ``Y`` the fast reference outputs (19),
    ``XI`` the mapped slow points (20), ``exact`` the exact obstacles, ``alpha`` check (b)."""
    tau, S = design.tau, design.n_sensors
    t_hi = k * N + tau
    t_lo = max(tau, (k - 1) * N + tau + 1)
    fm, dm, lam, em, dev, lam6 = [], [], [], [], [], []
    for i in range(S):
        test = design.obstacle_test[i]
        pts = Y[t_lo:t_hi + 1, i]
        fm.append(float(test.margin(pts).min()))
        em.append(float(test.margin(XI[k, i]).min()))
        if k == 0:
            dm.append(float("nan"))
            lam.append(float("nan"))
            dev.append(0.0)
            lam6.append(float("nan"))
            continue
        a, b = XI[k - 1, i], XI[k, i]
        seg = alpha[:, None] * a + (1 - alpha[:, None]) * b
        dm.append(float(test.margin(seg).min()))
        lam.append(segment_lp(exact[i], a, b).lambda_)
        d = float(point_segment_distance(pts, a, b).max())
        dev.append(d)
        lam6.append(segment_lp(exact[i].inflated(d), a, b).lambda_)
    fast_ok = all(v > 0 for v in fm)
    if k == 0:
        certified = fast_ok
        cut = False
    else:
        certified = fast_ok and all(v > 0 for v in dm) and all(v > 1 for v in lam)
        ends_ok = all(v > 0 for v in em) and all(
            float(design.obstacle_test[i].margin(XI[k - 1, i]).min()) > 0 for i in range(S))
        cut = ends_ok and (not fast_ok or not all(v > 1 for v in lam))
    return StepCertificate(k, tuple(fm), tuple(dm), tuple(lam), tuple(em), tuple(dev),
                           tuple(lam6), bool(certified), bool(cut))
