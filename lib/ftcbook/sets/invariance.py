"""Outer approximations of the minimal robust positively invariant (mRPI) set, as zonotopes.

For ``x+ = A x + w``, ``w in W`` (``A`` Schur stable, ``W`` compact), a set ``Omega`` is robust
positively invariant (RPI; Definition 1 of Stoican et al. 2018) when ``A Omega (+) W subset Omega``.
The smallest such set is ``F_inf = (+)_{i>=0} A^i W``; the paper's estimation-error sets ``S~^i``
and the lifted tracking-error set ``S^tau_z`` (Sec. 2.3) are outer approximations of it.

:func:`mrpi_outer` implements Algorithm 1 of Rakovic, Kerrigan, Kouramas & Mayne (2005): with
``F_s = (+)_{i<s} A^i W``, find the smallest ``s`` and ``alpha`` with ``A^s W subset alpha W``
such that ``alpha/(1-alpha) F_s`` fits in the ``eps``-ball of the infinity norm; then
``Omega = (1-alpha)^{-1} F_s`` is RPI and ``F_inf subset Omega subset F_inf (+) B_inf(eps)``.
Because ``W`` is a zonotope, ``F_s`` is the zonotope with generators ``[G, AG, ..., A^{s-1}G]``
(``s m`` columns; Minkowski sums are concatenations), both tests are closed-form support
functions of the blocks ``A^i G`` (``A^s W subset alpha W`` on the facet normals of ``W``, exact
for zonotopes, in closed form ``H = G^{-1}`` when ``W`` is a parallelotope such as a box), the
candidate ``s`` are tested in doubling batches from one product each, ``Omega`` is formed once at
the end and no polytope operation is ever performed: this is why it is fast
(``pipelines/bench_rpi.py`` times it against vertex enumeration and the support-function floor).

Two extensions, both exact:

* ``W`` is first centred: ``F_inf(W) = (I-A)^{-1} c_W + F_inf(W - c_W)`` and a zonotope minus its
  centre is symmetric about 0, so ``0 in int W`` holds whenever ``W`` is full-dimensional.
* When ``W`` is *not* full-dimensional (``w = B d`` with a thin ``B``, as in the lifted system
  ``x+ = Gamma x + Psi d`` of Sec. 2.3), ``A^s W subset alpha W`` has no solution. Then any RPI
  set ``X`` gives the RPI set ``F_s (+) A^s X`` (because ``A F_s (+) W = F_s (+) A^s W``), and
  ``F_inf subset F_s (+) A^s X subset F_inf (+) A^s X``: we take ``X`` from Algorithm 1 applied to
  the full-dimensional ``W (+) r B_inf`` (``r`` = the largest half-width of ``W``'s box hull) and
  the smallest ``s`` with ``A^s X subset B_inf(eps)``.

Raković & Fiacchini (2008), whom the paper cites, scale a fixed shape instead:
:func:`homothetic_rpi` gives the smallest ``gamma`` with ``gamma P`` RPI in closed form (exact on
``P``'s facets), but it needs a contractive shape ``P`` (``A P subset int P``) chosen beforehand and
its accuracy is set by that shape, not by ``eps``; Algorithm 1 needs nothing but ``eps`` and
certifies its error, so it is the default here. :func:`verify_rpi` checks ``A Omega (+) W subset
Omega`` independently of how ``Omega`` was built.

Drake (``pydrake.geometry.optimization``) has no affine image or support function of an
``HPolyhedron`` and only a lazy ``MinkowskiSum``, so none of this can be done there; use
:meth:`ftcbook.sets.zonotope.Zonotope.to_drake` on the result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from math import comb

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import finite_array, instance, integer
from ftcbook.sets import compiled_search
from ftcbook.sets.outward import OutwardBounds, centre_residual
from ftcbook.sets.zonotope import MAX_FACET_SUBSETS, Zonotope

MAX_S = 100_000
"""Largest number of terms ``s`` that :func:`mrpi_outer` tries before giving up."""
AUX_ALPHA = 0.5
"""Contraction ``alpha`` of the auxiliary RPI set ``X`` in the non-full-dimensional case."""


@dataclass(frozen=True)
class MRPIOuter:
    """Result of :func:`mrpi_outer`.

    Attributes
    ----------
    Omega : Zonotope
        The RPI outer approximation, ``F_inf subset Omega subset F_inf (+) B_inf(eps)``.
    s : int
        Number of terms of ``F_s`` in ``Omega``.
    alpha : float
        ``A^s W subset alpha W`` (method ``'rkkm2005'``); for ``'rkkm2005+tail'`` the ``alpha``
        of the auxiliary RPI set ``X``.
    eps : float
        Certified accuracy (``<=`` the requested ``eps``): ``alpha/(1-alpha) max_j h_{F_s}(+-e_j)``,
        or ``max_j h_{A^s X}(+-e_j)`` for the tail method.
    seconds : float
        Wall-clock time of the computation.
    method : str
        ``'rkkm2005'`` (``Omega = (1-alpha)^{-1} F_s``, full-dimensional ``W``),
        ``'rkkm2005+tail'`` (``Omega = F_s (+) A^s X``) or ``'point'`` (``W`` is a point).
    outward : bool
        Whether ``alpha`` and ``eps`` carry the rounding bounds of
        :mod:`ftcbook.sets.outward`, so that the float ``Omega`` itself is RPI and within
        ``eps`` (``'rkkm2005'`` with a parallelotope ``B W``).
    """

    Omega: Zonotope
    s: int
    alpha: float
    eps: float
    seconds: float
    method: str
    outward: bool = False


def spectral_radius(A: ArrayLike) -> float:
    """Largest modulus of the eigenvalues of ``A``."""
    A = finite_array(A, "A")
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be a square matrix; got shape {A.shape}")
    return _rho(A)


def _rho(A: NDArray) -> float:
    """:func:`spectral_radius` of a validated ``A``."""
    return float(np.abs(np.linalg.eigvals(A)).max())


def _system(A: ArrayLike, W: Zonotope,
            B: ArrayLike | None) -> tuple[NDArray, Zonotope, float]:
    """Validate ``A`` (square, finite, Schur stable) and return ``(A, B W, rho(A))``."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise ValueError(f"A must be a non-empty square matrix; got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ValueError("A must be finite; it holds NaN or infinity")
    if not isinstance(W, Zonotope):
        raise ValueError(f"W must be a Zonotope; got {type(W).__name__}")
    n = A.shape[0]
    if B is None:
        if W.dim != n:
            raise ValueError(f"W has dimension {W.dim}; expected {n} to match A (or pass B)")
        Wx = W
    else:
        B = np.asarray(B, dtype=float)
        if B.ndim != 2 or B.shape != (n, W.dim):
            raise ValueError(f"B must have shape ({n}, {W.dim}) to map W into the state space; "
                             f"got {B.shape}")
        if not np.isfinite(B).all():
            raise ValueError("B must be finite; it holds NaN or infinity")
        Wx = Zonotope._trusted(B @ W.center, B @ W.generators)
    rho = _rho(A)
    if not rho < 1:
        raise ValueError(f"A is not Schur stable: spectral radius {rho:.6g} >= 1 (no bounded "
                         f"RPI set exists)")
    return A, Wx, rho


