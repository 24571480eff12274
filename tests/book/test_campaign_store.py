"""Stored chunks of the campaign runner (ftcbook.book.chunk_store): a damaged, truncated, swapped,
emptied, foreign or old-format chunk is rejected, counted and recomputed, never loaded; the
resumed campaign equals a clean run exactly. All in process (scheduler "sync")."""

from __future__ import annotations

import json
import pickle
import struct
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftcbook.book.campaign import (
    CHUNK_MAGIC,
    STORE_VERSION,
    CampaignResult,
    CampaignRunner,
    ChunkRejected,
    decode_chunk,
    encode_chunk,
)

N, CHUNK, SEED = 30, 3, 7
COUNT = N // CHUNK  # 10 chunks
PREFIX = struct.Struct(">8sIIQ")
FIXED = PREFIX.size + 32


def draws(rng: np.random.Generator, trials: np.ndarray) -> np.ndarray:
    """Trial index and two draws per trial (vectorised over the chunk)."""
    return np.column_stack([trials, rng.standard_normal((trials.size, 2))])


def resume(store: Path | None, seed: int = SEED, params=None) -> tuple[CampaignResult, str]:
    """The campaign ``t`` run in process on ``store``, and the runner's store summary."""
    with CampaignRunner("sync", progress=False, store=store) as r:
        return r.run("t", draws, N, seed=seed, chunk_size=CHUNK, params=params), \
            r.store_summary()


def run(store: Path | None, seed: int = SEED, params=None) -> CampaignResult:
    return resume(store, seed, params)[0]


def files(store: Path) -> list[Path]:
    """The store's chunk files in chunk order (names end in -chunkNNNNNN.pkl)."""
    return sorted(store.glob("*.pkl"))


def stored_header(data: bytes) -> dict:
    """The JSON header of a well-formed stored chunk."""
    _, _, n_head, _ = PREFIX.unpack_from(data)
    return json.loads(data[FIXED:FIXED + n_head])


def same(a, b) -> bool:
    return len(a.chunks) == len(b.chunks) and all(
        x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y)
        for x, y in zip(a.chunks, b.chunks, strict=True))


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    """A clean run, the bytes of its stored chunks, and the chunks of two foreign campaigns
    (another seed, other params) whose checksums are valid but whose headers are not ours."""
    root = tmp_path_factory.mktemp("stores")
    clean = run(None)
    run(root / "ours")
    run(root / "seed", seed=SEED + 1)
    run(root / "params", params={"a": 1})
    blobs = {k: [p.read_bytes() for p in files(root / k)] for k in ("ours", "seed", "params")}
    paths = [p.name for p in files(root / "ours")]
    assert len(paths) == COUNT
    return clean, paths, blobs


