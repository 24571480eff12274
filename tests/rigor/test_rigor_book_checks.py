"""Tests of ftcbook.rigor.book_checks: the chapters' rigorous re-checks against independent
floating-point computations, and cases built to fail by less than 1e-12."""

import numpy as np
import pytest
from flint import fmpq

from ftcbook.fdi.design import paper_design
from ftcbook.rigor import book_checks as bc
from ftcbook.rigor.invariance import prove_rpi
from ftcbook.rigor.polytope import ExactPolytope
from ftcbook.sets.invariance import verify_rpi


@pytest.fixture(scope="module")
def design():
    return paper_design(eps=1e-3)


@pytest.fixture(scope="module")
def proofs(design):
    return [bc.prove_estimation_set(design, i) for i in range(design.n_sensors)]


def test_inflation_factor_rounds_up_to_the_first_step():
    assert bc.inflation_factor(fmpq(1) + fmpq(145, 10**17)) == 1 + 1e-12
    assert bc.inflation_factor(fmpq(1) + fmpq(1, 10**10)) == 1 + 1e-9
    assert bc.inflation_factor(fmpq(1, 2)) == 1 + 1e-12
    with pytest.raises(ValueError, match="witness"):
        bc.inflation_factor(fmpq(101, 100))


def test_bad_input_raises(design):
    with pytest.raises(ValueError, match="i must be"):
        bc.error_system(design, 3)
    with pytest.raises(ValueError, match="gamma"):
        bc.scaled(design.estimation[0].Omega, float("nan"))
    with pytest.raises(ValueError, match="points"):
        bc.prove_points_outside_scaled(design.obstacles[0], 1.0, [[np.inf, 0.0]],
                                       design.obstacle_test[0].H, design.obstacle_test[0].h)
    with pytest.raises(ValueError, match="n must be"):
        bc.closest_steps([{"fast_margin": [1.0], "dense_margin": [1.0]}], 0)


def test_estimation_verdicts_agree_with_floats(design, proofs):
    for i, pr in enumerate(proofs):
        F, Bd, D = bc.error_system(design, i)
        float_margin = verify_rpi(F, D, design.estimation[i].Omega, B=Bd)
        # the exact margin and the float one agree to rounding (both ~1e-17 here)
        assert abs(pr.rpi.bounds[0] - float_margin) < 1e-15
        # a refuted set is refuted by less than its inflation, and the inflated one is proved
        assert pr.rpi.proved == (pr.inflated is None)
        if pr.rpi.refuted:
            assert 1 < float(pr.rpi.witness["inflation"]) <= pr.gamma
            assert pr.inflated.proved and pr.inflated.bounds[0] > 0
        # the proved eps: the printed one if it holds, else the exact best one rounded up
        best, printed = float(pr.eps.witness["eps_exact"]), design.estimation[i].eps
        assert pr.eps_verdict.proved and best <= pr.eps_proved
        exact = pr.eps.witness["eps_exact"]
        assert pr.eps.proved == (fmpq(*printed.as_integer_ratio()) >= exact)
        if pr.eps.proved:
            assert pr.eps_proved == printed
        else:
            assert printed < pr.eps_proved <= np.nextafter(best, 1)
        # observer stability: the proved 1 - rho against numpy's eigenvalues
        rho = np.max(np.abs(np.linalg.eigvals(F)))
        assert pr.schur.proved and abs(pr.schur.bounds[0] - (1 - rho)) < 1e-9


def test_set_shrunk_by_1e13_is_refuted(design, proofs):
    # The plain float set of Algorithm 1 is invariant with no margin: shrunk by 1e-13 it fails.
    # The book's outward set keeps an exact margin of about 1e-14: shrunk by 1e-14 it still
    # holds, by 1e-10 (which moves its facets by ~1e-12) it fails.
    from ftcbook.sets.invariance import mrpi_outer

    i = next(k for k, pr in enumerate(proofs) if pr.rpi.proved)
    F, Bd, D = bc.error_system(design, i)
    plain = mrpi_outer(F, D, 1e-3, B=Bd, outward=False).Omega
    assert prove_rpi(F, D, bc.scaled(plain, 1 - 1e-13), B=Bd).refuted
    Omega = design.estimation[i].Omega
    assert prove_rpi(F, D, bc.scaled(Omega, 1 - 1e-14), B=Bd).proved
    assert prove_rpi(F, D, bc.scaled(Omega, 1 - 1e-10), B=Bd).refuted