def _facets(G: NDArray) -> tuple[NDArray, NDArray] | None:
    """Facet normals ``H`` and offsets ``h`` of the symmetric zonotope ``G B_inf``, or ``None``
    if it is not full-dimensional. A parallelotope (``G`` square and invertible; a box ``W``
    under an invertible ``B``) has ``H = G^{-1}``, ``h = 1`` in closed form; otherwise the facets
    are enumerated (:meth:`Zonotope.halfspaces`)."""
    n, m = G.shape
    if m == n:
        try:
            Ginv = np.linalg.inv(G)
        except np.linalg.LinAlgError:
            return None
        # Condition number in the infinity norm; beyond 1e10 the facets are not trustworthy.
        if np.abs(Ginv).sum(axis=1).max() * np.abs(G).sum(axis=1).max() < 1e10:
            return Ginv, np.ones(n)
        return None
    if m < n or np.linalg.matrix_rank(G) < n:
        return None
    return Zonotope(np.zeros(n), G).halfspaces()


def _first_batch(rho: float, shrink: float) -> int:
    """Blocks in the first test of :func:`_search`: a power of two above ``1.25 s*``, where
    ``rho^{s*} = shrink`` is the decay the test waits for (were ``A`` normal), and at least 64.
    Only the cost depends on it: every ``s`` is tested in order, whatever the batches."""
    if not (0 < shrink < 1 and 0 < rho < 1):
        return 64
    guess = min(1.25 * math.log(shrink) / math.log(rho), 1e6)
    return max(64, 1 << math.ceil(math.log2(guess + 1)))


