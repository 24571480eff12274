"""The stored form of a campaign's chunks (:mod:`ftcbook.book.campaign`): checked before loaded.

A stored chunk is a fixed binary prefix (:data:`CHUNK_MAGIC`, :data:`STORE_VERSION`, the lengths
of header and payload, the SHA-256 digest of prefix, header and payload), a JSON header naming the
chunk (campaign, seed, store key, chunk index, trials) and the pickled result. :func:`decode_chunk`
checks length, digest and header before it unpickles anything, and turns every failure, of the
checks or of the unpickling (any exception, ``MemoryError`` included), into
:class:`ChunkRejected`: a damaged, truncated, swapped or stale file is never loaded.
"""

from __future__ import annotations

import hashlib
import json
import pickle
import struct
from collections.abc import Iterable
from pathlib import Path
from typing import Any

STORE_VERSION = 2
"""Format of the stored chunks; bumping it invalidates every store (1: bare pickles, no checksum;
2: prefix with SHA-256, JSON header, pickle)."""
CHUNK_MAGIC = b"FTCBCHNK"
"""First bytes of every stored chunk."""
_PREFIX = struct.Struct(">8sIIQ")  # magic, format version, header length, payload length
_DIGEST_SIZE = hashlib.sha256().digest_size
_FIXED = _PREFIX.size + _DIGEST_SIZE


class ChunkRejected(ValueError):
    """A stored chunk that must not be loaded (:func:`decode_chunk`); the message says why."""


def params_hash(params: Any = None, inputs: Iterable[str | Path] = ()) -> str:
    """SHA-256 of the pickled ``params`` and of the name and bytes of every ``inputs`` file.

    ``params`` must hold everything the chunks' results depend on besides the seed and the trial
    indices (sizes, references, designs, ...); ``inputs`` names the source files whose edits must
    invalidate stored chunks: the pipelines pass their computed inputs (the pipeline file and
    :func:`ftcbook.book.manifest.library_sources`). Every part is length-prefixed, so no two
    different lists of files give the same stream.
    """
    h = hashlib.sha256()

    def part(data: bytes) -> None:
        h.update(len(data).to_bytes(8, "big"))
        h.update(data)

    part(pickle.dumps(params, protocol=5))
    for p in inputs:
        p = Path(p)
        part(p.name.encode())
        part(p.read_bytes())
    return h.hexdigest()


def _header_bytes(header: dict) -> bytes:
    return json.dumps(header, sort_keys=True, separators=(",", ":")).encode()


def encode_chunk(header: dict, result: Any) -> bytes:
    """The stored form of one chunk: prefix (magic, :data:`STORE_VERSION`, lengths), SHA-256 of
    prefix, header and payload, the JSON ``header``, then the pickled ``result`` (the payload)."""
    head = _header_bytes(header)
    payload = pickle.dumps(result, protocol=5)
    prefix = _PREFIX.pack(CHUNK_MAGIC, STORE_VERSION, len(head), len(payload))
    digest = hashlib.sha256(prefix + head + payload).digest()
    return prefix + digest + head + payload


def _header_difference(stored: bytes, header: dict) -> str:
    try:
        got = json.loads(stored)
    except ValueError:
        return "unreadable header"
    if not isinstance(got, dict):
        return "header is not a mapping"
    want = json.loads(_header_bytes(header))
    diff = [f"{k} {got.get(k)!r} != {want.get(k)!r}" for k in sorted(set(got) | set(want))
            if got.get(k) != want.get(k)]
    return "header mismatch: " + ", ".join(diff)


def decode_chunk(data: bytes, header: dict) -> Any:
    """The result stored in ``data`` (:func:`encode_chunk`) for the chunk described by ``header``.

    Nothing is unpickled before the length, the SHA-256 digest and the header are checked.

    Raises
    ------
    ChunkRejected
        If ``data`` is empty or truncated, is not a chunk of format :data:`STORE_VERSION`, fails
        its checksum, belongs to another chunk or campaign, or its payload fails to unpickle (any
        exception, ``MemoryError`` included).
    """
    view = memoryview(data)
    if len(view) < _FIXED:
        if bytes(view[:1]) == b"\x80":
            raise ChunkRejected(f"a bare pickle of store format 1 (no checksum), {len(view)} bytes")
        raise ChunkRejected(f"truncated: {len(view)} bytes, shorter than the {_FIXED}-byte prefix")
    magic, version, n_head, n_payload = _PREFIX.unpack_from(view)
    if magic != CHUNK_MAGIC:
        old = bytes(view[:1]) == b"\x80"
        raise ChunkRejected("a bare pickle of store format 1 (no checksum)" if old
                            else f"not a stored chunk (magic {magic!r})")
    if version != STORE_VERSION:
        raise ChunkRejected(f"store format {version}, expected {STORE_VERSION}")
    if len(view) != _FIXED + n_head + n_payload:
        raise ChunkRejected(f"truncated or padded: {len(view)} bytes, the prefix says "
                            f"{_FIXED + n_head + n_payload}")
    h = hashlib.sha256(view[:_PREFIX.size])
    h.update(view[_FIXED:])
    if h.digest() != bytes(view[_PREFIX.size:_FIXED]):
        raise ChunkRejected("SHA-256 checksum mismatch")
    head = bytes(view[_FIXED:_FIXED + n_head])
    if head != _header_bytes(header):
        raise ChunkRejected(_header_difference(head, header))
    try:
        return pickle.loads(view[_FIXED + n_head:])
    except Exception as err:  # MemoryError, RecursionError, a class that moved: never loaded
        raise ChunkRejected(f"payload failed to unpickle: {type(err).__name__}: {err}") from err
