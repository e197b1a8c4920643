"""Legged robots: the floating base as a task frame, contact frames, and the whole-body law
(``wbc``) against Pinocchio's rigid-contact dynamics.

The law's physics is checked, not only its formula: the generated joint torques (zeros on the
base) go into the KKT system of Pinocchio's M, h and its contact Jacobians,

    [ M    -J_sᵀ ] [ q̈ ]   [ Sᵀ τ - h ]
    [ J_s   0    ] [ f ] = [ -J̇_s q̇  ],

over the stance contacts s; every task row and every swing contact must then get its a_des,
and the stance forces must be the generated f. Go2 of example-robot-data: four point feet.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from osc_codegen.catalog import GenerationOptions, parse_task
from osc_codegen.cli import main
from osc_codegen.errors import ModelError, UsageError
from osc_codegen.examples import EXAMPLES
from osc_codegen.model import RobotSpec, load_robot
from osc_codegen.reference import Reference
from osc_codegen.render import generate_package
from osc_codegen.runtime import STRICT_FLAGS, GeneratedLibrary, compile_shared

from helpers import assert_matches_pinocchio
from urdfs import random_tree

FEET = tuple(f"{leg}_foot" for leg in ("FL", "FR", "RL", "RR"))
#: Every stance of four feet with at least three down (two feet never balance a trunk's six rows).
STANCES = [s for s in itertools.product((0.0, 1.0), repeat=4) if sum(s) >= 3]


@pytest.fixture(scope="module", params=["all", "rx,ry,rz"], ids=["trunk_pose", "trunk_orientation"])
def go2(request, tmp_path_factory):
    """Go2's whole-body law, four point feet and the trunk (its pose: 18 rows, no null space; its
    orientation: 15 rows, a posture torque acts), compiled once per module."""
    spec = EXAMPLES["go2"].spec()
    tasks = [parse_task("position")] * 4 + [parse_task(request.param)]
    options = GenerationOptions(task=tasks[0], extra_tasks=tuple(tasks[1:]), contacts=4,
                                functions=("wbc", "wbc_damped"))
    robot = load_robot(spec)
    package = generate_package(robot, options, "go2")
    folder = tmp_path_factory.mktemp("go2")
    for name, text in package.files.items():
        (folder / name).write_text(text)
    library = compile_shared(folder, "go2", folder / "libgo2.so", "gcc", (*STRICT_FLAGS, "-O1"))
    return GeneratedLibrary(library, package.manifest), Reference.of(robot, options), options


def _state(reference: Reference, rng: np.random.Generator):
    q = reference.random_configuration(rng)
    return q, rng.uniform(-1.0, 1.0, 18)


def _kkt(ref, stance, tau_actuated, contact_rows):
    """q̈ and the stance forces of Pinocchio's rigid-contact dynamics under ``tau_actuated``."""
    rows = [r for k, (a, b) in enumerate(contact_rows) if stance[k] for r in range(a, b)]
    J_s, a_s = ref.jacobian[rows], ref.bias_acceleration[rows]
    nv, m = ref.mass_matrix.shape[0], len(rows)
    K = np.block([[ref.mass_matrix, -J_s.T], [J_s, np.zeros((m, m))]])
    rhs = np.concatenate([np.concatenate([np.zeros(6), tau_actuated]) - ref.nonlinear, -a_s])
    solution = np.linalg.solve(K, rhs)
    return solution[:nv], solution[nv:], rows


@pytest.mark.parametrize("stance", STANCES, ids=lambda s: "".join(str(int(v)) for v in s))
def test_the_whole_body_law_gives_every_row_its_acceleration_under_rigid_contacts(go2, stance):
    library, reference, options = go2
    rng = np.random.default_rng(int(sum(v * 2 ** k for k, v in enumerate(stance))))
    checked = 0
    for _ in range(40):
        q, qd = _state(reference, rng)
        ref = reference.values(q, qd)
        if np.linalg.cond(ref.omega) > 1e6:
            continue
        a_des = rng.normal(size=options.task_dim)
        stance_rows = [r for k, (a, b) in enumerate(options.contact_rows) if stance[k] for r in range(a, b)]
        a_des[stance_rows] = 0.0  # a stance foot held
        tau0 = rng.normal(size=12) * 5.0
        rc, (tau, force) = library.call("wbc", q, qd, np.array(stance), a_des, tau0)
        assert rc == 0 and tau.shape == (12,) and force.shape == (12,)
        qdd, f_stance, rows = _kkt(ref, stance, tau, options.contact_rows)
        achieved = ref.jacobian @ qdd + ref.bias_acceleration
        scale = 1.0 + np.abs(a_des).max()
        np.testing.assert_allclose(achieved, a_des, rtol=0, atol=1e-9 * scale * np.linalg.cond(ref.omega))
        np.testing.assert_allclose(force[rows], f_stance, rtol=0, atol=1e-9 * (1.0 + np.abs(f_stance).max()) * 10)
        swing = [r for r in range(12) if r not in rows]
        assert np.all(force[swing] == 0.0)
        checked += 1
    assert checked >= 30


