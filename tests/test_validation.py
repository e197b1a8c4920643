"""Bad robot files are refused with one line naming the culprit, exit 1, output untouched;
oddities that real robots carry only warn."""

from __future__ import annotations

import re
import subprocess
import tempfile
from pathlib import Path

import pytest

from osc_codegen import validate
from osc_codegen.cli import main
from osc_codegen.examples import example_urdf
from osc_codegen.model import list_frames
from osc_codegen.runtime import STRICT_FLAGS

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


def _line_of(text: str, link: str, inside: str | None = None) -> int:
    """The line of ``<link name=link>``, or of the first ``inside`` within it."""
    start = _link(text, link)[0]
    if inside is not None:
        start = text.index(inside, start)
    return text.count("\n", 0, start) + 1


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


def test_negative_mass_is_refused_naming_the_link_and_its_line(capsys, tmp_path):
    line = _line_of(GOOD, "link5", "<mass")
    _refused(capsys, tmp_path, _set_inertial(GOOD, "link5", value="-3.0"), f"robot.urdf:{line}:", "link 'link5'",
             "negative mass")


def test_inertia_that_is_not_positive_semidefinite_is_refused(capsys, tmp_path):
    line = _line_of(GOOD, "link4", "<inertia ")
    _refused(capsys, tmp_path, _set_inertial(GOOD, "link4", ixx="-1.0"), f"robot.urdf:{line}:", "link 'link4'",
             "joint 'joint4'", "positive semi-definite")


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


def test_zero_mass_body_warns_naming_its_link_and_joint(capsys, tmp_path):
    code, err, _ = _run(capsys, tmp_path, _set_inertial(GOOD, "link3", value="0"))
    assert code == 0
    assert "warning" in err and "link 'link3'" in err and "joint 'joint3'" in err and "zero mass" in err
    assert f"robot.urdf:{_line_of(GOOD, 'link3')}:" in err


def test_broken_triangle_inequality_warns_naming_its_joint(capsys, tmp_path):
    text = _set_inertial(GOOD, "link2", ixx="0.01", ixy="0", ixz="0", iyy="0.01", iyz="0", izz="0.5")
    code, err, _ = _run(capsys, tmp_path, text)
    assert code == 0
    assert "warning" in err and "joint 'joint2'" in err and "triangle inequality" in err


def test_each_link_whose_own_inertia_breaks_the_triangle_inequality_is_warned(capsys, tmp_path):
    from osc_codegen.cli import main
    from osc_codegen.examples import example_urdf

    # Allegro's links 3.0 (on the chain), 7.0, 11.0 and 15.0 (off it): merged or not, each is said.
    hand = example_urdf("allegro_hand_description/urdf/allegro_right_hand.urdf")
    assert main([str(hand), "--tip", "link_3.0_tip", "--task", "position", "--out", str(tmp_path / "out"),
                 "--quiet"]) == 0
    warned = [line for line in capsys.readouterr().err.splitlines() if "triangle inequality" in line]
    assert [line.split(".urdf:")[1].split(":")[0] for line in warned] == ["143", "281", "419", "565"], warned
    assert "link 'link_3.0' (moved by joint 'joint_3.0')" in warned[0] and "7.2659e-06" in warned[0]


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


# ---------------------------------------------------------------------------
# Issue 16: what a campaign of random mutations found, with the messages they now give.

ERD_ROBOTS = example_urdf("ur_description/urdf/ur5_robot.urdf").parents[2]  # example-robot-data's robots/
UR5 = example_urdf("ur_description/urdf/ur5_robot.urdf").read_text()
PANDA = example_urdf("panda_description/urdf/panda.urdf").read_text()
PANDA_ARGS = ("--tip", "panda_hand_tcp", "--lock", "panda_finger_joint1", "panda_finger_joint2")


def _in_link(text: str, link: str, old: str, new: str) -> str:
    """``old`` replaced by ``new`` once, inside ``<link name=link>``."""
    start, end = _link(text, link)
    assert old in text[start:end], (link, old)
    return text[:start] + text[start:end].replace(old, new, 1) + text[end:]


def _main(capfd, tmp_path, text: str, *args: str, name: str = "ur5_robot.urdf"):
    """The CLI on ``text``; (exit code, stderr as the terminal sees it: file descriptor 2)."""
    urdf = tmp_path / name
    urdf.write_text(text, encoding="utf-8")
    out = Path(tempfile.mkdtemp(dir=tmp_path)) / "out"
    capfd.readouterr()
    code = main([str(urdf), *(args or ("--tip", "tool0")), "--out", str(out), "--functions", "pose", "--quiet"])
    err = capfd.readouterr().err.strip()
    return code, err, out


