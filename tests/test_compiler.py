"""The compile-once cache of :mod:`ftcbook.compiler`."""

import ctypes
from pathlib import Path

import pytest

from ftcbook import compiler as compiler_mod


def test_build_is_cached_by_source_hash(tmp_path, monkeypatch):
    monkeypatch.setenv("FTCBOOK_C_CACHE", str(tmp_path))
    cc = compiler_mod.compiler()
    lib = compiler_mod.build("int ftc_answer(void) { return 42; }\n", cc)
    assert lib.parent == tmp_path and lib.exists()
    assert ctypes.CDLL(str(lib)).ftc_answer() == 42
    assert compiler_mod.build("int ftc_answer(void) { return 42; }\n", cc) == lib
    assert compiler_mod.build("int ftc_answer(void) { return 43; }\n", cc) != lib
    with pytest.raises(RuntimeError, match="failed"):
        compiler_mod.build("this is not C", cc)


def test_the_compiler_follows_cc(monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-here")
    assert compiler_mod.compiler() is None
    monkeypatch.delenv("CC")
    assert compiler_mod.compiler() is not None


def test_objects_are_kept_under_build_c_of_the_repository_by_default(monkeypatch):
    monkeypatch.delenv("FTCBOOK_C_CACHE", raising=False)
    assert compiler_mod.cache_dir() == Path(__file__).resolve().parents[1] / "build" / "c"
