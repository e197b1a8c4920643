"""MJCF input, read as MuJoCo's compiler makes it (osc_codegen/mjcf.py).

Two kinds of file: Panda from example-robot-data turned into MJCF by MuJoCo's own
URDF importer (the ``mujoco`` package from PyPI; mujoco-menagerie's PyPI package
only downloads its robots from GitHub at first use, which neither CI nor these
machines can reach), compared with Pinocchio on the model it gives; and files
written for MuJoCo (tests/data/), compared with MuJoCo's own dynamics.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from osc_codegen.catalog import TASK_AXES, GenerationOptions, parse_task
from osc_codegen.cli import main
from osc_codegen.errors import ModelError
from osc_codegen.examples import EXAMPLES
from osc_codegen.model import RobotSpec, list_frames, load_robot

from helpers import TOLERANCE, assert_matches_pinocchio
from urdfs import FLOATING_MJCF, MULTI_JOINT_BODY, mjcf_from_urdf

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

    manifest = g.package.manifest
    options = GenerationOptions(frame=manifest["frame"], task=tuple(manifest["task"]),
                                extra_tasks=tuple(tuple(block["task"]) for block in manifest.get("tips", [])[1:]))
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


# --- Files in MuJoCo's usual style: several joints in one body, planar roots, free objects ---

HOPPER = DATA / "mjcf_hopper.xml"  # rootx, rootz (slides), rooty (hinge) in the torso body; task x,z
WALKER = DATA / "mjcf_walker.xml"  # the same root, two legs, two feet
HUMANOID = DATA / "mjcf_humanoid.xml"  # a free torso, 3 hinges per hip body, 2 in the waist, shoulders, ankles, wrists
QUADRUPED = DATA / "mjcf_quadruped.xml"  # a free trunk, 2 hinges per hip body, 4 point feet
SCENE = DATA / "mjcf_scene.xml"  # a free ball listed first, an object with 2 slides and a hinge, a 2-hinge body in an arm
BALL_ARM = DATA / "mjcf_ball_arm.xml"  # a ball joint (off its body's origin, with armature) in an arm's chain

#: Per file: the task frames and their tasks (a planar robot's x,z; a point foot's position).
MULTI_JOINT = {
    "hopper": (HOPPER, (("sole", ("x", "z")),)),
    "walker": (WALKER, (("sole_r", ("x", "z")), ("sole_l", ("x", "z")))),
    "humanoid": (HUMANOID, tuple((tip, TASK_AXES) for tip in ("palm_r", "palm_l", "sole_r", "sole_l"))),
    "quadruped": (QUADRUPED, tuple((f"foot_{leg}", ("x", "y", "z")) for leg in ("fr", "fl", "rr", "rl"))),
    "scene": (SCENE, (("tool", TASK_AXES),)),
    "ball_arm": (BALL_ARM, (("tool", TASK_AXES),)),
    "ball_arm_two_tips": (BALL_ARM, (("tool", ("x", "y", "z")), ("fore", ("x", "y", "z")))),
}


def _multi_joint(generator, robot: str, frame: str):
    path, tips = MULTI_JOINT[robot]
    spec = RobotSpec(path, tips[0][0], extra_tips=tuple((tip, ()) for tip, _ in tips[1:]))
    with warnings.catch_warnings():  # the hopper's and walker's damping and motors, said by other tests
        warnings.simplefilter("ignore")
        return generator.spec(spec, frame, f"mjcf_{robot}_{frame}", tips[0][1], "-O1",
                              extra_tasks=tuple(task for _, task in tips[1:]))


@pytest.mark.full  # 30 DOF, four 6-D frames: three minutes to generate and compile on two cores
@pytest.mark.parametrize("frame", ["world", "local"])
def test_a_humanoid_with_several_hinges_per_body_matches_mujoco(generator, frame):
    g = _multi_joint(generator, "humanoid", frame)
    assert (g.library.nq, g.library.nv) == (31, 30)
    _against_mujoco(g)


#: Both frames of every file; the walker's and quadruped's local frames (half a minute of the
#: default suite on two cores) under -m full, the hopper's, scene's and ball arm's by default.
MULTI_JOINT_CASES = [pytest.param(robot, frame, marks=pytest.mark.full) if frame == "local" and robot in
                     ("walker", "quadruped") else (robot, frame)
                     for robot in ("hopper", "walker", "quadruped", "scene", "ball_arm", "ball_arm_two_tips")
                     for frame in ("world", "local")]


@pytest.mark.parametrize("robot, frame", MULTI_JOINT_CASES)
def test_mjcf_with_several_joints_in_one_body_or_a_ball_joint_matches_mujoco(generator, robot, frame):
    import mujoco

    g = _multi_joint(generator, robot, frame)
    m = mujoco.MjModel.from_xml_path(str(MULTI_JOINT[robot][0]))
    moving = m.nv - (12 if robot == "scene" else 0)  # the free ball, the object, the pendulum's ball joint
    assert g.library.nv == moving
    _against_mujoco(g)


def test_several_joints_in_one_body_keep_mujocos_order_and_meaning(generator):
    """q is MuJoCo's qpos joint by joint: a slide's ``ref`` folded in, as a hinge's is."""
    g = _multi_joint(generator, "hopper", "world")
    assert g.robot.chain.joints == ("rootx", "rootz", "rooty", "thigh_joint", "leg_joint", "foot_joint")
    import mujoco

    m = mujoco.MjModel.from_xml_path(str(HOPPER))
    d = mujoco.MjData(m)
    d.qpos[:] = m.qpos0
    mujoco.mj_forward(m, d)
    _, (p, _) = g.library.call("pose", np.array(m.qpos0))
    np.testing.assert_allclose(p, d.site_xpos[0], atol=1e-12)


