"""The numerical example of the governor paper (Sec. 4; Stoican et al., IFAC SAFEPROCESS 2018).

A double-integrator-like plant with two inputs, one scalar disturbance and three scalar sensors,
sampled at the fast period. Values as restated in the book's notes from the paper's eqs. (31)-(32);
the paper prints the observer gains without saying which sensor each belongs to (the OCR of that
line is scrambled): :data:`PRINTED_OBSERVER_GAINS` keeps them in printed order, and the chapter
matches them to sensors by the poles they give.
"""

from __future__ import annotations

import numpy as np

A = np.array([[1.0, 0.1], [0.0, 1.0]])
B = np.array([[0.0, 0.5], [1.0, 1.0]])
E = np.array([[0.0], [0.1]])
C = (np.array([[1.5, 0.0]]), np.array([[1.0, -1.0]]), np.array([[1.5, 1.0]]))
"""Sensor matrices ``C^1, C^2, C^3``."""

W_BOUND = 0.1
"""``|w| <= 0.1``: the disturbance box ``W``."""
ETA_BOUND = 0.1
"""``|eta^i| <= 0.1``: the healthy measurement-noise boxes ``V^i``."""
ETA_FAULT_BOUND = 0.1
"""``|eta^{i,F}| <= 0.1``: what a lost sensor outputs, ``V^{i,F}``."""

PRINTED_OBSERVER_GAINS = (np.array([[0.148], [0.033]]), np.array([[0.078], [0.033]]),
                          np.array([[0.100], [0.033]]))
"""The three observer gains as the paper prints them (sensor order not legible)."""
OBSERVER_POLE_RANGE = (0.9, 0.95)
"""The paper places the observer poles "between 0.9 and 0.95"."""

TAU = 2
"""Feedback delay and residual window (samples); makes ``Theta^tau_{C^i, A}`` invertible."""
K = np.array([[-0.15, -0.15], [0.15, 0.20]])
"""Delayed static feedback of eq. (32)."""

# Governor (Sec. 4): slow-rate multiplier, horizon, bounds, weights, reference circle.
N_SLOW = 2
N_PREDICTION = 3
U_BOUND = 10.0
X_BOUND = 50.0
REFERENCE_RADIUS = 25.0
