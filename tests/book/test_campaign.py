"""The campaign runner (ftcbook.book.campaign): same results on a cluster and in process, lost
workers, resume from the store, error paths. One LocalCluster of 2 process workers per module."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import cloudpickle
import numpy as np
import pytest
from distributed import Client, LocalCluster

from ftcbook.book.campaign import (
    ENV_SCHEDULER,
    CampaignError,
    CampaignRunner,
    chunk_seed,
    chunk_trials,
    n_chunks,
    run_campaign,
    scheduler_address,
)

# the workers cannot import this test module: ship its functions by value
cloudpickle.register_pickle_by_value(sys.modules[__name__])


@pytest.fixture(scope="module")
def client():
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    c = Client(cluster)
    c.wait_for_workers(2, timeout=60)
    yield c
    c.close()
    cluster.close()


def draws(rng: np.random.Generator, trials: np.ndarray) -> np.ndarray:
    """Trial index and two draws per trial (vectorised over the chunk)."""
    return np.column_stack([trials, rng.standard_normal((trials.size, 2))])


def slow_draws(rng: np.random.Generator, trials: np.ndarray, delay: float = 0.25,
               marker: str | None = None, victim: int = -1) -> np.ndarray:
    """``draws`` after a pause; the chunk holding trial ``victim`` kills its worker process
    the first time it runs on a Dask worker (the marker file records that it did)."""
    time.sleep(delay)
    if marker is not None and victim in trials and not Path(marker).exists():
        from distributed import get_worker

        try:
            get_worker()
        except ValueError:
            pass  # not on a worker: never kill the test process
        else:
            Path(marker).write_text(str(os.getpid()))
            os.kill(os.getpid(), signal.SIGKILL)
    return draws(rng, trials)


def sync_run(fn=draws, n=23, chunk=5, seed=7, **kw):
    with CampaignRunner("sync", progress=False, **kw) as r:
        return r.run("t", fn, n, seed=seed, chunk_size=chunk)


def stacked(res) -> np.ndarray:
    return np.vstack(res.chunks)


def test_chunk_seeds_are_numpy_spawns():
    children = np.random.SeedSequence([5, 9]).spawn(4)
    for c, child in enumerate(children):
        assert np.array_equal(chunk_seed((5, 9), c).generate_state(4), child.generate_state(4))
    assert chunk_trials(23, 5, 4).tolist() == [20, 21, 22]
    assert n_chunks(23, 5) == 5 and n_chunks(5, 5) == 1


def test_cluster_equals_sync(client):
    ref = sync_run()
    with CampaignRunner(client=client, progress=False) as r:
        got = r.run("t", draws, 23, seed=7, chunk_size=5)
    assert np.array_equal(stacked(got), stacked(ref))
    assert stacked(ref)[:, 0].tolist() == list(range(23))
    assert got.computed == tuple(range(5)) and got.loaded == ()
    # the draws belong to (seed, chunk): another seed changes them, the trial order does not
    other = sync_run(seed=8)
    assert not np.array_equal(stacked(other)[:, 1:], stacked(ref)[:, 1:])
    # the runner leaves a client it was given open
    assert client.status == "running"


def test_killed_worker_loses_and_duplicates_nothing(client, tmp_path):
    marker = tmp_path / "killed"
    n, chunk = 40, 4
    pids_before = set(client.run(os.getpid).values())
    fn = lambda rng, t: slow_draws(rng, t, 0.25, str(marker), victim=13)  # noqa: E731
    with CampaignRunner(client=client, progress=False, store=tmp_path / "store") as r:
        got = r.run("kill", fn, n, seed=11, chunk_size=chunk)
    assert marker.exists() and int(marker.read_text()) in pids_before  # a worker did die
    ref = sync_run(draws, n=n, chunk=chunk, seed=11)
    idx = stacked(got)[:, 0].astype(int)
    assert sorted(idx.tolist()) == list(range(n)) and idx.tolist() == list(range(n))
    assert np.array_equal(stacked(got), stacked(ref))
    assert len(list((tmp_path / "store").glob("*.pkl"))) == n_chunks(n, chunk)
    client.wait_for_workers(2, timeout=60)  # the nanny restarts the killed worker


def failing_at(chunk_to_fail: int):
    def fn(rng, trials):
        if trials[0] // 5 == chunk_to_fail:
            raise ArithmeticError("boom in the trial code")
        return draws(rng, trials)
    return fn


def test_resume_computes_only_missing_chunks(client, tmp_path):
    store = tmp_path / "store"
    with pytest.raises(CampaignError, match=r"chunk 3 \(trials 15\.\.19\).*ArithmeticError"):
        sync_run(failing_at(3), store=store)
    assert len(list(store.glob("*.pkl"))) == 3  # chunks 0, 1, 2 were kept
    again = sync_run(store=store)
    assert again.loaded == (0, 1, 2) and again.computed == (3, 4)
    assert np.array_equal(stacked(again), stacked(sync_run()))
    # a complete store: nothing computed, on the cluster as well
    with CampaignRunner(client=client, progress=False, store=store) as r:
        done = r.run("t", draws, 23, seed=7, chunk_size=5)
    assert done.computed == () and np.array_equal(stacked(done), stacked(again))
    # a torn file is recomputed; other parameters or another seed use other keys
    victim = sorted(store.glob("*.pkl"))[1]
    victim.write_bytes(victim.read_bytes()[:10])
    torn = sync_run(store=store)
    assert torn.computed == (1,) and torn.rejected == ((1, "truncated: 10 bytes, shorter than "
                                                            "the 56-byte prefix"),)
    assert again.rejected == () and done.rejected == ()
    with CampaignRunner("sync", progress=False, store=store) as r:
        assert r.run("t", draws, 23, seed=7, chunk_size=5, params={"a": 1}).loaded == ()
    assert sync_run(store=store, seed=8).loaded == ()
    assert sync_run(store=store, chunk=4).loaded == ()


def test_resume_on_cluster_after_failure(client, tmp_path):
    store = tmp_path / "store"
    with pytest.raises(CampaignError, match="chunk 4"), \
            CampaignRunner(client=client, progress=False, store=store) as r:
        r.run("t", failing_at(4), 23, seed=7, chunk_size=5)
    again = sync_run(store=store)
    assert 4 in again.computed and set(again.computed) | set(again.loaded) == set(range(5))
    assert np.array_equal(stacked(again), stacked(sync_run()))


def test_bad_sizes_and_names():
    with CampaignRunner("sync", progress=False) as r:
        for kw, msg in (({"n_trials": 0}, "n_trials must be an integer >= 1"),
                        ({"chunk_size": 0}, "chunk_size must be an integer >= 1"),
                        ({"chunk_size": 2.5}, "chunk_size"),
                        ({"n_trials": True}, "n_trials")):
            args = {"n_trials": 10, "chunk_size": 3, **kw}
            with pytest.raises(ValueError, match=msg):
                r.run("t", draws, args["n_trials"], seed=1, chunk_size=args["chunk_size"])
        with pytest.raises(ValueError, match="campaign name"):
            r.run("a/b", draws, 3, seed=1, chunk_size=1)
        with pytest.raises(ValueError, match="seed"):
            r.run("t", draws, 3, seed=-1, chunk_size=1)
    with pytest.raises(ValueError, match="out of range"):
        chunk_trials(10, 3, 4)
    with pytest.raises(ValueError, match="n_workers"):
        CampaignRunner("local", n_workers=0)


def test_unreachable_scheduler_is_reported():
    t0 = time.perf_counter()
    with pytest.raises(CampaignError, match=r"cannot reach the Dask scheduler at 'tcp://127\.0"
                                            r"\.0\.1:9'.*FTCBOOK_DASK_SCHEDULER"):
        CampaignRunner("tcp://127.0.0.1:9", connect_timeout=2)
    assert time.perf_counter() - t0 < 30


def test_raising_trial_on_cluster_names_its_chunk(client):
    with pytest.raises(CampaignError, match=r"campaign 't': chunk 2 \(trials 10\.\.14\) failed: "
                                            "ArithmeticError: boom"), \
            CampaignRunner(client=client, progress=False) as r:
        r.run("t", failing_at(2), 23, seed=7, chunk_size=5)


def test_scheduler_from_environment(monkeypatch):
    monkeypatch.delenv(ENV_SCHEDULER, raising=False)
    assert scheduler_address() == "local"
    monkeypatch.setenv(ENV_SCHEDULER, " sync ")
    assert scheduler_address() == "sync"
    assert scheduler_address("tcp://h:1") == "tcp://h:1"
    res = run_campaign("t", draws, 23, seed=7, chunk_size=5, progress=False)
    assert np.array_equal(stacked(res), stacked(sync_run()))


def test_store_option_defaults_to_the_environment(monkeypatch, tmp_path):
    import argparse

    from ftcbook.book.campaign import ENV_STORE, add_store_argument

    monkeypatch.delenv(ENV_STORE, raising=False)
    p = argparse.ArgumentParser()
    add_store_argument(p, tmp_path / "default")
    assert p.parse_args([]).store == tmp_path / "default"
    monkeypatch.setenv(ENV_STORE, str(tmp_path / "env"))
    p = argparse.ArgumentParser()
    add_store_argument(p, tmp_path / "default")
    assert p.parse_args([]).store == tmp_path / "env"
    assert p.parse_args(["--store", "x"]).store.name == "x"


def test_local_mode_starts_one_single_threaded_process_per_worker(monkeypatch):
    """``"local"`` asks for ``n_workers`` worker processes of one thread each (the BLAS is
    pinned to one thread too), and closing the runner closes the cluster and its client."""
    import distributed

    made = {}

    class FakeCluster:
        def __init__(self, **kw):
            made["cluster"] = kw

        def close(self):
            made["cluster closed"] = True

    class FakeClient:
        def __init__(self, cluster):
            made["client of"] = cluster

        def close(self):
            made["client closed"] = True

    monkeypatch.setattr(distributed, "LocalCluster", FakeCluster)
    monkeypatch.setattr(distributed, "Client", FakeClient)
    with CampaignRunner("local", n_workers=3, progress=False) as r:
        assert r.mode == "local" and isinstance(r.client, FakeClient)
    assert made["cluster"] == {"n_workers": 3, "threads_per_worker": 1, "processes": True,
                               "dashboard_address": None}
    assert isinstance(made["client of"], FakeCluster)
    assert made["cluster closed"] and made["client closed"]
    # by default, as many workers as the processors this process may use (1 if unknown)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 5}, raising=False)
    CampaignRunner("local").close()
    assert made["cluster"]["n_workers"] == 3
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    for cpus, workers in ((6, 6), (None, 1)):
        monkeypatch.setattr(os, "cpu_count", lambda cpus=cpus: cpus)
        CampaignRunner("local").close()
        assert made["cluster"]["n_workers"] == workers


def test_progress_bar_counts_each_chunk_once(monkeypatch, tmp_path):
    """The bar starts at the chunks loaded from the store and ends at the number of chunks."""
    import tqdm as tqdm_module

    from ftcbook.book import campaign

    bars = []

    class Recorder(tqdm_module.tqdm):
        def close(self):
            if not self.disable:                    # the first close, not the one at exit
                bars.append((self.total, self.n))
            super().close()

    monkeypatch.setattr(campaign, "tqdm", Recorder)
    store = tmp_path / "store"
    with CampaignRunner("sync", progress=True) as r:
        r.run("t", draws, 10, seed=3, chunk_size=5)              # 2 chunks, no store
    with CampaignRunner("sync", progress=True, store=store) as r:
        r.run("t", draws, 23, seed=3, chunk_size=5)              # 5 chunks, none stored
    [first] = store.glob("*chunk000000.pkl")
    first.unlink()
    with CampaignRunner("sync", progress=True, store=store) as r:
        res = r.run("t", draws, 23, seed=3, chunk_size=5)        # 1 recomputed, 4 loaded
    assert (res.computed, res.loaded) == ((0,), (1, 2, 3, 4))
    assert bars == [(2, 2), (5, 5), (5, 5)]
