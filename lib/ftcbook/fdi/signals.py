"""Bounded signals and fault masks for closed-loop trials (eqs. (1), (8)).

Noise and disturbances at random vertices of their boxes (the extreme inputs) or uniformly
inside, points of a zonotope drawn the same way (initial errors), and the mask of samples where
a sensor outputs ``eta^{i,F}`` only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import choice, finite_array, integer
from ftcbook.sets.zonotope import Zonotope

NOISE_MODES = ("vertex", "uniform", "mixed", "zero")
"""How :func:`box_noise` draws a bounded signal: at random box vertices, uniformly inside, each
trial one of the two (``'mixed'``), or identically zero."""

def box_noise(rng: np.random.Generator, bound: float | ArrayLike, shape: tuple[int, ...],
              mode: str | NDArray = "mixed") -> NDArray[np.float64]:
    """A bounded signal of shape ``shape`` (first axis: trials; last axis: components).

    ``mode`` is one of :data:`NOISE_MODES` or a boolean array over trials (True = vertices);
    ``'mixed'`` draws, for each trial, whether it uses vertices or uniform interior points.
    """
    b = finite_array(bound, "bound", nonempty=False)
    if np.any(b < 0):
        raise ValueError(f"bound must be >= 0; got {bound!r}")
    shape = tuple(integer(s, "shape entries", 0) for s in shape)
    if isinstance(mode, str):
        choice(mode, NOISE_MODES, "noise mode")
        if mode == "zero":
            return np.zeros(shape)
        if mode == "vertex":
            return b * rng.choice([-1.0, 1.0], size=shape)
        if mode == "uniform":
            return b * rng.uniform(-1.0, 1.0, size=shape)
        mode = rng.random(shape[0]) < 0.5
    vert = np.asarray(mode, dtype=bool).reshape((shape[0],) + (1,) * (len(shape) - 1))
    sign = rng.choice([-1.0, 1.0], size=shape)
    return b * np.where(vert, sign, rng.uniform(-1.0, 1.0, size=shape))


def zonotope_points(rng: np.random.Generator, Z: Zonotope, k: int,
                    mode: str | NDArray = "mixed") -> NDArray[np.float64]:
    """``k`` points ``c + G xi`` of ``Z`` with ``xi`` drawn by :func:`box_noise` (vertices of the
    generator cube reach the boundary of ``Z``)."""
    xi = box_noise(rng, 1.0, (k, Z.n_generators), mode)
    return Z.center + xi @ Z.generators.T


def fault_mask(faults: Sequence[tuple[int, int, int | None]] | ArrayLike, n_trials: int, T: int,
               n_sensors: int) -> NDArray[np.bool_]:
    """Boolean mask (n_trials, T, n_sensors): True where ``y^i_t = eta^{i,F}_t`` (eq. (8)).

    ``faults`` is a list of ``(sensor, onset, end)`` applied to every trial (``end`` exclusive,
    ``None`` = permanent), or already a mask of shape (T, S) or (n_trials, T, S).
    """
    n_trials, T = integer(n_trials, "n_trials", 1), integer(T, "T", 0)
    n_sensors = integer(n_sensors, "n_sensors", 1)
    if isinstance(faults, np.ndarray) and faults.dtype == bool:
        m = np.broadcast_to(faults, (n_trials, T, n_sensors))
        return np.array(m)
    mask = np.zeros((n_trials, T, n_sensors), dtype=bool)
    for f in faults:
        if len(f) != 3:
            raise ValueError(f"a fault is (sensor, onset, end); got {f!r}")
        s, on = integer(f[0], "fault sensor"), integer(f[1], "fault onset")
        end = None if f[2] is None else integer(f[2], "fault end")
        if not 0 <= s < n_sensors:
            raise ValueError(f"fault sensor {s} out of range 0..{n_sensors - 1}")
        if not 0 <= on < T or (end is not None and end <= on):
            raise ValueError(f"fault onset must lie in [0, {T}) and end after onset; got "
                             f"onset {on}, end {end}")
        mask[:, on:end if end is not None else T, s] = True
    return mask
