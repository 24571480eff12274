"""The Albus CMAC: addressing against a brute-force table, locality, training, errors."""

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftcbook.learning.cmac import CMAC


def brute_force_table(levels, n_a, weights_of):
    """Output for every quantisation cell by looping over tilings and tiles one at a time.

    ``weights_of(j, coords)`` gives the weight of tile ``coords`` of tiling ``j``. A tile of tiling
    ``j`` covers the levels ``[c * n_a - j, (c + 1) * n_a - j)`` on each axis (shift ``j``).
    """
    table = {}
    for cell in itertools.product(*(range(n) for n in levels)):
        total = 0.0
        for j in range(n_a):
            coords = []
            for q in cell:
                c = 0
                while not (c * n_a - j <= q < (c + 1) * n_a - j):
                    c += 1
                coords.append(c)
            total += weights_of(j, tuple(coords))
        table[cell] = total
    return table


@pytest.mark.parametrize("levels, n_a", [((17,), 4), ((7, 5), 3), ((4, 3, 5), 2)])
def test_matches_direct_table_lookup(levels, n_a):
    dim = len(levels)
    cmac = CMAC(np.zeros(dim), np.ones(dim), levels, n_a)
    rng = np.random.default_rng(0)
    cmac.weights[:] = rng.normal(size=cmac.n_weights)
    shape = tuple(int(t) for t in cmac.tiles_per_axis)

    def weight(j, coords):
        return cmac.weights[j * cmac.tiles_per_tiling + np.ravel_multi_index(coords, shape)]

    table = brute_force_table(levels, n_a, weight)
    cells = np.array(list(table))
    centres = (cells + 0.5) / np.array(levels)  # the middle of each quantisation cell
    np.testing.assert_allclose(cmac.predict(centres if dim > 1 else centres[:, 0]),
                               [table[tuple(c)] for c in cells], rtol=0, atol=1e-12)
    # features @ weights is the same look-up
    np.testing.assert_allclose(cmac.features(centres) @ cmac.weights,
                               cmac.predict(centres), atol=1e-12)


