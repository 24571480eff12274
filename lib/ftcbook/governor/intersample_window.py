"""The mapped point (21) applied between the slow samples, where its held-input window breaks.

Stoican, Petzke, Prodan & Streif (IFAC SAFEPROCESS 2018), Sec. 3.1: with the input held over
``N`` fast samples (19), the reference output of sensor ``i`` at the slow sample ``lN + tau`` is
``xi^i_l = Theta^tau_{C^i,A} x_l + Phi^tau_{C^i,A,B} [I; ...; I] u_l`` (20)-(21), exact whenever
``tau <= N`` (:func:`ftcbook.governor.slow_model.held_window_error`). At the fast instant
``lN + tau + j``, ``0 < j < N``, the window ``u_{[lN+j, lN+j+tau-1]}`` holds ``min(tau, N - j)``
copies of ``u_l`` and the rest of ``u_{l+1}``: the same formula, evaluated at the fast state
``x_bar_{lN+j}`` with ``u_l`` held, is exact only for ``j <= N - tau``.
:func:`intersample_window_error` measures the error for each ``j``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, integer
from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.separation import reference_outputs
from ftcbook.governor.slow_model import SlowModel, mapped_point_matrices, points_of


def intersample_window_error(design: FDIDesign, model: SlowModel, x0: ArrayLike,
                             U: ArrayLike) -> NDArray[np.float64]:
    """Largest ``|Theta x_bar_{lN+j} + Phi_slow u_l - y_bar_{lN+j+tau}|`` over slow steps ``l``
    and sensors, for each inter-sample ``j = 1..N-1`` (module docstring).

    Parameters
    ----------
    design : FDIDesign
    model : SlowModel
        With ``N >= 2`` (there is no inter-sample otherwise) and ``N >= tau``.
    x0 : array_like, shape (n,)
    U : array_like, shape (T, m)
        Slow inputs, ``T >= 2``; held over ``N`` fast samples each (19).

    Returns
    -------
    ndarray, shape (N - 1,)
    """
    N = integer(model.N, "model.N", 2)
    U = finite_array(U, "U").reshape(-1, model.m)
    integer(U.shape[0], "number of slow inputs", 2)
    theta, phi = mapped_point_matrices(design, N)
    xbar, ubar = model.fast_reference(x0, U)
    Y = reference_outputs(design, xbar, ubar)
    tau, last = design.tau, U.shape[0] - 2            # y_bar reaches (T - 1) N + tau + j
    out = np.empty(N - 1)
    for j in range(1, N):
        fast = np.arange(last + 1) * N + j
        xi = points_of(theta, phi, xbar[fast], U[:last + 1])
        out[j - 1] = float(np.abs(xi - Y[fast + tau]).max())
    return out
