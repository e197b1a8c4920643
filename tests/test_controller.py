"""The law ``NAME_osc`` is a controller: the plant's task acceleration under its torque
is the commanded one, whatever the posture torque, and it costs less than the
functions it replaces called one after the other."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import FRAMES, ROBOTS, assert_law_gives_commanded_acceleration

SAMPLES = 200


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("robot", ROBOTS)
def test_osc_torque_produces_the_commanded_task_acceleration(generator, robot, frame):
    assert_law_gives_commanded_acceleration(generator.example(robot, frame), SAMPLES, 21)


@pytest.mark.parametrize("robot", ROBOTS)
def test_posture_torque_leaves_the_task_acceleration_unchanged(generator, robot):
    g = generator.example(robot)
    rng = np.random.default_rng(22)
    q = g.reference.random_configuration(rng)
    qd = rng.normal(size=g.library.nv)
    a_des = rng.normal(size=g.library.task_dim)
    ref = g.reference.values(q, qd)
    _, (without,) = g.library.call("osc", q, qd, a_des, np.zeros(g.library.nv))
    for _ in range(10):
        _, (tau,) = g.library.call("osc", q, qd, a_des, rng.normal(size=g.library.nv) * 50.0)
        if g.library.nv > g.library.task_dim:
            assert not np.allclose(tau, without)  # the posture torque acts in the null space
        else:  # a square Jacobian leaves no null space: the posture torque drops out exactly
            np.testing.assert_array_equal(tau, without)
        np.testing.assert_allclose(ref.task_acceleration(tau), ref.task_acceleration(without), atol=1e-8)


@pytest.mark.parametrize("robot", ROBOTS)
def test_osc_at_zero_posture_torque_is_jtf_of_the_task_force(generator, robot):
    g = generator.example(robot)
    rng = np.random.default_rng(23)
    for _ in range(20):
        q = g.reference.random_configuration(rng)
        qd = rng.normal(size=g.library.nv)
        a_des = rng.normal(size=g.library.task_dim)
        rc, (lam, mu, p) = g.library.call("dynamics", q, qd)
        if rc != 0:
            continue
        _, (expected,) = g.library.call("jtf", q, lam @ a_des + mu + p)
        _, (tau,) = g.library.call("osc", q, qd, a_des, np.zeros(g.library.nv))
        np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


@pytest.mark.parametrize("robot", ROBOTS)
def test_osc_costs_fewer_operations_than_dynamics_and_jtf(generator, robot):
    ops = {k: e["ops"] for k, e in generator.example(robot).package.manifest["functions"].items()}
    assert ops["osc"] < ops["dynamics"] + ops["jtf"], ops
    assert ops["osc_damped"] < ops["dynamics_damped"] + ops["jtf"], ops


def test_osc_reports_a_singular_pose_and_the_damped_law_stays_finite(generator):
    g = generator.example("ur5")
    q = np.zeros(6)  # UR5 at zero: the elbow is stretched out
    args = (q, np.ones(6), np.ones(6), np.ones(6))
    rc, (tau,) = g.library.call("osc", *args)
    assert rc == 1 and np.all(np.isnan(tau))
    rc, (tau,) = g.library.call("osc_damped", *args, 1e-3)
    assert rc == 0 and np.all(np.isfinite(tau))


@pytest.mark.parametrize("robot", ROBOTS)
def test_every_output_entry_is_written(generator, robot):
    """A structural zero (of the Jacobian, the pose) is written too, not left as it was."""
    g = generator.example(robot)
    rng = np.random.default_rng(24)
    q = g.reference.random_configuration(rng)
    inputs = {"q": q, "qd": rng.normal(size=g.library.nv), "f": rng.normal(size=g.library.task_dim),
              "a_des": rng.normal(size=g.library.task_dim), "tau0": rng.normal(size=g.library.nv), "damping": 1e-3}
    for key, entry in g.package.manifest["functions"].items():
        args = [inputs[a["name"]] for a in entry["arguments"] if a["direction"] == "in"]
        _, outputs = g.library.call(key, *args)
        for out in outputs:
            assert not np.any(out == -12345.0), key  # GeneratedLibrary's fill value