def _ur5_refused(capfd, tmp_path, text: str, *words: str, args: tuple[str, ...] = ()) -> str:
    code, err, out = _main(capfd, tmp_path, text, *args)
    assert code == 1, err
    assert len(err.splitlines()) == 1 and err.startswith("osc-codegen: error: "), err
    for noise in ("Error:", ".cpp", "Traceback"):
        assert noise not in err, err
    for word in words:
        assert word in err, err
    assert not out.exists()
    return err


def _line(text: str, needle: str, after: str = "") -> int:
    return text.count("\n", 0, text.index(needle, text.index(after) if after else 0)) + 1


def test_absurd_inertial_origin_is_refused_before_any_arithmetic(capfd, tmp_path):
    """Was a numpy LinAlgError traceback (eigenvalues of an inertia with entries of 1e616)."""
    text = _in_link(UR5, "wrist_1_link", '<origin rpy="0 0 0" xyz="0.0 0.0 0.0"/>',
                    '<origin rpy="0 0 0" xyz="1e308 0.0 0.0"/>')
    line = _line(UR5, '<origin rpy="0 0 0"', '<link name="wrist_1_link"')
    _ur5_refused(capfd, tmp_path, text, f"ur5_robot.urdf:{line}: <origin> xyz='1e308 0.0 0.0' of link 'wrist_1_link'",
                 "1e308 is out of range: a position must be within ±1e3 m")


def test_a_digit_of_another_script_is_refused_not_left_to_urdfdom(capfd, tmp_path):
    """Python's float() reads '١' (Arabic-Indic one); urdfdom printed its own errors for it."""
    text = UR5.replace('rpy="0.0 0.0 0.0"', 'rpy="١ 0 0"', 1)
    line = _line(UR5, 'rpy="0.0 0.0 0.0"')
    _ur5_refused(capfd, tmp_path, text, f"ur5_robot.urdf:{line}:",
                 "<origin> rpy='١ 0 0' of joint 'shoulder_pan_joint'", "'١' is not a number as URDF writes them",
                 "U+0661 (ARABIC-INDIC DIGIT ONE)")


@pytest.mark.parametrize("value, culprit", [("8_393", "'_'"), ("８.393", "U+FF18 (FULLWIDTH DIGIT EIGHT)"),
                                            ("1_0e1_0", "'_'"), ("0x10", "'0x10' is not a number"),
                                            ("1e", "'1e' is not a number"), ("infinity", "not finite"),
                                            ("NaN", "not finite")])
def test_numbers_that_python_reads_and_urdf_does_not_are_refused(capfd, tmp_path, value, culprit):
    """'8_393' made urdfdom drop upper_arm_link's inertia, and the run exit 0 with wrong C."""
    line = _line(UR5, 'value="8.393"')
    err = _ur5_refused(capfd, tmp_path, UR5.replace('value="8.393"', f'value="{value}"'),
                       f"ur5_robot.urdf:{line}: <mass> value='{value}' of link 'upper_arm_link'",
                       culprit)
    assert "is not a number" in err or "not finite" in err


@pytest.mark.parametrize("space", ["\t", "&#9;", "\n"])
def test_numbers_separated_by_anything_but_spaces_are_refused(capfd, tmp_path, space):
    text = UR5.replace('xyz="0.0 0.0 0.089159"', f'xyz="0.0{space}0.0 0.089159"')
    line = _line(UR5, 'xyz="0.0 0.0 0.089159"')
    _ur5_refused(capfd, tmp_path, text, f"ur5_robot.urdf:{line}:",
                 "of joint 'shoulder_pan_joint'", "separate numbers with spaces")


def test_a_space_after_a_single_number_is_refused_by_us_not_by_urdfdom(capfd, tmp_path):
    """urdfdom reads ' 3.7' and refuses '3.7 ' (then drops the link's inertia)."""
    line = _line(UR5, 'value="3.7"')
    _ur5_refused(capfd, tmp_path, UR5.replace('value="3.7"', 'value="3.7 "'),
                 f"ur5_robot.urdf:{line}: <mass> value='3.7 ' of link 'shoulder_link': a space after the number")
    code, err, _ = _main(capfd, tmp_path, UR5.replace('value="3.7"', 'value=" 3.7"'))
    assert code == 0, err


