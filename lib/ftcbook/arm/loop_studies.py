"""Studies of the observer-based feedback-linearised loop (thesis Sec. 3.4–3.6, and beyond).

Ackermann's formula written out (3.37), the two observers raced from the same initial error,
the map of the loop's local stability margin over the joint space, and the loop's offsets when
the controller's model of the masses is wrong. Each returns data; chapter 4 shows it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.arm import kinematics as kin
from ftcbook.arm.computed_torque import ClosedLoopRun, observer_stability_margin, simulate
from ftcbook.arm.observers import LinearObserver
from ftcbook.arm.parameters import ArmParameters
from ftcbook.book.checks import finite_array, finite_matrix, finite_vector, instance, integer
from ftcbook.control.linear_design import controllability_matrix


def ackermann_by_hand(A: ArrayLike, B: ArrayLike, poles: ArrayLike) -> dict[str, NDArray]:
    """Eq. (3.37) written out: ``K = [0 ... 0 1] Q_c^{-1} phi(A)`` with ``phi`` the monic
    polynomial whose roots are ``poles``.

    Returns ``{"Q_c": ..., "char": coefficients of phi (highest first), "K": ...}``.
    """
    A = finite_matrix(A, None, "A")
    B = finite_matrix(B, (A.shape[0], 1), "B")   # one input: Q_c must be square
    if isinstance(poles, (str, bytes)):
        raise TypeError(f"poles must be numbers; got {poles!r}")
    finite_array(np.abs(np.asarray(poles, dtype=complex)), "poles")
    n = A.shape[0]
    Qc = controllability_matrix(A, B)
    char = np.real(np.poly(np.asarray(poles)))
    if len(char) != n + 1:
        raise ValueError(f"need {n} poles for a {n}-state system; got {len(char) - 1}")
    phiA = sum(c * np.linalg.matrix_power(A, n - k) for k, c in enumerate(char))
    K = np.eye(n)[-1:] @ np.linalg.solve(Qc, phiA)
    return {"Q_c": Qc, "char": char, "K": K}


def polynomial_text(coeffs: ArrayLike, var: str = "λ") -> str:
    """A real polynomial, highest power first, as text: ``[1, 2, 2]`` gives ``λ² + 2λ + 2``
    (zero terms left out, unit coefficients not written, ``g`` format otherwise)."""
    c = finite_vector(coeffs, "coeffs")
    sup = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")
    n, text = len(c) - 1, ""
    for k, a in enumerate(c):
        power, mag = n - k, abs(float(a))
        if mag == 0:
            continue
        body = f"{mag:g}" if mag != 1 or power == 0 else ""
        if power >= 1:
            body += var + (str(power).translate(sup) if power > 1 else "")
        sign = "−" if a < 0 else "+"
        text += (f" {sign} " if text else ("−" if a < 0 else "")) + body
    return text or "0"


def observer_race(arm: ArmParameters, K: ArrayLike, observers: Iterable[LinearObserver],
                  q0: ArrayLike, rate_error: float = 1.0, t_final: float = 10.0,
                  n_samples: int = 1001) -> dict[str, ClosedLoopRun]:
    """Each observer in the loop (exact model, regulation to zero) from rest at ``q0``, started
    with the same error: angles right, every rate estimate off by ``-rate_error`` rad/s (a
    reduced-order observer cannot be wrong about the angle it measures). Keyed by kind."""
    q0 = finite_vector(q0, "q0", 3)
    observers = [instance(obs, LinearObserver, "each of observers") for obs in observers]
    x_hat0 = np.column_stack([q0, -rate_error * np.ones(3)])
    return {obs.kind: simulate(arm, arm, K, obs, q0,
                               np.array([obs.initial_state(x_hat0[j], [q0[j]]) for j in range(3)]),
                               np.zeros(3), t_final=t_final, n_samples=n_samples)
            for obs in observers}


def margin_map(arm: ArmParameters, L: ArrayLike, n: int = 121
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`~ftcbook.arm.computed_torque.observer_stability_margin` on an ``n x n`` grid of
    ``(theta_2, theta_3)`` in ``[-pi, pi]`` (joint 1 plays no part). Returns the grid's angles
    (rad) and the margin, indexed ``[i2, i3]``."""
    n = integer(n, "n", 1)
    angles = np.radians(np.linspace(-180, 180, n))
    Q2, Q3 = np.meshgrid(angles, angles, indexing="ij")
    poses = np.column_stack([np.zeros(Q2.size), Q2.ravel(), Q3.ravel()])
    return angles, observer_stability_margin(arm, poses, L).reshape(Q2.shape)


def scaled_masses(arm: ArmParameters, factor: float, name: str) -> ArmParameters:
    """``arm`` with every link mass multiplied by ``factor`` (geometry and inertia kept)."""
    instance(arm, ArmParameters, "arm")
    return ArmParameters(arm.lengths, factor * arm.masses, arm.com, arm.inertia, name=name)


def model_error_rows(plants: Mapping[str, ArmParameters], model: ArmParameters, K: ArrayLike,
                     observer: LinearObserver, q0: ArrayLike, q_ref: ArrayLike,
                     target: ArrayLike, t_final: float = 40.0,
                     n_samples: int = 401) -> list[dict[str, object]]:
    """The move from ``q0`` to ``q_ref`` with the controller's ``model`` driving each plant
    (observer started at zero): final angle error (°, largest joint) and tool error (mm)."""
    instance(plants, Mapping, "plants")
    for name, plant in plants.items():
        instance(plant, ArmParameters, f"plants[{name!r}]")
    finite_vector(target, "target", 3)
    rows = []
    for name, plant in plants.items():
        r = simulate(plant, model, K, observer, q0, np.zeros((3, observer.order)), q_ref,
                     t_final=t_final, n_samples=n_samples, rtol=1e-8)
        rows.append({"plant (controller: point masses)": name,
                     "final angle error (°)": float(np.degrees(
                         np.abs(kin.wrap(r.q[-1] - np.asarray(q_ref))).max())),
                     "final tool error (mm)": float(1e3 * np.linalg.norm(
                         kin.forward_kinematics(model, r.q[-1]) - np.asarray(target)))})
    return rows
