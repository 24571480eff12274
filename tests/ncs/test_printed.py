"""Tests of the example as printed (``ftcbook.ncs.printed``): values against closed forms and
against the independent state-space route of :mod:`ftcbook.ncs.observer`."""

import numpy as np
import pytest
from scipy.linalg import expm

from ftcbook.ncs import eigenstructure as es
from ftcbook.ncs import example as ex
from ftcbook.ncs import isolation
from ftcbook.ncs import model_matching as mm
from ftcbook.ncs import observer as no
from ftcbook.ncs import printed as pr

E = np.e
C_HOLD = (E ** 2 - 3) / 4          # int_0^1 e^{As} ds = I + C_HOLD A for A = ones


def test_printed_plant_both_readings_closed_form():
    ew, zoh = (pr.printed_plant(r) for r in pr.READINGS)
    for plant in (ew, zoh):
        assert np.allclose(plant.Phi, expm(np.ones((2, 2))))
        assert np.allclose(plant.Phi, ex.PHI_PRINTED, atol=5e-5)
    assert np.allclose(ew.Gamma_f, [[2 * (E - 1), 0], [2 * (E - 1), 0]], atol=1e-8)
    assert np.allclose(ew.Gamma_f, pr.GAMMA_F_PRINTED, atol=5e-5)
    assert np.allclose(ew.Gamma_d.ravel(), [E - 1, E - 1], atol=1e-8)
    assert np.allclose(zoh.Gamma_f, [[(E ** 2 - 1) / 2, 0], [(E ** 2 - 1) / 2, 0]], atol=1e-10)
    assert np.allclose(zoh.Gamma_d.ravel(), [1 + C_HOLD, C_HOLD], atol=1e-10)
    e2 = pr.printed_plant("ZOH", B_d=(0, 1), B=(0, 1))
    assert np.allclose(e2.Gamma.ravel(), [C_HOLD, 1 + C_HOLD], atol=1e-10)


def test_fixed_markov_does_not_depend_on_the_gain():
    rs = np.random.default_rng(3)
    Phi = expm(0.4 * rs.normal(size=(3, 3)))
    plant = no.make_plant(Phi, np.zeros((3, 1)), rs.normal(size=(3, 1)), rs.normal(size=(3, 2)),
                          np.eye(3), np.zeros((3, 2)), 0.5)
    Q = rs.normal(size=(1, 3))
    fixed = pr.fixed_markov(plant, Q)
    assert np.allclose(fixed[0], Q @ plant.Gamma_d)
    assert np.allclose(fixed[1], Q @ Phi @ plant.Gamma_d)
    for tau in (1, 2, 3):
        for _ in range(3):
            F = 3 * rs.normal(size=(3, 3))
            mk = no.markov_parameters(no.g_rd(plant, F, Q, tau), 3)
            assert abs(mk[0, 0, 0]) < 1e-12          # no direct term from d
            assert np.allclose(mk[1:3, 0, 0], fixed.ravel(), atol=1e-9)


def test_remark_grf_matches_the_state_space_route():
    rs = np.random.default_rng(11)
    Phi = expm(0.5 * rs.normal(size=(4, 4)))
    Gd = rs.normal(size=(4, 1))
    plant = no.make_plant(Phi, np.zeros((4, 1)), Gd, rs.normal(size=(4, 2)), np.eye(4),
                          rs.normal(size=(4, 2)), 1.0)
    for tau in (1, 2):
        Q = es.admissible_q(Phi, np.eye(4), Gd, tau)[:1]
        design = es.decoupled_observer(Phi, np.eye(4), Gd, tau, [0.2, -0.1, 0.4], Q=Q)
        remark = pr.laurent_sum(*pr.remark_grf(plant, design.F, Q, tau))
        state_space = pr.markov_laurent(no.g_rf(plant, design.F, Q, tau), 8)
        for k in set(remark) | set(state_space):
            assert np.allclose(remark.get(k, 0.0), state_space.get(k, 0.0), atol=1e-8)
    with pytest.raises(ValueError, match="H L"):
        pr.remark_grf(plant, np.zeros((4, 4)), Q, 1)