def _search(A: NDArray, G: NDArray, test: Callable[[NDArray, int], NDArray], max_s: int,
            what: str, first: int = 64) -> tuple[int, NDArray]:
    """Smallest ``s <= max_s`` that passes ``test``, with the blocks ``[G, AG, ..., A^s G]``.

    The blocks sit side by side in one ``(n, (s+1) m)`` matrix (the generators of ``F_{s+1}``)
    and double in number by one matrix product per doubling; ``test(new, first)`` sees only the
    blocks not tested before (``A^i G`` for ``i = first, first + 1, ...``, as an ``(n, k, m)``
    view) and returns a boolean per block. The first test sees ``first`` blocks (64, or as
    :func:`_first_batch` predicts), each later one as many as all before it; the blocks are the
    same whatever the batches (one doubling sequence).
    """
    n, m = G.shape
    F = G
    AK = A
    done = 0
    while True:
        while F.shape[1] < min(max(2 * done, first), max_s + 1) * m:
            F = np.concatenate([F, AK @ F], axis=1)
            AK = AK @ AK
        new = F[:, done * m:(max_s + 1) * m]
        hit = np.flatnonzero(test(new.reshape(n, -1, m), done))
        if hit.size:
            s = done + int(hit[0])
            return s, F[:, :(s + 1) * m]
        done += new.shape[1] // m
        if done > max_s:
            raise ValueError(f"no s <= {max_s} satisfies {what}; A is too close to instability "
                             f"or eps too small")


def _rkkm(A: NDArray, G: NDArray, facets: tuple[NDArray, NDArray], limit: float,
          alpha_only: bool, max_s: int, first: int, outward: OutwardBounds | None = None,
          compiled: bool = True) -> tuple[int, float, float, float, NDArray]:
    """Algorithm 1's search, by support functions of ``A^i W`` alone (``W = G B_inf``).

    Returns ``s``, ``alpha``, ``M(s)``, ``e`` and the generators ``[G, ..., A^s G]`` at the
    first ``s >= 1`` with ``alpha < 1`` and ``alpha M + e <= limit (1 - alpha)`` (or ``alpha <=
    limit`` with ``alpha_only``). Here ``alpha = alpha_o(s)``, the
    smallest ``alpha`` with ``A^s W subset alpha W``, is exact on the facets ``H x <= h`` of
    ``W``: ``alpha_o(s) = max_a h_{A^s W}(a) / h_W(a)`` with ``h_{A^s W}(a) = ||(A^s G)^T a||_1``;
    and ``M(s) = max_j h_{F_s}(+-e_j) = max_j sum_{i<s} ||e_j^T A^i G||_1``, as in RKKM05's
    Algorithm 1. Both come from one product with ``[H / h; I]``; nothing else is formed.
    With ``outward``, ``alpha`` and ``M`` are raised by its rounding bounds and ``e`` is the
    float set's displacement (:meth:`OutwardBounds.adjust`); without, ``e = 0``.
    ``compiled``: by :func:`ftcbook.sets.compiled_search.search` when a C compiler is found
    (the same test, one block at a time, without the numpy calls); else by numpy, below.
    """
    H, h = facets
    Hs = H / h[:, None]
    if compiled:
        found = compiled_search.search(A, G, Hs, limit, alpha_only, max_s, first, outward)
        if found is not None:
            return found
    n = A.shape[0]
    D = np.vstack([Hs, np.eye(n)])

    def stop(a: NDArray, M: NDArray, e: NDArray) -> NDArray:
        return a <= limit if alpha_only else a * M + e <= limit * (1 - a)
    state = {"row": np.zeros((n, 1))}  # |.|-row sums of the blocks tested so far

    def test(new: NDArray, first: int) -> NDArray:
        k = new.shape[1]
        supp = np.abs(D @ new.reshape(n, -1)).reshape(D.shape[0], k, -1).sum(axis=2)
        alpha = supp[:-n].max(axis=0)
        cum = np.cumsum(supp[-n:], axis=1)
        cum += state["row"]  # sum_{i <= first + j}
        M = np.concatenate([state["row"], cum[:, :-1]], axis=1).max(axis=0)  # M(first + j)
        e = np.zeros(k)
        if outward is not None:
            alpha, M, e = outward.adjust(new, first, alpha, M)
        ok = (alpha < 1) & stop(alpha, M, e)
        if first == 0:
            ok[0] = False
        state.update(row=cum[:, -1:], alpha=alpha, M=M, e=e, first=first)
        return ok

    s, F = _search(A, G, test, max_s, "the stopping test of Algorithm 1", first)
    j = s - state["first"]
    return s, float(state["alpha"][j]), float(state["M"][j]), float(state["e"][j]), F


