"""Algorithm 1's search for ``s`` and ``alpha``, compiled: one C loop over the blocks ``A^j G``.

:func:`ftcbook.sets.invariance.mrpi_outer` spends most of its time, on the book's planar sets,
in the few dozen numpy calls of its search (each a few microseconds on matrices of a few hundred
entries), not in arithmetic. :func:`search` does the same search in one call into C (the source
is :data:`ftcbook.sets.rkkm_c.SOURCE`): each block ``B_j = fl(A B_{j-1})``, its supports on the
facets of ``W`` and the unit vectors, the stopping test, and the outward rounding bounds of
:mod:`ftcbook.sets.outward` (written there for this recursion), stopping at the first ``s`` that
passes; :func:`reduce_parallel` merges the parallel generators of the result the same way. The
C is compiled once per machine with the system C compiler (:mod:`ftcbook.compiler`) and called
through :mod:`ctypes`. Without a compiler both return ``None`` after one ``RuntimeWarning``, and
the numpy route, which stays the reference, is used. Hand-written: no library runs a
support-function search of this kind in compiled code.
"""

from __future__ import annotations

import ctypes
import math
import warnings

import numpy as np
from numpy.typing import NDArray

from ftcbook.compiler import build, compiler
from ftcbook.sets.directions import PARALLEL_TOL
from ftcbook.sets.outward import OutwardBounds
from ftcbook.sets.rkkm_c import SOURCE
from ftcbook.sets.zonotope import Zonotope

_P = ctypes.c_void_p
_LL = ctypes.c_longlong
_STATE: dict[str, object] = {}


class SearchFailed(RuntimeError):
    """A compiled function could not allocate its work space."""


def kernel() -> ctypes.CDLL | None:
    """The compiled library (``ftc_rkkm_search``, ``ftc_reduce_parallel``), loaded once per
    process, or ``None`` without a C compiler (then one ``RuntimeWarning`` per process says that
    the numpy route is used)."""
    if "lib" not in _STATE:
        cc = compiler()
        if cc is None:
            if not _STATE.get("warned"):
                _STATE["warned"] = True
                warnings.warn("no C compiler found ($CC, gcc or cc): invariant sets use the "
                              "numpy search of Algorithm 1 (slower, the same s)", RuntimeWarning,
                              stacklevel=4)
            return None
        lib = ctypes.CDLL(str(build(SOURCE, cc)))
        lib.ftc_rkkm_search.argtypes = [_LL, _LL, _LL, _P, _P, _P, ctypes.c_double, ctypes.c_int,
                                        _LL, _P, _P, _P, _P]
        lib.ftc_rkkm_search.restype = ctypes.c_int
        lib.ftc_reduce_parallel.argtypes = [_LL, _LL, _P, ctypes.c_double, ctypes.c_double, _P]
        lib.ftc_reduce_parallel.restype = _LL
        _STATE["lib"] = lib
    return _STATE["lib"]  # type: ignore[return-value]


def _address(a: NDArray) -> int:
    return a.__array_interface__["data"][0]


def search(A: NDArray, G: NDArray, Hs: NDArray, limit: float, alpha_only: bool, max_s: int,
           first: int, outward: OutwardBounds | None = None
           ) -> tuple[int, float, float, float, NDArray] | None:
    """The compiled counterpart of :func:`ftcbook.sets.invariance._rkkm`.

    ``Hs`` are the facet rows of ``W = G B_inf`` scaled to offset 1; the test is
    ``alpha M + e <= limit (1 - alpha)``, or ``alpha <= limit`` with ``alpha_only``. Returns
    ``(s, alpha, M, e, [G, ..., A^s G])`` (``None`` without a compiler) or raises
    ``ValueError`` when no ``s <= max_s`` passes. ``first`` sizes the first attempt's buffer
    (in blocks); it doubles until ``max_s``. Inputs are the validated float arrays of the caller.
    """
    lib = kernel()
    if lib is None:
        return None
    n, m = G.shape
    A, G, Hs = (np.ascontiguousarray(x, dtype=float) for x in (A, G, Hs))
    ob = absD = None
    if outward is not None:
        ob = np.array([outward.mu, outward.rW, outward.c_res])
        absD = np.ascontiguousarray(outward.absD)
    out = np.zeros(4)
    cap = min(max(first, 1), max_s)
    while True:
        F = np.empty((n, (cap + 1) * m))
        status = lib.ftc_rkkm_search(
            n, m, Hs.shape[0], _address(A), _address(G), _address(Hs), limit, int(alpha_only),
            cap, None if ob is None else _address(ob), None if absD is None else _address(absD),
            _address(F), _address(out))
        if status == 0:
            s = int(out[0])
            return s, float(out[1]), float(out[2]), float(out[3]), F[:, :(s + 1) * m]
        if status != 1:
            raise SearchFailed(f"the compiled search of Algorithm 1 failed (status {status})")
        if cap >= max_s:
            raise ValueError(f"no s <= {max_s} satisfies the stopping test of Algorithm 1; A is "
                             f"too close to instability or eps too small")
        cap = min(2 * cap, max_s)


def reduce_parallel(Z: Zonotope, tol: float = PARALLEL_TOL) -> Zonotope | None:
    """:meth:`Zonotope.reduce_parallel` in one compiled call, step for step the same (the
    generators' norms summed in row order), or ``None`` without a C compiler."""
    lib = kernel()
    if lib is None:
        return None
    G = np.ascontiguousarray(Z.generators)
    n, k = G.shape
    if k == 0:
        return Z
    decimals = max(0, -math.floor(math.log10(tol)))
    out = np.empty((n, k))
    kept = lib.ftc_reduce_parallel(n, k, _address(G), tol, 10.0 ** decimals, _address(out))
    if kept < 0:
        raise SearchFailed("the compiled reduce_parallel ran out of memory")
    return Zonotope._trusted(Z.center, out[:, :kept].copy())
