"""Two gaps in Lemma 2 of the paper as printed, each shown by a random 3-state counterexample.

(a) For ``tau = 2`` the printed second condition asks the *sum*
``H F C sum_i Phi^{i-tau-1} Gamma_d`` to vanish; in eq. (11) each term carries its own ``z^{-i}``,
so ``G_rd = 0`` needs every term to vanish. A ``Q`` meeting the summed condition only, with
``H L = 0`` assigned, leaves ``G_rd`` non-zero.

(b) Case 2 (``L Gamma_d = 0``, a right eigenvector) with ``tau = 1`` and
``H Gamma_d = H F C Phi^{-1} Gamma_d = 0`` still leaves ``G_rd`` non-zero: the disturbance
re-enters through ``F C Phi^{-1} Gamma_d``, which ``L`` need not keep inside ``ker H``.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from ftcbook.book.checks import integer
from ftcbook.ncs import eigenstructure as es
from ftcbook.ncs import observer as no

SUM_KEY = "H F C sum Phi^(i-tau-1) Gamma_d (sum, as printed)"
TERM_KEY = "H F C Phi^(i-tau-1) Gamma_d"


def _last_null_row(M: np.ndarray) -> np.ndarray:
    """The right-singular row of ``M^T`` for its smallest singular value (``q M ~ 0``)."""
    return np.linalg.svd(M.T)[2][-1:]


def lemma2_counterexamples(seed: int = 7, markov_terms: int = 10) -> dict[str, dict[str, float]]:
    """Both counterexamples on one random system (``C = I``, ``Phi = e^{0.6 N}``, ``T = 0.5``).

    Returns ``{"summed": ..., "case2": ...}``: for each design the norms of
    :func:`ftcbook.ncs.eigenstructure.lemma2_residuals`, plus ``"max |Markov(G_rd)|"``, the
    largest of the first ``markov_terms`` Markov parameters of ``G_rd`` (zero iff the residual
    is decoupled).
    """
    rs = np.random.default_rng(integer(seed, "seed", 0))
    Phi3, Gd3 = expm(0.6 * rs.normal(size=(3, 3))), rs.normal(size=(3, 1))
    C3 = np.eye(3)
    plant = no.make_plant(Phi3, np.zeros((3, 1)), Gd3, rs.normal(size=(3, 2)), C3,
                          np.zeros((3, 2)), 0.5)
    # (a) tau = 2, Q meeting the printed (summed) condition only
    Qs = _last_null_row(np.hstack([Gd3, Phi3 @ Gd3 + Phi3 @ Phi3 @ Gd3]))
    a2 = es.assign_left_eigenvectors(Phi3, es.effective_output(Phi3, C3, 2), Qs, [0.2, 0.1])
    summed = es.lemma2_residuals(Phi3, C3, Gd3, 2, a2.F, Qs)
    summed["max |Markov(G_rd)|"] = float(np.abs(no.markov_parameters(
        no.g_rd(plant, a2.F, Qs, 2), markov_terms)).max())
    # (b) tau = 1, case 2: Q Gamma_d = 0 and Q Phi Gamma_d = 0 (so H F C Phi^-1 Gamma_d = 0)
    Qr = _last_null_row(np.hstack([Gd3, Phi3 @ Gd3]))
    dr = es.decoupled_observer(Phi3, C3, Gd3, 1, [0.2, -0.3], Q=Qr, mode="right")
    case2 = es.lemma2_residuals(Phi3, C3, Gd3, 1, dr.F, Qr)
    case2["max |Markov(G_rd)|"] = float(np.abs(no.markov_parameters(
        no.g_rd(plant, dr.F, Qr, 1), markov_terms)).max())
    return {"summed": summed, "case2": case2}