def test_the_contact_forces_are_the_least_norm_balance_of_the_base(go2):
    library, reference, options = go2
    rng = np.random.default_rng(3)
    for stance in STANCES:
        q, qd = _state(reference, rng)
        ref = reference.values(q, qd)
        J = ref.row_weights(np.array(stance))[:, None] * ref.jacobian[:12, :6]  # a swing foot's rows zero
        a_des, tau0 = rng.normal(size=options.task_dim), rng.normal(size=12)
        rc, (tau, force) = library.call("wbc", q, qd, np.array(stance), a_des, tau0)
        assert rc == 0
        # The balance: the forces' base wrench is the law's, J_c,b^T f = Gamma_b.
        gamma = ref.osc(a_des, np.concatenate([np.zeros(6), tau0]))
        np.testing.assert_allclose(ref.jacobian[:12, :6].T @ force, gamma[:6], rtol=0,
                                   atol=1e-9 * np.abs(gamma[:6]).max())
        # The least norm: f = J̃ y lies in the range of J̃, where its projection leaves it unchanged.
        in_range = J @ np.linalg.lstsq(J, force, rcond=None)[0]
        np.testing.assert_allclose(in_range, force, rtol=0, atol=1e-9 * np.abs(force).max())


def test_a_posture_torque_changes_the_torques_and_forces_but_no_row(go2):
    library, reference, options = go2
    rng = np.random.default_rng(4)
    q, qd = _state(reference, rng)
    ref = reference.values(q, qd)
    stance, a_des = np.ones(4), rng.normal(size=options.task_dim)
    a_des[:12] = 0.0  # the feet held
    _, (tau_a, f_a) = library.call("wbc", q, qd, stance, a_des, np.zeros(12))
    _, (tau_b, f_b) = library.call("wbc", q, qd, stance, a_des, rng.normal(size=12) * 5.0)
    qdd_a, _, _ = _kkt(ref, stance, tau_a, options.contact_rows)
    qdd_b, _, _ = _kkt(ref, stance, tau_b, options.contact_rows)
    np.testing.assert_allclose(ref.jacobian @ qdd_b, ref.jacobian @ qdd_a, rtol=0, atol=1e-8)
    if options.task_dim < 18:  # a null space: τ₀ acts there
        assert np.abs(tau_b - tau_a).max() > 1e-3 and np.abs(f_b - f_a).max() > 1e-3
    else:
        np.testing.assert_allclose(tau_b, tau_a, rtol=0, atol=1e-9 * np.abs(tau_a).max())


@pytest.mark.parametrize("stance", [(1.0, 0.0, 0.0, 1.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)],
                         ids=["diagonal_pair", "one_foot", "flight"])
def test_a_stance_that_cannot_balance_the_base_returns_2_and_nan(go2, stance):
    library, reference, options = go2
    rng = np.random.default_rng(5)
    q, qd = _state(reference, rng)
    rc, outputs = library.call("wbc", q, qd, np.array(stance), rng.normal(size=options.task_dim), np.zeros(12))
    assert rc == 2 and all(np.all(np.isnan(v)) for v in outputs)


def test_the_whole_body_law_matches_pinocchio_at_random_stances(go2):
    library, reference, _ = go2
    from osc_codegen.verify import compare_with_reference

    result = compare_with_reference(library, reference, 60, seed=6)
    assert min(result.compared["wbc"], result.compared["wbc_damped"]) >= 20 and not result.failed_calls, result
    assert max(result.max_error.values()) <= 1e-9, result.max_error