def test_prismatic_joint_without_limit_is_refused_at_its_line(capfd, tmp_path):
    start = UR5.index('<joint name="elbow_joint" type="revolute">')
    end = UR5.index("</joint>", start)
    block = re.sub(r"<limit [^>]*/>", "", UR5[start:end]).replace('type="revolute"', 'type="prismatic"')
    line = _line(UR5, 'name="elbow_joint"')
    _ur5_refused(capfd, tmp_path, UR5[:start] + block + UR5[end:], f"ur5_robot.urdf:{line}:",
                 "prismatic joint 'elbow_joint' has no <limit>")


def test_inertial_without_inertia_names_the_link_not_a_pivot(capfd, tmp_path):
    """Was a message about D = Sᵀ I^A S being 0 at wrist_3_joint, after urdfdom's own lines."""
    text = _in_link(UR5, "wrist_3_link", '<inertia ixx="0.0171364731454" ixy="0.0" ixz="0.0" iyy="0.0171364731454" '
                    'iyz="0.0" izz="0.033822"/>', "")
    line = _line(UR5, "<inertial>", '<link name="wrist_3_link"')
    err = _ur5_refused(capfd, tmp_path, text, f"ur5_robot.urdf:{line}: the <inertial> of link 'wrist_3_link' "
                       "has no <inertia>")
    assert "D = " not in err


def test_inertial_without_mass_or_an_inertia_entry_is_refused(capfd, tmp_path):
    text = _in_link(UR5, "forearm_link", '<mass value="2.275"/>', "")
    _ur5_refused(capfd, tmp_path, text, "the <inertial> of link 'forearm_link' has no <mass value=...>")
    text = _in_link(UR5, "forearm_link", ' izz="0.004095"', "")
    _ur5_refused(capfd, tmp_path, text, "the <inertia> of link 'forearm_link' has no izz")


def test_negative_mass_names_the_link_and_its_line(capfd, tmp_path):
    """Was "the body moved by joint 'wrist_2_joint' ... has negative mass -1.2"."""
    text = _in_link(UR5, "wrist_2_link", 'value="1.219"', 'value="-1.2"')
    line = _line(UR5, "<mass", '<link name="wrist_2_link"')
    _ur5_refused(capfd, tmp_path, text, f"ur5_robot.urdf:{line}: <mass> value='-1.2' of link 'wrist_2_link': "
                 "negative mass")


@pytest.mark.parametrize("old, new, words", [
    ('value="1.219"', 'value="2e6"', "a mass must be within 0 and 1e6 kg"),
    ('izz="0.21942"', 'izz="1e7"', "an inertia entry must be within ±1e6 kg m^2"),
    ('rpy="0 0 0"', 'rpy="0 1e10 0"', "an angle must be within ±1e3 rad"),
])
def test_masses_inertias_and_origins_beyond_the_documented_bounds_are_refused(capfd, tmp_path, old, new, words):
    _ur5_refused(capfd, tmp_path, _in_link(UR5, "wrist_2_link", old, new), "of link 'wrist_2_link'", words)


def test_joint_limits_need_only_be_finite_and_ordered(capfd, tmp_path):
    huge = UR5.replace('lower="-6.28318530718" upper="6.28318530718"', 'lower="-1e16" upper="1e16"', 1)
    code, err, _ = _main(capfd, tmp_path, huge)
    assert code == 0, err
    swapped = UR5.replace('lower="-6.28318530718" upper="6.28318530718"', 'lower="1" upper="-1"', 1)
    _ur5_refused(capfd, tmp_path, swapped, "the <limit> of joint 'shoulder_pan_joint' has lower 1 above upper -1")
    no_effort = UR5.replace('<limit effort="150.0" ', "<limit ", 1)
    _ur5_refused(capfd, tmp_path, no_effort, f"ur5_robot.urdf:{_line(UR5, '<limit')}:",
                 "the <limit> of joint 'shoulder_pan_joint' has no effort")


def test_link_without_inertial_warns_once_naming_the_link_and_its_line(capfd, tmp_path):
    """Was a warning about "the body moved by joint 'panda_joint4'"."""
    start, end = _link(PANDA, "panda_link4")
    text = PANDA[:start] + re.sub(r"<inertial>.*?</inertial>", "", PANDA[start:end], flags=re.S) + PANDA[end:]
    code, err, out = _main(capfd, tmp_path, text, *PANDA_ARGS, name="panda.urdf")
    assert code == 0, err
    line = _line(PANDA, '<link name="panda_link4"')
    assert err == (f"osc-codegen: warning: {tmp_path / 'panda.urdf'}:{line}: "
                   "link 'panda_link4' (moved by joint 'panda_joint4') has zero mass (no <inertial>, or mass 0)")
    assert (out / "panda.c").is_file()


