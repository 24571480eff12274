"""The two routes from Python into the compiled dynamics, and the batched sines and cosines."""

from pathlib import Path

import numpy as np
import pytest

from ftcbook.arm import compiled_dynamics as cd
from ftcbook.arm import entry_points as ep
from ftcbook.arm import newton_euler as ne
from ftcbook.arm import vector_trig as vt
from ftcbook.arm.parameters import irb120_distributed

ARM = irb120_distributed()
RNG = np.random.default_rng(29)
Q, QD, QDD = (RNG.uniform(-lim, lim, (1500, 3)) for lim in (np.pi, 3.0, 10.0))
TAU = ne.inverse_dynamics(ARM, Q, QD, QDD)
CALLS = {"tau": (Q, QD, QDD), "tau_nog": (Q, QD, QDD), "mass": (Q,), "bias": (Q, QD),
         "grav": (Q,), "fd": (Q, QD, TAU)}
REFERENCE = {"tau": lambda q, qd, x: ne.inverse_dynamics(ARM, q, qd, x),
             "tau_nog": lambda q, qd, x: ne.inverse_dynamics(ARM, q, qd, x, gravity=False),
             "mass": lambda q: ne.mass_matrix(ARM, q),
             "bias": lambda q, qd: ne.bias_terms(ARM, q, qd),
             "grav": lambda q: ne.gravity_torques(ARM, q),
             "fd": lambda q, qd, x: ne.forward_dynamics(ARM, q, qd, x)}


@pytest.fixture(scope="module")
def routes():
    return {r: cd.CompiledDynamics(ARM, route=r) for r in ("extension", "ctypes")}


def counted(monkeypatch, dyn):
    """Record the names that reach ``dyn._call`` (the converting, validating path)."""
    seen = []
    monkeypatch.setattr(dyn, "_call", lambda name, xs: seen.append(name)
                        or cd.CompiledDynamics._call(dyn, name, xs))
    return seen


@pytest.mark.parametrize("name", sorted(cd.FUNCTIONS))
def test_routes_agree_bit_for_bit_and_with_numpy(routes, name):
    """Both routes run the same C loop: identical bits on one state, a batch inside and a batch
    beyond the ctypes buffer's capacity; the numpy reference within 1e-12 (1e-11 for qdd)."""
    ext, cty = routes["extension"], routes["ctypes"]
    for n in (1, 7, cd.CAPACITY + 5):
        xs = tuple(x[:n] for x in CALLS[name])
        one = tuple(x[0] for x in xs) if n == 1 else xs
        a, b = ext._fast[name](*one), cty._fast[name](*one)
        np.testing.assert_array_equal(a, b)
        ref = REFERENCE[name](*one)
        assert np.abs(a - ref).max() <= (1e-11 if name == "fd" else 1e-12) * max(
            1.0, np.abs(ref).max())


def test_extension_takes_arrays_without_the_python_path(routes, monkeypatch):
    """float64 single states (even strided columns) and C-contiguous batches stay in C; lists,
    ints, Fortran-ordered and strided batches are converted by ``_call`` and give equal numbers."""
    ext = routes["extension"]
    seen = counted(monkeypatch, ext)
    X = np.column_stack([Q[:4], QD[:4]])                  # (4, 6): X[:, :3] is strided
    col = Q[:3, 0].copy()                                 # a contiguous copy of a column
    strided = Q[:3, 0]                                    # the same numbers with stride 24
    assert not strided.flags.c_contiguous
    np.testing.assert_array_equal(ext.gravity_torques(strided), ext.gravity_torques(col))
    ext.mass_matrix(Q[:9])
    assert seen == []
    for q in (list(Q[0]), Q[0].astype(np.float32), np.asfortranarray(Q[:4]), X[:, :3]):
        ext.mass_matrix(q)
    assert seen == ["mass"] * 4
    np.testing.assert_array_equal(ext.mass_matrix(X[:, :3]), ext.mass_matrix(Q[:4]))
    np.testing.assert_array_equal(ext.bias_terms([1, -2, 3], [0, 1, 0]),
                                  ext.bias_terms(np.array([1.0, -2, 3]), np.array([0.0, 1, 0])))


