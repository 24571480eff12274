"""One runner for the book's Monte Carlo campaigns and sweeps, on Dask or in process.

A campaign is ``n_trials`` independent trials cut into chunks of ``chunk_size`` consecutive trial
indices; a chunk is the unit of work, so trial code vectorised over trials stays vectorised. The
chunk function is called as ``fn(rng, trials)`` with ``trials`` the chunk's trial indices (int
array) and ``rng`` a :class:`numpy.random.Generator` seeded by
``SeedSequence(seed, spawn_key=(chunk_index,))`` (what ``SeedSequence(seed).spawn`` gives the
chunk): the draws depend on the campaign seed and the chunk index only, never on which worker ran
the chunk or when, and the results come back in trial order. Hence the same results for the same
seed on one process, two workers or a remote cluster.

Where it runs (:func:`scheduler_address`): ``FTCBOOK_DASK_SCHEDULER`` unset (or ``local``), a
``dask.distributed`` ``LocalCluster`` of process workers, one per core; ``sync``, in this process,
chunk after chunk; anything else, the address of a running Dask scheduler
(``tcp://host:8786``). An existing ``distributed.Client`` can also be handed to
:class:`CampaignRunner`.

With a ``store`` folder, every finished chunk is written there at once (atomic rename), under a
key made of the campaign name, the seed, the chunk index and :func:`params_hash` of the campaign's
``params``, its sizes, the package versions (:func:`ftcbook.book.manifest.versions`) and the
contents of its ``inputs``. The pipelines pass their computed inputs there, the same list their
manifests record: the pipeline file and every ``ftcbook`` module loaded in the process
(:func:`ftcbook.book.manifest.library_sources`, i.e. everything it imports, directly or not), so an
edit of any of them starts the campaign afresh. A stored chunk (:func:`encode_chunk`) is a fixed
binary prefix (magic, format version, lengths, SHA-256 digest), a JSON header (name, seed, key,
chunk, trials) and the pickled result; :func:`decode_chunk` checks the digest and the header
before it unpickles anything. A re-run after an interruption loads the chunks that pass and
recomputes all others: a chunk that is truncated, fails its checksum or header, was written by
another format (e.g. the unchecked pickles of version 1) or fails to unpickle for any reason is
never loaded; it is recomputed, and listed in :attr:`CampaignResult.rejected` with the reason.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from ftcbook.book.chunk_store import (
    CHUNK_MAGIC,
    STORE_VERSION,
    ChunkRejected,
    decode_chunk,
    encode_chunk,
    params_hash,
)

__all__ = ["CHUNK_MAGIC", "ENV_SCHEDULER", "ENV_STORE", "LOCAL", "STORE_VERSION", "SYNC",
           "CampaignError", "CampaignResult", "CampaignRunner", "ChunkRejected",
           "add_store_argument", "chunk_seed", "chunk_trials", "decode_chunk", "encode_chunk",
           "n_chunks", "params_hash", "run_campaign", "scheduler_address"]

ENV_SCHEDULER = "FTCBOOK_DASK_SCHEDULER"
"""Environment variable choosing where campaigns run: unset/``local``, ``sync`` or an address."""
SYNC = "sync"
LOCAL = "local"
ENV_STORE = "FTCBOOK_CAMPAIGN_STORE"
"""Environment variable overriding the pipelines' default store folder (``make verify`` and the
reproducibility test point it at an empty folder, so their re-runs compute every chunk)."""
Seed = int | Sequence[int]
ChunkFunction = Callable[[np.random.Generator, np.ndarray], Any]


class CampaignError(RuntimeError):
    """A campaign could not run: no scheduler, or a chunk's trial function raised."""


@dataclass(frozen=True)
class CampaignResult:
    """What :meth:`CampaignRunner.run` returns.

    Attributes
    ----------
    name, seed, n_trials, chunk_size
        The campaign.
    chunks : list
        The chunk function's return values, in chunk (hence trial) order.
    computed, loaded : tuple of int
        Indices of the chunks computed in this run and of those loaded from the store.
    rejected : tuple of (int, str)
        Stored chunks that were found but not loaded (damaged, stale format, foreign header, not
        unpickleable), with the reason; all of them are in ``computed``.
    """

    name: str
    seed: Seed
    n_trials: int
    chunk_size: int
    chunks: list
    computed: tuple[int, ...]
    loaded: tuple[int, ...]
    rejected: tuple[tuple[int, str], ...] = ()

    def trials(self, chunk: int) -> np.ndarray:
        """Trial indices of chunk ``chunk``."""
        return chunk_trials(self.n_trials, self.chunk_size, chunk)


