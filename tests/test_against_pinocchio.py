"""Every generated function against Pinocchio, at many random configurations.

Measure: relative error of one call, Frobenius norm of the difference
over that of Pinocchio's value; at most 1e-9 wherever cond(Ω) ≤ 1e6. Beyond
that, the error is allowed to grow as cond(Ω)·ε, and is checked as such.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from osc_codegen.catalog import FUNCTIONS
from osc_codegen.verify import compare_with_reference, relative_error

from helpers import FRAMES, ROBOTS, TOLERANCE

SAMPLES = 500
EPS = np.finfo(float).eps


@functools.lru_cache(maxsize=None)
def _comparison(generator, robot, frame):
    g = generator.example(robot, frame)
    return compare_with_reference(g.library, g.reference, SAMPLES, seed=2)


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("key", [f.key for f in FUNCTIONS if not f.needs_contacts])  # wbc: test_legged.py
def test_function_matches_pinocchio(generator, robot, frame, key):
    result = _comparison(generator, robot, frame)
    assert result.samples == SAMPLES
    assert result.samples - result.ill_conditioned >= 0.8 * SAMPLES  # the check covers most poses
    assert result.failed_calls.get(key, 0) == 0
    assert result.max_error[key] <= TOLERANCE, f"{robot} {frame} {key}: {result.max_error[key]:.3e}"


@pytest.mark.parametrize("robot", ROBOTS)
def test_ill_conditioned_poses_stay_within_cond_times_eps(generator, robot):
    g = generator.example(robot)
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(2000):
        q = g.reference.random_configuration(rng)
        ref = g.reference.values(q, np.zeros(g.library.nv))
        cond = np.linalg.cond(ref.omega)
        if cond <= 1e6:
            continue
        rc, (lam,) = g.library.call("lambda", q)
        if rc != 0:
            continue
        checked += 1
        assert relative_error(lam, ref.lambda_) <= 100 * cond * EPS
        assert np.linalg.norm(lam @ ref.omega - np.eye(6)) <= 100 * cond * EPS
    assert checked >= 5


def test_unaligned_and_negative_axes_match_pinocchio(generator, tmp_path):
    from osc_codegen.model import RobotSpec

    from urdfs import random_chain

    urdf = tmp_path / "chain.urdf"
    urdf.write_text(random_chain(8, seed=11))
    for frame in FRAMES:
        g = generator.spec(RobotSpec(urdf, "tip"), frame, f"random8_{frame}")
        result = compare_with_reference(g.library, g.reference, 200, seed=4)
        assert result.samples - result.ill_conditioned >= 150
        assert not result.failed_calls
        assert max(result.max_error.values()) <= TOLERANCE, result.max_error


def test_joint_locked_on_the_chain_is_welded_at_its_value(generator):
    from osc_codegen.examples import EXAMPLES
    from osc_codegen.model import RobotSpec

    base = EXAMPLES["panda"].spec()
    spec = RobotSpec(base.urdf, base.tip, base.locks + (("panda_joint7", 0.4),))
    g = generator.spec(spec, "world", "panda_joint7_locked")
    assert g.library.nq == 6
    assert ("panda_joint7", 0.4) in g.robot.chain.locked
    result = compare_with_reference(g.library, g.reference, 200, seed=5)
    assert not result.failed_calls
    assert max(result.max_error.values()) <= TOLERANCE, result.max_error


def test_branch_off_the_chain_is_locked_and_its_mass_carried(generator, tmp_path):
    import pinocchio as pin

    from osc_codegen.model import RobotSpec

    from urdfs import random_chain, with_branch

    urdf = tmp_path / "branched.urdf"
    urdf.write_text(with_branch(random_chain(6, seed=12), kind="continuous"))
    g = generator.spec(RobotSpec(urdf, "tip"), "world", "branched")
    assert g.library.nq == 6 and ("side_joint", 0.0) in g.robot.chain.locked
    full = pin.buildModelFromUrdf(str(urdf))
    assert g.robot.chain.links[0].mass == pytest.approx(full.inertias[1].mass + 2.0)
    result = compare_with_reference(g.library, g.reference, 200, seed=6)
    assert max(result.max_error.values()) <= TOLERANCE, result.max_error


def test_custom_gravity_matches_pinocchio(generator):
    from osc_codegen.examples import EXAMPLES
    from osc_codegen.model import RobotSpec

    base = EXAMPLES["ur5"].spec()
    g = generator.spec(RobotSpec(base.urdf, base.tip, base.locks, (1.0, -2.0, -9.0)), "local", "ur5_tilted")
    result = compare_with_reference(g.library, g.reference, 100, seed=7)
    assert max(result.max_error.values()) <= TOLERANCE, result.max_error


def test_zero_gravity_gives_zero_gravity_force(generator):
    from osc_codegen.examples import EXAMPLES
    from osc_codegen.model import RobotSpec

    base = EXAMPLES["panda"].spec()
    g = generator.spec(RobotSpec(base.urdf, base.tip, base.locks, (0.0, 0.0, 0.0)), "world", "panda_nog")
    rng = np.random.default_rng(8)
    for _ in range(20):
        rc, (p,) = g.library.call("gravity", g.reference.random_configuration(rng))
        assert rc == 0 and np.all(p == 0.0)


@pytest.mark.parametrize("robot", ROBOTS)
def test_snapped_angles_save_operations_and_stay_within_tolerance(generator, robot):
    from dataclasses import replace

    from osc_codegen.catalog import GenerationOptions
    from osc_codegen.examples import EXAMPLES
    from osc_codegen.functions import build_functions
    from osc_codegen.model import load_robot

    spec = EXAMPLES[robot].spec()
    snapped = generator.spec(replace(spec, snap_tolerance=1e-9), "world", f"{robot}_snapped")
    ops = {k: e["ops"] for k, e in snapped.package.manifest["functions"].items()}
    default_ops = {k: e["ops"] for k, e in generator.example(robot).package.manifest["functions"].items()}
    as_pinocchio = {b.spec.key: b.ops for b in build_functions(
        load_robot(replace(spec, snap_tolerance=0.0)).chain, GenerationOptions(), robot)}
    # Panda's right angles are exact by default already (round-off), UR5's truncated pi is not.
    assert sum(ops.values()) < sum(as_pinocchio.values())
    assert all(ops[k] <= default_ops[k] for k in ("lambda", "coriolis", "gravity", "dynamics", "osc")), ops
    # The reference is Pinocchio's unsnapped model: this measures what snapping changes, which
    # grows as cond(Ω) times the change (UR5's truncated pi moves entries by 4.9e-12: up to
    # 1e-9 relative at cond 1e6), hence the tighter conditioning bound here.
    result = compare_with_reference(snapped.library, snapped.reference, 200, seed=10, cond_max=1e5)
    assert not result.failed_calls
    assert max(result.max_error.values()) <= TOLERANCE, result.max_error
