"""Many feedback-error learning loops at once: the loop of
:class:`~ftcbook.learning.feedback_error_learning.FBEController` vectorised over controllers.

A sensitivity sweep trains dozens of loops that differ only in their gains, rates, starting
state, reference or CMAC. Each step of one loop is a handful of scalar operations, so the Python
overhead dominates; here step ``k`` of every loop is done by one set of array operations, with
the same arithmetic in the same order as the scalar loop (eqs. 4.7–4.9 of the thesis, Euler's
method, output limiting of Sec. 4.11). The weights of all CMACs live in one flat table, and
one indexing operation per step gathers (and one updates) the active weights of every loop; a
loop with fewer tilings than the widest is padded with a private dummy weight that stays 0.
Loops are ordered by plant, and each plant's acceleration is evaluated once per step on its
loops.

Divergence is checked once per pass (the scalar loop checks every step): a loop whose state or
``x_a`` left the bound during a pass is reported as diverged at that pass, with the same learning
curve the scalar loop gives; its trained weights are then not meaningful.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import instance, integer
from ftcbook.learning import feedback_error_learning as fel


def _check_batch(controllers: Sequence[fel.FBEController],
                 y0s: Sequence[ArrayLike | None] | None) -> list[NDArray[np.float64]]:
    """Validate the controllers (one step size and pass length, plants with a vectorised
    acceleration, no shared CMAC) and the starting states."""
    if len(controllers) == 0:
        raise ValueError("controllers must hold at least one FBEController")
    for i, ctl in enumerate(controllers):
        instance(ctl, fel.FBEController, f"controllers[{i}]")
    first = controllers[0].reference
    for i, ctl in enumerate(controllers):
        ref = ctl.reference
        if ref.h != first.h or ref.n_steps != first.n_steps:
            raise ValueError(f"controllers[{i}] has step {ref.h} and {ref.n_steps} steps; every "
                             f"loop of a batch needs h = {first.h} and {first.n_steps} steps")
        if ctl.plant.vector_accel is None:
            raise ValueError(f"controllers[{i}] has plant {ctl.plant.name!r}, which has no "
                             f"vectorised acceleration (vector_accel)")
    if len({id(c.cmac) for c in controllers}) != len(controllers):
        raise ValueError("controllers must not share a CMAC")
    if y0s is None:
        y0s = [None] * len(controllers)
    if len(y0s) != len(controllers):
        raise ValueError(f"y0s must hold one start per controller ({len(controllers)}); "
                         f"got {len(y0s)}")
    starts = []
    for i, (ctl, y0) in enumerate(zip(controllers, y0s, strict=True)):
        s = ctl.reference.y[0] if y0 is None else np.asarray(y0, dtype=float)
        if s.shape != (2,) or not np.all(np.isfinite(s)):
            raise ValueError(f"y0s[{i}] must be a finite (position, velocity) pair; got {y0!r}")
        starts.append(s)
    return starts


def _snapshot_sets(snapshots: Sequence[int] | Sequence[Sequence[int]],
                   n: int) -> list[frozenset[int]]:
    """One set of passes to keep per loop, from one shared sequence or one per loop."""
    items = list(snapshots)
    if items and all(isinstance(s, Sequence) and not isinstance(s, str) for s in items):
        if len(items) != n:
            raise ValueError(f"snapshots must hold one sequence per controller ({n}); got "
                             f"{len(items)}")
        return [frozenset(int(i) for i in s) for s in items]
    return [frozenset(int(i) for i in items)] * n


@dataclass
class _Segment:
    """Loops with one plant: columns ``cols`` of the batch and the plant's acceleration on
    arrays (None for the unit mass, whose acceleration is its input)."""

    cols: slice
    accel: Callable[..., NDArray[np.float64]] | None


def _plant_key(ctl: fel.FBEController) -> tuple[str, str]:
    return ctl.plant.name, repr(sorted(ctl.plant.params.items()))


def _layout(controllers: Sequence[fel.FBEController]) -> tuple[
        list[int], list[_Segment], NDArray[np.int64], NDArray[np.float64], list[int]]:
    """Order the loops by plant; return that order, the plant segments, the gather addresses
    ``(N, A, B)`` into the flat weight table (``A`` the most tilings; a loop with fewer points
    the rest at its own dummy weight, which stays 0), the table and each loop's offset in it."""
    order = sorted(range(len(controllers)), key=lambda j: _plant_key(controllers[j]))
    sizes = [c.cmac.n_weights + 1 for c in controllers]  # + the loop's dummy weight
    offsets = list(np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int))
    w = np.zeros(int(sum(sizes)))
    width = max(c.cmac.n_tilings for c in controllers)
    idx = np.empty((controllers[0].reference.n_steps, width, len(order)), dtype=np.int64)
    for col, j in enumerate(order):
        c = controllers[j]
        w[offsets[j]:offsets[j] + c.cmac.n_weights] = c.cmac.weights
        idx[:, :c.cmac.n_tilings, col] = offsets[j] + c._idx  # noqa: SLF001 - its addresses
        idx[:, c.cmac.n_tilings:, col] = offsets[j] + c.cmac.n_weights
    segments, start = [], 0
    while start < len(order):
        stop = start
        while stop < len(order) and _plant_key(controllers[order[stop]]) == \
                _plant_key(controllers[order[start]]):
            stop += 1
        plant = controllers[order[start]].plant
        segments.append(_Segment(slice(start, stop),
                                 None if plant.name == "unit mass" else plant.vector_accel))
        start = stop
    return order, segments, idx, w, offsets


