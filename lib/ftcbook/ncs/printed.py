"""The example of Sec. 5 as the scan prints it, under both readings of the hold integral (3).

Legible in the scan: ``A = [[1, 1], [1, 1]]`` (behind the printed ``Phi``, see
:func:`ftcbook.ncs.example.continuous_matrix`), ``B_f = [[1, 0], [1, 0]]`` with its sampled
``Gamma_f = [[3.4366, 0], [3.4366, 0]]``, the entry ``1.7183`` of the sampled input matrices,
``Q = [1, -1]`` (Step 1), ``F`` and ``L`` (Step 2), ``G_rf = [-z^-2, z^-2]`` (Step 3),
``Lambda = I`` and ``P = [-z^2, z^2]^T`` (Step 4) and the first row ``[1, -1]`` of
``r(z) = P G_rf f``. Not legible: which unit vectors ``B`` and ``B_d`` are (the same glyph) and
``D``; ``C = I`` follows from the printed ``F`` and ``L``.

The two readings of (3) are ``"entry-wise"`` (the exponential taken entry by entry, which
reproduces ``1.7183 = e - 1`` and ``3.4366 = 2(e - 1)``) and ``"ZOH"`` (the matrix exponential,
a zero-order hold).
``Phi`` is the printed one, the true ``e^{AT}``, in both.

Because the printed ``P`` is not causal, the transfer functions of Steps 3–4 are handled here as
Laurent polynomials: a dict ``{power of z: coefficient matrix}``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from ftcbook.book.checks import choice, finite_array, finite_matrix, instance, integer, positive
from ftcbook.ncs import example as ex
from ftcbook.ncs import observer as no
from ftcbook.ncs.eigenstructure import check_system
from ftcbook.ncs.model_matching import minimal

Laurent = dict[int, NDArray[np.float64]]

READINGS = ("entry-wise", "ZOH")
B_F_PRINTED = np.array([[1.0, 0.0], [1.0, 0.0]])
"""``B_f`` of the continuous plant (1) as printed: fault 1 enters both states, fault 2 neither."""
GAMMA_F_PRINTED = np.array([[3.4366, 0.0], [3.4366, 0.0]])
"""The sampled fault matrix of Sec. 5 as printed."""
ENTRY_PRINTED = 1.7183
"""The entry of the sampled input and disturbance matrices as printed."""
G_RF_PRINTED: Laurent = {-2: np.array([[-1.0, 1.0]])}
"""Step 3 as printed: ``G_rf(z) = [-z^-2, z^-2]``."""
P_PRINTED: Laurent = {2: np.array([[-1.0], [1.0]])}
"""Step 4 as printed: ``P(z) = [-z^2, z^2]^T`` (with ``Lambda = I``)."""
R_ROW_PRINTED = np.array([1.0, -1.0])
"""The legible first row of ``r(z) = [...] f(z)``."""
D_SENSOR = np.array([[0.0, 0.0], [0.0, 1.0]])
"""A ``D`` for "fault 1 actuator, fault 2 sensor on output 2" (``D`` is not legible)."""


def printed_plant(reading: str, B_d: ArrayLike = (1.0, 0.0), D: ArrayLike = D_SENSOR,
                  B: ArrayLike = (1.0, 0.0), T: float = 1.0) -> no.SampledPlant:
    """The printed plant of Sec. 5 sampled by one reading of (3): ``Phi = e^{AT}``,
    ``Gamma_* = M B_*`` with ``M`` the hold integral of ``reading``
    (:func:`ftcbook.ncs.example.hold_integrals`), ``B_f`` as printed and ``C = I``."""
    choice(reading, READINGS, "reading")
    positive(T, "T")
    B_d = finite_array(B_d, "B_d", (2,))[:, None]
    B = finite_array(B, "B", (2,))[:, None]
    D = finite_matrix(D, (2, 2), "D")
    A = np.ones((2, 2))
    M = ex.hold_integrals(A, T)["entrywise" if reading == "entry-wise" else "zoh"]
    return no.make_plant(expm(A * T), M @ B, M @ B_d, M @ B_F_PRINTED, np.eye(2), D, T)


def fixed_markov(plant: no.SampledPlant, Q: ArrayLike) -> NDArray[np.float64]:
    """``[Q C Gamma_d, Q C Phi Gamma_d]``: the first two Markov parameters of ``G_rd`` (11),
    the same for every gain ``F`` when ``tau >= 1`` (the impulse gives ``e(1) = Gamma_d`` and
    ``e(2) = L Gamma_d + F C Phi^-tau Gamma_d = Phi Gamma_d``). Both must vanish for ``G_rd = 0``,
    whatever Step 2 does."""
    instance(plant, no.SampledPlant, "plant")
    Q = np.atleast_2d(finite_array(Q, "Q"))
    if Q.ndim != 2 or Q.shape[1] != plant.C.shape[0]:
        raise ValueError(f"Q must have {plant.C.shape[0]} columns; got shape {Q.shape}")
    H = Q @ plant.C
    return np.array([H @ plant.Gamma_d, H @ plant.Phi @ plant.Gamma_d])


def markov_laurent(sys: ct.StateSpace, count: int = 6, tol: float = 1e-12) -> Laurent:
    """The impulse response of a causal system as a Laurent polynomial ``{-k: M_k}`` (its first
    ``count`` Markov parameters of a minimal realisation; terms below ``tol`` dropped)."""
    mk = no.markov_parameters(minimal(sys), integer(count, "count", 1))
    return {-k: m for k, m in enumerate(mk) if np.abs(m).max() > tol}


def remark_grf(plant: no.SampledPlant, F: ArrayLike, Q: ArrayLike, tau: int,
               tol: float = 1e-8) -> tuple[Laurent, Laurent]:
    """``G_rf`` of the Remark to Lemma 2 (``H L = 0``), split into its state path and D path.

    With ``H (zI - L)^{-1} = z^{-1} H``, eq. (12) reads ``G_rf = Q D + z^-1 H Gamma_f
    + sum_i z^{-1-i} H F C Phi^{i-tau-1} Gamma_f - z^{-1-tau} H F D``. Returns
    ``(state, dpath)``: the terms in ``Gamma_f`` and the terms in ``D``.

    Raises
    ------
    ValueError
        If ``H L`` is not zero (to ``tol`` relative to ``|H| |L|``), or on bad shapes.
    """
    instance(plant, no.SampledPlant, "plant")
    tau = integer(tau, "tau", 0)
    L = no.observer_matrix(plant.Phi, plant.C, F, tau)
    F = np.asarray(F, dtype=float)
    Q = np.atleast_2d(finite_array(Q, "Q"))
    if Q.shape[1] != plant.C.shape[0]:
        raise ValueError(f"Q must have {plant.C.shape[0]} columns; got shape {Q.shape}")
    H = Q @ plant.C
    if np.linalg.norm(H @ L) > tol * max(1.0, np.linalg.norm(H) * np.linalg.norm(L)):
        raise ValueError(f"H L = {np.round(H @ L, 6).tolist()} is not zero: the Remark to "
                         "Lemma 2 (an FIR G_rf) does not apply to this gain")
    Pinv = np.linalg.inv(plant.Phi)
    state: Laurent = {-1: H @ plant.Gamma_f}
    for i in range(1, tau + 1):
        state[-1 - i] = H @ F @ plant.C @ np.linalg.matrix_power(Pinv, tau + 1 - i) @ plant.Gamma_f
    dpath: Laurent = {0: Q @ plant.D, -1 - tau: -H @ F @ plant.D}
    return state, dpath


def _laurent(P: Mapping[int, ArrayLike], name: str) -> Laurent:
    if not isinstance(P, Mapping) or not P:
        raise ValueError(f"{name} must be a non-empty dict {{power of z: matrix}}; got {P!r:.80}")
    out = {integer(k, f"{name} power"): np.atleast_2d(finite_array(v, f"{name}[{k}]"))
           for k, v in P.items()}
    if len({m.shape for m in out.values()}) != 1:
        raise ValueError(f"{name}: every coefficient must have the same shape")
    return out


def laurent_sum(*terms: Mapping[int, ArrayLike]) -> Laurent:
    """The sum of Laurent polynomials (coefficients of equal powers added)."""
    out: Laurent = {}
    for j, t in enumerate(terms):
        for k, m in _laurent(t, f"terms[{j}]").items():
            out[k] = out.get(k, 0.0) + m
    return out


def laurent_product(P: Mapping[int, ArrayLike], G: Mapping[int, ArrayLike]) -> Laurent:
    """``P(z) G(z)`` for Laurent polynomials ``P`` (``a x b``) and ``G`` (``b x c``)."""
    P, G = _laurent(P, "P"), _laurent(G, "G")
    out: Laurent = {}
    for i, a in P.items():
        for j, b in G.items():
            if a.shape[1] != b.shape[0]:
                raise ValueError(f"P is {a.shape} and G is {b.shape}: they cannot be multiplied")
            out[i + j] = out.get(i + j, 0.0) + a @ b
    return out


def laurent_eval(P: Mapping[int, ArrayLike], z: ArrayLike) -> NDArray[np.complex128]:
    """``P(z) = sum_k P_k z^k`` at the points ``z``: shape ``(len(z), rows, cols)``."""
    P = _laurent(P, "P")
    zs = np.atleast_1d(np.asarray(z, dtype=complex))
    if zs.ndim != 1 or zs.size == 0 or not np.all(np.isfinite(zs)) or np.any(zs == 0):
        raise ValueError("z must be a non-empty vector of finite non-zero points")
    return sum(np.multiply.outer(zs ** k, m) for k, m in P.items())


def matching_error(P: Mapping[int, ArrayLike], G: Mapping[int, ArrayLike],
                   Lambda: ArrayLike | None = None, n_freq: int = 4001) -> float:
    """``J = max_w sigma_max(Lambda - P G)(e^{jw})`` of (14) on ``n_freq`` points of
    ``[0, pi]``, for Laurent ``P`` and ``G`` (a non-causal ``P`` allowed); ``Lambda = I`` by
    default."""
    w = np.linspace(0.0, np.pi, integer(n_freq, "n_freq", 2))
    PG = laurent_eval(laurent_product(P, G), np.exp(1j * w))
    m = PG.shape[1]
    Lam = np.eye(m) if Lambda is None else finite_matrix(Lambda, (m, m), "Lambda")
    return float(max(np.linalg.norm(Lam - X, 2) for X in PG))


def max_advance(P: Mapping[int, ArrayLike]) -> int:
    """The largest power of ``z`` with a non-zero coefficient: how many steps ahead ``P`` looks
    (``> 0`` means not causal)."""
    P = _laurent(P, "P")
    return max(k for k, m in P.items() if np.abs(m).max() > 0)


def step1_rows(Q: ArrayLike, gains: Mapping[str, ArrayLike], tau: int = 1
               ) -> list[dict[str, object]]:
    """Step 1 on the printed plant for each reading and each unit ``B_d`` (``e1``, ``e2``).

    Per case: ``Q C Gamma_d`` for the given ``Q``; the ``Q`` of Step 1 (the row with ``Q C Gamma_d =
    0``, first entry 1) and its :func:`fixed_markov` second term ``Q C Phi Gamma_d``; the second
    Markov parameter of ``G_rd`` realised for each gain of ``gains`` with that ``Q`` (equal to the
    fixed term whatever the gain); and whether case 1 of Lemma 2 admits any ``Q``
    (:func:`ftcbook.ncs.eigenstructure.admissible_q`).
    """
    from ftcbook.ncs.eigenstructure import DecouplingInfeasible, admissible_q

    Q = np.atleast_2d(finite_array(Q, "Q", (None, 2)))
    if not gains:
        raise ValueError("gains must name at least one gain F")
    tau = integer(tau, "tau", 1)
    rows = []
    for reading in READINGS:
        for j, B_d in enumerate(np.eye(2)):
            plant = printed_plant(reading, B_d=B_d)
            check_system(plant.Phi, plant.C, plant.Gamma_d, tau)
            q1 = np.linalg.svd((plant.C @ plant.Gamma_d).T)[2][-1:]
            q1 = q1 / (q1[0, 0] if abs(q1[0, 0]) > 1e-9 else q1[0, np.argmax(np.abs(q1[0]))])
            row = {"reading": reading, "B_d": f"e{j + 1}",
                   "Q C Γ_d, Q = [1, −1]": _clean(fixed_markov(plant, Q)[0, 0, 0]),
                   "Q of Step 1": as_text(q1),
                   "Q C Φ Γ_d (fixed)": _clean(fixed_markov(plant, q1)[1, 0, 0])}
            for name, F in gains.items():
                mk = no.markov_parameters(minimal(no.g_rd(plant, F, q1, tau)), 3)
                row[f"2nd Markov of G_rd, {name}"] = _clean(mk[2, 0, 0])
            try:
                row["case 1 admits"] = as_text(admissible_q(plant.Phi, plant.C, plant.Gamma_d,
                                                            tau))
            except DecouplingInfeasible:
                row["case 1 admits"] = "no Q"
            rows.append(row)
    return rows


def _clean(x: float, tol: float = 1e-12) -> float:
    """``x`` as a float, with round-off below ``tol`` (and ``-0.0``) shown as 0."""
    return float(x) if abs(x) > tol else 0.0


def as_text(m: ArrayLike | None, digits: int = 5) -> str:
    """A coefficient as compact text: ``[1, −1]`` for a vector (row or column), nested brackets
    for a matrix, ``"0"`` for ``None``; ``digits`` significant digits, round-off (below
    ``1e-12`` of the largest entry) shown as 0."""
    if m is None:
        return "0"
    a = np.atleast_2d(finite_array(m, "m"))
    a = np.where(np.abs(a) > 1e-12 * max(1.0, float(np.abs(a).max())), a, 0.0)  # no -0, no 1e-16

    def row(v: NDArray[np.float64]) -> str:
        return "[" + ", ".join(f"{x:.{digits}g}".replace("-", "−") for x in v) + "]"

    if 1 in a.shape:
        return row(a.ravel())
    return "[" + ", ".join(row(r) for r in a) + "]"


def grf_rows(plants: Mapping[str, no.SampledPlant], F: ArrayLike, Q: ArrayLike, tau: int = 1,
             powers: tuple[int, ...] = (0, -1, -2, -3)) -> tuple[list[dict[str, str]],
                                                                  dict[str, Laurent]]:
    """Step 3 term by term: per power of ``z``, the printed coefficient of ``G_rf`` beside, for
    each named plant, the state path of :func:`remark_grf` (the terms in ``Gamma_f``) and ``G_rf``
    realised in state space (eq. (12), :func:`ftcbook.ncs.observer.g_rf`).

    Returns the rows (cells as text, ``"0"`` for a vanishing term) and, per plant, the realised
    ``G_rf`` as a Laurent polynomial; ``ValueError`` if the Remark's sum and the realisation
    disagree (they are independent routes to (12)).
    """
    if not plants:
        raise ValueError("plants must name at least one plant")
    parts, realised = {}, {}
    for name, plant in plants.items():
        state, dpath = remark_grf(plant, F, Q, tau)
        total = markov_laurent(no.g_rf(plant, F, Q, tau), 2 + tau + 2)
        remark = laurent_sum(state, dpath)
        for k in set(remark) | set(total):
            gap = np.abs(remark.get(k, 0.0) - total.get(k, 0.0)).max()
            if gap > 1e-8:
                raise ValueError(f"{name}: the Remark's G_rf and eq. (12) differ at z^{k} by "
                                 f"{gap:.2e}")
        parts[name], realised[name] = (state, total), total
    rows = []
    for k in powers:
        row = {"term": f"z^{k}", "printed": as_text(G_RF_PRINTED.get(k))}
        for name, (state, total) in parts.items():
            row[f"state path, {name}"] = as_text(_nonzero(state.get(k)))
            row[f"G_rf (12), {name}"] = as_text(_nonzero(total.get(k)))
        rows.append(row)
    return rows, realised


def _nonzero(m: NDArray[np.float64] | None, tol: float = 1e-12) -> NDArray[np.float64] | None:
    return None if m is None or np.abs(m).max() <= tol else m


def sampling_table() -> tuple[dict[str, dict[str, str]], dict[str, dict[int, no.SampledPlant]]]:
    """The sampled matrices of (3) for both readings beside the printed ones.

    Returns the table rows (``"printed"`` and one per reading: ``Gamma``/``Gamma_d`` for
    ``B = B_d = e_j`` and ``Gamma_f``, as text) and the plants ``{reading: {j: plant}}``.
    """
    plants = {rd: {j: printed_plant(rd, B_d=e, B=e) for j, e in ((1, (1, 0)), (2, (0, 1)))}
              for rd in READINGS}
    cols = ("Γ, Γ_d (B, B_d = e1)", "Γ, Γ_d (B, B_d = e2)")
    rows = {"printed": {cols[0]: f"[{ENTRY_PRINTED}, …]", cols[1]: f"[{ENTRY_PRINTED}, …]",
                        "Γ_f": as_text(GAMMA_F_PRINTED)}}
    for rd, p in plants.items():
        rows[rd] = {cols[0]: as_text(p[1].Gamma_d), cols[1]: as_text(p[2].Gamma_d),
                    "Γ_f": as_text(p[1].Gamma_f)}
    return rows, plants


@dataclass(frozen=True)
class Step3:
    """Step 3 on the printed plant (:func:`step3`)."""

    rows: list[dict[str, str]]
    G: Laurent
    """``G_rf`` of (12), entry-wise plant, ``D = I``."""
    G_actuator: Laurent
    """``G_rf`` of (12), entry-wise plant, ``D = D_SENSOR`` (fault 1 an actuator fault only)."""
    state_max: float
    """Largest state-path coefficient of :func:`remark_grf`, over both readings."""
    opposite: float
    """Largest ``|z^0 + z^{-1-tau}|`` coefficient of the D path over a basis of ``D``."""


def step3(F: ArrayLike, Q: ArrayLike, tau: int = 1) -> Step3:
    """Step 3 (eq. (12)) on the printed plant: :func:`grf_rows` for both readings with
    ``D = I``, the size of the state path, and the D path's ``z^0`` and ``z^{-1-tau}`` terms
    checked opposite on a basis of ``D`` (``G_rf`` is linear in ``D``; the terms are opposite
    when ``H F = Q``, as for the published gain)."""
    plants = {rd: printed_plant(rd, D=np.eye(2)) for rd in READINGS}
    rows, realised = grf_rows(plants, F, Q, tau)
    state_max = max(float(np.abs(m).max()) for p in plants.values()
                    for m in remark_grf(p, F, Q, tau)[0].values())
    opposite = max(float(np.abs(sum(remark_grf(printed_plant("ZOH", D=E), F, Q,
                                               tau)[1].values())).max())
                   for E in np.eye(4).reshape(4, 2, 2))
    G_act = markov_laurent(no.g_rf(printed_plant("entry-wise"), F, Q, tau), 2 + tau + 2)
    return Step3(rows, realised["entry-wise"], G_act, state_max, opposite)


@dataclass(frozen=True)
class Step4:
    """Step 4 on the printed plant (:func:`step4`)."""

    refusal: str | None
    """The message with which (13) refused ``G_rf`` (``None`` if it was accepted)."""
    PG: Laurent
    """``P G_rf`` for the printed ``P`` and ``G_rf``."""
    J_printed: float
    J_ours: float
    J_zero: float
    fir: dict[str, float]
    """:func:`ftcbook.ncs.isolation.fir_matching_rows` for the causal FIR of ``order``."""


def step4(F: ArrayLike, Q: ArrayLike, tau: int = 1, order: int = 2) -> Step4:
    """Step 4 on the printed plant (entry-wise, ``D = I``): the exact inverse (13) tried,
    ``P G_rf`` and ``J`` of (14) for the printed ``P`` with the printed ``G_rf`` and with ours,
    ``J`` for ``P = 0``, and the optimum of (14) over causal FIR filters of ``order``."""
    from ftcbook.ncs.isolation import fir_matching_rows
    from ftcbook.ncs.model_matching import exact_inverse

    G_ss = no.g_rf(printed_plant("entry-wise", D=np.eye(2)), F, Q, tau)
    try:
        exact_inverse(G_ss)
        refusal = None
    except ValueError as err:
        refusal = str(err)
    G = markov_laurent(G_ss, 2 + tau + 2)
    return Step4(refusal, laurent_product(P_PRINTED, G_RF_PRINTED),
                 matching_error(P_PRINTED, G_RF_PRINTED), matching_error(P_PRINTED, G),
                 matching_error({0: np.zeros((2, 1))}, G),
                 fir_matching_rows(G_ss, orders=(integer(order, "order", 0),))[0])