def add_store_argument(parser: Any, default: Path) -> None:
    """Give a campaign pipeline's ``argparse`` parser its ``--store`` option (resume folder),
    defaulting to ``$FTCBOOK_CAMPAIGN_STORE`` when set, else to ``default``."""
    env = os.environ.get(ENV_STORE, "").strip()
    parser.add_argument("--store", type=Path, default=Path(env) if env else default,
                        help=f"folder of finished chunks (resume; default ${ENV_STORE} or "
                        f"{default}); {ENV_SCHEDULER} picks the scheduler (unset: local "
                        "cluster, sync: in process, or an address)")


def scheduler_address(scheduler: str | None = None) -> str:
    """Where to run: ``scheduler`` if given, else ``$FTCBOOK_DASK_SCHEDULER``, else ``local``.

    Returns ``"sync"``, ``"local"`` or a scheduler address.
    """
    value = scheduler if scheduler is not None else os.environ.get(ENV_SCHEDULER, "")
    value = value.strip()
    return value if value else LOCAL


def _is_int(w: object) -> bool:
    """An int or numpy integer that is not a bool (``True`` is not the seed 1)."""
    return isinstance(w, (int, np.integer)) and not isinstance(w, (bool, np.bool_))


def _seed_words(seed: Seed) -> tuple[int, ...]:
    """The seed's non-negative integer words; ``ValueError`` naming ``seed`` for anything else
    (a float, a bool, a string, a ``SeedSequence``, an empty or nested sequence)."""
    if _is_int(seed):
        words: tuple = (seed,)
    elif isinstance(seed, (Sequence, np.ndarray)) and not isinstance(seed, (str, bytes)):
        words = tuple(seed)
    else:
        words = ()
    if not words or not all(_is_int(w) and w >= 0 for w in words):
        raise ValueError(f"seed must be a non-negative int or a non-empty sequence of them; "
                         f"got {seed!r}")
    return tuple(int(w) for w in words)


def chunk_seed(seed: Seed, chunk: int) -> np.random.SeedSequence:
    """The seed sequence of chunk ``chunk``: ``SeedSequence(seed, spawn_key=(chunk,))``."""
    return np.random.SeedSequence(list(_seed_words(seed)), spawn_key=(int(chunk),))


