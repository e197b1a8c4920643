"""MJCF input: where Pinocchio's MJCF parser reads the file, it works like a URDF.

The arm is Panda from example-robot-data, turned into MJCF by MuJoCo's own URDF
importer (the ``mujoco`` package from PyPI): mujoco-menagerie's PyPI package only
downloads its robots from GitHub at first use, which neither CI nor these
machines can reach.
"""

from __future__ import annotations

import numpy as np
import pytest

from helpers import assert_matches_pinocchio
from osc_codegen.cli import main
from osc_codegen.examples import EXAMPLES
from osc_codegen.catalog import parse_task
from osc_codegen.model import RobotSpec, list_frames
from urdfs import FLOATING_MJCF, mjcf_from_urdf

PANDA_LOCKS = (("panda_finger_joint1", None), ("panda_finger_joint2", None))


@pytest.fixture(scope="module")
def panda_mjcf(tmp_path_factory):
    path = tmp_path_factory.mktemp("mjcf") / "panda.xml"
    mjcf_from_urdf(EXAMPLES["panda"].spec().urdf.read_text(), path)
    return path


def _assert_matches(g, samples=100, seed=0):
    return assert_matches_pinocchio(g, samples, seed)


@pytest.mark.parametrize("frame", ["world", "local"])
def test_mjcf_arm_matches_pinocchio(generator, panda_mjcf, frame):
    g = generator.spec(RobotSpec(panda_mjcf, "panda_hand_tcp", PANDA_LOCKS), frame, f"panda_mjcf_{frame}",
                       optimisation="-O1")
    assert g.library.nv == 7
    _assert_matches(g)


def test_mjcf_and_urdf_of_one_arm_give_the_same_lambda(generator, panda_mjcf):
    """MuJoCo writes six significant digits, so the two files agree to about 1e-5."""
    mjcf = generator.spec(RobotSpec(panda_mjcf, "panda_hand_tcp", PANDA_LOCKS), "world", "panda_mjcf_world",
                          optimisation="-O1")
    urdf = generator.example("panda")
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = urdf.reference.random_configuration(rng)
        _, (a,) = mjcf.library.call("lambda", q)
        _, (b,) = urdf.library.call("lambda", q)
        if np.linalg.cond(b) < 1e4:
            assert np.linalg.norm(a - b) <= 1e-3 * np.linalg.norm(b)


def test_mjcf_lists_its_bodies_and_sites_as_frames(panda_mjcf):
    assert {"panda_link7", "panda_hand_tcp"} <= set(list_frames(panda_mjcf))


def test_mjcf_equality_coupled_joint_is_refused(capsys, panda_mjcf, tmp_path):
    code = main([str(panda_mjcf), "--tip", "panda_rightfinger", "--task", "position", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 1 and "panda_finger_joint2" in err and "<equality><joint>" in err and "--lock" in err
    assert not (tmp_path / "o").exists()


def test_mjcf_free_joint_is_the_floating_base(generator, tmp_path_factory):
    path = tmp_path_factory.mktemp("mjcf") / "floating.xml"
    path.write_text(FLOATING_MJCF)
    g = generator.spec(RobotSpec(path, "tool"), "world", "floating_mjcf", parse_task("x,y,z,rx"), "-O1")
    assert g.package.manifest["floating_base"] == "free" and (g.library.nq, g.library.nv) == (10, 9)
    _assert_matches(g)


def test_mjcf_zero_axis_is_refused(capsys, tmp_path):
    path = tmp_path / "zero.xml"
    path.write_text(FLOATING_MJCF.replace('axis="1 0 0"', 'axis="0 0 0"'))
    code = main([str(path), "--tip", "tool", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 1 and "zero.xml:" in err and "'wrist'" in err and "zero axis" in err


def test_mjcf_number_that_is_not_one_is_refused(capsys, tmp_path):
    path = tmp_path / "nan.xml"
    path.write_text(FLOATING_MJCF.replace('mass="1.2"', 'mass="1,2"'))
    code = main([str(path), "--tip", "tool", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 1 and "mass='1,2'" in err and "not a number" in err