def test_an_mjcf_body_with_k_joints_costs_no_more_than_a_urdf_chain_with_massless_links(generator, tmp_path):
    """MuJoCo refuses massless moving bodies, so the URDF side (k − 1 massless links between
    the joints) goes through the project's own URDF reading; each function's operations are counted."""
    from osc_codegen.functions import build_functions

    body = MULTI_JOINT_BODY
    mjcf, urdf = tmp_path / "body.xml", tmp_path / "body.urdf"
    mjcf.write_text(body.mjcf)
    urdf.write_text(body.urdf)
    options = GenerationOptions(frame="world", task=("x", "y", "z"))
    counts = [{b.spec.key: b.ops for b in build_functions(load_robot(RobotSpec(path, "tool")).chain, options, "r")}
              for path in (mjcf, urdf)]
    assert counts[0].keys() == counts[1].keys()
    for key in counts[0]:
        assert counts[0][key] <= counts[1][key], (key, counts[0][key], counts[1][key])


def test_off_chain_bodies_are_locked_where_the_file_draws_them(generator):
    g = _multi_joint(generator, "scene", "world")
    locked = dict(g.robot.chain.locked)
    assert locked["object_x"] == 0.1 and locked["object_y"] == 0.0 and locked["object_yaw"] == 0.0  # qpos0: ref
    assert locked["ball_free"] == (0.6, 0.4, 0.9, 0.0, 0.0, 0.0, 1.0)  # its drawn pose, quaternion x y z w
    assert locked["pendulum_ball"] == (0.0, 0.0, 0.0, 1.0)
    assert g.robot.chain.base is None  # the free ball listed first is not the floating base


def test_free_branches_move_an_off_chain_object_and_leave_a_free_body_welded(generator):
    spec = RobotSpec(SCENE, "tool", (("object_y", 0.05), ("pendulum_ball", None)), free_branches=True)
    g = generator.spec(spec, "local", "mjcf_scene_free_branches", optimisation="-O1")
    assert g.robot.chain.joints == ("j1", "j2", "j3", "j4", "j5", "j6", "object_x", "object_yaw")
    assert "ball_free" in dict(g.robot.chain.locked)
    _against_mujoco(g, samples=100)


