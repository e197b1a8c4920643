"""The reference robots, from the ``example-robot-data`` package on PyPI.

Version 6.0.0 ships the URDFs under its install prefix but no Python loader, so
the files are found through the installed distribution's file list.
"""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass
from pathlib import Path

from .catalog import GenerationOptions, parse_task
from .errors import ModelError
from .model import RobotSpec


@dataclass(frozen=True)
class Example:
    """A robot of example-robot-data with the options the README shows for it."""

    urdf: str  # path inside the package's robots/ folder
    tip: str
    locks: tuple[str, ...] = ()
    task: str = "all"  # see functions.parse_task
    golden: bool = False  # its generated folder is checked into generated/
    kind: str = ""  # what it exercises, for the README's table
    free_branches: bool = False
    floating_base: bool = False
    more_tips: tuple[tuple[str, str], ...] = ()  # (tip, task) of the second, third, ... task frame
    contacts: tuple[tuple[str, str], ...] = ()  # (frame, task) of each contact frame (--contact)

    def spec(self) -> RobotSpec:
        return RobotSpec(urdf=example_urdf(self.urdf), tip=self.tip, locks=tuple((j, None) for j in self.locks),
                         free_branches=self.free_branches, floating_base=self.floating_base,
                         extra_tips=tuple((tip, ()) for tip, _ in self.more_tips),
                         contacts=tuple((frame, ()) for frame, _ in self.contacts))

    @property
    def tasks(self) -> tuple[str, ...]:
        """Each task frame's task, in the stacked order (the contacts first; see catalog.parse_task)."""
        return (*(task for _, task in self.contacts), self.task, *(task for _, task in self.more_tips))

    def options(self, **more) -> GenerationOptions:
        """The generation options of ``--example NAME`` (each frame's task), with ``more`` set."""
        tasks = [parse_task(task) for task in self.tasks]
        return GenerationOptions(task=tasks[0], extra_tasks=tuple(tasks[1:]), contacts=len(self.contacts), **more)