class _Batch:
    """The loops' parameters as arrays ``(B,)`` in plant order, their references ``(N+1, B)``
    and the flat weight table, with the buffers of the current pass."""

    def __init__(self, controllers: Sequence[fel.FBEController],
                 starts: list[NDArray[np.float64]]) -> None:
        self.order, self.segments, self.idx, self.w, self.offsets = _layout(controllers)
        ctl = [controllers[j] for j in self.order]
        n, b = ctl[0].reference.n_steps, len(ctl)
        self.h = ctl[0].reference.h
        self.kp, self.kv = (np.array([getattr(c, a) for c in ctl]) for a in ("kp", "kv"))
        self.gain = self.h * np.array([c.alpha for c in ctl])
        self.hb = self.h * np.array([c.beta for c in ctl])
        self.bound = np.array([c.bound for c in ctl])
        self.pd = np.stack([c.reference.y[:, 0] for c in ctl], axis=1)
        self.vd = np.stack([c.reference.y[:, 1] for c in ctl], axis=1)
        tilings = np.array([c.cmac.n_tilings for c in ctl])
        self.mask = (np.arange(self.idx.shape[1])[:, None] < tilings[None]).astype(float)
        self.padded = bool(np.any(self.mask == 0))
        self.unique = all(c._fast for c in ctl)  # noqa: SLF001 - no weight active twice
        self.y0 = np.array([starts[j] for j in self.order])
        self.yp, self.yv = np.empty((n + 1, b)), np.empty((n + 1, b))
        self.xa, self.xq = np.empty((n, b)), np.empty((n, b))

    def _accel(self, p: NDArray[np.float64], v: NDArray[np.float64],
               x: NDArray[np.float64]) -> NDArray[np.float64]:
        segs = self.segments
        if len(segs) == 1:
            return x if segs[0].accel is None else segs[0].accel(p, v, x)
        acc = np.empty_like(x)
        for s in segs:
            acc[s.cols] = x[s.cols] if s.accel is None else s.accel(p[s.cols], v[s.cols],
                                                                     x[s.cols])
        return acc

    def run_pass(self) -> NDArray[np.bool_]:
        """One training pass of every loop; returns which loops stayed within their bound."""
        w, idx, h, kp, kv, gain, hb = (self.w, self.idx, self.h, self.kp, self.kv, self.gain,
                                       self.hb)
        pd, vd, mask, padded, unique = self.pd, self.vd, self.mask, self.padded, self.unique
        identity = len(self.segments) == 1 and self.segments[0].accel is None
        p, v = self.y0[:, 0].copy(), self.y0[:, 1].copy()
        self.yp[0], self.yv[0] = p, v
        yp, yv, xa_s = self.yp, self.yv, self.xa
        for k in range(xa_s.shape[0]):
            ik = idx[k]
            xa = w[ik].sum(axis=0)
            xq = kp * (pd[k] - p) + kv * (vd[k] - v)
            x = xa + xq
            acc = x if identity else self._accel(p, v, x)
            p, v = p + h * v, v + h * acc
            delta = gain * xq - hb * xa  # eq. (4.7), plus output limiting towards 0
            upd = delta * mask if padded else delta
            if unique:
                w[ik] += upd
            else:
                np.add.at(w, ik, np.broadcast_to(upd, ik.shape))
            xa_s[k], yp[k + 1], yv[k + 1] = xa, p, v
        # x_q again from the stored states: the same operations, so the same values
        self.xq[:] = kp * (pd[:-1] - yp[:-1]) + kv * (vd[:-1] - yv[:-1])
        return (np.abs(yp) <= self.bound).all(0) & (np.abs(yv) <= self.bound).all(0) \
            & (np.abs(xa_s) <= self.bound).all(0)

    def result(self, col: int) -> fel.PassResult:
        """The last pass of the loop in batch column ``col``."""
        return fel.PassResult(np.column_stack([self.yp[:, col], self.yv[:, col]]),
                              self.xa[:, col].copy(), self.xq[:, col].copy())


