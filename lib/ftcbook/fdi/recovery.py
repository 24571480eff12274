"""When may a repaired sensor's observer be trusted again? (our addition to Sec. 2).

During a total loss (8) observer ``i`` integrates noise and its error leaves ``S~^i``; the
paper's sets bound nothing until it returns. :func:`fault_error_bound` bounds the error at the
repair by zonotope propagation, and :func:`recovery_steps` counts the healthy steps it needs to
re-enter ``S~^i``: the switch keeps the estimator out of the feedback that long plus ``tau - 1``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ftcbook.book.checks import finite_array, integer
from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.residuals import sensor_index
from ftcbook.sets.zonotope import Zonotope


def fault_error_bound(design: FDIDesign, i: int, xbar_fault: ArrayLike) -> Zonotope:
    """Bound on observer ``i``'s error when its sensor recovers after a total loss (8).

    During the fault ``y^i = eta^{i,F}``, so (4) gives
    ``x~+ = (A - L C) x~ + L C (x_bar + z) - L eta^F + E w``. Starting from ``S~^i`` at the onset
    and bounding ``z`` by the interval hull of ``S^{tau,*}_z`` (valid while the feedback uses
    healthy estimators), this propagates the zonotope over the reference states ``xbar_fault``
    (shape (D, n), the reference at the ``D`` faulty samples) and returns the set at recovery.
    """
    i = sensor_index(design, i)
    xbar_fault = finite_array(xbar_fault, "xbar_fault", nonempty=False)
    if xbar_fault.shape[-1] != design.n:
        raise ValueError(f"xbar_fault must have shape (D, {design.n}); got {xbar_fault.shape}")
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
    i = sensor_index(design, i)
    integer(max_steps, "max_steps", 0)
    if not isinstance(X0, Zonotope) or X0.dim != design.n:
        raise TypeError(f"X0 must be a Zonotope of dimension {design.n}; got {X0!r:.80}")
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
