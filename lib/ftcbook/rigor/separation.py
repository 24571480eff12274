"""Two zonotopes proved disjoint by a separating hyperplane, exactly.

``Z1 cap Z2 = {}`` iff some ``a`` has ``max_{Z1} a.x < min_{Z2} a.x`` (separating hyperplane
theorem for compact convex sets); both sides are support functions, ``a.c +- sum_j |a.g_j|``,
exact in rationals, so the gap of a float normal ``a`` (supplied, or from one HiGHS LP) is decided
exactly (:func:`prove_disjoint`). The gap over ``||a||_2`` bounds the Euclidean distance between
the sets from below. When the LP finds no separating normal, an exact common point (a refutation)
is sought by re-solving the LP's coefficients on a basis in rationals.
"""

from __future__ import annotations

import numpy as np
from flint import fmpq, fmpq_mat
from numpy.typing import ArrayLike
from scipy import sparse
from scipy.optimize import linprog

from ftcbook.rigor.rationals import Dyadic, align, checked, dyadic, rationals
from ftcbook.rigor.verdict import Verdict, enclose, over_norm, timed
from ftcbook.rigor.zonotopes import ExactZonotope
from ftcbook.sets.zonotope import Zonotope


def separating_normal(Z1: Zonotope, Z2: Zonotope) -> np.ndarray:
    """A float normal ``a`` (``||a||_inf <= 1``) maximising ``min_{Z2} a.x - max_{Z1} a.x`` by
    one HiGHS LP (``a = 0`` is feasible, so the optimum is ``>= 0``, and ``0`` up to rounding
    when the sets meet). ``RuntimeError`` if HiGHS does not solve the LP."""
    G = np.hstack([Z1.generators, Z2.generators])
    d = Z2.center - Z1.center
    n, m = G.shape
    c = np.concatenate([-d, np.ones(m)])
    eye = sparse.identity(m, format="csr")
    A_ub = sparse.bmat([[sparse.csr_matrix(G.T), -eye], [sparse.csr_matrix(-G.T), -eye]])
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(2 * m), bounds=[(-1, 1)] * n + [(0, None)] * m,
                  method="highs")
    if res.status != 0:
        raise RuntimeError(f"HiGHS did not solve the separation LP: {res.message}")
    return res.x[:n]


def _lp_coefficients(Z1: Zonotope, Z2: Zonotope) -> np.ndarray | None:
    """Float ``xi = (xi1, xi2)`` of ``min r : G1 xi1 - G2 xi2 = c2 - c1, |xi| <= r`` (HiGHS),
    or ``None`` if the LP is not solved or ``r > 1`` (no common point in floating point; ``r``
    at 1 up to rounding is kept: touching sets are refuted when the exact re-solve succeeds)."""
    G = np.hstack([Z1.generators, -Z2.generators])
    n, m = G.shape
    eye, one = sparse.identity(m, format="csr"), sparse.csr_matrix(np.ones((m, 1)))
    res = linprog(np.r_[np.zeros(m), 1.0], A_eq=np.hstack([G, np.zeros((n, 1))]),
                  b_eq=Z2.center - Z1.center, A_ub=sparse.bmat([[eye, -one], [-eye, -one]]),
                  b_ub=np.zeros(2 * m), bounds=[(None, None)] * m + [(0, None)], method="highs")
    if res.status != 0 or res.x[-1] > 1 + 1e-9:
        return None
    return np.clip(res.x[:m], -1.0, 1.0)


def _basis(G: fmpq_mat, order: np.ndarray) -> list[int]:
    """Columns of ``G`` taken greedily in ``order`` while they stay linearly independent."""
    n = G.nrows()
    basis: list[int] = []
    for j in order.tolist():
        trial = basis + [j]
        if fmpq_mat(n, len(trial), [G[i, k] for i in range(n) for k in trial]).rank() == \
                len(trial):
            basis = trial
        if len(basis) == n:
            break
    return basis