@pytest.mark.parametrize("route", ["extension", "ctypes"])
@pytest.mark.parametrize("args, match", [
    ((np.array([0.1, np.nan, 0.0]), Q[0], Q[0]), "q must be finite"),
    ((Q[0], Q[0], np.array([0.0, np.inf, 0.0])), "qdd must be finite"),
    ((Q[0][:2], Q[0], Q[0]), r"q must have shape \(3,\) or \(B, 3\)"),
    ((Q[0][:1], Q[0], Q[0]), r"q must have shape \(3,\) or \(B, 3\)"),   # would broadcast
    ((Q[0], QD[0], np.float64(1.0)), r"qdd must have shape"),
    ((Q[:2], Q[:3], Q[:2]), "batch sizes differ"),
    ((np.zeros((2, 4)), Q[:2], Q[:2]), "q must have shape"),
])
def test_bad_inputs_raise_on_both_routes(routes, route, args, match):
    with pytest.raises(ValueError, match=match):
        routes[route].inverse_dynamics(*args)


def test_route_argument_is_checked(monkeypatch):
    with pytest.raises(ValueError, match="route must be"):
        cd.CompiledDynamics(ARM, route="fast")
    monkeypatch.setattr(ep, "include_flags", lambda: None)
    with pytest.raises(RuntimeError, match="needs Python.h"):
        cd.CompiledDynamics(ARM, route="extension")
    assert cd.CompiledDynamics(ARM).route == "ctypes"     # auto falls back without headers


def test_set_fallbacks_refuses_what_it_cannot_call(routes):
    module = routes["extension"]._fast["tau"].__self__     # the extension module
    assert module.__name__ == ep.MODULE
    with pytest.raises(TypeError, match="takes callables"):
        module.set_fallbacks(*([None] * len(cd.FUNCTIONS)))
    with pytest.raises(TypeError, match=f"takes {len(cd.FUNCTIONS)} callables"):
        module.set_fallbacks(print)


def test_a_state_gets_the_same_bits_anywhere_in_a_batch(routes):
    """The angles are taken four at a time (the last group padded): a state's torques must not
    depend on its place in the batch or on the batch's length."""
    ext = routes["extension"]
    q, qd, qdd = Q[:9], QD[:9], QDD[:9]
    whole = ext.inverse_dynamics(q, qd, qdd)
    for k in range(9):
        np.testing.assert_array_equal(ext.inverse_dynamics(q[k], qd[k], qdd[k]), whole[k])
        np.testing.assert_array_equal(ext.inverse_dynamics(q[k:], qd[k:], qdd[k:]), whole[k:])


def test_the_probe_tells_whether_avx2_vectors_run():
    """Without AVX2 (``-mno-avx2``) the vector path is compiled out, and the probe says so; with
    the library's flags it agrees with what the processor reports."""
    cc = cd.compiler()
    assert vt.available(cc, (*cd.CFLAGS, "-mno-avx2")) is False
    cpu = Path("/proc/cpuinfo")
    if cpu.exists():
        assert vt.available(cc, cd.CFLAGS) == (" avx2" in cpu.read_text())
    c = cd.compiled(ARM)        # the built library calls libmvec's sine exactly when it says so
    assert (b"_ZGVdN4v_sin" in c.library.read_bytes()) == c.vector_trig


def test_a_single_first_input_makes_the_result_single(routes):
    """States given as one ``(3,)`` input and ``(1, 3)`` batches of one are the same states:
    the first input decides whether the result is a single state, on either route."""
    for dyn in routes.values():
        one = dyn.inverse_dynamics(Q[0], QD[0], QDD[0])
        mixed = dyn.inverse_dynamics(list(Q[0]), [list(QD[0])], [list(QDD[0])])
        assert mixed.shape == (3,)
        np.testing.assert_array_equal(mixed, one)
        assert dyn.inverse_dynamics([list(Q[0])], list(QD[0]), list(QDD[0])).shape == (1, 3)
