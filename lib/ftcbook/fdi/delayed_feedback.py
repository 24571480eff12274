"""A delayed static state feedback, seen as a static output feedback of an extended system.

The tracking error of the governor paper obeys eq. (7), ``z_{k+1} = A z_k - B K z_{k-tau+1}``
(plus terms from the estimation error and the disturbance). With the extended state
``zeta_k = (z_k, z_{k-1}, ..., z_{k-tau+1})`` this is ``zeta+ = (A_e + B_e K C_e) zeta`` with
``C_e = [0 ... 0 -I]``: a static *output* feedback, as the paper notes after Bara & Boutayeb (2005).

Static output feedback is not convex. :func:`lmi_delayed_feedback` tries the standard convex
sufficient condition with a slack variable (de Oliveira et al. 1999; the structure trick of
Crusius & Trofino 1999): find ``P > 0`` and ``G = diag(G_1, G_2)`` (so that ``C_e G = M C_e``) with

    [[rho^2 P, A_e G + B_e N C_e], [(.)^T, G + G^T - P]] >= 0,   K = N G_2^{-1},

which certifies a spectral radius below ``rho``; solved by cvxpy (Clarabel), status checked, and
an infeasible or failed solve raises :class:`InfeasibleDesign`. :func:`minimise_delayed_loop_radius`
attacks the non-convex problem directly: minimise the spectral radius over ``K`` (Nelder-Mead from
given starts, scipy), with every result checked.
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from ftcbook.book.checks import finite_array, positive


class InfeasibleDesign(RuntimeError):
    """The LMI has no solution for the requested decay rate."""


@dataclass(frozen=True)
class DelayedFeedbackDesign:
    """Result of :func:`design_delayed_feedback`."""

    K: NDArray[np.float64]
    rho_certified: float
    spectral_radius: float
    P: NDArray[np.float64]



def extended_system(A: ArrayLike, B: ArrayLike, tau: int) -> tuple[NDArray, NDArray, NDArray]:
    """``(A_e, B_e, C_e)`` of the delayed loop of eq. (7) on ``(z_k, ..., z_{k-tau+1})``."""
    A = np.atleast_2d(finite_array(A, "A"))
    B = np.atleast_2d(finite_array(B, "B"))
    n = A.shape[0]
    if A.shape != (n, n) or B.shape[0] != n:
        raise ValueError(f"A must be square and B must have {n} rows; got {A.shape}, {B.shape}")
    if isinstance(tau, bool) or int(tau) != tau or tau < 1:
        raise ValueError(f"tau must be a positive integer; got {tau!r}")
    N = n * tau
    Ae = np.zeros((N, N))
    Ae[:n, :n] = A
    Ae[n:, :-n] = np.eye(N - n)          # shift register of past states
    Be = np.zeros((N, B.shape[1]))
    Be[:n] = B
    Ce = np.zeros((n, N))
    Ce[:, -n:] = -np.eye(n)              # u = K (x_tilde - z_{k-tau+1}): feedback of -z_{k-tau+1}
    return Ae, Be, Ce


def lmi_delayed_feedback(A: ArrayLike, B: ArrayLike, tau: int,
                         rho: float = 1.0) -> DelayedFeedbackDesign:
    """Gain ``K`` certified by the slack-variable LMI to give a spectral radius below ``rho``.

    Raises
    ------
    InfeasibleDesign
        If the LMI has no solution (or the solver fails) for this ``rho``.
    """
    Ae, Be, Ce = extended_system(A, B, tau)
    positive(rho, "rho")
    n = np.atleast_2d(A).shape[0]
    Nn, m = Ae.shape[0], Be.shape[1]
    lead = Nn - n
    P = cp.Variable((Nn, Nn), symmetric=True)
    G2 = cp.Variable((n, n))
    if lead:
        G1 = cp.Variable((lead, lead))
        G = cp.bmat([[G1, np.zeros((lead, n))], [np.zeros((n, lead)), G2]])
    else:
        G = G2
    Nk = cp.Variable((m, n))
    AG = Ae @ G + Be @ Nk @ Ce
    lmi = cp.bmat([[rho**2 * P, AG], [AG.T, G + G.T - P]])
    # Homogeneous in (P, G, N): P >= I fixes the scale, the trace bound keeps it finite.
    prob = cp.Problem(cp.Minimize(0), [0.5 * (lmi + lmi.T) >> 0, P >> np.eye(Nn),
                                       cp.trace(P) <= 1e5])
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as err:
        raise InfeasibleDesign(f"Clarabel failed on the delayed-feedback LMI (rho = {rho}, "
                               f"tau = {tau}): {err}; no K is certified this way") from err
    if prob.status != cp.OPTIMAL:
        raise InfeasibleDesign(f"the delayed-feedback LMI is {prob.status} for rho = {rho}, "
                               f"tau = {tau}: no K is certified this way")
    K = Nk.value @ np.linalg.inv(G2.value)
    radius = float(np.abs(np.linalg.eigvals(Ae + Be @ K @ Ce)).max())
    if radius >= rho:
        raise InfeasibleDesign(f"LMI solved but its K gives spectral radius {radius} >= {rho}")
    return DelayedFeedbackDesign(K=K, rho_certified=rho, spectral_radius=radius, P=P.value)


def minimise_delayed_loop_radius(A: ArrayLike, B: ArrayLike, tau: int,
                                 starts: list[ArrayLike]) -> tuple[NDArray[np.float64], float]:
    """Gain minimising the spectral radius of the delayed loop (non-convex; Nelder-Mead).

    Returns the best ``(K, radius)`` over the starts. Raises ``RuntimeError`` if no start
    converges to a stabilising gain.
    """
    Ae, Be, Ce = extended_system(A, B, tau)
    finite_array(starts, "starts")
    shape = (Be.shape[1], Ce.shape[0])

    def radius(k: NDArray) -> float:
        return float(np.abs(np.linalg.eigvals(Ae + Be @ k.reshape(shape) @ Ce)).max())

    best: tuple[NDArray, float] | None = None
    for k0 in starts:
        k0 = np.asarray(k0, dtype=float)
        if k0.shape != shape:
            raise ValueError(f"start gains must have shape {shape}; got {k0.shape}")
        res = minimize(radius, k0.ravel(), method="Nelder-Mead",
                       options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 20000})
        if res.success and res.fun < 1 and (best is None or res.fun < best[1]):
            best = (res.x.reshape(shape), float(res.fun))
    if best is None:
        raise RuntimeError("no start converged to a stabilising delayed feedback")
    return best
