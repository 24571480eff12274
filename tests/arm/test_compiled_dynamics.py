"""The compiled Newton-Euler route against the numpy reference, Pinocchio and Drake."""

import warnings

import numpy as np
import pinocchio as pin
import pytest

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


def test_build_is_cached_by_source_hash(tmp_path, monkeypatch):
    monkeypatch.setenv("FTCBOOK_CASADI_CACHE", str(tmp_path))
    cc = cd.compiler()
    lib = cd.build("int ftc_answer(void) { return 42; }\n", cc)
    assert lib.parent == tmp_path and lib.exists()
    assert cd.build("int ftc_answer(void) { return 42; }\n", cc) == lib
    assert cd.build("int ftc_answer(void) { return 43; }\n", cc) != lib
    with pytest.raises(RuntimeError, match="failed"):
        cd.build("this is not C", cc)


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
    fast = simulate(*args, t_final=5.0, n_samples=51)
    monkeypatch.setattr(cd, "compiler", lambda: None)
    monkeypatch.setattr(cd, "_COMPILED", {})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        slow_loop = ClosedLoop(plant, model, K, obs, args[-1])
        slow = simulate(*args, t_final=5.0, n_samples=51)
    assert isinstance(slow_loop._plant_dyn, cd.NumpyDynamics)
    close(fast_rhs, np.array([slow_loop.rhs(0.0, s) for s in states]))
    for name in ("q", "qd", "q_hat", "qd_hat", "tau"):
        close(getattr(fast, name), getattr(slow, name), 1e-6)
