"""Free branches (--free-branches) and a floating base (--floating-base), against Pinocchio.

The example robots of both kinds run in test_robots.py; here: random trees, a URDF
floating root joint, the coordinate layout, and the refusals.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from osc_codegen.catalog import parse_task
from osc_codegen.cli import main
from osc_codegen.errors import ModelError
from osc_codegen.examples import EXAMPLES
from osc_codegen.model import RobotSpec, load_robot

from helpers import assert_matches_pinocchio
from urdfs import random_chain, random_tree, with_branch


def _assert_matches(g, samples=100, seed=0):
    return assert_matches_pinocchio(g, samples, seed)


RANDOM_TREES = [
    (9, 51, "all", ("revolute", "prismatic"), False),
    (12, 52, "x,y,z,rz", ("revolute", "continuous", "prismatic"), True),
]


@pytest.mark.parametrize("frame", ["world", "local"])
@pytest.mark.parametrize("n,seed,task,kinds,floating", RANDOM_TREES)
def test_random_tree_with_free_branches_matches_pinocchio(generator, tmp_path_factory, n, seed, task, kinds,
                                                          floating, frame):
    urdf = tmp_path_factory.mktemp("tree") / f"tree{n}.urdf"
    urdf.write_text(random_tree(n, seed, kinds, name=f"tree{n}", floating_root=floating))
    spec = RobotSpec(urdf, "tip", free_branches=True, floating_base=floating)
    g = generator.spec(spec, frame, f"tree{n}_{frame}", parse_task(task), "-O1")
    assert g.package.manifest["free_branches"], "the random tree has no branch off the chain"
    assert g.library.nv == n + (6 if floating else 0)
    _assert_matches(g, seed=seed)


def test_free_branch_joints_follow_the_chain_in_q(generator):
    g = generator.example("baxter_free_branches", "world", "-O1")
    manifest, chain = g.package.manifest, g.robot.chain
    path = [link.joint for link in chain.links[:len(chain.path)]]
    assert manifest["joints"] == path + manifest["free_branches"]
    assert path == ["left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"]
    assert {"right_s0", "head_pan"} <= set(manifest["free_branches"])
    rng = np.random.default_rng(5)
    q = g.reference.random_configuration(rng)
    _, (J,) = g.library.call("jacobian", q)
    _, (tau,) = g.library.call("jtf", q, rng.normal(size=6))
    branch = slice(len(path), None)
    assert np.all(J[:, branch] == 0.0) and np.all(tau[branch] == 0.0)


def test_free_branch_on_the_chain_changes_lambda(generator, tmp_path_factory):
    urdf = tmp_path_factory.mktemp("branch") / "branch.urdf"
    urdf.write_text(with_branch(random_chain(4, seed=7), kind="revolute"))
    position = parse_task("position")
    free = generator.spec(RobotSpec(urdf, "tip", free_branches=True), "world", "branch_free", position, "-O1")
    locked = generator.spec(RobotSpec(urdf, "tip"), "world", "branch_locked", position, "-O1")
    assert free.package.manifest["free_branches"] == ["side_joint"]
    q = np.array([0.3, -0.5, 0.7, 0.2])
    _, (lam_free,) = free.library.call("lambda", np.r_[q, 0.4])
    _, (lam_locked,) = locked.library.call("lambda", q)
    assert np.linalg.norm(lam_free - lam_locked) > 1e-3 * np.linalg.norm(lam_locked)
    _assert_matches(free, 50, seed=7)


def test_urdf_floating_root_joint_is_the_floating_base(generator, tmp_path_factory):
    urdf = tmp_path_factory.mktemp("floating") / "floating.urdf"
    urdf.write_text(random_tree(5, 53, ("revolute", "prismatic"), name="floating5", floating_root=True, path=5))
    g = generator.spec(RobotSpec(urdf, "tip"), "world", "floating5", optimisation="-O1")
    assert g.package.manifest["floating_base"] == "base_free"
    assert (g.library.nq, g.library.nv) == (5 + 7, 5 + 6)
    _assert_matches(g, 50, seed=53)
    same = load_robot(RobotSpec(urdf, "tip", floating_base=True))
    assert same.chain == g.robot.chain  # --floating-base on a floating root adds nothing


def test_floating_base_quaternion_of_any_norm_is_normalised(generator):
    g = generator.example("b1_z1", "world", "-O1")
    assert (g.library.nq, g.library.nv) == (13, 12)
    rng = np.random.default_rng(9)
    q, qd = g.reference.random_configuration(rng), rng.normal(size=12)
    scaled = q.copy()
    scaled[3:7] *= 3.7
    for key, args in (("dynamics", (qd,)), ("pose", ()), ("jacobian", ())):
        _, unit = g.library.call(key, q, *args)
        _, other = g.library.call(key, scaled, *args)
        for a, b in zip(unit, other):
            assert np.allclose(a, b, rtol=1e-12, atol=1e-12), key


def test_floating_base_falls_with_gravity(generator):
    """With nothing holding it, the whole robot falls: p is Λ times the tip's gravity,
    and joint_gravity's base wrench carries the robot's weight."""
    g = generator.example("b1_z1", "world", "-O1")
    q = g.reference.random_configuration(np.random.default_rng(10))
    _, (lam,) = g.library.call("lambda", q)
    _, (p,) = g.library.call("gravity", q)
    gravity = np.r_[0.0, 0.0, -9.81, 0.0, 0.0, 0.0]
    assert np.allclose(p, -lam @ gravity, rtol=1e-9, atol=1e-9)
    _, (tau_g,) = g.library.call("joint_gravity", q)
    mass = sum(inertia.mass for inertia in g.robot.reference.inertias)
    x, y, z, w = q[3:7]
    R_base = pin.Quaternion(w, x, y, z).toRotationMatrix()
    assert np.allclose(R_base @ tau_g[0:3], [0.0, 0.0, 9.81 * mass], rtol=1e-9)


def test_mimic_joint_on_a_free_branch_is_refused(capsys):
    code = main(["--example", "baxter", "--free-branches", "--out", "/nonexistent/never"])
    err = capsys.readouterr().err
    assert code == 1 and "l_gripper_r_finger_joint" in err and "mimic" in err and "--lock" in err


def test_locking_the_floating_base_is_refused():
    spec = replace(EXAMPLES["b1_z1"].spec(), locks=(("root_joint", None),))
    with pytest.raises(ModelError, match="root_joint.*floating base"):
        load_robot(spec)


def test_naive_route_refuses_a_floating_base(capsys, tmp_path):
    code = main(["--example", "b1_z1", "--algorithm", "naive", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 1 and "floating base" in err and not (tmp_path / "out").exists()
