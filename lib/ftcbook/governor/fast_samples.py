"""The fast inter-samples of a slow plan as linear maps, so that they can be kept out of the
obstacles exactly instead of enlarging the obstacles for Remark 6 (governor paper, Sec. 3.2).

With the input held over ``N`` fast samples (19), the reference output (17) at the fast instant
``aN + tau + j`` (``0 < j < N``, strictly between the slow points ``xi_a`` and ``xi_{a+1}``) has
the window ``u_bar_{[aN + j, aN + j + tau - 1]}``: its first ``min(tau, N - j)`` inputs are
``u_a``, the others ``u_{a+1}``, and its state is ``x_bar_{aN + j} = A^j x_a + sum_{s<j} A^s B
u_a``. So

    f^i_{a,j} = E_x^{i,j} x_a + E_a^{i,j} u_a + E_b^{i,j} u_{a+1},

linear in the plan (:func:`inter_sample_maps`). For ``N = tau`` (the example) the window always
straddles the two inputs, which is why these points leave the segment ``[xi_a, xi_{a+1}]``
(:mod:`ftcbook.governor.curvature`). Constraining them as points outside the obstacles -- each
with its own separating line, the polar form of :mod:`ftcbook.governor.dual` -- is exactly
what the certificate's check (a) asks (:mod:`ftcbook.governor.certificate`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ftcbook.fdi.design import FDIDesign
from ftcbook.governor.slow_model import SlowModel, mapped_point_matrices


@dataclass(frozen=True)
class InterSampleMap:
    """``f = Ex x_a + Ea u_a + Eb u_{a+1}`` for one offset ``j`` and sensor (module docstring)."""

    j: int
    Ex: NDArray[np.float64]
    Ea: NDArray[np.float64]
    Eb: NDArray[np.float64]

    def __call__(self, x_a, u_a, u_b):
        """The inter-sample point (numbers, or Drake expressions in object arrays)."""
        return self.Ex @ x_a + self.Ea @ u_a + self.Eb @ u_b


def inter_sample_maps(design: FDIDesign, model: SlowModel) -> tuple[tuple[InterSampleMap, ...],
                                                                    ...]:
    """The maps of the inter-samples ``j = 1..N-1`` of every sensor: ``out[j - 1][i]``.

    Empty for ``N = 1``.

    Raises
    ------
    HeldWindowError
        If ``N < tau`` (as :func:`ftcbook.governor.slow_model.mapped_point_matrices`).
    """
    mapped_point_matrices(design, model.N)      # checks N >= tau
    A, B, N, tau = model.A, model.B, model.N, design.tau
    n, m = model.n, model.m
    out = []
    for j in range(1, N):
        Aj = np.linalg.matrix_power(A, j)
        Bj = sum((np.linalg.matrix_power(A, s) @ B for s in range(j)), np.zeros((n, m)))
        first = min(tau, N - j)                 # inputs of the window that are u_a
        row = []
        for i in range(design.n_sensors):
            T, P = design.theta[i], design.phi_B[i]
            Pa = sum(P[:, r * m:(r + 1) * m] for r in range(first))
            Pb = sum((P[:, r * m:(r + 1) * m] for r in range(first, tau)),
                     np.zeros((P.shape[0], m)))
            row.append(InterSampleMap(j, T @ Aj, T @ Bj + Pa, Pb))
        out.append(tuple(row))
    return tuple(out)