def test_the_damped_law_holds_the_stance_feet_and_gives_way_on_the_tasks(go2):
    """Damping on the task rows only: with a large damping the tasks lag their a_des, but every
    stance foot is still held exactly (its row is not damped), and the damping going to 0 gives
    the undamped law."""
    library, reference, options = go2
    rng = np.random.default_rng(14)
    stance = np.ones(4)
    q, qd = _state(reference, rng)
    ref = reference.values(q, qd)
    a_des = rng.normal(size=options.task_dim)
    a_des[:12] = 0.0
    tau0 = rng.normal(size=12)
    rc, (tau, _) = library.call("wbc_damped", q, qd, stance, a_des, tau0, 1.0)
    assert rc == 0
    qdd, _, _ = _kkt(ref, stance, tau, options.contact_rows)
    achieved = ref.jacobian @ qdd + ref.bias_acceleration
    np.testing.assert_allclose(achieved[:12], 0.0, rtol=0, atol=1e-9)
    assert np.abs(achieved[12:] - a_des[12:]).max() > 1e-3
    _, undamped = library.call("wbc", q, qd, stance, a_des, tau0)
    _, nearly = library.call("wbc_damped", q, qd, stance, a_des, tau0, 1e-12)
    for got, want in zip(nearly, undamped):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-6 * np.abs(want).max())


@pytest.mark.parametrize("damping, stance, code", [(0.0, (1.0, 1.0, 1.0, 1.0), 1), (np.nan, (1.0, 1.0, 1.0, 1.0), 1),
                                                   (1e-3, (1.0, -1.0, 1.0, 1.0), 2), (1e-3, (1.0, 0.0, 0.0, 1.0), 2)])
def test_the_damped_law_refuses_what_it_cannot_use(go2, damping, stance, code):
    library, reference, options = go2
    q, qd = _state(reference, np.random.default_rng(15))
    rc, outputs = library.call("wbc_damped", q, qd, np.array(stance), np.zeros(options.task_dim), np.zeros(12), damping)
    assert rc == code and all(np.all(np.isnan(v)) for v in outputs)


def _floating_tree(tmp_path_factory) -> RobotSpec:
    urdf = tmp_path_factory.mktemp("legged") / "floating_tree.urdf"
    urdf.write_text(random_tree(7, 61, ("revolute", "prismatic"), name="floating_tree", floating_root=True))
    return RobotSpec(urdf, "base", free_branches=True)


@pytest.mark.parametrize("frame", ["world", pytest.param("local", marks=pytest.mark.full)])
def test_the_floating_base_alone_is_a_task_frame(generator, tmp_path_factory, frame):
    g = generator.spec(_floating_tree(tmp_path_factory), frame, f"floating_tree_base_{frame}", optimisation="-O1")
    assert g.package.manifest["tip"] == "base" and g.library.nv == 13
    assert_matches_pinocchio(g, 60, seed=7)


@pytest.mark.parametrize("frame", [pytest.param("world", marks=pytest.mark.full), "local"])
def test_the_floating_base_among_other_task_frames(generator, tmp_path_factory, frame):
    spec = replace(_floating_tree(tmp_path_factory), tip="tip", extra_tips=(("base", ()),))
    g = generator.spec(spec, frame, f"floating_tree_tip_base_{frame}", parse_task("position"), "-O1",
                       extra_tasks=(parse_task("all"),))
    assert [block["tip"] for block in g.package.manifest["tips"]] == ["tip", "base"]
    assert_matches_pinocchio(g, 60, seed=8)


def test_a_frame_on_a_fixed_root_is_still_refused(tmp_path):
    urdf = tmp_path / "fixed_tree.urdf"
    urdf.write_text(random_tree(4, 62, name="fixed_tree", path=4))
    with pytest.raises(ModelError, match="attached to the root"):
        load_robot(RobotSpec(urdf, "base"))


def test_a_frame_given_as_contact_and_as_tip_is_refused_by_name():
    with pytest.raises(UsageError, match="'FL_foot' is given as --contact and as --tip"):
        replace(EXAMPLES["go2"].spec(), tip="FL_foot")


def test_contact_frames_need_a_floating_base(tmp_path):
    urdf = tmp_path / "fixed_tree.urdf"
    urdf.write_text(random_tree(4, 63, name="fixed_tree", path=4))
    with pytest.raises(ModelError, match="contact frames balance a floating base"):
        load_robot(RobotSpec(urdf, "tip", contacts=(("link2", ()),)))


def test_the_whole_body_law_needs_contact_frames():
    with pytest.raises(UsageError, match="needs contact frames"):
        GenerationOptions(functions=("wbc",))


