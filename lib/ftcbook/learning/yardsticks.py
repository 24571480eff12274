"""Yardsticks for a learned feed-forward: the best affine inverse, the least-squares floor of
the CMAC, where the residual's energy lies, and the frequency test of the PD loop.

Online FBE minimises the feedback effort ``x_q``, not the distance to the perfect inverse
``x* = F^{-1}(y_d, y_d')``; these measure that distance against what a feed-forward could do
(:func:`~ftcbook.learning.feedback_error_learning.best_feedforward` is the convex program) and
explain why weak PD gains learn slowly (Sec. 10 of the chapter).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, instance, nonnegative, positive
from ftcbook.learning import feedback_error_learning as fel


@dataclass(frozen=True)
class AffineFit:
    """Least-squares ``x* ~ c_0 p_d + c_1 v_d + c_2 a_d + c_3`` along the reference."""

    coefficients: NDArray[np.float64]
    fitted: NDArray[np.float64]
    residual_rms: float


def affine_feedforward(controller: fel.FBEController) -> AffineFit:
    """The best feed-forward affine in the desired state ``(p_d, v_d, a_d)``: a linear plant's
    exact inverse, so its residual measures the plant's nonlinearity along the reference."""
    instance(controller, fel.FBEController, "controller")
    ref = controller.reference
    features = np.column_stack([ref.state_inputs(), np.ones(ref.n_steps)])
    target = controller.target()
    coef = np.linalg.lstsq(features, target, rcond=None)[0]
    fitted = features @ coef
    return AffineFit(coef, fitted, float(np.sqrt(np.mean((fitted - target) ** 2))))


def floor_rows(controllers: Mapping[str, fel.FBEController]) -> dict[str, dict[str, float]]:
    """Rows ``label -> online residual RMS, least-squares floor, their ratio`` for trained
    controllers: the floor is :func:`~ftcbook.learning.feedback_error_learning.best_feedforward`,
    below which no weights of the same CMAC can go."""
    instance(controllers, Mapping, "controllers")
    for label, ctl in controllers.items():
        instance(ctl, fel.FBEController, f"controllers[{label!r}]")
    rows = {}
    for label, ctl in controllers.items():
        online = fel.feedforward_residual(ctl)
        floor = fel.best_feedforward(ctl).residual_rms
        rows[label] = {"residual RMS, online": online, "least-squares floor": floor,
                       "ratio": online / max(floor, 1e-12)}
    return rows


def energy_above(signal: ArrayLike, h: float, frequency: float) -> float:
    """Fraction of the energy of a sampled ``signal`` (step ``h``) above ``frequency`` in Hz."""
    x = np.asarray(signal, dtype=float).reshape(-1)
    if x.size < 2 or not np.all(np.isfinite(x)):
        raise ValueError("signal must hold at least two finite samples")
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"h must be positive and finite; got {h!r}")
    nonnegative(frequency, "frequency")
    spec = np.abs(np.fft.rfft(x)) ** 2
    total = spec.sum()
    if total == 0:
        raise ValueError("signal is identically zero: its energy has no distribution")
    return float(spec[np.fft.rfftfreq(x.size, h) > frequency].sum() / total)


def loop_real_part(kp: float, kv: float, omega: ArrayLike) -> NDArray[np.float64]:
    """``Re L(j omega)`` of ``L(s) = (k_v s + k_p) / (s^2 + k_v s + k_p)``, the map from a
    feed-forward error to the PD's output ``x_q`` for a unit mass (eq. 4.8 with eq. 4.9).

    Its sign is that of ``k_p^2 + (k_v^2 - k_p) omega^2``: a frequency is corrected the right
    way by eq. (4.7) only where it is positive.
    """
    positive(kp, "kp")
    nonnegative(kv, "kv")
    s = 1j * finite_array(omega, "omega")
    return ((kv * s + kp) / (s ** 2 + kv * s + kp)).real


def sign_change(kp: float, kv: float, omega: ArrayLike) -> float:
    """The first ``omega`` of the grid where ``Re L < 0`` (nan if ``L`` stays positive there)."""
    positive(kp, "kp")
    nonnegative(kv, "kv")
    w = finite_array(omega, "omega")
    neg = np.nonzero(loop_real_part(kp, kv, w) < 0)[0]
    return float(w[neg[0]]) if neg.size else float("nan")