def test_each_input_activates_one_tile_per_tiling():
    cmac = CMAC([0, 0], [1, 2], [10, 20], 5)
    idx = cmac.active(np.random.default_rng(1).uniform([0, 0], [1, 2], (200, 2)))
    assert idx.shape == (200, 5)
    # tiling j owns the block [j T, (j+1) T) of the table
    assert np.all(idx // cmac.tiles_per_tiling == np.arange(5))


@given(st.integers(0, 59), st.integers(0, 59))
def test_generalisation_is_local(q_train, q_query):
    # One unit update at level q_train changes the output at q_query by the number of shared
    # tiles: n_a - |dq| for |dq| < n_a, nothing farther away (Albus's overlap property).
    n_a, levels = 6, 60
    cmac = CMAC(0.0, 1.0, levels, n_a)
    centre = (np.array([q_train, q_query]) + 0.5) / levels
    cmac.update(centre[0], 1.0)
    shared = max(0, n_a - abs(q_train - q_query))
    assert cmac.predict(centre[1]) == pytest.approx(shared, abs=1e-12)


def test_training_reduces_error_on_fixed_target():
    cmac = CMAC([-1, -1], [1, 1], 40, 8)
    rng = np.random.default_rng(2)
    u = rng.uniform(-1, 1, (400, 2))
    target = np.sin(2 * u[:, 0]) * np.cos(u[:, 1])
    # batch gradient descent on the mean-square error decreases it monotonically when its step
    # rate / n_a is below 2 / lambda_max(Phi^T Phi); take half that bound
    phi = cmac.features(u)
    lam = np.linalg.eigvalsh((phi.T @ phi).toarray())[-1]
    errors = [cmac.train(u, target, 8 / lam) for _ in range(200)]
    assert all(b <= a + 1e-12 for a, b in zip(errors, errors[1:], strict=False))
    assert errors[-1] < 0.1 * errors[0]


def test_single_input_fitted_in_one_step_with_unit_rate():
    cmac = CMAC(0, 1, 20, 4)
    cmac.train([0.3], [2.5], 1.0)
    assert cmac.predict(0.3) == pytest.approx(2.5)


def test_hashing_bounds_memory_and_agrees_with_features():
    cmac = CMAC([0, 0, 0, 0], [1, 1, 1, 1], 50, 10, hash_size=997, seed=3)
    assert cmac.n_weights == 997
    u = np.random.default_rng(4).uniform(0, 1, (300, 4))
    idx = cmac.active(u)
    assert idx.min() >= 0 and idx.max() < 997
    cmac.weights[:] = np.random.default_rng(5).normal(size=997)
    np.testing.assert_allclose(cmac.features(u) @ cmac.weights, cmac.predict(u), atol=1e-12)
    # identical inputs hash identically; a different seed gives a different table
    np.testing.assert_array_equal(cmac.active(u[:5]), idx[:5])
    other = CMAC([0, 0, 0, 0], [1, 1, 1, 1], 50, 10, hash_size=997, seed=4)
    assert not np.array_equal(other.active(u[:5]), idx[:5])


def test_update_adds_contributions_of_repeated_inputs():
    cmac = CMAC(0, 1, 10, 2, hash_size=3)  # tiny table: collisions inside one input are likely
    cmac.update(np.array([0.5, 0.5]), np.array([1.0, 2.0]))
    assert cmac.predict(0.5) == pytest.approx(3.0 * (cmac.features([0.5]).toarray() ** 2).sum())


def test_clipping_and_range():
    cmac = CMAC(0, 1, 10, 2, clip=True)
    assert cmac.predict(5.0) == cmac.predict(1.0)
    strict = CMAC(0, 1, 10, 2)
    with pytest.raises(ValueError, match="outside the declared range"):
        strict.predict(1.5)
    assert strict.quantise(1.0)[0, 0] == 9  # the upper bound belongs to the top level


@pytest.mark.parametrize("kwargs, match", [
    (dict(low=0, high=1, levels=10, n_tilings=0), "n_tilings must be a positive integer"),
    (dict(low=0, high=1, levels=10, n_tilings=2.5), "n_tilings must be a positive integer"),
    (dict(low=1, high=1, levels=10, n_tilings=2), "each high must exceed its low"),
    (dict(low=0, high=np.inf, levels=10, n_tilings=2), "must be finite"),
    (dict(low=[0, 0], high=[1], levels=10, n_tilings=2), "vectors of one length"),
    (dict(low=0, high=1, levels=0, n_tilings=2), "levels must be positive integers"),
    (dict(low=0, high=1, levels=10, n_tilings=2, hash_size=0), "hash_size must be a positive"),
])
def test_invalid_configuration(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CMAC(**kwargs)


def test_invalid_inputs():
    cmac = CMAC([0, 0], [1, 1], 10, 2)
    with pytest.raises(ValueError, match="must be finite"):
        cmac.predict([np.nan, 0.5])
    with pytest.raises(ValueError, match=r"shape \(2,\) or \(B, 2\)"):
        cmac.predict([0.5, 0.5, 0.5])
    with pytest.raises(ValueError, match="rate must be positive"):
        cmac.train([[0.5, 0.5]], [1.0], 0.0)
    with pytest.raises(ValueError, match="one value per input"):
        cmac.train([[0.5, 0.5]], [1.0, 2.0], 0.1)
    with pytest.raises(ValueError, match="delta must be finite"):
        cmac.update([[0.5, 0.5]], [np.inf])


@given(st.lists(st.tuples(st.floats(0, 1), st.floats(0, 1)), min_size=1, max_size=20))
def test_random_inputs_address_the_brute_force_tiles(points):
    levels, n_a = (9, 13), 4
    cmac = CMAC([0, 0], [1, 1], levels, n_a)
    cmac.weights[:] = np.arange(cmac.n_weights, dtype=float) ** 1.5  # distinct weights
    shape = tuple(int(t) for t in cmac.tiles_per_axis)

    def weight(j, coords):
        return cmac.weights[j * cmac.tiles_per_tiling + np.ravel_multi_index(coords, shape)]

    table = brute_force_table(levels, n_a, weight)
    u = np.array(points)
    cells = [tuple(min(int(np.floor(x * n)), n - 1) for x, n in zip(p, levels, strict=True))
             for p in u]
    np.testing.assert_allclose(cmac.predict(u), [table[c] for c in cells], rtol=1e-12)
