"""The paper's example (Sec. 5 of Zheng, Fang, Wang & Li), reconstructed from its printed numbers.

The scan prints the sampled matrix ``Phi`` for ``T = 1`` s, the sampled input matrices (entries
``1.7183 = e - 1`` and ``3.4366 = 2(e - 1)``), the vector ``Q = [1, -1]`` and the gain ``F`` of
Step 2. :func:`continuous_matrix` recovers ``A`` from ``Phi``; :func:`hold_integrals` shows that
the printed input matrices come from an entry-wise exponential in the hold integral (3), not from
a zero-order hold; :func:`example_plant` is the consistent reconstruction chapter 3 uses (the
plant ``pipelines/ncs_detection.py`` builds too): ``f = (sensor, actuator)``, ``C = I``,
``B_d = [1, 1]^T``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import logm
from scipy.signal import place_poles

from ftcbook.book.checks import finite_array, finite_matrix, integer, positive
from ftcbook.ncs.observer import SampledPlant, sample_plant

PHI_PRINTED = np.array([[4.1945, 3.1945], [3.1945, 4.1945]])
"""``Phi = e^{AT}`` as printed in Sec. 5 (``T = 1`` s)."""
F_PAPER = np.array([[20.41, 19.41], [19.41, 20.41]])
"""The observer gain of Step 2 as printed."""
Q_PAPER = np.array([[1.0, -1.0]])
"""The residual weighting of Step 1 as printed."""


def continuous_matrix(Phi: ArrayLike, T: float = 1.0, decimals: int = 3) -> NDArray[np.float64]:
    """``A = log(Phi) / T`` (real part), rounded to ``decimals``: the plant behind a printed
    ``Phi = e^{AT}`` of eq. (3)."""
    Phi = finite_array(Phi, "Phi")
    positive(T, "T")
    integer(decimals, "decimals", 0)
    if Phi.ndim != 2 or Phi.shape[0] != Phi.shape[1]:
        raise ValueError(f"Phi must be a square matrix; got shape {Phi.shape}")
    if not T > 0:
        raise ValueError(f"T must be positive; got {T}")
    return np.round(np.real(logm(Phi)) / T, decimals)


def hold_integrals(A: ArrayLike, T: float = 1.0, n_points: int = 20001
                   ) -> dict[str, NDArray[np.float64]]:
    """The hold integral of eq. (3), ``int_0^T e^{A(T-s)} ds``, two ways.

    ``"zoh"`` with the matrix exponential (the zero-order hold, by
    :func:`ftcbook.ncs.observer.sample_plant` on ``B = I``), ``"entrywise"`` with the exponential
    taken entry by entry (trapezoidal rule on ``n_points``) — the slip that reproduces the
    printed ``1.7183 = e - 1``.
    """
    A = finite_matrix(A, None, "A")
    positive(T, "T")
    integer(n_points, "n_points", 2)
    n = A.shape[0]
    zoh = sample_plant(A, np.eye(n), np.zeros((n, 1)), np.zeros((n, 1)), np.eye(n),
                       np.zeros((n, 1)), T).Gamma
    s = np.linspace(0.0, T, n_points)
    entrywise = np.trapezoid(np.exp(np.multiply.outer(T - s, A)), s, axis=0)
    return {"zoh": zoh, "entrywise": entrywise}


def example_plant(A: ArrayLike | None = None) -> SampledPlant:
    """The reconstructed plant of Sec. 5, sampled exactly at ``T = 1`` s.

    ``A`` defaults to ``[[1, 1], [1, 1]]`` (what :func:`continuous_matrix` recovers from
    :data:`PHI_PRINTED`); ``B = [1, 0]^T``, ``B_d = [1, 1]^T``, ``B_f = [0  B]``, ``C = I`` and
    ``D = [[0, 0], [1, 0]]`` (the sensor fault corrupts output 2).
    """
    A = np.ones((2, 2)) if A is None else A
    return sample_plant(A, [[1.0], [0.0]], [[1.0], [1.0]], [[0.0, 1.0], [0.0, 0.0]], np.eye(2),
                        [[0.0, 0.0], [1.0, 0.0]], 1.0)


def stabilising_feedback(plant: SampledPlant, poles: ArrayLike = (0.5, 0.6)
                         ) -> NDArray[np.float64]:
    """State feedback ``K_c`` placing ``eig(Phi - Gamma K_c)`` at ``poles`` (the example's plant
    is open-loop unstable, so every simulation closes the loop ``u = -K_c xhat``)."""
    p = finite_array(poles, "poles", (plant.n,))
    if max(p.tolist().count(v) for v in p.tolist()) > np.linalg.matrix_rank(plant.Gamma):
        raise ValueError(f"poles repeat more often than rank(Gamma) allows; got {p.tolist()}")
    return place_poles(plant.Phi, plant.Gamma, list(poles)).gain_matrix
