"""Bad robot files are refused with one line naming the culprit, exit 1, output untouched;
oddities that real robots carry only warn."""

from __future__ import annotations

import re
import subprocess

import pytest

from osc_codegen import validate
from osc_codegen.cli import main
from osc_codegen.examples import example_urdf
from osc_codegen.verify import STRICT_FLAGS
from urdfs import random_chain

GOOD = random_chain(6, seed=21)


def _link(text: str, name: str) -> tuple[int, int]:
    start = text.index(f'<link name="{name}">')
    return start, text.index("</link>", start)


def _set_inertial(text: str, link: str, **values: str) -> str:
    """Change attributes inside one link's <inertial>."""
    start, end = _link(text, link)
    block = text[start:end]
    for key, value in values.items():
        block = re.sub(rf'{key}="[^"]*"', f'{key}="{value}"', block, count=1)
    return text[:start] + block + text[end:]


def _run(capsys, tmp_path, text: str, tip: str = "tip"):
    urdf = tmp_path / "robot.urdf"
    urdf.write_text(text)
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    (out / "previous.txt").write_text("kept")
    code = main([str(urdf), "--tip", tip, "--out", str(out)])
    captured = capsys.readouterr()
    return code, captured.err.strip(), out


def _refused(capsys, tmp_path, text: str, *words: str) -> str:
    code, err, out = _run(capsys, tmp_path, text)
    assert code == 1, err
    assert len(err.splitlines()) == 1 and err.startswith("osc-codegen: error:"), err
    for word in words:
        assert word in err, err
    assert [p.name for p in out.iterdir()] == ["previous.txt"]
    assert (out / "previous.txt").read_text() == "kept"
    return err


def test_the_unmodified_file_generates(capsys, tmp_path):
    code, err, out = _run(capsys, tmp_path, GOOD)
    assert code == 0, err
    assert (out / "random_chain.c").is_file()


def test_nan_mass_is_refused(capsys, tmp_path):
    _refused(capsys, tmp_path, _set_inertial(GOOD, "link3", value="nan"), "link 'link3'", "not finite", "robot.urdf:")


def test_comma_decimal_is_refused(capsys, tmp_path):
    _refused(capsys, tmp_path, _set_inertial(GOOD, "link2", value="1,5"), "link 'link2'", "'1,5' is not a number")


def test_unexpanded_xacro_expression_is_refused(capsys, tmp_path):
    _refused(capsys, tmp_path, _set_inertial(GOOD, "link2", value="${m}"), "link 'link2'", "run xacro first")


def test_xacro_element_is_refused(capsys, tmp_path):
    text = GOOD.replace('<link name="base"/>', '<xacro:property name="m" value="1"/>\n  <link name="base"/>')
    _refused(capsys, tmp_path, text, "xacro:property", "run xacro first")


def test_doctype_and_entities_are_refused(capsys, tmp_path):
    text = GOOD.replace('<robot name=', '<!DOCTYPE robot [<!ENTITY m "1.0">]>\n<robot name=', 1)
    _refused(capsys, tmp_path, text, "DOCTYPE", "refused")


def test_zero_axis_on_a_moving_joint_is_refused(capsys, tmp_path):
    start = GOOD.index('<joint name="joint4"')
    axis = GOOD.index("<axis", start)
    end = GOOD.index("/>", axis)
    text = GOOD[:axis] + '<axis xyz="0 0 0"' + GOOD[end:]
    _refused(capsys, tmp_path, text, "joint 'joint4'", "zero axis")


def test_negative_merged_mass_is_refused(capsys, tmp_path):
    _refused(capsys, tmp_path, _set_inertial(GOOD, "link5", value="-3.0"), "joint 'joint5'", "negative mass")


def test_inertia_that_is_not_positive_semidefinite_is_refused(capsys, tmp_path):
    _refused(capsys, tmp_path, _set_inertial(GOOD, "link4", ixx="-1.0"), "joint 'joint4'", "positive semi-definite")


def test_joint_with_no_inertia_about_its_axis_is_refused(capsys, tmp_path):
    text = _set_inertial(GOOD, "link6", value="0", ixx="0", ixy="0", ixz="0", iyy="0", iyz="0", izz="0")
    text = _set_inertial(text, "tip", value="0", ixx="0", ixy="0", ixz="0", iyy="0", iyz="0", izz="0")
    _refused(capsys, tmp_path, text, "joint 'joint6'", "no inertia about its axis")


def test_duplicate_link_name_is_refused(capsys, tmp_path):
    text = GOOD.replace('<link name="tip">', '<link name="link2">')
    text = text.replace('<child link="tip"/>', '<child link="link2"/>')
    _refused(capsys, tmp_path, text, "duplicate link name 'link2'")


def test_duplicate_joint_name_is_refused(capsys, tmp_path):
    _refused(capsys, tmp_path, GOOD.replace('<joint name="joint3"', '<joint name="joint2"'),
             "duplicate joint name 'joint2'")


def test_link_with_two_parents_is_refused(capsys, tmp_path):
    extra = ('  <joint name="again" type="fixed"><parent link="base"/><child link="link3"/></joint>\n</robot>\n')
    _refused(capsys, tmp_path, GOOD.replace("</robot>\n", extra), "link 'link3' has two parent joints")


def test_cycle_is_refused(capsys, tmp_path):
    text = GOOD.replace('<parent link="base"/>', '<parent link="link6"/>')
    _refused(capsys, tmp_path, text, "cycle")


def test_several_roots_are_refused(capsys, tmp_path):
    _refused(capsys, tmp_path, GOOD.replace("</robot>\n", '  <link name="floating_part"/>\n</robot>\n'),
             "several root links", "floating_part")