def _check_sizes(n_trials: int, chunk_size: int) -> None:
    for label, v in (("n_trials", n_trials), ("chunk_size", chunk_size)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{label} must be an integer >= 1; got {v!r}")


def n_chunks(n_trials: int, chunk_size: int) -> int:
    """Number of chunks of a campaign (the last one may be shorter)."""
    _check_sizes(n_trials, chunk_size)
    return -(-int(n_trials) // int(chunk_size))


def chunk_trials(n_trials: int, chunk_size: int, chunk: int) -> np.ndarray:
    """Trial indices ``[chunk * chunk_size, min((chunk + 1) * chunk_size, n_trials))``."""
    if not 0 <= chunk < n_chunks(n_trials, chunk_size):
        raise ValueError(f"chunk {chunk} out of range [0, {n_chunks(n_trials, chunk_size)})")
    start = int(chunk) * int(chunk_size)
    return np.arange(start, min(start + int(chunk_size), int(n_trials)))


def _run_chunk(fn: ChunkFunction, seed: Seed, n_trials: int, chunk_size: int,
               chunk: int) -> Any:
    """Run one chunk (on a worker or here)."""
    trials = chunk_trials(n_trials, chunk_size, chunk)
    return fn(np.random.default_rng(chunk_seed(seed, chunk)), trials)


class CampaignRunner:
    """Runs campaigns on one Dask client (or in process); a context manager.

    Parameters
    ----------
    scheduler : str, optional
        ``"sync"``, ``"local"`` or a scheduler address; default ``$FTCBOOK_DASK_SCHEDULER``
        (:func:`scheduler_address`).
    store : path, optional
        Folder where finished chunks are kept (created); ``None`` keeps nothing.
    n_workers : int, optional
        Size of the local cluster; default the number of usable cores.
    client : distributed.Client, optional
        Use this client (not closed by the runner) instead of ``scheduler``.
    progress : bool
        Show a tqdm bar over finished chunks.
    connect_timeout : float
        Seconds to wait for a scheduler given by address.

    Raises
    ------
    CampaignError
        If the scheduler at the address cannot be reached.
    """

    def __init__(self, scheduler: str | None = None, store: str | Path | None = None,
                 n_workers: int | None = None, client: Any = None, progress: bool = True,
                 connect_timeout: float = 10.0) -> None:
        self.store = None if store is None else Path(store)
        self.progress = progress
        self.tally = {"loaded": 0, "computed": 0}
        """Chunks loaded and computed by all runs of this runner."""
        self.rejections: list[tuple[str, int, str]] = []
        """(campaign, chunk, reason) of every stored chunk rejected and recomputed."""
        self._client = client
        self._cluster = None
        self._owns_client = False
        if client is not None:
            self.mode = "client"
            return
        self.mode = scheduler_address(scheduler)
        if self.mode == SYNC:
            return
        import dask
        from distributed import Client, LocalCluster

        if self.mode == LOCAL:
            if n_workers is None:
                n_workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
                    else (os.cpu_count() or 1)
            if isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1:
                raise ValueError(f"n_workers must be an integer >= 1; got {n_workers!r}")
            # one BLAS thread per worker, but not dask's MALLOC_TRIM_THRESHOLD_=65536: glibc's
            # eager trimming made the numpy trial code of the fdi campaign ~25% slower (measured)
            env = {"OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1, "OPENBLAS_NUM_THREADS": 1}
            with dask.config.set({"distributed.nanny.pre-spawn-environ": env}):
                self._cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1,
                                             processes=True, dashboard_address=None)
            self._client = Client(self._cluster)
        else:
            try:
                self._client = Client(self.mode, timeout=f"{connect_timeout}s")
            except (OSError, TimeoutError) as err:
                raise CampaignError(
                    f"cannot reach the Dask scheduler at {self.mode!r} (from {ENV_SCHEDULER} or "
                    f"the scheduler argument) within {connect_timeout:g} s: {err}. Start one "
                    f"(`dask scheduler`), or set {ENV_SCHEDULER}=sync or unset it for a local "
                    "cluster") from err
        self._owns_client = True

    @property
    def client(self) -> Any:
        """The ``distributed.Client`` in use, or ``None`` in synchronous mode."""
        return self._client

    def close(self) -> None:
        """Close the client and the local cluster that this runner started."""
        if self._owns_client and self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None
        self._owns_client = False

    def __enter__(self) -> CampaignRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ store
    def _path(self, name: str, seed: Seed, key: str, chunk: int) -> Path:
        words = "-".join(str(w) for w in _seed_words(seed))
        return self.store / f"{name}-seed{words}-{key[:16]}-chunk{chunk:06d}.pkl"

    @staticmethod
    def _header(name: str, seed: Seed, key: str, chunk: int, trials: np.ndarray) -> dict:
        return {"version": STORE_VERSION, "name": name, "seed": list(_seed_words(seed)),
                "key": key, "chunk": chunk, "first": int(trials[0]), "last": int(trials[-1]),
                "trials": int(trials.size)}

    @staticmethod
    def _load(path: Path, header: dict) -> tuple[bool, Any]:
        """``(True, result)``, ``(False, None)`` if there is no file, ``(False, reason)`` if
        the file is rejected (:func:`decode_chunk`)."""
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            return False, None
        except OSError as err:
            return False, f"unreadable: {type(err).__name__}: {err}"
        try:
            return True, decode_chunk(data, header)
        except ChunkRejected as err:
            return False, str(err)

    @staticmethod
    def _save(path: Path, header: dict, result: Any) -> None:
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        try:
            tmp.write_bytes(encode_chunk(header, result))
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)

    def _resume(self, name: str, seed: Seed, key: str, n_trials: int, chunk_size: int,
                results: list) -> tuple[dict, list, list, list]:
        """Fill ``results`` from the store; headers, loaded, to-do and rejected chunks."""
        headers, loaded, todo, rejected = {}, [], [], []
        for c in range(len(results)):
            if self.store is None:
                todo.append(c)
                continue
            headers[c] = self._header(name, seed, key, c, chunk_trials(n_trials, chunk_size, c))
            ok, value = self._load(self._path(name, seed, key, c), headers[c])
            if ok:
                results[c] = value
                loaded.append(c)
                continue
            todo.append(c)
            if value is not None:
                rejected.append((c, value))
        self.tally["loaded"] += len(loaded)
        self.tally["computed"] += len(todo)
        self.rejections += [(name, c, why) for c, why in rejected]
        return headers, loaded, todo, rejected

    def store_summary(self, show: int = 5) -> str:
        """What the runs of this runner took from the store, for a pipeline's log: chunks
        loaded, computed and rejected (with the first ``show`` reasons)."""
        n = len(self.rejections)
        where = f"campaign store {self.store}" if self.store is not None else "no campaign store"
        lines = [f"{where}: {self.tally['loaded']} chunks loaded, {self.tally['computed']} "
                 f"computed, {n} rejected (damaged, stale or foreign; recomputed)"]
        lines += [f"  rejected {nm} chunk {c}: {why}" for nm, c, why in self.rejections[:show]]
        if n > show:
            lines.append(f"  ... and {n - show} more")
        return "\n".join(lines)

    # ------------------------------------------------------------------ run
    def run(self, name: str, fn: ChunkFunction, n_trials: int, *, seed: Seed, chunk_size: int,
            params: Any = None, inputs: Iterable[str | Path] = ()) -> CampaignResult:
        """Run the campaign ``name``: ``fn(rng, trials)`` on every chunk of trials.

        Parameters
        ----------
        name : str
            Letters, digits, ``._-``; names the stored chunks.
        fn : callable
            ``fn(rng, trials) -> result``; must be picklable (cloudpickle) for a cluster.
        n_trials, chunk_size : int
            At least 1.
        seed : int or sequence of int
            Campaign seed; chunk ``c`` draws from ``SeedSequence(seed, spawn_key=(c,))``.
        params, inputs
            What the results depend on, hashed into the store key (:func:`params_hash`, with the
            sizes and the package versions): ``inputs`` are the pipeline's computed inputs, the
            pipeline file and :func:`ftcbook.book.manifest.library_sources`.

        Raises
        ------
        ValueError
            Bad sizes, seed or name.
        CampaignError
            If ``fn`` raised on some chunk (its index and trials are named); chunks finished
            before are kept in the store.
        """
        _check_sizes(n_trials, chunk_size)
        if not re.fullmatch(r"[A-Za-z0-9._-]+", name):
            raise ValueError(f"campaign name must use letters, digits and ._- only; got {name!r}")
        _seed_words(seed)
        n_trials, chunk_size = int(n_trials), int(chunk_size)
        count = n_chunks(n_trials, chunk_size)
        key = ""
        if self.store is not None:
            from ftcbook.book.manifest import versions

            key = params_hash((params, n_trials, chunk_size, versions()), inputs)
            self.store.mkdir(parents=True, exist_ok=True)
        results: list[Any] = [None] * count
        headers, loaded, todo, rejected = self._resume(name, seed, key, n_trials, chunk_size,
                                                       results)

        def finish(c: int, value: Any) -> None:
            results[c] = value
            if self.store is not None:
                self._save(self._path(name, seed, key, c), headers[c], value)
            bar.update(1)

        def failed(c: int, err: BaseException) -> CampaignError:
            t = chunk_trials(n_trials, chunk_size, c)
            return CampaignError(f"campaign {name!r}: chunk {c} (trials {t[0]}..{t[-1]}) "
                                 f"failed: {type(err).__name__}: {err}")

        with tqdm(total=count, initial=len(loaded), desc=name, unit="chunk",
                  disable=not self.progress) as bar:
            if self._client is None:
                for c in todo:
                    try:
                        value = _run_chunk(fn, seed, n_trials, chunk_size, c)
                    except Exception as err:
                        raise failed(c, err) from err
                    finish(c, value)
            elif todo:
                self._run_distributed(fn, seed, n_trials, chunk_size, todo, finish, failed)
        return CampaignResult(name, seed, n_trials, chunk_size, results, tuple(todo),
                              tuple(loaded), tuple(rejected))

    def _run_distributed(self, fn, seed, n_trials, chunk_size, todo, finish, failed) -> None:
        from distributed import as_completed

        client = self._client
        [fn_future] = client.scatter([fn], broadcast=True, hash=False)
        futures = {client.submit(_run_chunk, fn_future, seed, n_trials, chunk_size, c,
                                 pure=False, key=f"campaign-chunk-{c}-{os.urandom(6).hex()}"): c
                   for c in todo}
        try:
            for fut in as_completed(futures):
                c = futures[fut]
                try:
                    value = fut.result()
                except Exception as err:  # the trial's error, KilledWorker, cancellation
                    raise failed(c, err) from err
                finish(c, value)
        finally:
            client.cancel(list(futures), force=True)
            client.cancel([fn_future], force=True)


def run_campaign(name: str, fn: ChunkFunction, n_trials: int, *, seed: Seed, chunk_size: int,
                 params: Any = None, inputs: Iterable[str | Path] = (),
                 store: str | Path | None = None, scheduler: str | None = None,
                 progress: bool = True) -> CampaignResult:
    """One campaign on a runner of its own (:class:`CampaignRunner`, :meth:`~CampaignRunner.run`).

    Pipelines with several campaigns open one :class:`CampaignRunner` and call ``run`` on it,
    so the cluster starts once.
    """
    with CampaignRunner(scheduler=scheduler, store=store, progress=progress) as runner:
        return runner.run(name, fn, n_trials, seed=seed, chunk_size=chunk_size, params=params,
                          inputs=inputs)