def test_a_massless_merged_body_warns_once_naming_all_its_links(capsys, tmp_path):
    text = _set_inertial(_set_inertial(GOOD, "link6", value="0"), "tip", value="0")
    code, err, _ = _run(capsys, tmp_path, text)
    assert code == 0, err
    warnings = [line for line in err.splitlines() if "zero mass" in line]
    assert warnings == [f"osc-codegen: warning: {tmp_path / 'robot.urdf'}:{_line_of(GOOD, 'link6')}: links 'link6' "
                        f"(line {_line_of(GOOD, 'link6')}), 'tip' (line {_line_of(GOOD, 'tip')}), merged into the "
                        "body moved by joint 'joint6', all have zero mass (no <inertial>, or mass 0)"], err


def test_urdfdom_complaints_are_refusals_and_never_reach_the_terminal(capfd, tmp_path):
    """A <sphere> without radius: urdfdom prints two Error: lines and Pinocchio still returns a model."""
    text = re.sub(r'<mesh filename="[^"]*"/>', "<sphere/>", UR5, count=1)
    line = _line(UR5, '<link name="base_link"')
    _ur5_refused(capfd, tmp_path, text, f"ur5_robot.urdf:{line}: link 'base_link': "
                 "urdfdom, Pinocchio's URDF reader, refuses it: Sphere shape must have a radius attribute")


def _erd_urdfs() -> list[str]:
    return sorted(str(p.relative_to(ERD_ROBOTS)) for p in ERD_ROBOTS.rglob("*.urdf"))


@pytest.mark.parametrize("relative", _erd_urdfs())
def test_every_urdf_of_example_robot_data_passes_validation(relative):
    """Every number of every file follows the grammar and its bounds; Pinocchio reads it without
    an urdfdom complaint. ur3.urdf is an empty stub (a <robot> without name or links)."""
    path = ERD_ROBOTS / relative
    if relative.endswith("ur_description/urdf/ur3.urdf"):
        with pytest.raises(validate.ModelError, match="has no name attribute"):
            list_frames(path)
        return
    root = validate.parse_xml(validate.read_urdf(path), path)
    validate.check_structure(root, path)
    validate.check_axes(root, path, {j.attrib["name"] for j in root.findall("joint")})
    assert list_frames(path)


def test_a_kinematics_only_file_is_said_to_be_one(capfd, tmp_path):
    bare = re.sub(r"<inertial>.*?</inertial>", "", UR5, flags=re.S)
    _ur5_refused(capfd, tmp_path, bare, "ur5_robot.urdf: no moving link has a mass or an inertia",
                 "kinematics only")


def test_a_negative_effort_is_no_limit_with_a_warning(capfd, tmp_path):
    exported = UR5.replace('<limit effort="150.0"', '<limit effort="-1"', 1)
    code, err, out = _main(capfd, tmp_path, exported)
    assert code == 0, err
    assert f"ur5_robot.urdf:{_line(UR5, '<limit')}: the <limit> of joint 'shoulder_pan_joint' has effort -1: " \
           "taken as no limit" in err
    assert (out / "ur5.c").read_text() == (_main(capfd, tmp_path, UR5)[2] / "ur5.c").read_text()


def test_an_undeclared_world_parent_welds_its_child_to_the_world(capfd, tmp_path):
    drake_style = UR5.replace('<link name="world"/>', "", 1)
    assert 'link="world"' in drake_style and 'name="world"' not in drake_style
    code, err, out = _main(capfd, tmp_path, drake_style)
    assert code == 0 and err == "", err
    assert (out / "ur5.c").read_text() == (_main(capfd, tmp_path, UR5)[2] / "ur5.c").read_text()


def test_a_negative_effort_in_any_quoting_or_layout_is_no_limit(capfd, tmp_path):
    spread = UR5.replace('<limit effort="150.0"', "<limit\n    effort = '-1'", 1)
    code, err, _ = _main(capfd, tmp_path, spread)
    assert code == 0 and "has effort -1: taken as no limit" in err, err


def test_a_negative_effort_written_as_a_character_reference_is_refused_at_its_line(capfd, tmp_path):
    _ur5_refused(capfd, tmp_path, UR5.replace('<limit effort="150.0"', '<limit effort="&#45;1"', 1),
                 f"ur5_robot.urdf:{_line(UR5, '<limit')}:", "write it as a plain number")


def test_an_undeclared_world_parent_is_found_with_any_end_tag_and_trailing_comment(capfd, tmp_path):
    drake_style = UR5.replace('<link name="world"/>', "", 1).replace("</robot>", "</robot >\n<!-- </robot> -->")
    code, err, _ = _main(capfd, tmp_path, drake_style)
    assert code == 0 and err == "", err
