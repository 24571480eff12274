"""Parallel generators: the unit directions and keys by which zonotope generators are grouped.

:meth:`ftcbook.sets.zonotope.Zonotope.reduce_parallel` merges generators along a common
direction; :mod:`ftcbook.rigor.tail` matches exact generators to the float ones they were merged
into by the same keys. Both use these functions, so the two cannot drift apart.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

PARALLEL_TOL = 1e-10
"""Relative tolerance below which two generators count as parallel, or one as zero."""


def group_rows(X: NDArray) -> tuple[NDArray[np.intp], NDArray[np.intp] | None]:
    """Groups of equal rows of ``X``, as ``np.unique(X, axis=0, return_index=True,
    return_inverse=True)`` gives them (groups in lexicographic order, each represented by its
    first row), by one stable ``lexsort``: ``np.unique`` with ``axis`` goes through a structured
    view that costs ~4x more on the few hundred rows of an mRPI set. Returns ``(first, label)``;
    ``label`` is ``None`` when every row is its own group (then ``first`` is the sort order)."""
    if X.shape[0] == 0:
        return np.zeros(0, np.intp), None
    order = np.lexsort(X.T[::-1])
    S = X[order]
    new = np.empty(S.shape[0], bool)
    new[0] = True
    np.logical_or.reduce(S[1:] != S[:-1], axis=1, out=new[1:])
    if new.all():
        return order, None
    label = np.empty(S.shape[0], np.intp)
    label[order] = np.cumsum(new) - 1
    return order[new], label


def unit_signed_columns(G: NDArray, norms: NDArray) -> NDArray:
    """``G / norms`` (non-zero ``norms``, one per column), each column signed so that its first
    entry of modulus above ``1e-6`` is positive: parallel columns give equal unit columns, up to
    rounding (the directions by which :meth:`Zonotope.reduce_parallel` groups generators)."""
    U = G / norms
    if (np.abs(U[0]) > 1e-6).all():      # the usual case: the first entry fixes every sign
        return U * np.sign(U[0])
    first = np.argmax(np.abs(U) > 1e-6, axis=0)
    return U * np.sign(U[first, np.arange(U.shape[1])])


def direction_keys(U: NDArray, tol: float = PARALLEL_TOL) -> NDArray:
    """The rows ``U^T`` rounded to the decimals of ``tol``: equal keys, parallel generators."""
    return np.round(U.T, max(0, -math.floor(math.log10(tol))))