def test_the_command_line_stacks_contacts_first(tmp_path, capsys):
    out = tmp_path / "go2"
    args = [str(EXAMPLES["go2"].spec().urdf), "--floating-base", "--tip", "base", "--task", "rx,ry,rz"]
    for foot in FEET[:3]:
        args += ["--contact", foot, "--task", "position"]
    assert main([*args, "--functions", "wbc", "--out", str(out), "--quiet"]) == 0
    import json

    manifest = json.loads((out / "go2_description.json").read_text())
    blocks = [(b["tip"], b.get("contact", False), b["rows"]) for b in manifest["tips"]]
    assert blocks == [("FL_foot", True, [0, 3]), ("FR_foot", True, [3, 6]), ("RL_foot", True, [6, 9]),
                      ("base", False, [9, 12])]
    wbc = {a["name"]: a["shape"] for a in manifest["functions"]["wbc"]["arguments"]}
    # The fourth leg carries no frame: locked, so 9 actuated joints.
    assert wbc == {"q": [16], "qd": [15], "stance": [3], "a_des": [12], "tau0_actuated": [9], "tau": [9],
                   "force": [9]}
    assert (manifest["tip"], manifest["task"]) == ("base", ["rx", "ry", "rz"])  # the first --tip frame's
    # verify reads the contacts back from the manifest and compares the law with Pinocchio.
    capsys.readouterr()
    assert main(["verify", str(out), "--urdf", args[0], "--samples", "40"]) == 0
    assert "go2_description_wbc" in capsys.readouterr().out
    # The binding says what code 2 means.
    import osc_codegen
    from osc_codegen.errors import OscError

    robot = osc_codegen.load(out)
    q = np.r_[0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 1.0, [0.0, 0.8, -1.6] * 3]
    tau, force = robot.wbc(q, np.zeros(15), [1.0, 1.0, 1.0], np.zeros(12))
    assert force[2::3].sum() > 0.0  # the ground pushes up
    with pytest.raises(OscError, match="the stance cannot balance the base"):
        robot.wbc(q, np.zeros(15), [1.0, 0.0, 0.0], np.zeros(12))


def test_an_examples_task_frames_take_the_options_given_before_any_tip():
    from osc_codegen.cli import parser
    from osc_codegen.cli_options import robot_spec, task_texts

    args = parser().parse_args(["--example", "go2", "--task", "rx,ry,rz"])
    assert [name for name, _ in robot_spec(args).tips] == [*FEET, "base"]
    assert task_texts(args) == ["position"] * 4 + ["rx,ry,rz"]  # the trunk's, not the first foot's
    args = parser().parse_args(["--example", "go2", "--tip", "imu"])  # the example's contacts stand
    assert [name for name, _ in robot_spec(args).contacts] == list(FEET) and task_texts(args)[-1] == "all"


def test_every_function_of_a_robot_with_contacts_matches_pinocchio():
    """Go2's stack with contacts through every catalogue function, as traced (CasADi evaluates the
    expressions the C is printed from; the compiled law is compared above)."""
    from osc_codegen.functions import build_functions
    from osc_codegen.verify import TracedFunctions, compare_with_reference

    robot, options = load_robot(EXAMPLES["go2"].spec()), EXAMPLES["go2"].options()
    traced = TracedFunctions(build_functions(robot.chain, options, "go2"), robot.chain.nv, options.task_dim)
    result = compare_with_reference(traced, Reference.of(robot, options), 40, seed=16)
    assert set(result.max_error) == {spec.key for spec in options.specs()} and not result.failed_calls, result
    assert max(result.max_error.values()) <= 1e-9, result.max_error


@pytest.fixture(scope="module")
def go2_twins(tmp_path_factory):
    """Go2's law with its batch twin, in double (clang, libm's sin and cos per lane: bit for bit;
    gcc with AVX2 vectors) and as a float build."""
    robot = load_robot(EXAMPLES["go2"].spec())
    root = tmp_path_factory.mktemp("go2_twins")
    built = {}
    for real, compiler, flags in (("double", "clang", ("-DGO2_SCALAR_TRIG",)), ("double", "gcc", ("-mavx2", "-mfma")),
                                  ("float", "gcc", ())):
        options = EXAMPLES["go2"].options(functions=("wbc", "wbc_damped"), batch=real == "double", real=real)
        package = generate_package(robot, options, "go2")
        folder = root / f"{real}_{compiler}"
        folder.mkdir()
        for name, text in package.files.items():
            (folder / name).write_text(text)
        # -O0: the twins' C and arithmetic are what is checked (tests/test_batch.py builds its twins so too).
        library = compile_shared(folder, "go2", folder / "libgo2.so", compiler, (*STRICT_FLAGS, *flags, "-O0"))
        built[real, compiler] = GeneratedLibrary(library, package.manifest)
    return built, Reference.of(robot, EXAMPLES["go2"].options())


