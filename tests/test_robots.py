"""The robots of example-robot-data and random chains of every joint kind, against Pinocchio.

Default run: every robot in the world frame, and every feature (joint kinds, task
subspaces, tip offset, armature) at least once in both frames. ``-m full`` adds
the local frame for every robot and the long random chains.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from osc_codegen.catalog import parse_task
from osc_codegen.examples import EXAMPLES
from osc_codegen.model import RobotSpec

from helpers import ROBOTS, assert_matches_pinocchio
from urdfs import random_chain

SAMPLES = 200
# The robots with several task frames run in test_several_frames.py.
OTHERS = [name for name, example in EXAMPLES.items()
          if name not in ROBOTS and not example.more_tips and not example.contacts]
#: Tiago with every branch free (48 joints) costs a minute and a quarter; its tree is checked by
#: baxter_free_branches and pr2_free_branches by default, and it under -m full.
SLOW = ("tiago_free_branches",)


def _assert_matches(g, samples=SAMPLES, seed=0):
    return assert_matches_pinocchio(g, samples, seed)


@pytest.mark.parametrize("robot", [pytest.param(r, marks=pytest.mark.full) if r in SLOW else r for r in OTHERS])
def test_robot_matches_pinocchio(generator, robot):
    _assert_matches(generator.example(robot, "world", "-O1"))


@pytest.mark.full
@pytest.mark.parametrize("robot", OTHERS)
def test_robot_matches_pinocchio_in_the_local_frame(generator, robot):
    _assert_matches(generator.example(robot, "local", "-O1"))


def test_continuous_joints_take_one_angle_each(generator):
    g = generator.example("kinova", "world", "-O1")
    kinds = g.package.manifest["joint_kinds"]
    assert kinds.count("continuous") == 3 and g.library.nq == 6
    assert g.robot.reference.nq == 9  # Pinocchio stores (cos, sin) for each of them


def test_prismatic_torso_moves_the_arm(generator):
    g = generator.example("tiago", "world", "-O1")
    assert g.package.manifest["joint_kinds"][0] == "prismatic"
    rc0, (lam0,) = g.library.call("lambda", np.r_[0.0, np.full(7, 0.4)])
    rc1, (lam1,) = g.library.call("lambda", np.r_[0.3, np.full(7, 0.4)])
    assert rc0 == rc1 == 0 and np.allclose(lam0, lam1, rtol=1e-12)  # Λ does not depend on a base slide


@pytest.mark.parametrize("frame", ["world", "local"])
def test_tip_offset_matches_pinocchio(generator, frame):
    offset = (0.02, -0.01, 0.05, 0.3, -0.2, 0.7)
    spec = replace(EXAMPLES["panda"].spec(), tip_offset=offset)
    g = generator.spec(spec, frame, f"panda_offset_{frame}", optimisation="-O1")
    assert g.package.manifest["tip_offset"] == list(offset)
    _assert_matches(g, 100, seed=1)


@pytest.mark.parametrize("frame", ["world", "local"])
def test_position_task_matches_pinocchio(generator, frame):
    g = generator.spec(EXAMPLES["ur5"].spec(), frame, f"ur5_position_{frame}", parse_task("position"), "-O1")
    assert g.library.task_dim == 3
    _assert_matches(g, 100, seed=2)


def test_orientation_task_matches_pinocchio_in_the_world_frame(generator):
    # The rotation block alone: the factor works in the last body's axes (taskspace.TipBasis)
    # and R̂ is the one block of the angular rows.
    g = generator.spec(EXAMPLES["ur5"].spec(), "world", "ur5_orientation_world", parse_task("orientation"), "-O1")
    assert g.library.task_dim == 3
    _assert_matches(g, 100, seed=4)


def test_armature_changes_lambda_and_matches_pinocchio(generator):
    joints = [f"panda_joint{i}" for i in range(1, 8)]
    armature = tuple((j, 0.1 + 0.02 * k) for k, j in enumerate(joints))
    g = generator.spec(replace(EXAMPLES["panda"].spec(), armature=armature), "world", "panda_armature",
                       optimisation="-O1")
    _assert_matches(g, 100, seed=3)
    plain = generator.example("panda")
    q = np.array([0.1, -0.4, 0.2, -2.0, 0.3, 1.6, 0.5])
    _, (with_rotors,) = g.library.call("lambda", q)
    _, (without,) = plain.library.call("lambda", q)
    assert np.linalg.norm(with_rotors - without) > 1e-2 * np.linalg.norm(without)


RANDOM_CHAINS = [
    (2, 41, "z,rx", ("revolute", "prismatic")),
    (5, 42, "x,y,z,rz", ("prismatic", "revolute", "continuous")),
    (9, 43, "all", ("revolute", "continuous", "prismatic")),
    (16, 44, "all", ("revolute", "prismatic", "revolute", "continuous")),
]


@pytest.mark.parametrize("n,seed,task,kinds,frame", [
    pytest.param(*chain, frame, marks=pytest.mark.full) if (chain[0], frame) == (16, "local") else (*chain, frame)
    for chain in RANDOM_CHAINS for frame in ("world", "local")])  # the longest chain's local frame: -m full
def test_random_chain_of_mixed_joints_matches_pinocchio(generator, tmp_path_factory, n, seed, task, kinds, frame):
    urdf = tmp_path_factory.mktemp("random") / f"chain{n}.urdf"
    urdf.write_text(random_chain(n, seed=seed, kinds=kinds, name=f"mixed{n}"))
    g = generator.spec(RobotSpec(urdf, "tip"), frame, f"mixed{n}_{frame}", parse_task(task), "-O1")
    assert set(g.package.manifest["joint_kinds"]) <= set(kinds)
    _assert_matches(g, 100, seed=seed)


@pytest.mark.full
def test_thirty_joint_chain_matches_pinocchio(generator, tmp_path_factory):
    urdf = tmp_path_factory.mktemp("random") / "chain30.urdf"
    urdf.write_text(random_chain(30, seed=45, kinds=("revolute", "prismatic", "continuous"), name="mixed30"))
    _assert_matches(generator.spec(RobotSpec(urdf, "tip"), "world", "mixed30", optimisation="-O0"), 50, seed=45)
