"""The compiled route of Algorithm 1 (ftcbook.sets.compiled_search) against the numpy reference:
the same s, alpha and sets up to the last bits of the blocks, the same merged generators bit for
bit, its outward sets proved exactly, and a clear fallback without a C compiler."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftcbook.rigor.invariance import prove_mrpi_eps, prove_rpi
from ftcbook.sets import compiled_search
from ftcbook.sets.invariance import mrpi_outer, spectral_radius
from ftcbook.sets.zonotope import Zonotope


def random_system(seed: int, n: int, m: int, rho: float):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= rho / spectral_radius(A)
    return A, Zonotope(rng.standard_normal(n) * 0.1, rng.standard_normal((n, m)))


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([(2, 2), (3, 3), (3, 5), (4, 4), (2, 1)]),
       st.sampled_from([1e-2, 1e-4]), st.booleans(), st.floats(0.3, 0.95))
def test_both_routes_take_the_same_s_and_agree_to_the_last_bits(seed, shape, eps, outward, rho):
    A, W = random_system(seed, *shape, rho)
    ref = mrpi_outer(A, W, eps, outward=outward, route="numpy")
    res = mrpi_outer(A, W, eps, outward=outward, route="compiled")
    assert (res.s, res.method, res.outward) == (ref.s, ref.method, ref.outward)
    assert res.alpha == pytest.approx(ref.alpha, rel=1e-9, abs=1e-12)
    assert res.eps == pytest.approx(ref.eps, rel=1e-7)
    assert res.Omega.n_generators == ref.Omega.n_generators
    scale = np.abs(ref.Omega.generators).max()
    np.testing.assert_allclose(res.Omega.generators, ref.Omega.generators, rtol=0,
                               atol=1e-12 * scale)
    np.testing.assert_allclose(res.Omega.center, ref.Omega.center, rtol=0, atol=1e-14)


@pytest.mark.parametrize("seed", range(6))
def test_compiled_outward_sets_are_rpi_as_computed(seed):
    # Its blocks are fl(A B_{j-1}) one by one: the residual left is the product's rounding only.
    A, W = random_system(seed, 2, 2, 0.9)
    res = mrpi_outer(A, W, 1e-3, route="compiled")
    assert res.outward
    assert prove_rpi(A, W, res.Omega).proved
    assert prove_mrpi_eps(A, W, res.s, res.eps, alpha=res.alpha).proved


def test_the_buffer_doubles_until_s_is_found_and_gives_the_same_blocks():
    A = np.array([[0.98, 0.1], [0.0, 0.5]])
    G = np.diag([1.0, 0.5])
    Hs = np.linalg.inv(G)
    small = compiled_search.search(A, G, Hs, 1e-3, False, 100_000, 1)
    large = compiled_search.search(A, G, Hs, 1e-3, False, 100_000, 4096)
    assert small[0] == large[0] > 128
    assert small[1:4] == large[1:4]
    np.testing.assert_array_equal(small[4], large[4])
    # the blocks are the products one after another: B_j = A B_{j-1}
    F = small[4].reshape(2, -1, 2)
    np.testing.assert_allclose(F[:, 1:], np.einsum("ik,kjc->ijc", A, F[:, :-1]), rtol=1e-15,
                               atol=0)
    with pytest.raises(ValueError, match=r"no s <= 50 satisfies"):
        compiled_search.search(A, G, Hs, 1e-3, False, 50, 8)


def test_alpha_only_stops_at_the_first_contraction_below_the_limit():
    A = np.diag([0.5, 0.8])
    G = np.eye(2)
    s, alpha, M, e, F = compiled_search.search(A, G, G, 0.3, True, 1000, 4)
    assert s == 6 and alpha == pytest.approx(0.8 ** 6) and e == 0      # 0.8^5 = 0.33 > 0.3
    assert M == pytest.approx(sum(0.8 ** i for i in range(6)))


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 3), st.integers(0, 30))
def test_compiled_reduce_parallel_is_numpys_bit_for_bit(seed, n, k):
    rng = np.random.default_rng(seed)
    G = rng.standard_normal((n, k))
    if k > 4:        # parallel pairs, of either sign, and a generator below the tolerance
        G[:, 1] = -2.5 * G[:, 0]
        G[:, 3] = 0.3 * G[:, 2]
        G[:, 4] *= 1e-12
    Z = Zonotope(rng.standard_normal(n), G)
    ref, res = Z.reduce_parallel(), compiled_search.reduce_parallel(Z)
    np.testing.assert_array_equal(res.generators, ref.generators)
    np.testing.assert_array_equal(res.center, ref.center)


def test_without_a_compiler_the_numpy_route_is_used_after_one_warning(monkeypatch):
    A, W = random_system(3, 2, 2, 0.9)
    ref = mrpi_outer(A, W, 1e-3, route="numpy")
    monkeypatch.setattr(compiled_search, "compiler", lambda: None)
    monkeypatch.setattr(compiled_search, "_STATE", {})
    with pytest.warns(RuntimeWarning, match="numpy search"):
        res = mrpi_outer(A, W, 1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = mrpi_outer(A, W, 1e-3)            # one warning per process
    for r in (res, again):
        assert (r.s, r.alpha, r.eps) == (ref.s, ref.alpha, ref.eps)
        np.testing.assert_array_equal(r.Omega.generators, ref.Omega.generators)
    with pytest.raises(RuntimeError, match="needs a C compiler"):
        mrpi_outer(A, W, 1e-3, route="compiled")


def test_a_route_that_does_not_exist_is_refused():
    A, W = random_system(0, 2, 2, 0.5)
    with pytest.raises(ValueError, match="route must be"):
        mrpi_outer(A, W, 1e-3, route="fortran")
