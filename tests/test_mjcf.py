"""MJCF input, read as MuJoCo's compiler makes it (osc_codegen/mjcf.py).

Two kinds of file: Panda from example-robot-data turned into MJCF by MuJoCo's own
URDF importer (the ``mujoco`` package from PyPI; mujoco-menagerie's PyPI package
only downloads its robots from GitHub at first use, which neither CI nor these
machines can reach), compared with Pinocchio on the model it gives; and files
written for MuJoCo (tests/data/), compared with MuJoCo's own dynamics.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from osc_codegen.catalog import GenerationOptions, parse_task
from osc_codegen.cli import main
from osc_codegen.errors import ModelError
from osc_codegen.examples import EXAMPLES
from osc_codegen.model import RobotSpec, list_frames, load_robot

from helpers import TOLERANCE, assert_matches_pinocchio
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


# --- MJCF as MuJoCo compiles it: files written for MuJoCo, compared with MuJoCo's dynamics ---

DATA = Path(__file__).resolve().parent / "data"
ARM = DATA / "mjcf_arm.xml"  # inertias from geoms, classes, every orientation form, degrees, armature
FLOATING = DATA / "mjcf_floating.xml"  # a <freejoint> base, zero gravity, an actuator and damping


def _against_mujoco(g, samples: int = 200, seed: int = 0):
    from osc_codegen.reference_mujoco import MujocoReference
    from osc_codegen.verify import compare_with_reference

    options = GenerationOptions(frame=g.package.manifest["frame"], task=tuple(g.package.manifest["task"]))
    result = compare_with_reference(g.library, MujocoReference(g.robot, options), samples, seed=seed)
    assert result.samples - result.ill_conditioned >= samples // 2, result
    assert not result.failed_calls, result.failed_calls
    assert max(result.max_error.values()) <= TOLERANCE, result.max_error
    return result


@pytest.mark.parametrize("frame", ["world", "local"])
def test_mjcf_arm_with_inertias_from_geoms_matches_mujoco(generator, frame):
    g = generator.spec(RobotSpec(ARM, "tool"), frame, f"mjcf_arm_{frame}", optimisation="-O1")
    assert g.library.nv == 7
    _against_mujoco(g)


def test_mjcf_arm_takes_masses_and_armature_from_mujocos_compiler(generator):
    import mujoco

    m = mujoco.MjModel.from_xml_path(str(ARM))
    chain = generator.spec(RobotSpec(ARM, "tool"), "world", "mjcf_arm_world", optimisation="-O1").robot.chain
    # link1 .. link7 each carry their own geoms (the base is fixed to the world).
    np.testing.assert_allclose([link.mass for link in chain.links], m.body_mass[2:9], rtol=1e-12)
    np.testing.assert_allclose([link.armature for link in chain.links],
                               [0.02, 0.02, 0.02, 0.02, 0.02, 0.005, 0.005], rtol=0, atol=0)


def test_mjcf_arm_generates_without_a_warning(capsys, tmp_path):
    assert main([str(ARM), "--tip", "tool", "--out", str(tmp_path / "arm"), "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_mjcf_free_joint_base_in_zero_gravity_matches_mujoco(generator):
    g = generator.spec(RobotSpec(FLOATING, "palm"), "world", "mjcf_floating_world", optimisation="-O1")
    assert (g.library.nq, g.library.nv) == (11, 10)
    assert g.package.manifest["gravity"] == [0.0, 0.0, 0.0]
    _against_mujoco(g)


def test_mjcf_gravity_option_is_the_default_and_the_manifest_says_which(capsys, tmp_path):
    assert main([str(FLOATING), "--tip", "palm", "--out", str(tmp_path / "file"), "--quiet"]) == 0
    assert main([str(FLOATING), "--tip", "palm", "--out", str(tmp_path / "given"), "--quiet",
                 "--gravity", "0", "0", "-9.81"]) == 0
    file_ = json.loads((tmp_path / "file" / "mjcf_floating.json").read_text())
    given = json.loads((tmp_path / "given" / "mjcf_floating.json").read_text())
    assert (file_["gravity"], file_["gravity_source"]) == ([0.0, 0.0, 0.0], "file")
    assert (given["gravity"], given["gravity_source"]) == ([0.0, 0.0, -9.81], "option")


def test_what_mujoco_models_and_these_dynamics_leave_out_is_said_once(capsys, tmp_path):
    assert main([str(FLOATING), "--tip", "palm", "--out", str(tmp_path / "o"), "--quiet"]) == 0
    warnings_ = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(warnings_) == 2, warnings_
    assert "actuators" in warnings_[0] and "m_s1" in warnings_[0]
    assert "damping" in warnings_[1] and "s1" in warnings_[1]


def test_a_missing_include_names_the_file_it_needs(capsys, tmp_path):
    path = tmp_path / "robot.xml"
    path.write_text(ARM.read_text().replace("<worldbody>", '<include file="parts/missing.xml"/>\n  <worldbody>'))
    assert main([str(path), "--tip", "tool", "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("osc-codegen: error:") and "missing.xml" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_mjcf_without_mujoco_says_what_to_install(monkeypatch, tmp_path):
    import builtins

    real_import = builtins.__import__

    def no_mujoco(name, *args, **kwargs):
        if name == "mujoco":
            raise ImportError("No module named 'mujoco'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_mujoco)
    with pytest.raises(ModelError, match=r"pip install 'osc-codegen\[mjcf\]'"):
        load_robot(RobotSpec(ARM, "tool"))


def test_verify_of_an_mjcf_package_compares_with_mujoco(capsys, tmp_path):
    out = tmp_path / "arm"
    assert main([str(ARM), "--tip", "tool", "--out", str(out), "--quiet"]) == 0
    assert main(["verify", str(out), "--urdf", str(ARM), "--samples", "40"]) == 0
    printed = capsys.readouterr().out
    assert "against MuJoCo" in printed and "all 14 functions within 1e-09" in printed


def test_mjcf_arm_with_locked_joints_matches_mujocos_free_rows_and_columns(generator, panda_mjcf):
    # The fingers are locked (their <equality> couples them): MuJoCo holds them at their
    # values with zero velocity and its rows and columns of the seven arm joints are compared.
    g = generator.spec(RobotSpec(panda_mjcf, "panda_hand_tcp", PANDA_LOCKS), "world", "panda_mjcf_world",
                       optimisation="-O1")
    _against_mujoco(g, samples=100)


def test_a_locked_slide_is_held_at_its_value_in_mujoco(generator):
    g = generator.spec(RobotSpec(ARM, "tool", (("j4", 0.05),)), "local", "mjcf_arm_locked_local",
                       optimisation="-O1")
    assert g.library.nv == 6
    _against_mujoco(g, samples=100)