def learn_many(controllers: Sequence[fel.FBEController], n_iterations: int,
               y0s: Sequence[ArrayLike | None] | None = None,
               snapshots: Sequence[int] | Sequence[Sequence[int]] = ()
               ) -> list[fel.LearningCurve]:
    """Train every controller for ``n_iterations`` passes, all loops in step together.

    Equivalent to ``[c.learn(n_iterations, y0, snapshots) for c, y0 in zip(controllers, y0s)]``
    (each controller's CMAC is trained in place and its iteration count advanced), but one array
    operation serves all loops at each Euler step. The loops must share the step size and the
    pass length; their plants need a ``vector_accel``. ``snapshots`` lists the passes to keep,
    for all loops or (a sequence of sequences) for each loop.

    Raises
    ------
    ValueError
        On an empty batch, mixed step sizes or pass lengths, a plant without ``vector_accel``,
        a shared CMAC, a start that is not a finite pair, or ``n_iterations`` not a positive
        integer.
    """
    starts = _check_batch(controllers, y0s)
    keep = _snapshot_sets(snapshots, len(controllers))
    if isinstance(n_iterations, bool):
        raise ValueError("n_iterations must be a positive integer; got a bool")
    n_iter = integer(n_iterations, "n_iterations", low=1)
    batch = _Batch(controllers, starts)
    b = len(controllers)
    col = np.argsort(batch.order)  # controller j sits in batch column col[j]
    rms, pxa, pxq = np.empty((n_iter, b)), np.empty((n_iter, b)), np.empty((n_iter, b))
    diverged = np.zeros(b, dtype=int)  # per controller: 0, or the 1-based pass that diverged
    snaps: list[dict[int, fel.PassResult]] = [{} for _ in controllers]
    with np.errstate(all="ignore"):  # a diverging loop overflows in its own column only
        for i in range(1, n_iter + 1):
            diverged[~batch.run_pass()[col] & (diverged == 0)] = i
            err = np.ascontiguousarray((batch.pd - batch.yp).T)  # per loop, as PassResult does
            rms[i - 1] = np.sqrt(np.mean(err ** 2, axis=1))[col]
            pxa[i - 1] = np.abs(batch.xa).max(0)[col]
            pxq[i - 1] = np.abs(batch.xq).max(0)[col]
            for j in np.nonzero(diverged == 0)[0]:
                if i in keep[j]:
                    snaps[j][i] = batch.result(int(col[j]))
            if np.all(diverged):
                break
    curves = []
    for j, ctl in enumerate(controllers):
        ok = diverged[j] == 0
        done = n_iter if ok else int(diverged[j]) - 1
        ctl.cmac.weights[:] = batch.w[batch.offsets[j]:batch.offsets[j] + ctl.cmac.n_weights]
        ctl.iteration += n_iter if ok else int(diverged[j])
        curves.append(fel.LearningCurve(rms[:done, j].copy(), pxa[:done, j].copy(),
                                        pxq[:done, j].copy(), "completed" if ok else "diverged",
                                        None if ok else int(diverged[j]), snaps[j]))
    return curves
