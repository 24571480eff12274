"""Albus's CMAC: a table of weights addressed by overlapping, displaced tilings of the input.

Each input component ``u_i`` in ``[low_i, high_i]`` is quantised to one of ``levels_i`` integer
levels ``q_i``. There are ``n_a`` tilings; a tile of any tiling spans ``n_a`` levels along every
axis, and tiling ``j`` is shifted by ``(j * displacement_i) mod n_a`` levels along axis ``i``
(Albus's original scheme has ``displacement = (1, ..., 1)``). An input activates exactly one tile
per tiling; the output is the sum of the ``n_a`` active weights, so ``d x_a / d w`` is the 0/1
indicator of the active tiles, which is what the gradient rule of eq. (4.7) of the thesis needs.
Two inputs share tiles only if their levels differ by less than ``n_a`` on every axis: the
generalisation is local.

Without hashing every tile of every tiling owns a weight. With ``hash_size`` the tile coordinates
are hashed into a table of that many weights (collisions allowed), which keeps the memory bounded
for inputs of several dimensions.

No maintained Python package implements a plain Albus CMAC with gradient access (tile coding in
reinforcement-learning toolkits hides the feature indices), so it is written here, vectorised with
numpy and sparse matrices from scipy.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


def _splitmix64(x: NDArray[np.uint64]) -> NDArray[np.uint64]:
    """The splitmix64 finaliser (Steele et al.), a cheap well-mixing 64-bit hash step."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