def _common_point(E1: ExactZonotope, E2: ExactZonotope, Z1: Zonotope,
                  Z2: Zonotope) -> list[fmpq] | None:
    """An exact point of ``Z1 cap Z2``: the float coefficients of :func:`_lp_coefficients`
    kept off a basis of columns, the basis coefficients re-solved exactly, accepted if all lie in
    ``[-1, 1]``; ``None`` otherwise."""
    xi = _lp_coefficients(Z1, Z2)
    if xi is None:
        return None
    (g1, g2), e = align(E1.generators, E2.generators)
    G = Dyadic.make(np.hstack([g1, -g2]), e).to_fmpq()
    n, m = G.nrows(), G.ncols()
    basis = _basis(G, np.argsort(np.abs(xi), kind="stable"))
    if len(basis) < n:
        return None
    coef = [fmpq(*float(v).as_integer_ratio()) for v in xi]
    c1 = E1.center.to_fmpq()
    rhs = [b - a for a, b in zip(c1, E2.center.to_fmpq(), strict=True)]
    rest = [j for j in range(m) if j not in basis]
    rhs = [r - sum((G[i, j] * coef[j] for j in rest), fmpq(0)) for i, r in enumerate(rhs)]
    sol = fmpq_mat(n, n, [G[i, k] for i in range(n) for k in basis]).solve(fmpq_mat(n, 1, rhs))
    for k, j in enumerate(basis):
        coef[j] = sol[k, 0]
    if any(abs(v) > 1 for v in coef):
        return None
    m1 = E1.generators.shape[1]
    return [c1[i] + sum((G[i, j] * coef[j] for j in range(m1)), fmpq(0)) for i in range(n)]


@timed
def prove_disjoint(Z1: Zonotope, Z2: Zonotope, normal: ArrayLike | None = None) -> Verdict:
    """Prove ``Z1 cap Z2 = {}`` by the separating hyperplane ``{x : a.x = b}``, exactly.

    What is proved: ``max_{x in Z1} a.x < min_{x in Z2} a.x`` for the rational ``a`` the float
    ``normal`` holds (so ``a.x <= b`` on ``Z1`` and ``a.x > b`` on ``Z2`` for ``b = max_{Z1}
    a.x``). Without ``normal``, ``a`` comes from :func:`separating_normal` (HiGHS); if that LP
    finds none, an exact common point is sought (:func:`_common_point`) to refute.

    Returns
    -------
    Verdict
        ``margin`` is the exact gap ``min_{Z2} a.x - max_{Z1} a.x`` (for ``a`` as given, not
        normalised); ``witness``: ``normal`` (the float ``a``), ``distance`` (a float lower bound
        of the Euclidean distance between the sets, ``gap / ||a||_2``), or ``point`` (exact, in
        both sets) when refuted. ``undecided`` when the supplied normal does not separate, or
        the LP finds no normal and no exact common point is found.
    """
    E1, E2 = ExactZonotope.of(Z1, "Z1"), ExactZonotope.of(Z2, "Z2")
    if E1.dim != E2.dim:
        raise ValueError(f"Z1 and Z2 must have the same dimension; got {E1.dim} and {E2.dim}")
    given = normal is not None
    a = checked(normal, "normal", (E1.dim,)) if given else separating_normal(Z1, Z2)
    what = "Z1 cap Z2 = {} (separating hyperplane)"
    gap, wit = _gap(E1, E2, a)
    measure = "gap min_{Z2} a.x - max_{Z1} a.x"
    if gap > 0:
        return Verdict("proved", what, margin=gap, bounds=enclose(gap), measure=measure,
                       witness=wit, note="exact rationals" + ("" if given else
                                                              "; normal from HiGHS"))
    if given:
        return Verdict("undecided", what, margin=gap, bounds=enclose(gap), measure=measure,
                       witness=wit, note="this normal does not separate (gap <= 0); other "
                       "normals may")
    point = _common_point(E1, E2, Z1, Z2)
    if point is not None:
        return Verdict("refuted", what, witness={"point": point},
                       note="exact common point (LP basis re-solved in rationals)")
    return Verdict("undecided", what, margin=gap, bounds=enclose(gap), measure=measure,
                   witness=wit, note="the LP's normal does not separate and no exact common "
                   "point was found (the sets touch or nearly touch)")


def _gap(E1: ExactZonotope, E2: ExactZonotope, a: np.ndarray) -> tuple[fmpq, dict]:
    """Exact ``min_{Z2} a.x - max_{Z1} a.x`` and the witness (normal, distance bound)."""
    aq = dyadic(a, "normal")
    N = aq.ints.reshape(1, -1)
    (c1, s1, c2, s2), e = align(*E1.support_parts(N), *E2.support_parts(N))
    gap = rationals(c2 - s2 - c1 - s1, e + aq.exp)[0]
    norm2 = sum((x * x for x in aq.to_fmpq()), fmpq(0))
    return gap, {"normal": tuple(float(x) for x in a),
                 "distance": over_norm(gap, norm2)[0] if gap > 0 else None}