def test_points_outside_scaled_obstacle(design):
    Z, T = design.obstacles[0], design.obstacle_test[0]
    gamma = 1 + 1e-12
    far = Z.center + 2 * np.abs(Z.generators).sum(axis=1)
    inside = Z.center
    v_far, v_in = bc.prove_points_outside_scaled(Z, gamma, [far, inside], T.H, T.h)
    a = T.H[int(np.argmax(T.H @ far - T.h))]
    gap = a @ far - gamma * (a @ Z.center + np.abs(a @ Z.generators).sum())
    assert v_far.proved and v_far.bounds[0] == pytest.approx(gap, rel=1e-9)
    assert not v_in.proved  # the centre is inside: no normal separates it


def _square_run():
    """A unit square obstacle, N = tau = 2, one sensor: XI (3, 1, 2), Y (7, 1, 2)."""
    H = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]])
    h = np.ones(4)
    XI = np.array([[[3.0, 0.0]], [[3.0, 2.0]], [[-3.0, 0.5]]])
    Y = np.full((7, 1, 2), 5.0)
    return ExactPolytope(H, h), XI, Y


def test_governed_steps_proved_and_refuted():
    P, XI, Y = _square_run()
    v = bc.prove_governed_steps([P], XI, Y, N=2, tau=2)
    assert [x.status for x in v] == ["proved", "proved", "refuted"]
    # step 1: segment x = 3 from y = 0 to 2: inf-norm distance 2 to the square; points at 4
    assert v[1].bounds[0] == pytest.approx(2.0)
    # the supplied multipliers are used when they certify
    y = np.array([1.0, 0, 0, 0])
    duals = [[None], [y], [None]]
    w = bc.prove_governed_steps([P], XI, Y, N=2, tau=2, duals=duals, steps=[1])
    seg = w[0].witness["parts"][0]
    assert "supplied_failed" not in seg.witness and seg.witness["f0"] == 2
    with pytest.raises(ValueError, match="XI and Y"):
        bc.prove_governed_steps([P], XI[:, 0], Y, N=2, tau=2)


def test_closest_steps_and_rows():
    recs = [{"fast_margin": [m, 9.0], "dense_margin": ["NaN" if k == 0 else m + 1, 9.0]}
            for k, m in enumerate([0.5, 0.1, 3.0, 0.2])]
    assert bc.closest_steps(recs, 2) == [1, 3]
    P, XI, Y = _square_run()
    v = bc.prove_governed_steps([P], XI, Y, N=2, tau=2, steps=[1])[0]
    row = bc.verdict_row("step 1", v, 1.5)
    assert row == {"claim": "step 1", "float margin": 1.5, "rigorous verdict": "proved",
                   "proved margin": v.bounds[0], "seconds": v.seconds}


def test_closest_separation_gaps_match_float_margins(design):
    from ftcbook.fdi.references import circle_reference
    from ftcbook.fdi.separation import separation_margins

    xbar, ubar = circle_reference(design.A, design.B, 25.0, 200, 60)
    v = bc.prove_closest_separation(design, 1.0, xbar, ubar, n=3)
    m = separation_margins(design, xbar, ubar)[design.tau:]
    want = np.sort(m, axis=0)[:3].T.ravel()  # per sensor, the three closest samples
    # unit facet normals: the exact gap in the most violated direction is the float margin
    assert all(x.proved for x in v)
    assert np.allclose([x.bounds[0] for x in v], want, rtol=1e-9, atol=1e-9)
    with pytest.raises(ValueError, match="gamma"):
        bc.prove_closest_separation(design, 0.5, xbar, ubar)


def test_estimation_rows(design, proofs):
    rows = bc.estimation_rows(proofs, design.estimation_margins)
    n_inflated = sum(pr.inflated is not None for pr in proofs)
    assert len(rows) == 3 * len(proofs) + n_inflated
    assert rows[0]["float margin"] == design.estimation_margins[0]
    assert rows[0]["rigorous verdict"] == proofs[0].rpi.status
    with pytest.raises(ValueError, match="float_margins"):
        bc.estimation_rows(proofs, (0.0,))


def test_eps_excess_sign(design, proofs):
    for i, pr in enumerate(proofs):
        excess = pr.eps_excess(design.estimation[i].eps)
        # the outward eps lies above the exact one by its rounding bounds (relative ~5e-10)
        assert (excess > 0) == pr.eps.refuted and abs(excess) < 1e-8