#: Robots of the batch call given a stance that cannot hold the trunk, or a refused weight: code 2.
UNBALANCED = {3: (1.0, 0.0, 0.0, 1.0), 4: (0.0, 0.0, 0.0, 0.0), 5: (1.0, 1.0, -0.5, 1.0), 6: (1.0, np.nan, 1.0, 1.0)}


@pytest.mark.parametrize("compiler", ["clang", "gcc"])
def test_the_whole_body_laws_twin_is_its_scalar_function_robot_by_robot(go2_twins, compiler):
    built, reference = go2_twins
    library = built["double", compiler]
    count, rng = 13, np.random.default_rng(9)
    q = np.stack([reference.random_configuration(rng) for _ in range(count)])
    qd, a_des, tau0 = rng.uniform(-1, 1, (count, 18)), rng.normal(size=(count, 18)), rng.normal(size=(count, 12))
    stance = rng.uniform(0.2, 2.0, (count, 4))  # weights: every foot in stance, sharing unequally
    for k, s in UNBALANCED.items():
        stance[k] = s
    damping = rng.uniform(1e-4, 1e-2, count)
    damping[7] = -1.0  # refused: code 1
    for key, extra in (("wbc", ()), ("wbc_damped", (damping,))):
        codes, (tau, force) = library.call_batch(key, count, q, qd, stance, a_des, tau0, *extra)
        for k in range(count):
            rc, (tau_k, force_k) = library.call(key, q[k], qd[k], stance[k], a_des[k], tau0[k], *(e[k] for e in extra))
            expected = 2 if k in UNBALANCED else 1 if extra and k == 7 else 0
            assert codes[k] == rc == expected, (key, k)
            if compiler == "clang" or rc:
                assert tau[k].tobytes() == tau_k.tobytes() and force[k].tobytes() == force_k.tobytes(), (key, k)
            else:
                np.testing.assert_allclose(tau[k], tau_k, rtol=0, atol=1e-9 * (1 + np.abs(tau_k).max()))
                np.testing.assert_allclose(force[k], force_k, rtol=0, atol=1e-9 * (1 + np.abs(force_k).max()))


def test_stance_weights_share_the_force_as_the_weighted_least_norm(go2_twins):
    built, reference = go2_twins
    library, rng = built["double", "clang"], np.random.default_rng(10)
    q, qd = _state(reference, rng)
    ref = reference.values(q, qd)
    stance, a_des, tau0 = np.array([0.5, 1.0, 2.0, 1.0]), rng.normal(size=18), rng.normal(size=12)
    rc, (tau, force) = library.call("wbc", q, qd, stance, a_des, tau0)
    expected_tau, expected_force = ref.whole_body(stance, a_des, tau0)
    assert rc == 0
    np.testing.assert_allclose(force, expected_force, rtol=0, atol=1e-9 * np.abs(expected_force).max())
    np.testing.assert_allclose(tau, expected_tau, rtol=0, atol=1e-9 * np.abs(expected_tau).max())
    # The weighted least norm: any other balance of the base costs more in sum |f_k|^2 / w_k.
    J_cb, weights = ref.jacobian[:12, :6], ref.row_weights(stance)
    null = np.linalg.svd(J_cb.T)[2][6:]  # forces that add no wrench on the base
    cost = lambda f: float(np.sum(f * f / weights))  # noqa: E731
    assert all(cost(force + 0.1 * n) > cost(force) for n in null)


