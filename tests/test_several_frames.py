"""Several task frames at once: the stacked Ω, Λ, μ, p, Jᵀ F and the law, against Pinocchio.

Every function of each package is compared with Pinocchio's stacked quantities (J of
each frame stacked, Ω = J M⁻¹ Jᵀ, Λ = Ω⁻¹ ...; osc_codegen/reference.py) at random
states, as for one frame; Ω also with Pinocchio's own O(n) Delassus matrix; and the
law by its defining property. Talos (24 rows, 34 velocities) compiles for over a
minute here, so the default suite evaluates its CasADi functions (the very graphs
CasADi writes as C) and ``-m full`` compiles it too.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from osc_codegen.catalog import GenerationOptions, parse_task
from osc_codegen.cli import main
from osc_codegen.examples import EXAMPLES
from osc_codegen.functions import build_functions
from osc_codegen.model import RobotSpec, load_robot
from osc_codegen.reference import Reference
from osc_codegen.verify import TracedFunctions, compare_with_reference, relative_error

from helpers import TOLERANCE, assert_law_gives_commanded_acceleration, assert_matches_pinocchio
from urdfs import random_tree

ALL = parse_task("all")
POSITION = parse_task("position")


@pytest.mark.parametrize("robot,frame", [("pr2_two_hands", "world"),
                                         pytest.param("pr2_two_hands", "local", marks=pytest.mark.full),
                                         ("baxter_two_hands", "world"),
                                         pytest.param("b1_z1_feet_arm", "world", marks=pytest.mark.full)])
def test_several_frames_match_pinocchio(generator, robot, frame):
    g = generator.example(robot, frame, "-O1")
    assert len(g.package.manifest["tips"]) == len(EXAMPLES[robot].tasks)
    assert_matches_pinocchio(g, 200)


#: Random trees: (links, seed, task of each tip, floating). The tips are the chain's end and the
#: first leaves; a random tree's branches are one or two joints long, so their tasks are small
#: (a 6-D task on a leaf two joints from the chain is singular everywhere, and refused).
RANDOM_TREES = [
    (10, 60, ("position", "position"), False),
    (13, 60, ("all", "x,y", "z", "rz"), True),
    (16, 60, ("position", "z", "x,y", "rz", "position", "z"), False),
]


def _leaves(text: str) -> list[str]:
    """The tree's links that carry no further link, in file order (``tip`` first)."""
    import re

    parents = set(re.findall(r'<parent link="([^"]+)"', text))
    links = re.findall(r'<link name="(link\d+)"', text)
    return ["tip"] + [link for link in links if link not in parents]


def _tree(tmp_path_factory, n: int, seed: int, tasks: tuple[str, ...], floating: bool) -> RobotSpec:
    urdf = tmp_path_factory.mktemp("tree") / f"tree{n}.urdf"
    text = random_tree(n, seed, ("revolute", "prismatic", "continuous"), name=f"tree{n}", floating_root=floating)
    urdf.write_text(text)
    tips = _leaves(text)[:len(tasks)]
    assert len(tips) == len(tasks), tips
    return RobotSpec(urdf, tips[0], free_branches=True, floating_base=floating,
                     extra_tips=tuple((tip, ()) for tip in tips[1:]))


@pytest.mark.parametrize("frame", ["world", "local"])
@pytest.mark.parametrize("n,seed,tasks,floating", RANDOM_TREES)
def test_random_trees_with_several_frames_match_pinocchio(tmp_path_factory, n, seed, tasks, floating, frame):
    worst = _casadi_comparison(_tree(tmp_path_factory, n, seed, tasks, floating), [parse_task(t) for t in tasks],
                               frame, 200)
    assert len(worst) == 14 and max(worst.values()) <= TOLERANCE, worst