def mrpi_outer(A: ArrayLike, W: Zonotope, eps: float, B: ArrayLike | None = None,
               max_s: int = MAX_S, outward: bool = True, route: str = "auto") -> MRPIOuter:
    """RPI outer ``eps``-approximation of the minimal RPI set of ``x+ = A x + B d``, ``d in W``.

    Algorithm 1 of Rakovic, Kerrigan, Kouramas & Mayne (2005) on zonotopes (see the module
    docstring; the paper computes its sets ``S~^i`` and ``S^tau_z`` of Sec. 2.3 this way).
    ``s`` and ``alpha`` come from support functions of ``A^i W`` alone; ``Omega`` is formed once,
    at the end.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Schur-stable state matrix (``Gamma`` for the lifted system).
    W : Zonotope
        Disturbance set, of dimension ``n`` (``B=None``) or ``p``.
    eps : float
        Accuracy in the infinity norm, ``> 0``: ``Omega subset F_inf (+) B_inf(eps)``.
    B : array_like, shape (n, p), optional
        Disturbance matrix (``Psi``): the disturbance is ``B d`` with ``d in W``.
    max_s : int
        Give up (``ValueError``) beyond this many terms; an integer ``>= 1``.
    outward : bool
        When ``B W`` is a parallelotope (method ``'rkkm2005'``): raise ``alpha`` and ``eps`` by
        bounds on every rounding of the search (:class:`~ftcbook.sets.outward.OutwardBounds`;
        on the book's sets ``alpha`` by 6e-13 to 4e-12, ``eps`` by a relative 2e-11 to 4e-8),
        so that the float ``Omega`` itself is RPI and within ``eps``; its generators are then
        merged only if none is parallel to another (a merge moves the set). ``False``:
        Algorithm 1 on the floats as they come. Ignored for other ``W``.
    route : {'auto', 'compiled', 'numpy'}
        The search for ``s`` and ``alpha``: by :mod:`ftcbook.sets.compiled_search` (one C
        loop), by numpy (the reference, blocks by doubling), or compiled if a C compiler is
        found. The same ``s`` on the book's sets; ``alpha`` and ``eps`` differ in last bits.

    Returns
    -------
    MRPIOuter
        ``Omega`` with ``s``, ``alpha``, the certified ``eps``, the time and the method.
        ``Omega``'s parallel generators are merged (:meth:`Zonotope.reduce_parallel`), which
        keeps facet enumeration (:func:`verify_rpi`, :meth:`Zonotope.halfspaces`) affordable.

    Raises
    ------
    ValueError
        On ill-shaped inputs, ``eps <= 0``, or an ``A`` with spectral radius ``>= 1``.
    RuntimeError
        With ``route='compiled'`` on a machine without a C compiler.
    """
    t0 = time.perf_counter()
    compiled = _compiled(route)
    eps = float(eps)
    if not (np.isfinite(eps) and eps > 0):
        raise ValueError(f"eps must be a finite number > 0; got {eps}")
    max_s = integer(max_s, "max_s", 1)
    A, Wx, rho = _system(A, W, B)
    n = A.shape[0]
    offset = np.linalg.solve(np.eye(n) - A, Wx.center) if Wx.center.any() else np.zeros(n)
    G = Wx.generators
    if G.shape[1] != n or not np.abs(G).sum(axis=0).all():
        G = Wx.reduce_parallel().generators
    if G.shape[1] == 0:
        return MRPIOuter(Zonotope(offset, np.zeros((n, 0))), 0, 0.0, 0.0,
                         time.perf_counter() - t0, "point")
    r = float(np.abs(G).sum(axis=1).max())
    facets = _facets(G)
    if facets is not None:
        bounds = None
        if outward and G.shape[1] == n:     # a parallelotope: the facets are G^{-1}
            bounds = OutwardBounds(A, G, facets[0], centre_residual(A, offset, Wx.center))
        # F_inf is about r / (1 - rho) wide: the test waits for alpha ~ rho^s below eps over that
        s, alpha, M, e, F = _rkkm(A, G, facets, eps, False, max_s,
                                  _first_batch(rho, eps * (1 - rho) / r), bounds, compiled)
        Fs = Zonotope._trusted(offset, F[:, :s * G.shape[1]] / (1 - alpha))
        merged = (compiled and compiled_search.reduce_parallel(Fs)) or Fs.reduce_parallel()
        # outward: only a merge-free pass (it re-normalises and sorts, within the bounds' 3n u)
        if bounds is None or merged.n_generators == Fs.n_generators:
            Fs = merged
        return MRPIOuter(Fs, s, alpha, (alpha * M + e) / (1 - alpha),
                         time.perf_counter() - t0, "rkkm2005", bounds is not None)
    return _tail_outer(A, G, r, rho, offset, eps, max_s, t0, compiled)