@pytest.mark.parametrize("joint", ["ball_free", "pendulum_ball"])
def test_a_free_or_ball_joint_locked_with_a_value_is_refused_by_name(capsys, tmp_path, joint):
    code = main([str(SCENE), "--tip", "tool", "--lock", f"{joint}=1", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 1 and f"--lock {joint}=1.0" in err and f"--lock {joint} and no value" in err
    assert not (tmp_path / "o").exists()


def test_free_branches_move_an_off_chain_ball_joint(generator):
    g = generator.spec(RobotSpec(SCENE, "tool", free_branches=True), "world", "mjcf_scene_all_free", optimisation="-O1")
    assert "pendulum_ball" in g.robot.chain.joints and (g.library.nq, g.library.nv) == (13, 12)
    _against_mujoco(g, samples=100)


def test_task_frames_on_two_free_bodies_are_refused(capsys, tmp_path):
    code = main([str(SCENE), "--tip", "tool", "--tip", "ball", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 1 and "different free bodies" in err and "'ball' on 'ball_free'" in err


def test_a_scene_generates_without_a_warning(capsys, tmp_path):
    assert main([str(SCENE), "--tip", "tool", "--out", str(tmp_path / "scene"), "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_mujocos_warnings_are_ours_and_no_log_file_is_written(capsys, tmp_path, monkeypatch):
    path = tmp_path / "robot.xml"
    path.write_text(HOPPER.read_text().replace('<compiler angle="degree"', '<compiler settotalmass="14" angle="degree"'))
    monkeypatch.chdir(tmp_path)
    assert main([str(path), "--tip", "sole", "--task", "x,z", "--out", str(tmp_path / "o"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "osc-codegen: warning: " in err and "MuJoCo's compiler: compiler attribute 'settotalmass'" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o", "robot.xml"]  # no MUJOCO_LOG.TXT


def test_a_task_too_large_for_the_chain_is_answered_with_one_that_fits(capsys, tmp_path):
    assert main([str(ARM), "--tip", "link2", "--task", "position", "--out", str(tmp_path / "o")]) == 1
    assert "a task that fits: --task rx,rz" in capsys.readouterr().err  # link2's origin lies on both axes
    assert main([str(HOPPER), "--tip", "sole", "--out", str(tmp_path / "o")]) == 1
    assert "a task that fits: --task x,z,ry" in capsys.readouterr().err  # planar
    feet = [a for leg in ("fr", "fl", "rr", "rl") for a in ("--tip", f"foot_{leg}")]
    assert main([str(QUADRUPED), *feet, "--out", str(tmp_path / "o")]) == 1
    assert "tasks that fit: " + " ".join(f"--tip foot_{leg} --task x,y,z" for leg in ("fr", "fl", "rr", "rl")) \
        in capsys.readouterr().err


@pytest.mark.parametrize("robot", ["quadruped", "scene", "ball_arm", pytest.param("humanoid", marks=pytest.mark.full)])
def test_the_law_through_from_and_to_mujoco_gives_mujoco_the_commanded_accelerations(generator, robot):
    """A floating base, locked joints and free bodies beside the robot: MuJoCo, driven by
    ``to_mujoco(osc(*from_mujoco(qpos, qvel), a_des), q)`` with contacts and limits off, accelerates
    the task frames as commanded."""
    import mujoco

    from osc_codegen.binding import Robot
    from osc_codegen.reference_mujoco import MujocoReference

    g = _multi_joint(generator, robot, "world")
    path, tips = MULTI_JOINT[robot]
    law = Robot(g.library)
    m = mujoco.MjModel.from_xml_path(str(path))
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT  # contacts, and limits (the ball's cone)
    d = mujoco.MjData(m)
    manifest = g.package.manifest
    state = MujocoReference(g.robot, GenerationOptions(frame="world", task=tuple(manifest["task"])))
    sites = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, tip) for tip, _ in tips]
    rows = [[TASK_AXES.index(a) for a in task] for _, task in tips]
    rng = np.random.default_rng(5)
    for _ in range(20):
        q, qd = g.reference.random_configuration(rng), rng.uniform(-1.0, 1.0, law.nv)
        qpos, qvel, _, _ = state._state(q, qd)
        q_back, qd_back = law.from_mujoco(qpos, qvel)
        np.testing.assert_allclose(q_back, q, atol=1e-15)
        np.testing.assert_allclose(qd_back, qd, atol=1e-14)
        a_des = rng.uniform(-2.0, 2.0, law.task_dim)
        d.qpos[:], d.qvel[:] = qpos, qvel
        d.qfrc_applied[:] = law.to_mujoco(law.osc(*law.from_mujoco(d.qpos, d.qvel), a_des), q)
        mujoco.mj_forward(m, d)
        achieved = []
        for site, r in zip(sites, rows):
            jacp, jacr, dotp, dotr = (np.zeros((3, m.nv)) for _ in range(4))
            mujoco.mj_jacSite(m, d, jacp, jacr, site)
            mujoco.mj_jacDot(m, d, dotp, dotr, d.site_xpos[site], int(m.site_bodyid[site]))
            achieved.append((np.vstack([jacp, jacr]) @ d.qacc + np.vstack([dotp, dotr]) @ d.qvel)[r])
        np.testing.assert_allclose(np.concatenate(achieved), a_des, rtol=0, atol=1e-9 * max(1.0, np.abs(a_des).max()))


def test_to_mujoco_of_a_floating_base_asks_for_q(generator):
    from osc_codegen.binding import Robot

    law = Robot(_multi_joint(generator, "quadruped", "world").library)
    with pytest.raises(TypeError, match=r"to_mujoco\(tau, q\)"):
        law.to_mujoco(np.zeros(law.nv))


def test_the_manifest_says_where_each_joint_is_in_mujocos_state(generator):
    layout = _multi_joint(generator, "scene", "world").package.manifest["mujoco"]
    assert (layout["nq"], layout["nv"]) == (20, 18)
    first = layout["coordinates"][0]
    assert first == {"joint": "j1", "kind": "hinge", "qposadr": 14, "dofadr": 12, "q": 0, "v": 0, "map": "copy"}


def test_the_mujoco_loop_example_tracks_its_figure_eight(tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("mujoco_loop", DATA.parent.parent / "examples" / "mujoco_loop.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    result = example.run(SCENE, "tool", example.START, 1.0, tmp_path)
    assert result.rms_position_error < 1e-4 and result.rms_orientation_error < 1e-4, \
        (result.rms_position_error, result.rms_orientation_error)


def test_a_ball_joint_is_three_links_whose_rates_are_the_childs_angular_velocity(generator):
    g = _multi_joint(generator, "ball_arm", "world")
    chain = g.robot.chain
    assert chain.joints == ("yaw", "shoulder", "elbow", "wrist_pitch", "wrist_roll")
    assert [(link.joint, link.ball_axis) for link in chain.links if link.kind == "ball"] == \
        [("shoulder", 0), ("shoulder", 1), ("shoulder", 2)]
    assert (g.library.nq, g.library.nv) == (8, 7) and g.package.manifest["joint_kinds"][1] == "ball"
    assert [link.armature for link in chain.links[1:4]] == [0.05, 0.05, 0.05]  # MuJoCo's, on each of its DOFs


def test_a_ball_joints_quaternion_of_any_norm_stands_for_its_normalisation(generator):
    g = _multi_joint(generator, "ball_arm", "world")
    rng = np.random.default_rng(8)
    q, qd = g.reference.random_configuration(rng), rng.uniform(-1.0, 1.0, g.library.nv)
    scaled = q.copy()
    scaled[1:5] *= 3.7
    for key in ("dynamics", "pose", "jacobian", "bias_acceleration"):
        inputs = (q, qd) if key in ("dynamics", "bias_acceleration") else (q,)
        inputs_scaled = (scaled, qd) if key in ("dynamics", "bias_acceleration") else (scaled,)
        (_, a), (_, b) = g.library.call(key, *inputs), g.library.call(key, *inputs_scaled)
        for x, y in zip(a, b):
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("variant", ["naive", "payload"])
def test_a_ball_joint_in_the_naive_route_and_with_a_payload_matches_pinocchio(generator, variant):
    options = {"algorithm": "naive"} if variant == "naive" else {"payload": True}
    g = generator.spec(RobotSpec(BALL_ARM, "tool"), "local", f"mjcf_ball_arm_{variant}", optimisation="-O1",
                       **options)
    assert_matches_pinocchio(g, 100, 0)