#: The robots the tests cover; ``--example NAME`` generates any of them.
EXAMPLES: dict[str, Example] = {
    "panda": Example("panda_description/urdf/panda.urdf", "panda_hand_tcp",
                     ("panda_finger_joint1", "panda_finger_joint2"), golden=True, kind="7-DOF arm, mimic finger locked"),
    "ur5": Example("ur_description/urdf/ur5_robot.urdf", "tool0", golden=True, kind="6-DOF arm"),
    "ur3": Example("ur_description/urdf/ur3_robot.urdf", "tool0", kind="6-DOF arm"),
    "ur10": Example("ur_description/urdf/ur10_robot.urdf", "tool0", kind="6-DOF arm"),
    "kinova": Example("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", golden=True,
                      kind="continuous joints"),
    "xarm7": Example("xarm_description/urdf/xarm7.urdf", "link_eef", kind="7-DOF arm"),
    "z1": Example("z1_description/urdf/z1.urdf", "link06", kind="6-DOF arm"),
    "talos_left_arm": Example("talos_data/robots/talos_left_arm.urdf", "gripper_left_base_link", kind="humanoid arm"),
    "so101": Example("so_arm_description/urdf/so101.urdf", "gripper_frame_link", task="position", golden=True,
                     kind="5 DOF, gripper off the chain, position task"),
    "finger_edu": Example("finger_edu_description/robots/finger_edu.urdf", "finger_tip_link", task="position",
                          kind="3 DOF, unaligned axis, position task"),
    "double_pendulum": Example("double_pendulum_description/urdf/double_pendulum.urdf", "link2", task="z,rx",
                               kind="planar, 2-axis task"),
    "tiago": Example("tiago_description/robots/tiago.urdf", "arm_tool_link", golden=True,
                     kind="tree: arm with prismatic torso"),
    "pr2": Example("pr2_description/urdf/pr2.urdf", "l_gripper_palm_link",
                   kind="tree: left arm, prismatic torso, continuous joints"),
    "baxter": Example("baxter_description/urdf/baxter.urdf", "left_gripper", kind="tree: left arm"),
    "baxter_free_branches": Example("baxter_description/urdf/baxter.urdf", "left_gripper",
                                    ("l_gripper_r_finger_joint", "r_gripper_r_finger_joint"), free_branches=True,
                                    golden=True, kind="tree, --free-branches: right arm, head, fingers free"),
    "pr2_free_branches": Example("pr2_description/urdf/pr2.urdf", "l_gripper_palm_link", (
        "l_gripper_l_finger_tip_joint", "l_gripper_l_parallel_root_joint", "l_gripper_r_finger_joint",
        "l_gripper_r_finger_tip_joint", "l_gripper_r_parallel_root_joint", "r_gripper_l_finger_tip_joint",
        "r_gripper_l_parallel_root_joint", "r_gripper_r_finger_joint", "r_gripper_r_finger_tip_joint",
        "r_gripper_r_parallel_root_joint"), free_branches=True,
        kind="tree, --free-branches (mimic gripper joints locked)"),
    "tiago_free_branches": Example("tiago_description/robots/tiago.urdf", "arm_tool_link", free_branches=True,
                                   kind="tree, --free-branches: head, wheels, 36-joint hand free"),
    "b1_z1": Example("b1_description/urdf/b1-z1.urdf", "link06", ("jointGripper",), floating_base=True, golden=True,
                     kind="floating base: quadruped (legs locked) with a 6-DOF arm"),
    "pr2_two_hands": Example("pr2_description/urdf/pr2.urdf", "l_gripper_palm_link",
                             more_tips=(("r_gripper_palm_link", "all"),),
                             kind="several frames: both hands, coupled through the prismatic torso"),
    "baxter_two_hands": Example("baxter_description/urdf/baxter.urdf", "left_gripper",
                                more_tips=(("right_gripper", "all"),), golden=True,
                                kind="several frames: both grippers, no shared joint (Omega block-diagonal)"),
    "talos_hands_feet": Example("talos_data/robots/talos_full_v2.urdf", "gripper_left_base_link",
                                floating_base=True,
                                more_tips=(("gripper_right_base_link", "all"), ("left_sole_link", "all"),
                                           ("right_sole_link", "all")),
                                kind="several frames, floating base: humanoid hands and feet (24 rows)"),
    "b1_z1_feet_arm": Example("b1_description/urdf/b1-z1.urdf", "FL_foot", ("jointGripper",), task="position",
                              floating_base=True, golden=True,
                              more_tips=(("FR_foot", "position"), ("RL_foot", "position"), ("RR_foot", "position"),
                                         ("link06", "all")),
                              kind="several frames, floating base: quadruped feet and arm (18 rows)"),
    "go2": Example("go2_description/urdf/go2.urdf", "base", floating_base=True,
                   contacts=tuple((f"{leg}_foot", "position") for leg in ("FL", "FR", "RL", "RR")),
                   kind="legged: four point feet in contact, the trunk's pose (the whole-body law, wbc)"),
    "anymal_kinova": Example("anymal_b_simple_description/robots/anymal-kinova.urdf", "j2s6s200_end_effector",
                             floating_base=True, kind="floating base: quadruped (legs locked) with a 6-DOF arm"),
}

#: The robots whose generated code is checked into generated/ (golden files).
GOLDEN = tuple(name for name, example in EXAMPLES.items() if example.golden)
#: Golden folders of an example with more command-line options: folder -> (example, options).
GOLDEN_VARIANTS: dict[str, tuple[str, tuple[str, ...]]] = {"panda_batch": ("panda", ("--batch",))}


def example_urdf(relative: str) -> Path:
    """The installed file ``robots/<relative>`` of example-robot-data."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as err:
        raise ModelError("example-robot-data is not installed (pip install example-robot-data)") from err
    suffix = "/robots/" + relative
    for f in dist.files or ():
        if str(f).replace("\\", "/").endswith(suffix):
            return Path(dist.locate_file(f))
    raise ModelError(f"example-robot-data {dist.version} has no file robots/{relative}")