def _compiled(route: str) -> bool:
    """Whether :func:`mrpi_outer`'s ``route`` asks for the compiled search (``'auto'``: if a C
    compiler is found, else numpy after one warning)."""
    if route not in ("auto", "compiled", "numpy"):
        raise ValueError(f"route must be 'auto', 'compiled' or 'numpy'; got {route!r}")
    if route == "compiled" and compiled_search.kernel() is None:
        raise RuntimeError("route='compiled' needs a C compiler ($CC, gcc or cc); none is found")
    return route != "numpy"


def _tail_outer(A: NDArray, G: NDArray, r: float, rho: float, offset: NDArray, eps: float,
                max_s: int, t0: float, compiled: bool) -> MRPIOuter:
    """The method ``'rkkm2005+tail'`` of :func:`mrpi_outer`, for a ``W = G B_inf`` that is not
    full-dimensional: ``Omega = F_s (+) A^s X`` with ``X`` RPI for the enlarged ``W (+) r
    B_inf`` (module docstring), ``s`` the smallest with ``A^s X subset B_inf(eps)``."""
    n = A.shape[0]
    GW = np.hstack([G, r * np.eye(n)])
    sx, ax, _, _, FX = _rkkm(A, GW, Zonotope(np.zeros(n), GW).halfspaces(), AUX_ALPHA, True,
                             max_s, _first_batch(rho, AUX_ALPHA), compiled=compiled)
    GX = FX[:, :sx * GW.shape[1]] / (1 - ax)
    tails: dict[int, float] = {}

    def small_tail(new: NDArray, first: int) -> NDArray:  # max_j h_{A^s X}(+-e_j) <= eps
        tail = np.abs(new @ GX).sum(axis=2).max(axis=0)  # new[:, j] = A^{first + j}
        tails.update(enumerate(tail, start=first))
        return tail <= eps

    s, Pw = _search(A, np.eye(n), small_tail, max_s, "A^s X subset B_inf(eps)",
                    _first_batch(rho, eps / float(np.abs(GX).sum(axis=1).max())))
    Pw = Pw.reshape(n, s + 1, n)  # Pw[:, i] = A^i
    gens = [(Pw[:, :s] @ G).reshape(n, -1), Pw[:, s] @ GX]
    Omega = Zonotope(offset, np.hstack(gens)).reduce_parallel()
    return MRPIOuter(Omega, s, ax, tails[s], time.perf_counter() - t0, "rkkm2005+tail")