@pytest.mark.full
@pytest.mark.parametrize("n,seed,tasks,floating", RANDOM_TREES)
def test_random_trees_with_several_frames_compiled_match_pinocchio(generator, tmp_path_factory, n, seed, tasks,
                                                                   floating):
    parsed = [parse_task(t) for t in tasks]
    g = generator.spec(_tree(tmp_path_factory, n, seed, tasks, floating), "world", f"tree{n}_tips", parsed[0],
                       "-O1", extra_tasks=tuple(parsed[1:]))
    assert g.library.task_dim == sum(len(t) for t in parsed)
    assert_matches_pinocchio(g, 200, seed)


@pytest.mark.parametrize("robot,frame", [("b1_z1_feet_arm", "world"), ("b1_z1_feet_arm", "local"),
                                         ("baxter_two_hands", "local")])
def test_several_frames_casadi_functions_match_pinocchio(robot, frame):
    example = EXAMPLES[robot]
    worst = _casadi_comparison(example.spec(), [parse_task(t) for t in example.tasks], frame, 200)
    assert len(worst) == 14 and max(worst.values()) <= TOLERANCE, worst


def _casadi_comparison(spec: RobotSpec, tasks: list[tuple[str, ...]], frame: str, samples: int):
    """Every CasADi function of the package against Pinocchio: the largest relative error each."""
    robot = load_robot(spec)
    options = GenerationOptions(frame=frame, task=tasks[0], extra_tasks=tuple(tasks[1:]))
    traced = TracedFunctions(build_functions(robot.chain, options, "x"), robot.chain.nv, options.task_dim)
    result = compare_with_reference(traced, Reference.of(robot, options), samples, seed=7)
    assert not result.failed_calls, result.failed_calls
    return result.max_error


@pytest.mark.parametrize("frame", ["world", pytest.param("local", marks=pytest.mark.full)])
def test_talos_hands_and_feet_match_pinocchio(frame):
    example = EXAMPLES["talos_hands_feet"]
    worst = _casadi_comparison(example.spec(), [parse_task(t) for t in example.tasks], frame, 200)
    assert len(worst) == 14 and max(worst.values()) <= TOLERANCE, worst


@pytest.mark.full
def test_talos_hands_and_feet_compiled_match_pinocchio(generator):
    assert_matches_pinocchio(generator.example("talos_hands_feet", "world", "-O1"), 200)


def _delassus(model, data, q, frames):
    """Pinocchio's O(n) Delassus matrix of 6-D contacts at ``frames`` (LOCAL, [linear; angular])."""
    import pinocchio as pin

    models, datas = pin.StdVec_RigidConstraintModel(), pin.StdVec_RigidConstraintData()
    for name in frames:
        frame = model.frames[model.getFrameId(name)]
        models.append(pin.RigidConstraintModel(pin.ContactType.CONTACT_6D, model, frame.parentJoint,
                                               frame.placement, pin.ReferenceFrame.LOCAL))
        datas.append(models[-1].createData())
    return pin.computeDelassusMatrix(model, data, q, models, datas, 0.0)


def test_local_omega_is_pinocchios_delassus_matrix(generator):
    g = generator.example("pr2_two_hands", "local", "-O1")
    model, data = g.robot.reference, g.robot.reference.createData()
    rng = np.random.default_rng(8)
    for _ in range(50):
        q = g.reference.random_configuration(rng)
        _, (omega,) = g.library.call("omega", q)
        delassus = _delassus(model, data, g.reference.pinocchio_q(q), g.robot.reference_frames)
        assert relative_error(omega, delassus) <= TOLERANCE


@pytest.mark.parametrize("robot", ["pr2_two_hands", "baxter_two_hands"])
def test_the_law_gives_every_frame_its_commanded_acceleration(generator, robot):
    assert_law_gives_commanded_acceleration(generator.example(robot, "world", "-O1"), 100, 9)


