"""The seed each chunk of a campaign receives, recomputed here from numpy's SeedSequence, for
int, numpy-int, list, tuple and array seeds, and campaigns whose chunks hold a single trial.
In process only (``sync``): where the chunks run is tested in test_campaign.py."""

import numpy as np
import pytest

from ftcbook.book.campaign import CampaignRunner, chunk_trials, n_chunks


def draws(rng: np.random.Generator, trials: np.ndarray) -> np.ndarray:
    """Trial index, then three draws per trial."""
    return np.column_stack([trials, rng.standard_normal((trials.size, 3))])


def expected(entropy: list[int], n_trials: int, chunk_size: int) -> list[np.ndarray]:
    """What every chunk must return: chunk c draws from the c-th child of
    ``SeedSequence(entropy).spawn`` and holds trials ``c*chunk_size ...`` (at most n_trials)."""
    count = -(-n_trials // chunk_size)
    children = np.random.SeedSequence(entropy).spawn(count)
    out = []
    for c, child in enumerate(children):
        trials = np.arange(c * chunk_size, min((c + 1) * chunk_size, n_trials))
        out.append(np.column_stack([trials, np.random.Generator(np.random.PCG64(child))
                                    .standard_normal((trials.size, 3))]))
    return out


def run(seed, n_trials, chunk_size, store=None):
    with CampaignRunner("sync", store=store, progress=False) as r:
        return r.run("seeds", draws, n_trials, seed=seed, chunk_size=chunk_size)


SEEDS = [(7, [7]), (np.int64(7), [7]), ([5, 9], [5, 9]), ((5, 9), [5, 9]),
         (np.array([5, 9]), [5, 9]), (np.array([5, 9], dtype=np.uint32), [5, 9]),
         ([0, 2**40], [0, 2**40])]


@pytest.mark.parametrize("seed, entropy", SEEDS, ids=[repr(s[0]) for s in SEEDS])
@pytest.mark.parametrize("n_trials, chunk_size", [(11, 5), (4, 1), (1, 5), (6, 6)])
def test_every_chunk_draws_from_the_seed_it_should_receive(seed, entropy, n_trials, chunk_size):
    res = run(seed, n_trials, chunk_size)
    want = expected(entropy, n_trials, chunk_size)
    assert len(res.chunks) == len(want) == n_chunks(n_trials, chunk_size)
    for c, (got, ref) in enumerate(zip(res.chunks, want, strict=True)):
        np.testing.assert_array_equal(got, ref)
        np.testing.assert_array_equal(res.trials(c), ref[:, 0])
    assert res.computed == tuple(range(len(want))) and res.loaded == ()


def test_one_trial_chunks_hold_consecutive_trials():
    assert [chunk_trials(11, 5, c).tolist() for c in range(3)] == [[0, 1, 2, 3, 4],
                                                                   [5, 6, 7, 8, 9], [10]]
    assert [chunk_trials(3, 1, c).tolist() for c in range(3)] == [[0], [1], [2]]
    assert chunk_trials(1, 5, 0).tolist() == [0]
    with pytest.raises(ValueError, match="out of range"):
        chunk_trials(1, 5, 1)


def test_an_array_seed_resumes_from_the_store_as_its_list(tmp_path):
    """The store keys an array seed by its words: a list of the same words finds the chunks, a
    different array does not."""
    store = tmp_path / "store"
    first = run(np.array([5, 9]), 11, 5, store)
    names = sorted(p.name for p in store.glob("*.pkl"))
    assert len(names) == 3 and all(n.startswith("seeds-seed5-9-") for n in names)
    again = run([5, 9], 11, 5, store)
    assert again.computed == () and again.loaded == (0, 1, 2)
    for a, b in zip(first.chunks, again.chunks, strict=True):
        np.testing.assert_array_equal(a, b)
    swapped = run(np.array([9, 5]), 11, 5, store)
    assert swapped.loaded == () and swapped.rejected == ()   # its own files, not [5, 9]'s
    assert run([5, 9], 11, 5, store).loaded == (0, 1, 2)


@pytest.mark.parametrize("bad", [[], [1, -2], [1.0], np.array([[1, 2]]), "ab"])
def test_bad_seeds_are_refused(bad):
    with pytest.raises(ValueError, match="seed must be a non-negative int"):
        run(bad, 3, 1)


@pytest.mark.parametrize("bad", [1.0, 2.5, True, [True], np.True_, "7", b"7", [], [-1], [[1, 2]],
                                 np.random.SeedSequence(3), None, {1: 2}])
def test_a_seed_of_the_wrong_kind_is_refused_by_name(bad):
    """Anything but a non-negative int or a non-empty sequence of them is a ValueError that
    names ``seed`` (a bool is not the seed 1; a SeedSequence is not iterable)."""
    from ftcbook.book.campaign import chunk_seed

    with pytest.raises(ValueError, match="seed must be"):
        chunk_seed(bad, 0)
    assert chunk_seed([0, 1], 2).entropy == [0, 1] and chunk_seed(np.int64(5), 1).entropy == [5]
