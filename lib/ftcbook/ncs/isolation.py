"""Fault isolation from one residual: the model-matching problem (14) solved and bounded.

With ``G_rf`` of shape ``1 x 2`` (one residual, two faults) the exact inverse (13) does not
exist, and no filter ``P`` can do better than ``J = ||I - P G_rf||_inf = 1``: at each frequency
``G_rf`` has a null vector ``v`` and ``(I - P G_rf) v = v``. :func:`fir_matching_rows` solves (14)
over FIR filters of several orders and checks each SDP optimum with a frequency sweep;
:func:`matching_error_gain` measures ``J`` for any given filter.
"""

from __future__ import annotations

from collections.abc import Iterable

import control as ct
import numpy as np

from ftcbook.book.checks import instance, integer
from ftcbook.ncs import model_matching as mm
from ftcbook.ncs.observer import frequency_gain


def fir_matching_rows(G: ct.StateSpace, orders: Iterable[int] = (0, 1, 2, 4),
                      n_freq: int = 4000) -> list[dict[str, float]]:
    """Per FIR order ``N``: the optimum ``gamma`` of (14) with ``Lambda = I`` from the SDP, the
    largest singular value of the achieved error on ``n_freq`` frequencies, and the largest tap
    of the optimal filter."""
    instance(G, ct.StateSpace, "G")
    orders = [integer(N, "orders", 0) for N in orders]
    integer(n_freq, "n_freq", 1)
    rows = []
    for N in orders:
        res = mm.fir_model_matching(G, np.eye(G.ninputs), N)
        rows.append({"FIR order N": int(N), "γ from the SDP": res.gamma,
                     "sweep max σ": frequency_gain(res.error_system, n_freq)[1].max(),
                     "max |P_j|": float(np.abs(res.taps).max())})
    return rows


def matching_error_gain(G: ct.StateSpace, P: ct.StateSpace, n_freq: int = 4000) -> float:
    """``J = max_w sigma_max(I - P G)`` of (14) with ``Lambda = I``, by a frequency sweep."""
    integer(n_freq, "n_freq", 1)
    for sys, name in ((G, "G"), (P, "P")):
        if not isinstance(sys, ct.StateSpace):
            raise TypeError(f"{name} must be a control.StateSpace; got {type(sys).__name__}")
    m = G.ninputs
    identity = ct.ss(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((m, 0)), np.eye(m), dt=G.dt)
    return float(frequency_gain(identity - ct.series(G, P), n_freq)[1].max())