def test_unknown_joint_kind_is_refused(capsys, tmp_path):
    _refused(capsys, tmp_path, GOOD.replace('<joint name="joint2" type="revolute"', '<joint name="joint2" type="hinge"'),
             "joint 'joint2'", "unknown type 'hinge'")


def test_file_over_the_size_cap_is_refused_before_parsing(capsys, tmp_path):
    padding = "<!-- " + "x" * (validate.MAX_FILE_BYTES + 10) + " -->\n"
    _refused(capsys, tmp_path, GOOD.replace("</robot>", padding + "</robot>"), "over the limit")


def test_chain_over_the_length_cap_is_refused_before_parsing(capsys, tmp_path):
    n = validate.MAX_JOINTS + 1
    links = "".join(f'  <link name="l{i}"/>\n' for i in range(n + 1))
    joints = "".join(f'  <joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
                     '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n'
                     for i in range(n))
    _refused(capsys, tmp_path, f'<robot name="long">\n{links}{joints}</robot>\n', f"{n} joints", "limit")


def test_zero_mass_body_warns_naming_its_joint(capsys, tmp_path):
    code, err, _ = _run(capsys, tmp_path, _set_inertial(GOOD, "link3", value="0"))
    assert code == 0
    assert "warning" in err and "joint 'joint3'" in err and "zero mass" in err


def test_broken_triangle_inequality_warns_naming_its_joint(capsys, tmp_path):
    text = _set_inertial(GOOD, "link2", ixx="0.01", ixy="0", ixz="0", iyy="0.01", iyz="0", izz="0.5")
    code, err, _ = _run(capsys, tmp_path, text)
    assert code == 0
    assert "warning" in err and "joint 'joint2'" in err and "triangle inequality" in err


def test_hostile_names_never_reach_the_c_code_unescaped(capsys, tmp_path):
    text = GOOD.replace('name="joint3"', 'name="j3 */ int x; /*"').replace('<robot name="random_chain">',
                                                                        '<robot name="evil */ robot">')
    code, err, out = _run(capsys, tmp_path, text)
    assert code == 0, err
    name = "evil____robot"
    for suffix in (".c", ".h"):
        source = (out / f"{name}{suffix}").read_text()
        assert "*/ int x" not in source and "evil */" not in source
    assert "j3 *? int x; ?*" in (out / f"{name}.h").read_text()  # shown, defused
    subprocess.run(["gcc", *STRICT_FLAGS, "-c", str(out / f"{name}.c"), "-o", str(tmp_path / "e.o")],
                   check=True, capture_output=True)


ISSUE_ROBOTS = [
    "panda_description/urdf/panda.urdf", "ur_description/urdf/ur3_robot.urdf", "ur_description/urdf/ur5_robot.urdf",
    "ur_description/urdf/ur10_robot.urdf", "kinova_description/robots/kinova.urdf", "xarm_description/urdf/xarm7.urdf",
    "z1_description/urdf/z1.urdf", "talos_data/robots/talos_left_arm.urdf", "so_arm_description/urdf/so101.urdf",
    "finger_edu_description/robots/finger_edu.urdf", "double_pendulum_description/urdf/double_pendulum.urdf",
    "tiago_description/robots/tiago.urdf", "pr2_description/urdf/pr2.urdf", "baxter_description/urdf/baxter.urdf",
]


@pytest.mark.parametrize("relative", ISSUE_ROBOTS)
def test_every_real_robot_passes_validation(relative):
    path = example_urdf(relative)
    root = validate.parse_xml(validate.read_urdf(path), path)
    validate.check_structure(root, path)
    validate.check_axes(root, path, {j.attrib["name"] for j in root.findall("joint")})


def test_robot_without_a_name_is_refused(capsys, tmp_path):
    _refused(capsys, tmp_path, GOOD.replace('<robot name="random_chain">', "<robot>"), "robot.urdf:2", "no name")


def test_task_axis_the_joints_cannot_move_is_refused(capsys, tmp_path):
    """One joint about z with the tip on its axis: the tip can only turn about z."""
    text = ('<?xml version="1.0"?>\n<robot name="rotor">\n  <link name="base"/>\n'
            '  <link name="rotor"><inertial><mass value="0.1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" '
            'iyz="0" izz="2e-3"/></inertial></link>\n'
            '  <joint name="spin" type="continuous"><parent link="base"/><child link="rotor"/>'
            '<axis xyz="0 0 1"/></joint>\n</robot>\n')
    urdf = tmp_path / "rotor.urdf"
    urdf.write_text(text)
    code = main([str(urdf), "--tip", "rotor", "--task", "z", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 1 and "task z at 'rotor'" in err and "singular at every pose" in err
    assert not (tmp_path / "o").exists()
    assert main([str(urdf), "--tip", "rotor", "--task", "rz", "--out", str(tmp_path / "o"), "--quiet"]) == 0
    # one velocity: Pinocchio hands back its 6 x 1 Jacobian as a vector, the check still runs
    assert main(["verify", str(tmp_path / "o"), "--urdf", str(urdf), "--samples", "20"]) == 0


def test_tip_name_shared_by_a_link_and_a_joint_takes_the_link(capsys, tmp_path):
    """URDF lets a link and a joint share a name; Pinocchio then has two frames of it."""
    text = GOOD.replace('<joint name="joint3"', '<joint name="link5"').replace("tip_joint", "tip_fixed")
    urdf = tmp_path / "robot.urdf"
    urdf.write_text(text)
    with pytest.warns(UserWarning, match="'link5' names frames of kinds BODY, JOINT"):
        from osc_codegen.model import RobotSpec, load_robot
        robot = load_robot(RobotSpec(urdf, "link5"))
    assert len(robot.chain.path) == 5