class CMAC:
    """An Albus CMAC with ``n_tilings`` tilings over a box of inputs.

    Parameters
    ----------
    low, high
        Bounds of the input box, one value per input dimension (scalars for one input).
    levels
        Quantisation levels per dimension (an int for all dimensions, or one per dimension).
    n_tilings
        Number of tilings ``n_a``; also the width of a tile in quantisation levels.
    hash_size
        If given, the tiles are hashed into a table of this many weights.
    clip
        If true, inputs outside the box are clipped to it; otherwise they are an error.
    displacement
        Shift of tiling ``j`` along axis ``i`` is ``(j * displacement[i]) mod n_a`` levels.
        Defaults to Albus's ``(1, ..., 1)``.
    seed
        Seed of the random hash coefficients (only with ``hash_size``).
    """

    def __init__(self, low: ArrayLike, high: ArrayLike, levels: int | ArrayLike,
                 n_tilings: int, *, hash_size: int | None = None, clip: bool = False,
                 displacement: ArrayLike | None = None, seed: int = 0) -> None:
        low_a = np.atleast_1d(np.asarray(low, dtype=float))
        high_a = np.atleast_1d(np.asarray(high, dtype=float))
        if low_a.ndim != 1 or low_a.shape != high_a.shape:
            raise ValueError(f"low and high must be vectors of one length; got shapes "
                             f"{np.shape(low)} and {np.shape(high)}")
        if not (np.all(np.isfinite(low_a)) and np.all(np.isfinite(high_a))):
            raise ValueError("low and high must be finite")
        if np.any(high_a <= low_a):
            raise ValueError(f"each high must exceed its low; got low={low_a}, high={high_a}")
        dim = low_a.size
        if isinstance(n_tilings, bool) or int(n_tilings) != n_tilings or n_tilings < 1:
            raise ValueError(f"n_tilings must be a positive integer; got {n_tilings!r}")
        lev = np.broadcast_to(np.asarray(levels), (dim,))
        if lev.dtype == bool or np.any(lev < 1) or np.any(lev != np.floor(lev)):
            raise ValueError(f"levels must be positive integers, one per dimension; got {levels!r}")
        disp = (np.ones(dim, dtype=np.int64) if displacement is None
                else np.broadcast_to(np.asarray(displacement), (dim,)))
        if np.any(disp != np.floor(disp)):
            raise ValueError(f"displacement must be integers; got {displacement!r}")
        if hash_size is not None and (int(hash_size) != hash_size or hash_size < 1):
            raise ValueError(f"hash_size must be a positive integer or None; got {hash_size!r}")
        self.low, self.high, self.dim = low_a, high_a, dim
        self.levels = lev.astype(np.int64)
        self.n_tilings = int(n_tilings)
        self.clip = bool(clip)
        self.hash_size = None if hash_size is None else int(hash_size)
        # offsets[j, i]: how many levels tiling j is shifted along axis i
        self.offsets = (np.arange(self.n_tilings)[:, None] * disp.astype(np.int64)[None, :]) \
            % self.n_tilings
        # tiles per axis in one tiling: enough to cover the top level after the largest shift
        self.tiles_per_axis = (self.levels + self.n_tilings - 1) // self.n_tilings + 1
        self.tiles_per_tiling = int(np.prod(self.tiles_per_axis))
        if self.hash_size is None:
            self.n_weights = self.n_tilings * self.tiles_per_tiling
        else:
            self.n_weights = self.hash_size
            self._hash_seed = np.uint64(np.random.default_rng(seed).integers(0, 2**63))
        self.weights = np.zeros(self.n_weights)

    # -- addressing ----------------------------------------------------------------------------
    def _as_inputs(self, u: ArrayLike) -> tuple[NDArray[np.float64], bool]:
        a = np.asarray(u, dtype=float)
        if self.dim == 1 and a.ndim <= 1:  # a scalar, or a batch of scalars
            single = a.ndim == 0
            a = a.reshape(-1, 1)
        else:
            single = a.ndim == 1
            a = a[None, :] if single else a
        if a.ndim != 2 or a.shape[1] != self.dim:
            raise ValueError(f"inputs must have shape ({self.dim},) or (B, {self.dim}); "
                             f"got {np.shape(u)}")
        if not np.all(np.isfinite(a)):
            raise ValueError("CMAC inputs must be finite; they hold NaN or infinity")
        outside = (a < self.low) | (a > self.high)
        if np.any(outside):
            if not self.clip:
                k = int(np.argwhere(outside)[0, 0])
                raise ValueError(f"input {a[k]} lies outside the declared range "
                                 f"[{self.low}, {self.high}]; pass clip=True to clip it")
            a = np.clip(a, self.low, self.high)
        return a, single

    def quantise(self, u: ArrayLike) -> NDArray[np.int64]:
        """Quantisation levels ``(B, dim)`` of the inputs; ``high`` maps to the top level."""
        a, _ = self._as_inputs(u)
        q = np.floor((a - self.low) / (self.high - self.low) * self.levels).astype(np.int64)
        return np.minimum(q, self.levels - 1)

    def active(self, u: ArrayLike) -> NDArray[np.int64]:
        """Indices ``(B, n_a)`` of the weight each tiling activates for each input."""
        q = self.quantise(u)
        coords = (q[:, None, :] + self.offsets[None, :, :]) // self.n_tilings  # (B, n_a, dim)
        if self.hash_size is None:
            flat = np.zeros(coords.shape[:2], dtype=np.int64)
            for i in range(self.dim):  # row-major ravel of the tile coordinates
                flat = flat * self.tiles_per_axis[i] + coords[:, :, i]
            return flat + np.arange(self.n_tilings)[None, :] * self.tiles_per_tiling
        # hash of (seed, tiling, coordinates): splitmix64 mixing, wrapping uint64 arithmetic
        h = np.full(coords.shape[:2], self._hash_seed, dtype=np.uint64)
        keys = [np.broadcast_to(np.arange(self.n_tilings)[None, :], coords.shape[:2]),
                *(coords[:, :, i] for i in range(self.dim))]
        for key in keys:
            h = _splitmix64(h ^ (key.astype(np.uint64) + _GOLDEN))
        return (h % np.uint64(self.hash_size)).astype(np.int64)

    def features(self, u: ArrayLike) -> sp.csr_matrix:
        """The sparse ``(B, n_weights)`` matrix ``d x_a / d w``: counts of active tiles per weight.

        ``features(u) @ weights`` equals ``predict(u)``.
        """
        idx = self.active(u)
        b = idx.shape[0]
        rows = np.repeat(np.arange(b), self.n_tilings)
        m = sp.coo_matrix((np.ones(idx.size), (rows, idx.ravel())), shape=(b, self.n_weights))
        return m.tocsr()  # duplicates (hash collisions) are summed

    # -- evaluation and training ---------------------------------------------------------------
    def predict(self, u: ArrayLike) -> NDArray[np.float64] | float:
        """Output: the sum of the active weights, ``(B,)`` or a float for a single input."""
        a, single = self._as_inputs(u)
        out = self.weights[self.active(a)].sum(axis=1)
        return float(out[0]) if single else out

    __call__ = predict

    def update(self, u: ArrayLike, delta: ArrayLike) -> None:
        """Add ``delta[b]`` to every weight that input ``b`` activates: ``w += (dx_a/dw)^T delta``.

        This is one Euler step of eq. (4.7) of the thesis with ``delta = h * alpha * e``.
        Contributions of several inputs to one weight add up.
        """
        idx = self.active(u)
        d = np.broadcast_to(np.asarray(delta, dtype=float), (idx.shape[0],))
        if not np.all(np.isfinite(d)):
            raise ValueError("update delta must be finite")
        np.add.at(self.weights, idx.ravel(), np.repeat(d, self.n_tilings))

    def train(self, u: ArrayLike, target: ArrayLike, rate: float) -> float:
        """One batch least-mean-squares step towards ``target``; returns the RMS error before it.

        Every weight moves by ``rate / n_a`` times the sum of the errors of the inputs that
        activate it, so a single input with ``rate = 1`` is fitted exactly in one step.
        """
        if not (np.isfinite(rate) and rate > 0):
            raise ValueError(f"rate must be positive and finite; got {rate!r}")
        a, _ = self._as_inputs(u)
        t = np.asarray(target, dtype=float).reshape(-1)
        if t.shape[0] != a.shape[0]:
            raise ValueError(f"target must have one value per input ({a.shape[0]}); "
                             f"got {t.shape[0]}")
        if not np.all(np.isfinite(t)):
            raise ValueError("target must be finite")
        err = t - self.weights[self.active(a)].sum(axis=1)
        self.update(a, rate / self.n_tilings * err)
        return float(np.sqrt(np.mean(err ** 2)))

    def copy(self) -> CMAC:
        """An independent copy (same addressing, copied weights)."""
        new = object.__new__(CMAC)
        new.__dict__.update(self.__dict__)
        new.weights = self.weights.copy()
        return new