def test_the_float_build_of_the_law_stays_within_cond_times_float_epsilon(go2_twins):
    built, reference = go2_twins
    library, rng = built["float", "gcc"], np.random.default_rng(11)
    from osc_codegen.verify import relative_error

    checked = 0
    for _ in range(100):
        q, qd = _state(reference, rng)
        ref = reference.values(q, qd)
        stance = np.array(STANCES[checked % len(STANCES)])
        if np.linalg.cond(ref.omega) > 1e3:  # verify's bound for a float build
            continue
        cond = max(np.linalg.cond(ref.omega), np.linalg.cond(ref.mass_matrix), np.linalg.cond(ref.stance_gram(stance)))
        a_des, tau0 = rng.normal(size=18), rng.normal(size=12)
        rc, (tau, force) = library.call("wbc", q, qd, stance, a_des, tau0)
        expected_tau, expected_force = ref.whole_body(stance, a_des, tau0)
        assert rc == 0
        error = max(relative_error(tau, expected_tau), relative_error(force, expected_force))
        assert error <= 1e-6 * cond, (cond, error)
        checked += 1
    assert checked >= 30


def test_the_stance_forces_are_pinocchios_constrained_dynamics(go2):
    """The second route: Pinocchio's own RigidConstraintModel (CONTACT_3D at each stance foot)
    with constraintDynamics, at states where the stance feet are at rest (q̇ in the null space of
    their Jacobian: there a point's classical acceleration, which the law holds, and Pinocchio's
    constraint agree). Its lambda_c is the force on the robot."""
    import pinocchio as pin

    library, reference, options = go2
    model, data = reference.model, reference.model.createData()
    rng = np.random.default_rng(12)
    for stance in STANCES:
        q, _ = _state(reference, rng)
        ref = reference.values(q, np.zeros(18))
        rows = [r for k, (a, b) in enumerate(options.contact_rows) if stance[k] for r in range(a, b)]
        null = np.linalg.svd(ref.jacobian[rows])[2][len(rows):]  # velocities that leave the stance feet at rest
        qd = null.T @ rng.normal(size=null.shape[0])
        ref = reference.values(q, qd)
        a_des = rng.normal(size=options.task_dim)
        a_des[rows] = 0.0
        rc, (tau, force) = library.call("wbc", q, qd, np.array(stance), a_des, np.zeros(12))
        assert rc == 0
        feet = [FEET[k] for k in range(4) if stance[k]]
        constraints, constraint_data = pin.StdVec_RigidConstraintModel(), pin.StdVec_RigidConstraintData()
        for foot in feet:
            frame = model.frames[model.getFrameId(foot)]
            constraints.append(pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, frame.parentJoint,
                                                        frame.placement, pin.LOCAL_WORLD_ALIGNED))
            constraint_data.append(constraints[-1].createData())
        pin.initConstraintDynamics(model, data, constraints, constraint_data)
        settings = pin.ProximalSettings(1e-14, 1e-12, 100)
        tau_pin = reference.pinocchio_v(np.concatenate([np.zeros(6), tau]))
        ddq = pin.constraintDynamics(model, data, reference.pinocchio_q(q), reference.pinocchio_v(qd), tau_pin,
                                     constraints, constraint_data, settings)
        np.testing.assert_allclose(data.lambda_c, force[rows], rtol=0, atol=1e-8 * np.abs(force).max())
        achieved = ref.jacobian @ ddq[reference.perm] + ref.bias_acceleration
        np.testing.assert_allclose(achieved, a_des, rtol=0, atol=1e-8 * (1 + np.abs(a_des).max()))


@pytest.mark.full
@pytest.mark.parametrize("stance", [(1.0, 1.0), (1.0, 0.0), (0.0, 1.0)], ids=["both", "left", "right"])
def test_talos_on_flat_feet_gets_every_row_under_rigid_contacts(tmp_path_factory, stance):
    """Talos: two flat feet (six rows each) in contact, both hands and the trunk's orientation as
    tasks; every stance of the two feet (one flat foot alone balances the base)."""
    spec = RobotSpec(EXAMPLES["talos_hands_feet"].spec().urdf, "gripper_left_base_link", floating_base=True,
                     extra_tips=(("gripper_right_base_link", ()), ("torso_2_link", ())),
                     contacts=(("left_sole_link", ()), ("right_sole_link", ())))
    tasks = [parse_task("all")] * 4 + [parse_task("rx,ry,rz")]
    options = GenerationOptions(task=tasks[0], extra_tasks=tuple(tasks[1:]), contacts=2, functions=("wbc",))
    robot = load_robot(spec)
    package = generate_package(robot, options, "talos")
    folder = tmp_path_factory.mktemp("talos")
    for name, text in package.files.items():
        (folder / name).write_text(text)
    library = GeneratedLibrary(compile_shared(folder, "talos", folder / "libtalos.so", "gcc", (*STRICT_FLAGS, "-O1")),
                               package.manifest)
    reference = Reference.of(robot, options)
    rng = np.random.default_rng(13)
    na = robot.chain.nv - 6
    checked = 0
    for _ in range(20):
        q = reference.random_configuration(rng)
        qd = rng.uniform(-0.5, 0.5, robot.chain.nv)
        ref = reference.values(q, qd)
        if np.linalg.cond(ref.omega) > 1e6:
            continue
        a_des = rng.normal(size=options.task_dim)
        rows = [r for k, (a, b) in enumerate(options.contact_rows) if stance[k] for r in range(a, b)]
        a_des[rows] = 0.0
        rc, (tau, force) = library.call("wbc", q, qd, np.array(stance), a_des, rng.normal(size=na))
        assert rc == 0 and tau.shape == (na,)
        qdd, f_stance, rows = _kkt(ref, stance, tau, options.contact_rows)
        np.testing.assert_allclose(ref.jacobian @ qdd + ref.bias_acceleration, a_des, rtol=0,
                                   atol=1e-9 * (1 + np.abs(a_des).max()) * np.linalg.cond(ref.omega))
        np.testing.assert_allclose(force[rows], f_stance, rtol=0, atol=1e-8 * (1 + np.abs(f_stance).max()))
        checked += 1
    assert checked >= 10