# --------------------------------------------------------------------- damage
def damage(cur: list[bytes | None], op: tuple, blobs: dict) -> None:
    """Apply one damage operation to the chunk contents ``cur`` (None: no file)."""
    kind, c = op[0], op[1]
    data = cur[c]
    if kind == "swap":
        cur[c], cur[op[2]] = cur[op[2]], cur[c]
    elif kind == "foreign":
        cur[c] = blobs[op[2]][c]
    elif kind == "delete":
        cur[c] = None
    elif data is None:
        return
    elif kind == "overwrite":
        at = op[2] % len(data) if data else 0
        cur[c] = data[:at] + op[3] + data[at + len(op[3]):]
    elif kind == "flip":
        if data:
            bit = op[2] % (8 * len(data))
            b = bytearray(data)
            b[bit // 8] ^= 1 << (bit % 8)
            cur[c] = bytes(b)
    elif kind == "truncate":
        cur[c] = data[:op[2] % len(data)] if data else data
    elif kind == "empty":
        cur[c] = b""
    elif kind == "append":
        cur[c] = data + op[2]


chunk = st.integers(0, COUNT - 1)
position = st.integers(0, 10**6)
operations = st.lists(st.one_of(
    st.tuples(st.just("overwrite"), chunk, position, st.binary(min_size=1, max_size=8)),
    st.tuples(st.just("flip"), chunk, position),
    st.tuples(st.just("truncate"), chunk, position),
    st.tuples(st.just("empty"), chunk),
    st.tuples(st.just("swap"), chunk, chunk),
    st.tuples(st.just("foreign"), chunk, st.sampled_from(["seed", "params"])),
    st.tuples(st.just("append"), chunk, st.binary(min_size=1, max_size=8)),
    st.tuples(st.just("delete"), chunk),
), min_size=1, max_size=8)

COVERED = {"examples": 0, "damaged": 0, "files": 0}


def check_resume(store: Path, cur: list[bytes | None], stores) -> int:
    """Write ``cur`` into ``store``, resume, and check against the clean run; the number of
    damaged (changed) files."""
    clean, paths, blobs = stores
    for name, data in zip(paths, cur, strict=True):
        if data is not None:
            (store / name).write_bytes(data)
    changed = {c for c, d in enumerate(cur) if d is not None and d != blobs["ours"][c]}
    missing = {c for c, d in enumerate(cur) if d is None}
    res, summary = resume(store)
    assert same(res, clean)  # exactly the clean run's values, dtypes and shapes
    assert {c for c, _ in res.rejected} == changed and len(res.rejected) == len(changed)
    assert set(res.computed) == changed | missing
    assert set(res.loaded) == set(range(COUNT)) - changed - missing
    assert f" computed, {len(changed)} rejected" in summary
    # the store is healed: every file is the clean one again, and a re-run loads them all
    assert [p.read_bytes() for p in files(store)] == blobs["ours"]
    again = run(store)
    assert again.loaded == tuple(range(COUNT)) and again.rejected == () and same(again, clean)
    return len(changed)


@settings(max_examples=400)
@given(ops=operations)
def test_fuzzed_store_resumes_to_the_clean_run(stores, ops):
    _, _, blobs = stores
    cur: list[bytes | None] = list(blobs["ours"])
    for op in ops:
        damage(cur, op, blobs)
    with tempfile.TemporaryDirectory() as tmp:
        n = check_resume(Path(tmp), cur, stores)
    COVERED["examples"] += 1
    COVERED["damaged"] += n
    COVERED["files"] += COUNT


def test_1500_damaged_files_are_all_recomputed(stores):
    """150 stores with every one of their 10 chunks damaged (seeded draws of the same kinds of
    damage as the fuzz test, each one changing the file): 1 500 damaged files, all rejected."""
    _, _, blobs = stores
    rng = np.random.default_rng(2024)
    kinds = ["overwrite", "flip", "truncate", "empty", "swap", "foreign", "append"]
    total = 0
    for _ in range(150):
        cur: list[bytes | None] = list(blobs["ours"])
        perm = rng.permutation(COUNT)
        for c in range(COUNT):
            kind = kinds[rng.integers(len(kinds))]
            if kind == "overwrite":  # XOR with non-zero bytes: always a change
                at = int(rng.integers(len(cur[c])))
                n = int(rng.integers(1, 9))
                b = bytearray(cur[c])
                for i in range(at, min(at + n, len(b))):
                    b[i] ^= int(rng.integers(1, 256))
                cur[c] = bytes(b)
            elif kind == "swap":
                cur[c] = blobs["ours"][perm[c]] if perm[c] != c else b""
            elif kind == "foreign":
                damage(cur, ("foreign", c, ["seed", "params"][rng.integers(2)]), blobs)
            elif kind == "append":
                damage(cur, (kind, c, rng.bytes(int(rng.integers(1, 9)))), blobs)
            else:
                damage(cur, (kind, c, int(rng.integers(1, 10**6))), blobs)
        assert all(d != o for d, o in zip(cur, blobs["ours"], strict=True))
        with tempfile.TemporaryDirectory() as tmp:
            total += check_resume(Path(tmp), cur, stores)
    assert total == 1500


# ------------------------------------------------------------------- format
def test_old_format_chunk_is_recomputed(stores, tmp_path):
    """A chunk of store format 1 (a bare pickle whose header the old loader accepted) is never
    loaded, even though its header matches in every field: it is rejected and recomputed."""
    clean, paths, blobs = stores
    assert STORE_VERSION == 2
    for name, data in zip(paths, blobs["ours"], strict=True):
        (tmp_path / name).write_bytes(data)
    h = stored_header(blobs["ours"][4])
    old_header = {"version": 1, "name": h["name"], "seed": tuple(h["seed"]), "key": h["key"],
                  "chunk": h["chunk"], "first": h["first"], "last": h["last"]}
    bogus = np.full((3, 3), -1.15e308)
    with (tmp_path / paths[4]).open("wb") as fh:
        pickle.dump({"header": old_header, "result": bogus}, fh, protocol=5)
    res = run(tmp_path)
    assert res.rejected == ((4, "a bare pickle of store format 1 (no checksum)"),)
    assert res.computed == (4,) and same(res, clean)
    assert not np.any(np.vstack(res.chunks) == -1.15e308)


def explode(kind: str):
    raise {"MemoryError": MemoryError, "TypeError": TypeError, "KeyError": KeyError,
           "OverflowError": OverflowError, "RecursionError": RecursionError}[kind]("unpickled")


class Bomb:
    """Pickles to a call of :func:`explode`: unpickling raises ``kind``."""

    def __init__(self, kind: str) -> None:
        self.kind = kind

    def __reduce__(self):
        return explode, (self.kind,)


@pytest.mark.parametrize("kind", ["MemoryError", "TypeError", "KeyError", "OverflowError",
                                  "RecursionError"])
def test_payload_that_fails_to_unpickle_is_recomputed(stores, tmp_path, kind):
    """A chunk with a valid checksum and header whose payload raises on unpickling (any
    exception, MemoryError included) does not crash the resume: it is recomputed."""
    clean, paths, blobs = stores
    for name, data in zip(paths, blobs["ours"], strict=True):
        (tmp_path / name).write_bytes(data)
    (tmp_path / paths[2]).write_bytes(encode_chunk(stored_header(blobs["ours"][2]), Bomb(kind)))
    res = run(tmp_path)
    assert [c for c, _ in res.rejected] == [2] and same(res, clean)
    with pytest.raises(BaseException) as err:
        explode(kind)
    assert res.rejected[0][1] == f"payload failed to unpickle: {kind}: {err.value}"


def test_header_is_matched_field_by_field(stores):
    """Every field of the header (name, seed, key, chunk, trials) must match; a re-encoded
    chunk with a valid checksum but one field changed is rejected and names the field."""
    _, _, blobs = stores
    data = blobs["ours"][1]
    header = stored_header(data)
    clean, _, _ = stores
    value = decode_chunk(data, header)
    assert np.array_equal(value, clean.chunks[1])
    for field, other in (("name", "u"), ("seed", [8]), ("key", "0" * 64), ("chunk", 2),
                         ("first", 4), ("last", 4), ("trials", 2), ("version", 1)):
        forged = encode_chunk({**header, field: other}, value)
        with pytest.raises(ChunkRejected, match=rf"header mismatch: {field} "):
            decode_chunk(forged, header)


@pytest.mark.parametrize(("data", "reason"), [
    (b"", "truncated: 0 bytes"),
    (b"\x80\x05N.", "a bare pickle of store format 1"),
    (b"x" * 100, "not a stored chunk"),
    (PREFIX.pack(CHUNK_MAGIC, 3, 0, 0) + bytes(32), "store format 3, expected 2"),
    (PREFIX.pack(CHUNK_MAGIC, 2, 10**9, 10**12) + bytes(32), "truncated or padded"),
    (PREFIX.pack(CHUNK_MAGIC, 2, 0, 0) + bytes(32), "SHA-256 checksum mismatch"),
])
def test_decode_names_the_reason(data, reason):
    with pytest.raises(ChunkRejected, match=reason):
        decode_chunk(data, {"name": "t"})


def test_unreadable_file_is_recomputed(stores, tmp_path):
    clean, paths, blobs = stores
    for name, data in zip(paths, blobs["ours"], strict=True):
        (tmp_path / name).write_bytes(data)
    (tmp_path / paths[0]).unlink()
    (tmp_path / paths[0]).mkdir()  # a folder where the chunk should be: IsADirectoryError
    with CampaignRunner("sync", progress=False, store=tmp_path) as r:
        with pytest.raises(IsADirectoryError):  # cannot be replaced: the save says so
            r.run("t", draws, N, seed=SEED, chunk_size=CHUNK)
        assert r.rejections[0][:2] == ("t", 0) and "unreadable" in r.rejections[0][2]
    (tmp_path / paths[0]).rmdir()
    assert same(run(tmp_path), clean)


def test_store_summary_counts_every_run(stores, tmp_path):
    _, paths, blobs = stores
    with CampaignRunner("sync", progress=False, store=tmp_path) as r:
        r.run("t", draws, N, seed=SEED, chunk_size=CHUNK)
        assert r.store_summary().endswith(f"0 chunks loaded, {COUNT} computed, 0 rejected "
                                          "(damaged, stale or foreign; recomputed)")
        (tmp_path / paths[3]).write_bytes(blobs["ours"][3][:-1])
        (tmp_path / paths[5]).write_bytes(b"")
        r.run("t", draws, N, seed=SEED, chunk_size=CHUNK)
        lines = r.store_summary(show=1).splitlines()
    assert lines[0].endswith(f"{COUNT - 2} chunks loaded, {COUNT + 2} computed, 2 rejected "
                             "(damaged, stale or foreign; recomputed)")
    assert lines[1].startswith("  rejected t chunk 3: truncated or padded")
    assert lines[2] == "  ... and 1 more"
    assert CampaignRunner("sync").store_summary().startswith("no campaign store: 0 chunks")


def test_fuzz_coverage_is_reported():
    """The fuzz test ran (pytest runs a module's tests in file order); the counts it covered."""
    if COVERED["examples"] == 0:
        pytest.skip("run with test_fuzzed_store_resumes_to_the_clean_run")
    print(f"fuzz: {COVERED['damaged']} damaged of {COVERED['files']} stored chunk files in "
          f"{COVERED['examples']} stores, all rejected and recomputed")
    assert COVERED["damaged"] > COVERED["examples"]


def test_params_hash_is_the_sha256_of_length_prefixed_parts(tmp_path):
    """Recomputed by hand: each part (the pickled params, then every input's name and bytes)
    preceded by its length as 8 big-endian bytes."""
    import hashlib

    from ftcbook.book.campaign import params_hash

    f = tmp_path / "in.py"
    f.write_bytes(b"x = 1\n")
    params = {"n": 3, "ref": [1.0, 2.0]}
    h = hashlib.sha256()
    for part in (pickle.dumps(params, protocol=5), b"in.py", b"x = 1\n"):
        h.update(struct.pack(">Q", len(part)) + part)
    assert params_hash(params, [f]) == h.hexdigest()
    assert params_hash(params) != params_hash(params, [f])