def test_printed_grf_and_isolation_values():
    plant = pr.printed_plant("entry-wise", D=np.eye(2))
    state, dpath = pr.remark_grf(plant, ex.F_PAPER, ex.Q_PAPER, 1)
    assert all(np.abs(v).max() < 1e-12 for v in state.values())   # Gamma_f along [1, 1]
    assert np.allclose(dpath[0], [[1, -1]]) and np.allclose(dpath[-2], [[-1, 1]], atol=1e-4)
    rows, real = pr.grf_rows({"ew": plant}, ex.F_PAPER, ex.Q_PAPER)
    assert [r["G_rf (12), ew"] for r in rows] == ["[1, −1]", "0", "[−1, 1]", "0"]
    assert [r["printed"] for r in rows] == ["0", "0", "[−1, 1]", "0"]
    G = real["ew"]
    # (1 - z^-2)[1, -1] with P = [-z^2, z^2]^T: I - P G has eigenvalues 1 and 2 z^2 - 1
    assert np.isclose(pr.matching_error(pr.P_PRINTED, G), 3.0, atol=1e-6)
    assert np.isclose(pr.matching_error(pr.P_PRINTED, pr.G_RF_PRINTED), 1.0, atol=1e-12)
    assert pr.max_advance(pr.P_PRINTED) == 2
    # a causal FIR P: the Laurent route agrees with the state-space sweep of isolation
    taps = np.random.default_rng(2).normal(size=(3, 2, 1))
    P = {-j: taps[j] for j in range(3)}
    G_ss = no.g_rf(plant, ex.F_PAPER, ex.Q_PAPER, 1)
    assert np.isclose(pr.matching_error(P, G, n_freq=4000),
                      isolation.matching_error_gain(G_ss, mm.fir_filter(taps, 1.0)), rtol=1e-9)


def test_laurent_product_is_pointwise():
    rs = np.random.default_rng(4)
    P = {2: rs.normal(size=(2, 1)), -1: rs.normal(size=(2, 1))}
    G = {0: rs.normal(size=(1, 3)), -3: rs.normal(size=(1, 3))}
    z = np.exp(1j * rs.uniform(0, np.pi, 5)) * rs.uniform(0.5, 2, 5)
    lhs = pr.laurent_eval(pr.laurent_product(P, G), z)
    rhs = np.einsum("kij,kjl->kil", pr.laurent_eval(P, z), pr.laurent_eval(G, z))
    assert np.allclose(lhs, rhs)
    assert np.allclose(pr.laurent_sum(P, P)[2], 2 * P[2])


def test_step1_rows_values():
    rows = pr.step1_rows(ex.Q_PAPER, {"paper F": ex.F_PAPER})
    ew = [r for r in rows if r["reading"] == "entry-wise"]
    zoh = {r["B_d"]: r for r in rows if r["reading"] == "ZOH"}
    assert all(r["Q C Γ_d, Q = [1, −1]"] == 0.0 and r["Q C Φ Γ_d (fixed)"] == 0.0 for r in ew)
    assert all(r["case 1 admits"] != "no Q" for r in ew)
    Gd = np.array([1 + C_HOLD, C_HOLD])                # ZOH, B_d = e1
    q = np.array([1.0, -Gd[0] / Gd[1]])                # Step 1's Q, first entry 1
    Phi = expm(np.ones((2, 2)))
    assert np.isclose(zoh["e1"]["Q C Γ_d, Q = [1, −1]"], Gd[0] - Gd[1])
    assert np.isclose(zoh["e1"]["Q C Φ Γ_d (fixed)"], q @ Phi @ Gd)
    assert np.isclose(zoh["e1"]["2nd Markov of G_rd, paper F"], q @ Phi @ Gd)
    assert zoh["e1"]["case 1 admits"] == zoh["e2"]["case 1 admits"] == "no Q"


def test_as_text():
    assert pr.as_text(pr.GAMMA_F_PRINTED) == "[[3.4366, 0], [3.4366, 0]]"
    assert pr.as_text([[2.0973], [1e-17]]) == "[2.0973, 0]"
    assert pr.as_text([[-1.0, 1.0]]) == "[−1, 1]" and pr.as_text(None) == "0"


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="reading"):
        pr.printed_plant("exact")
    with pytest.raises(ValueError, match="D"):
        pr.printed_plant("ZOH", D=np.eye(3))
    with pytest.raises(ValueError, match="B_d"):
        pr.printed_plant("ZOH", B_d=(np.nan, 1.0))
    with pytest.raises(ValueError, match="Q"):
        pr.fixed_markov(pr.printed_plant("ZOH"), [[1.0, 2.0, 3.0]])
    with pytest.raises(ValueError, match="P"):
        pr.laurent_eval({}, [1.0])
    with pytest.raises(ValueError, match=r"P\[0\]"):
        pr.laurent_eval({0: [[np.inf]]}, [1.0])
    with pytest.raises(ValueError, match="cannot be multiplied"):
        pr.laurent_product({0: np.ones((2, 2))}, {0: np.ones((3, 1))})
    with pytest.raises(ValueError, match="z must"):
        pr.laurent_eval({0: [[1.0]]}, [0.0])
    with pytest.raises(ValueError, match="gains"):
        pr.step1_rows(ex.Q_PAPER, {})
    with pytest.raises(ValueError, match="Lambda"):
        pr.matching_error(pr.P_PRINTED, pr.G_RF_PRINTED, Lambda=np.eye(3))
