"""The compiled Newton-Euler route against the numpy reference, Pinocchio and Drake."""

import warnings

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftcbook.arm import compiled_dynamics as cd
from ftcbook.arm import multibody as mb
from ftcbook.arm import newton_euler as ne
from ftcbook.arm.computed_torque import DOUBLE_INTEGRATOR, ClosedLoop, simulate
from ftcbook.arm.observers import full_order_observer
from ftcbook.arm.parameters import irb120_distributed, irb120_point_mass
from ftcbook.control.linear_design import state_feedback_gain

ARMS = {"point_mass": irb120_point_mass, "distributed": irb120_distributed}
RNG = np.random.default_rng(17)
Q, QD, QDD = (RNG.uniform(-lim, lim, (200, 3)) for lim in (np.pi, 3.0, 10.0))


def close(a, b, rtol=1e-12):
    """Agreement to ``rtol`` on the scale of the reference values (at least 1)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    gap = np.abs(a - b).max()
    assert gap <= rtol * max(1.0, np.abs(b).max()), gap


@pytest.fixture(params=sorted(ARMS))
def arm(request):
    return ARMS[request.param]()


def test_compiled_equals_numpy_reference(arm):
    c = cd.CompiledDynamics(arm)
    tau = ne.inverse_dynamics(arm, Q, QD, QDD)
    close(c.inverse_dynamics(Q, QD, QDD), tau)
    close(c.inverse_dynamics(Q, QD, QDD, gravity=False),
          ne.inverse_dynamics(arm, Q, QD, QDD, gravity=False))
    close(c.mass_matrix(Q), ne.mass_matrix(arm, Q))
    close(c.bias_terms(Q, QD), ne.bias_terms(arm, Q, QD))
    close(c.gravity_torques(Q), ne.gravity_torques(arm, Q))
    close(c.forward_dynamics(Q, QD, tau), ne.forward_dynamics(arm, Q, QD, tau))
    close(c.forward_dynamics(Q, QD, tau), QDD, 1e-11)   # the round trip tau -> qdd


def test_single_states_equal_the_batch(arm):
    c = cd.CompiledDynamics(arm)
    tau = c.inverse_dynamics(Q, QD, QDD)
    M = c.mass_matrix(Q)
    for k in range(5):
        np.testing.assert_array_equal(c.inverse_dynamics(Q[k], QD[k], QDD[k]), tau[k])
        np.testing.assert_array_equal(c.mass_matrix(Q[k]), M[k])
        np.testing.assert_array_equal(c.forward_dynamics(Q[k], QD[k], tau[k]),
                                      c.forward_dynamics(Q[k:k + 1], QD[k:k + 1], tau[k:k + 1])[0])
    # lists and strided views take the checked path and give the same numbers
    np.testing.assert_array_equal(c.gravity_torques(list(Q[0])), c.gravity_torques(Q[0]))
    np.testing.assert_array_equal(c.bias_terms(Q[::2], QD[::2]), c.bias_terms(Q, QD)[::2])


def test_compiled_matches_pinocchio_and_drake(arm):
    c = cd.CompiledDynamics(arm)
    model, data = mb.pinocchio_model(arm)
    plant, context = mb.drake_plant(arm)
    q, qd, qdd = Q[:40], QD[:40], QDD[:40]
    tau = c.inverse_dynamics(q, qd, qdd)
    close(tau, [pin.rnea(model, data, *s) for s in zip(q, qd, qdd, strict=True)])
    close(tau, mb.drake_inverse_dynamics(plant, context, q, qd, qdd))
    M_pin = []
    for x in q:
        Mx = pin.crba(model, data, x)
        M_pin.append(np.triu(Mx) + np.triu(Mx, 1).T)
    close(c.mass_matrix(q), M_pin)
    close(c.mass_matrix(q), mb.drake_mass_matrix(plant, context, q))
    close(c.bias_terms(q, qd), mb.drake_bias(plant, context, q, qd))
    close(c.gravity_torques(q), mb.drake_gravity(plant, context, q))
    close(c.forward_dynamics(q, qd, tau),
          [pin.aba(model, data, *s) for s in zip(q, qd, tau, strict=True)], 1e-11)


def test_operation_counts_are_far_below_the_numpy_route():
    counts = cd.operation_counts(irb120_point_mass())
    # sin and cos of the three joints; joint 1's cosine and sine of q[0] are both used
    assert counts["tau"]["sin_cos_sqrt"] <= 6
    assert 0 < counts["grav"]["flops"] < counts["bias"]["flops"] < counts["tau"]["flops"] < 200
    assert counts["fd"]["sin_cos_sqrt"] == counts["tau"]["sin_cos_sqrt"] + 3  # Cholesky sqrts


@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros((4, 2)), [0.0, np.nan, 0.0],
                                 np.array([0.0, 0.0, np.inf]), np.full((2, 3), np.nan)])
def test_bad_inputs_raise_before_the_c_code(bad, monkeypatch):
    c = cd.CompiledDynamics(irb120_point_mass())

    def never(*_args):
        raise AssertionError("the C code saw bad input")

    monkeypatch.setattr(c, "_loops", {name: never for name in cd.FUNCTIONS})
    with pytest.raises(ValueError, match="qd"):
        c.inverse_dynamics(np.zeros(3), bad, np.zeros(3))
    with pytest.raises(ValueError, match="q"):
        c.mass_matrix(bad)
    # the buffers are clean again: a good call afterwards is unaffected
    monkeypatch.undo()
    np.testing.assert_array_equal(c.gravity_torques(Q[0]), cd.CompiledDynamics(
        irb120_point_mass()).gravity_torques(Q[0].copy()))


def test_batch_sizes_must_agree():
    c = cd.CompiledDynamics(irb120_point_mass())
    with pytest.raises(ValueError, match="batch sizes differ"):
        c.inverse_dynamics(Q[:3], QD[:4], QDD[:3])


def test_without_compiler_falls_back_to_numpy_with_one_warning(monkeypatch):
    monkeypatch.setattr(cd, "compiler", lambda: None)
    monkeypatch.setattr(cd, "_COMPILED", {})
    monkeypatch.setattr(cd, "_WARNED", [])
    arm = irb120_distributed()
    with pytest.warns(RuntimeWarning, match="no C compiler") as record:
        tau = cd.inverse_dynamics(arm, Q, QD, QDD)
        M = cd.mass_matrix(arm, Q)
        qdd = cd.forward_dynamics(arm, Q, QD, tau)
        G = cd.gravity_torques(arm, Q)
        V = cd.bias_terms(arm, Q, QD)
    assert len([w for w in record if "C compiler" in str(w.message)]) == 1
    np.testing.assert_array_equal(tau, ne.inverse_dynamics(arm, Q, QD, QDD))
    np.testing.assert_array_equal(M, ne.mass_matrix(arm, Q))
    np.testing.assert_array_equal(qdd, ne.forward_dynamics(arm, Q, QD, tau))
    np.testing.assert_array_equal(G, ne.gravity_torques(arm, Q))
    np.testing.assert_array_equal(V, ne.bias_terms(arm, Q, QD))
    with pytest.raises(RuntimeError, match="no C compiler"):
        cd.CompiledDynamics(arm)


def test_casadi_external_gives_the_same_torques():
    arm = irb120_distributed()
    f = cd.CompiledDynamics(arm).external("tau")
    np.testing.assert_allclose(np.array(f(Q[0], QD[0], QDD[0])).ravel(),
                               ne.inverse_dynamics(arm, Q[0], QD[0], QDD[0]), rtol=0, atol=1e-12)


def test_closed_loop_unchanged_by_the_compiled_route(monkeypatch):
    """The loop's right-hand side agrees to 1e-12; the adaptive DOP853 run then agrees to its own
    tolerance: its step choices are discontinuous in the data, and scaling the numpy route's
    accelerations by (1 + 1e-15) alone moves this run by about 1e-7 rad."""
    A, B, C = DOUBLE_INTEGRATOR
    K = state_feedback_gain(A, B, [-1 + 1j, -1 - 1j])
    obs = full_order_observer(A, B, C, [-5.0, -5.0])
    plant, model = irb120_distributed(), irb120_point_mass()
    args = (plant, model, K, obs, np.radians([20.0, 30.0, -20.0]), np.zeros((3, 2)),
            np.radians([40.0, 10.0, -30.0]))
    states = np.random.default_rng(3).normal(size=(50, 12))
    fast_loop = ClosedLoop(plant, model, K, obs, args[-1])
    assert isinstance(fast_loop._plant_dyn, cd.CompiledDynamics)
    fast_rhs = np.array([fast_loop.rhs(0.0, s) for s in states])
    fast = simulate(*args, t_final=1.5, n_samples=16)
    monkeypatch.setattr(cd, "compiler", lambda: None)
    monkeypatch.setattr(cd, "_COMPILED", {})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        slow_loop = ClosedLoop(plant, model, K, obs, args[-1])
        slow = simulate(*args, t_final=1.5, n_samples=16)
    assert isinstance(slow_loop._plant_dyn, cd.NumpyDynamics)
    close(fast_rhs, np.array([slow_loop.rhs(0.0, s) for s in states]))
    for name in ("q", "qd", "q_hat", "qd_hat", "tau"):
        close(getattr(fast, name), getattr(slow, name), 1e-6)


# --- the buffered entry points (single states and batches up to CAPACITY) -------------------

REFERENCE = {"tau": lambda arm, q, qd, x: ne.inverse_dynamics(arm, q, qd, x),
             "tau_nog": lambda arm, q, qd, x: ne.inverse_dynamics(arm, q, qd, x, gravity=False),
             "mass": lambda arm, q, qd, x: ne.mass_matrix(arm, q),
             "bias": lambda arm, q, qd, x: ne.bias_terms(arm, q, qd),
             "grav": lambda arm, q, qd, x: ne.gravity_torques(arm, q),
             "fd": lambda arm, q, qd, x: ne.forward_dynamics(arm, q, qd, x)}


def evaluate(c, name, q, qd, x):
    """The public method of ``c`` behind generated function ``name``."""
    calls = {"tau": lambda: c.inverse_dynamics(q, qd, x),
             "tau_nog": lambda: c.inverse_dynamics(q, qd, x, gravity=False),
             "mass": lambda: c.mass_matrix(q), "bias": lambda: c.bias_terms(q, qd),
             "grav": lambda: c.gravity_torques(q), "fd": lambda: c.forward_dynamics(q, qd, x)}
    return calls[name]()


_SHARED = {}


def shared(key):
    """One compiled object per arm for the hypothesis tests (built once)."""
    if key not in _SHARED:
        _SHARED[key] = cd.CompiledDynamics(ARMS[key]())
    return _SHARED[key]


finite_floats = st.floats(-20.0, 20.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(key=st.sampled_from(sorted(ARMS)), name=st.sampled_from(sorted(cd.FUNCTIONS)),
       batch=st.one_of(st.none(), st.integers(1, 40)), data=st.data())
def test_buffered_path_equals_numpy_reference_on_random_states(key, name, batch, data):
    shape = (3,) if batch is None else (batch, 3)
    q, qd, x = (np.array(data.draw(st.lists(finite_floats, min_size=int(np.prod(shape)),
                                            max_size=int(np.prod(shape))))).reshape(shape)
                for _ in range(3))
    c, arm = shared(key), ARMS[key]()
    if name == "fd":      # a torque the arm can take: tau(q, qd, qdd) for a bounded qdd
        x = ne.inverse_dynamics(arm, q, qd, x)
    got = evaluate(c, name, q, qd, x)
    ref = REFERENCE[name](arm, q, qd, x)
    close(got, ref, 1e-11 if name == "fd" else 1e-12)
    # the checked path (lists) runs the same C code on the same numbers
    np.testing.assert_array_equal(got, evaluate(c, name, q.tolist(), qd.tolist(), x.tolist()))


@pytest.mark.parametrize("n", [cd.CAPACITY - 1, cd.CAPACITY, cd.CAPACITY + 1])
def test_batches_around_the_buffer_capacity(n):
    arm = irb120_distributed()
    c = shared("distributed")
    rng = np.random.default_rng(n)
    q, qd, qdd = (rng.uniform(-3, 3, (n, 3)) for _ in range(3))
    tau = c.inverse_dynamics(q, qd, qdd)
    close(tau, ne.inverse_dynamics(arm, q, qd, qdd))
    close(c.mass_matrix(q), ne.mass_matrix(arm, q))
    close(c.forward_dynamics(q, qd, tau), qdd, 1e-11)


def test_views_other_dtypes_and_sequences_give_the_same_numbers():
    c = shared("point_mass")
    q, qd, qdd = Q[:7], QD[:7], QDD[:7]
    want = c.inverse_dynamics(q, qd, qdd)
    wide = np.concatenate([q, qd, qdd], axis=1)                     # strided (7, 3) views
    fortran = [np.asfortranarray(a) for a in (q, qd, qdd)]
    backwards = [a[::-1] for a in (q, qd, qdd)]
    np.testing.assert_array_equal(c.inverse_dynamics(wide[:, :3], wide[:, 3:6], wide[:, 6:]), want)
    np.testing.assert_array_equal(c.inverse_dynamics(*fortran), want)
    np.testing.assert_array_equal(c.inverse_dynamics(*backwards), want[::-1])
    column = Q[:3, 0]                                               # a strided single state
    assert not column.flags.c_contiguous
    np.testing.assert_array_equal(c.gravity_torques(column), c.gravity_torques(column.copy()))
    np.testing.assert_array_equal(c.gravity_torques(column), c.gravity_torques(list(column)))
    ints = np.array([1, -2, 3])
    np.testing.assert_array_equal(c.bias_terms(ints, ints), c.bias_terms([1.0, -2.0, 3.0],
                                                                        (1.0, -2.0, 3.0)))
    np.testing.assert_array_equal(c.mass_matrix(Q[0].astype(np.float32)),
                                  c.mass_matrix(Q[0].astype(np.float32).astype(float)))
    empty = np.zeros((0, 3))
    assert c.inverse_dynamics(empty, empty, empty).shape == (0, 3)
    assert c.mass_matrix(empty).shape == (0, 3, 3)
    # results are fresh arrays, not views of the library's buffer
    first = c.inverse_dynamics(Q[0], QD[0], QDD[0])
    kept = first.copy()
    c.inverse_dynamics(Q[1], QD[1], QDD[1])
    first += 1.0
    np.testing.assert_array_equal(c.inverse_dynamics(Q[0], QD[0], QDD[0]), kept)


def test_objects_of_one_arm_and_of_two_arms_interleave():
    point, distributed = irb120_point_mass(), irb120_distributed()
    a, b = cd.CompiledDynamics(point), cd.CompiledDynamics(point)
    for k in range(5):
        for c, arm in ((a, point), (shared("distributed"), distributed), (b, point)):
            close(c.inverse_dynamics(Q[k], QD[k], QDD[k]),
                  ne.inverse_dynamics(arm, Q[k], QD[k], QDD[k]))
            close(c.mass_matrix(Q[k:k + 3]), ne.mass_matrix(arm, Q[k:k + 3]))


@pytest.mark.parametrize("batch", [None, 1, 5])
@pytest.mark.parametrize("position", [0, 1, 2])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_input_is_named_and_nothing_is_evaluated(batch, position, bad):
    c = shared("point_mass")
    shape = (3,) if batch is None else (batch, 3)
    xs = [np.zeros(shape), np.zeros(shape), np.zeros(shape)]
    xs[position][..., 1] = bad
    out = c._outs["fd"]
    out[:8] = 12345.0                       # a sentinel in the output buffer
    with pytest.raises(ValueError, match=rf"^{('q', 'qd', 'tau')[position]} must be finite"):
        c.forward_dynamics(*xs)
    np.testing.assert_array_equal(out[:8], 12345.0)
    names = ("q", "qd", "qdd")
    with pytest.raises(ValueError, match=rf"^{names[position]} must be finite"):
        c.inverse_dynamics(*xs)
    if position == 0:
        with pytest.raises(ValueError, match="^q must be finite"):
            c.mass_matrix(xs[0])


@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros(4), np.zeros((3, 1)), np.zeros((2, 3, 3)),
                                 np.zeros((4, 2)), np.zeros(()), [0.0, 1.0], 1.0])
def test_wrong_shapes_are_named(bad):
    c = shared("point_mass")
    with pytest.raises(ValueError, match="^qd must have shape"):
        c.bias_terms(np.zeros(3), bad)
    with pytest.raises(ValueError, match="^q must have shape"):
        c.gravity_torques(bad)


def test_non_numeric_inputs_are_named():
    c = shared("point_mass")
    with pytest.raises(TypeError, match="qdd"):
        c.inverse_dynamics(np.zeros(3), np.zeros(3), np.array(["a", "b", "c"]))
    with pytest.raises(TypeError, match="^q must"):
        c.mass_matrix(np.array([{}, 1.0, 2.0], dtype=object))
    with pytest.raises(ValueError, match="^q must be finite"):     # None converts to NaN
        c.mass_matrix(np.array([None, 1.0, 2.0], dtype=object))


def test_large_finite_inputs_are_not_refused():
    """Finite inputs near the float64 limit pass (the check is on the exponent bits, not on a sum
    that could overflow); the values then overflow inside the dynamics, as on the checked path."""
    c = shared("distributed")
    q, qd = np.array([0.1, 1e300, -0.2]), np.array([1e200, 0.0, 1.0])
    got = c.bias_terms(q, qd)
    np.testing.assert_array_equal(got, c.bias_terms(list(q), list(qd)))
    assert not np.isfinite(got).all()


def test_the_closed_loop_takes_the_buffered_path(monkeypatch):
    A, B, C = DOUBLE_INTEGRATOR
    K = state_feedback_gain(A, B, [-1 + 1j, -1 - 1j])
    obs = full_order_observer(A, B, C, [-5.0, -5.0])
    loop = ClosedLoop(irb120_distributed(), irb120_point_mass(), K, obs,
                      np.radians([40.0, 10.0, -30.0]))

    def checked(*_args):
        raise AssertionError("the closed loop left the buffered path")

    for dyn in (loop._plant_dyn, loop._model_dyn):
        monkeypatch.setattr(dyn, "_call", checked)
    s = np.random.default_rng(5).normal(size=12)
    q, qd, z = s[:3], s[3:6], s[6:].reshape(3, 2)
    x_hat, v, tau = loop.control(q, z)
    close(tau, ne.inverse_dynamics(irb120_point_mass(), x_hat[:, 0], x_hat[:, 1], v))
    close(loop.rhs(0.0, s)[3:6], ne.forward_dynamics(irb120_distributed(), q, qd, tau))


def test_batches_of_states_take_the_buffered_path(monkeypatch):
    """A C-contiguous float64 ``(B, 3)`` batch (B <= CAPACITY) of every function, with one, two
    and three inputs, is evaluated in the library's buffer, never by the checked ``_call``, and
    gives the numpy reference's numbers."""
    arm = irb120_distributed()
    c = cd.CompiledDynamics(arm)
    calls = []
    monkeypatch.setattr(c, "_call", lambda name, xs: calls.append(name) or cd.CompiledDynamics
                        ._call(c, name, xs))
    q, qd, qdd = Q[:6].copy(), QD[:6].copy(), QDD[:6].copy()
    tau = ne.inverse_dynamics(arm, q, qd, qdd)
    close(c.mass_matrix(q), ne.mass_matrix(arm, q))
    close(c.gravity_torques(q), ne.gravity_torques(arm, q))
    close(c.bias_terms(q, qd), ne.bias_terms(arm, q, qd))
    close(c.inverse_dynamics(q, qd, qdd), tau)
    close(c.forward_dynamics(q, qd, tau), qdd, 1e-11)
    assert calls == []
    c.mass_matrix(list(q))                      # a list does go through the checked path
    assert calls == ["mass"]