def test_arms_that_share_no_joint_have_exact_zero_blocks(generator):
    # Baxter's torso joint is fixed: the two arms' Ω and Λ are block-diagonal, written as such.
    example = EXAMPLES["baxter_two_hands"]
    robot = load_robot(example.spec())
    built = {b.spec.key: b for b in build_functions(robot.chain, GenerationOptions(extra_tasks=(ALL,)), "x")}
    q = ca.SX.sym("q", robot.chain.nq)
    for key in ("omega", "lambda"):
        matrix = ca.reshape(built[key].function.call([q, 1.0])[0], 12, 12)
        cross = [matrix[i, j] for i in range(6) for j in range(6, 12)]
        assert all(entry.is_zero() for entry in cross), key
        assert not any(matrix[i, i].is_zero() for i in range(12))


@pytest.mark.parametrize("second", [["--task", "x"], []])
def test_frames_that_cannot_move_independently_are_refused_naming_them(capsys, tmp_path, second):
    # The palm and the tool frame fixed to it: any task on the tool frame beside the palm's
    # full frame is a combination of the palm's rows (Ω singular everywhere); two full frames
    # there have more rows than the arm and torso have joints.
    code = main(["--example", "pr2", "--tip", "l_gripper_palm_link", "--tip", "l_gripper_tool_frame", *second,
                 "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 1 and "l_gripper_palm_link" in err and "l_gripper_tool_frame" in err, err
    assert "--task" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_a_task_after_a_tip_applies_to_that_tip(capsys, tmp_path):
    import json

    out = tmp_path / "pr2"
    assert main(["--example", "pr2", "--task", "position", "--tip", "l_gripper_palm_link",
                 "--tip", "r_gripper_palm_link", "--task", "x,y,rz", "--tip-offset", "0", "0", "0.1", "0", "0", "0",
                 "--out", str(out), "--quiet"]) == 0
    manifest = json.loads((out / "pr2.json").read_text())
    assert [(b["tip"], b["task"], b["rows"]) for b in manifest["tips"]] == [
        ("l_gripper_palm_link", ["x", "y", "z"], [0, 3]), ("r_gripper_palm_link", ["x", "y", "rz"], [3, 6])]
    assert manifest["tips"][1]["tip_offset"] == [0.0, 0.0, 0.1, 0.0, 0.0, 0.0]
    assert manifest["task_dim"] == 6 and manifest["functions"]["pose"]["arguments"][1]["shape"] == [3, 2]
    assert main(["verify", str(out), "--example", "pr2", "--samples", "30"]) == 0
    assert "all 14 functions within" in capsys.readouterr().out


def test_the_frames_joints_come_first_in_depth_first_order(generator):
    g = generator.example("pr2_two_hands", "world", "-O1")
    joints = g.package.manifest["joints"]
    assert joints[0] == "torso_lift_joint" and joints[1].startswith("l_") and joints[-1].startswith("r_")
    assert g.package.manifest["free_branches"] == []


def test_a_payload_on_each_frame_matches_pinocchio(generator):
    # Ten numbers per tip, each on its own body (PR2's two hands): against Pinocchio with both
    # boxes added, and through the binding, which holds one column per tip.
    import osc_codegen

    g = generator.spec(EXAMPLES["pr2_two_hands"].spec(), "world", "pr2_two_hands_payload", ALL, "-O1",
                       payload=True, extra_tasks=(ALL,))
    assert g.package.manifest["functions"]["lambda"]["arguments"][1]["shape"] == [10, 2]
    assert_matches_pinocchio(g, 100)
    robot = osc_codegen.load(g.folder)
    q = g.reference.random_configuration(np.random.default_rng(10))
    empty = robot.lambda_(q)
    robot.set_payload(np.column_stack([np.r_[1.5, np.zeros(9)], np.zeros(10)]))
    assert not np.allclose(robot.lambda_(q), empty)
    with pytest.raises(ValueError, match="10 finite numbers per tip"):
        robot.set_payload(np.zeros(10))
