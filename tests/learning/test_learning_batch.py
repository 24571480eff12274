"""Many FBE loops at once (`batch.learn_many`) against the scalar loop, value for value."""

import dataclasses

import numpy as np
import pytest

from ftcbook.arm.parameters import irb120_point_mass
from ftcbook.learning import batch, study
from ftcbook.learning import feedback_error_learning as fel
from ftcbook.learning.cmac import CMAC

SETUP = study.Setup(duration=4.0, period=4.0, levels=120, state_levels=20, t_step=2.0)


def mixed_loops():
    """Unit-mass loops of every role and of two tilings, and the arm joint's two inputs."""
    joint = fel.arm_joint(irb120_point_mass())
    m22 = joint.params["inertia"]
    arm_ref = SETUP.reference(amplitude=0.5, period=2.0)
    loops = []
    for s in (SETUP, dataclasses.replace(SETUP, n_a=3, alpha=0.35)):
        loops += [s.case(role) for role in study.Setup.ROLES]
        loops.append((s.controller(s.reference(), inputs="state"), None))
        loops += [(s.controller(arm_ref, inputs=f, plant=joint, kp=16 * m22, kv=5.6 * m22), None)
                  for f in ("time", "state")]
    return loops


def test_batch_equals_the_scalar_loop_value_for_value():
    serial, together = mixed_loops(), mixed_loops()
    want = [c.learn(5, y0=y0, snapshots=(2, 5)) for c, y0 in serial]
    got = batch.learn_many([c for c, _ in together], 5, [y for _, y in together],
                           snapshots=(2, 5))
    for (cs, _), (cb, _), a, b in zip(serial, together, want, got, strict=True):
        assert b.status == a.status == "completed"
        np.testing.assert_array_equal(b.rms_error, a.rms_error)
        np.testing.assert_array_equal(b.peak_xa, a.peak_xa)
        np.testing.assert_array_equal(b.peak_xq, a.peak_xq)
        for i in (2, 5):
            for f in ("y", "x_a", "x_q"):
                np.testing.assert_array_equal(getattr(b.snapshots[i], f),
                                              getattr(a.snapshots[i], f))
        np.testing.assert_array_equal(cb.cmac.weights, cs.cmac.weights)
        assert cb.iteration == cs.iteration == 5


def test_a_diverging_loop_stops_alone_at_the_scalar_loop_pass():
    def loops():
        ref = SETUP.reference()
        wild = SETUP.controller(ref)
        wild.alpha = 400.0  # h alpha n_a = 24: every pass multiplies the weights
        return [wild, SETUP.controller(ref)]

    serial, together = loops(), loops()
    want = [c.learn(30) for c in serial]
    got = batch.learn_many(together, 30)
    assert want[0].status == got[0].status == "diverged"
    assert got[0].diverged_at == want[0].diverged_at
    np.testing.assert_array_equal(got[0].rms_error, want[0].rms_error)
    assert got[1].status == "completed"
    np.testing.assert_array_equal(got[1].rms_error, want[1].rms_error)


def test_snapshots_may_differ_per_loop():
    loops = [SETUP.case("matched")[0], SETUP.case("step")[0]]
    got = batch.learn_many(loops, 3, snapshots=[(1,), (2, 3)])
    assert set(got[0].snapshots) == {1} and set(got[1].snapshots) == {2, 3}
    with pytest.raises(ValueError, match="one sequence per controller"):
        batch.learn_many([SETUP.case("matched")[0]], 1, snapshots=[(1,), (2,)])


def test_hashed_cmac_with_collisions_is_trained_like_the_scalar_loop():
    # A 30-weight hash table for a 3-input CMAC: tiles collide, so one step may add twice.
    ref = SETUP.reference()
    x = ref.state_inputs()

    def loop():
        cmac = CMAC(x.min(0) - 0.1, x.max(0) + 0.1, 10, 4, hash_size=30)
        return fel.FBEController(fel.unit_mass(), ref, cmac, 2.0, 2.0, 0.5, inputs="state")

    a, b = loop(), loop()
    assert not a._fast  # collisions present
    want, got = a.learn(3), batch.learn_many([b], 3)[0]
    np.testing.assert_allclose(got.rms_error, want.rms_error, rtol=1e-12)
    np.testing.assert_allclose(b.cmac.weights, a.cmac.weights, rtol=1e-12, atol=1e-15)


def test_bad_batches_are_refused():
    ref = SETUP.reference()
    good = SETUP.controller(ref)
    coarse = dataclasses.replace(SETUP, h=0.04)
    with pytest.raises(ValueError, match="at least one"):
        batch.learn_many([], 1)
    with pytest.raises(ValueError, match="needs h ="):
        batch.learn_many([good, coarse.controller(coarse.reference())], 1)
    with pytest.raises(ValueError, match="share a CMAC"):
        batch.learn_many([good, fel.FBEController(fel.unit_mass(), ref, good.cmac, 1, 1, 1)], 1)
    plain = fel.Plant("no arrays", lambda p, v, x: x, lambda p, v, a: a)
    with pytest.raises(ValueError, match="vector_accel"):
        batch.learn_many([fel.FBEController(plain, ref, CMAC(0, ref.duration, 40, 4), 1, 1,
                                            1)], 1)
    with pytest.raises(ValueError, match="y0s\\[0\\] must be a finite"):
        batch.learn_many([good], 1, [[np.nan, 0.0]])
    with pytest.raises(ValueError, match="one start per controller"):
        batch.learn_many([good], 1, [None, None])
    with pytest.raises(ValueError, match="positive integer"):
        batch.learn_many([good], True)
    with pytest.raises(ValueError, match="n_iterations"):
        batch.learn_many([good], 0)


def test_plants_accelerate_alike_on_arrays():
    pend = fel.pendulum(2.0, 10.0, 0.3)
    p, v, x = np.linspace(-1, 1, 5), np.linspace(2, -2, 5), np.linspace(0, 4, 5)
    want = [pend.accel(a, b, c) for a, b, c in zip(p, v, x, strict=True)]
    np.testing.assert_allclose(pend.vector_accel(p, v, x), want, rtol=1e-15)
    np.testing.assert_array_equal(fel.unit_mass().vector_accel(p, v, x), x)