def test_an_unknown_contact_frame_is_named_as_a_contact(capsys):
    args = [str(EXAMPLES["go2"].spec().urdf), "--floating-base", "--contact", "FL_fot", "--tip", "base"]
    assert main([*args, "--out", "unused"]) != 0
    assert "unknown contact frame 'FL_fot' in go2.urdf" in capsys.readouterr().err


def test_the_damped_law_checks_the_contact_rows_against_the_pivot_threshold(tmp_path):
    """The contact rows are not damped, so their pivots are checked as an undamped factor's: with a
    pivot threshold no contact row meets (0.999 of Omega's largest diagonal entry), wbc_damped
    refuses (code 1) a state that the default threshold accepts."""
    robot = load_robot(EXAMPLES["go2"].spec())
    rng = np.random.default_rng(17)
    reference = Reference.of(robot, EXAMPLES["go2"].options())
    q, qd = _state(reference, rng)
    codes = []
    for threshold in (None, 0.999):
        options = EXAMPLES["go2"].options(functions=("wbc_damped",), pivot_threshold=threshold)
        package = generate_package(robot, options, "go2")
        folder = tmp_path / f"threshold_{threshold}"
        folder.mkdir()
        for name, text in package.files.items():
            (folder / name).write_text(text)
        library = GeneratedLibrary(compile_shared(folder, "go2", folder / "libgo2.so", "gcc", (*STRICT_FLAGS, "-O0")),
                                   package.manifest)
        rc, outputs = library.call("wbc_damped", q, qd, np.ones(4), np.zeros(18), np.zeros(12), 1e-3)
        codes.append(rc)
    assert codes == [0, 1] and all(np.all(np.isnan(v)) for v in outputs)


def test_an_mjcf_quadruped_on_its_foot_sites_matches_mujoco():
    """MJCF as MuJoCo users write it: four foot sites as contacts and the trunk's pose, the law
    against MuJoCo's own dynamics of the file (traced: CasADi evaluates what the C is printed from)."""
    import warnings

    from osc_codegen.functions import build_functions
    from osc_codegen.verify import TracedFunctions, compare_with_reference, reference_for

    from helpers import DATA

    feet = tuple((f"foot_{leg}", ()) for leg in ("fr", "fl", "rr", "rl"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the file's damping and actuators, which test_mjcf.py checks are said
        robot = load_robot(RobotSpec(DATA / "mjcf_quadruped.xml", "trunk", contacts=feet))
    tasks = [parse_task("position")] * 4 + [parse_task("all")]
    options = GenerationOptions(task=tasks[0], extra_tasks=tuple(tasks[1:]), contacts=4,
                                functions=("wbc", "wbc_damped", "jacobian"))
    traced = TracedFunctions(build_functions(robot.chain, options, "quadruped"), robot.chain.nv, options.task_dim)
    reference, against = reference_for(robot, options)
    assert against.startswith("MuJoCo")
    result = compare_with_reference(traced, reference, 40, seed=18)
    assert min(result.compared["wbc"], result.compared["wbc_damped"]) >= 15 and not result.failed_calls, result
    assert max(result.max_error.values()) <= 1e-9, result.max_error