def verify_rpi(A: ArrayLike, W: Zonotope, Omega: Zonotope, B: ArrayLike | None = None,
               max_subsets: int = MAX_FACET_SUBSETS) -> float:
    """Invariance margin ``min_a h_Omega(a) - h_{A Omega}(a) - h_W(a)`` over ``Omega``'s facets.

    ``A Omega (+) B W subset Omega`` (Definition 1 of Stoican et al. 2018) iff the margin is
    ``>= 0``: the left side is a zonotope, so its support on each unit facet normal ``a`` of
    ``Omega`` is closed form and the test is exact; a negative value is (minus) the distance by
    which the worst facet is crossed. Independent of how ``Omega`` was computed.

    Parameters
    ----------
    A : array_like, shape (n, n)
    W : Zonotope
    Omega : Zonotope
        Full-dimensional candidate set in ``R^n``.
    B : array_like, shape (n, p), optional
        Disturbance matrix, as in :func:`mrpi_outer`.
    max_subsets : int
        Limit of the facet enumeration of ``Omega`` (after merging parallel generators), which
        visits ``C(m, n-1)`` subsets of its ``m`` generators in ``R^n``: with the default
        (2e6) any ``m`` in the plane, ``m <= 2000`` in ``R^3``, ``~230`` in ``R^4``, ``~85`` in
        ``R^5``, ``~49`` in ``R^6``. Beyond it, reduce the generators of a tighter candidate or
        verify the construction instead (``F_s (+) A^s X`` is RPI whenever ``X`` is). Cost:
        about 2 us per subset (e.g. 6 s for the 3.4e6 subsets of a 273-generator set in
        ``R^4``), memory bounded by streaming the subsets in chunks.

    Raises
    ------
    ValueError
        If ``Omega`` is not full-dimensional, the enumeration exceeds ``max_subsets``, or the
        shapes disagree. (Stability of ``A`` is not required to evaluate the margin.)
    """
    A = finite_array(A, "A")
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be a square matrix; got shape {A.shape}")
    if not isinstance(Omega, Zonotope) or Omega.dim != A.shape[0]:
        raise ValueError(f"Omega must be a Zonotope of dimension {A.shape[0]}")
    if not isinstance(W, Zonotope):
        raise ValueError(f"W must be a Zonotope; got {type(W).__name__}")
    Wx = W if B is None else W.linear_map(B)
    if Wx.dim != A.shape[0]:
        raise ValueError(f"B W has dimension {Wx.dim}; expected {A.shape[0]}")
    Z = Omega.reduce_parallel()
    G, AG, GW = Z.generators, A @ Z.generators, Wx.generators
    shift = Z.center - A @ Z.center - Wx.center
    margin = np.inf
    for N in Z.facet_normal_chunks(max_subsets):
        # Both normals +-a at once: the |.|-sums are even in a, the centre term is odd.
        even = (np.abs(N @ G).sum(axis=1) - np.abs(N @ AG).sum(axis=1)
                - np.abs(N @ GW).sum(axis=1))
        margin = min(margin, float(np.min(even - np.abs(N @ shift))))
    return margin


def homothetic_rpi(A: ArrayLike, W: Zonotope, P: Zonotope,
                   B: ArrayLike | None = None) -> tuple[float, Zonotope]:
    """Smallest ``gamma`` with ``c + gamma P0`` RPI, ``P0 = P - c_P`` (homothety, after Rakovic &
    Fiacchini 2008).

    The set is centred at the exact centre ``c = (I-A)^{-1} c_W`` of ``F_inf``. With ``a`` the
    facet normals of ``P0``, ``A (gamma P0) (+) W0 subset gamma P0`` iff
    ``gamma (h_P0(a) - h_{A P0}(a)) >= h_W0(a)`` for every ``a`` (exact), so
    ``gamma = max_a h_W0(a) / (h_P0(a) - h_{A P0}(a))``.

    Returns
    -------
    gamma : float
    Omega : Zonotope
        ``c + gamma P0``.

    Raises
    ------
    ValueError
        If ``P`` is not full-dimensional, or not contractive for ``A`` (some facet with
        ``h_{A P0}(a) >= h_P0(a)`` where ``h_W0(a) > 0``), or on ill-shaped inputs.
    """
    A, Wx, _ = _system(A, W, B)
    if not isinstance(P, Zonotope) or P.dim != A.shape[0]:
        raise ValueError(f"P must be a Zonotope of dimension {A.shape[0]}")
    n = A.shape[0]
    P0 = Zonotope(np.zeros(n), P.generators)
    W0 = Zonotope(np.zeros(n), Wx.generators)
    H, h = P0.halfspaces()
    slack = h - P0.linear_map(A).support(H)
    need = W0.support(H)
    bad = (slack <= 0) & (need > 0)
    if np.any(bad):
        raise ValueError(f"P is not contractive for A: {int(bad.sum())} facets have "
                         f"h_AP(a) >= h_P(a); no homothetic copy of P is RPI")
    gamma = float(np.max(np.where(need > 0, need / np.where(slack > 0, slack, 1.0), 0.0)))
    offset = np.linalg.solve(np.eye(n) - A, Wx.center) if Wx.center.any() else np.zeros(n)
    return gamma, Zonotope(offset, gamma * P.generators)


def facet_subsets(Omega: Zonotope) -> int:
    """Number of generator subsets that the facet enumeration of ``Omega`` would visit."""
    instance(Omega, Zonotope, "Omega")
    Z = Omega.reduce_parallel()
    return comb(Z.n_generators, Z.dim - 1)
