"""Operation counts: deterministic, so they are checked here; timings are not
(benchmarks/run.py measures those). The naive route is the baseline the recursions are
measured against, and a cross-check of the numbers."""

from __future__ import annotations

import numpy as np
import pytest

from osc_codegen.catalog import GenerationOptions
from osc_codegen.examples import EXAMPLES
from osc_codegen.frames import reframe, same_kinematics
from osc_codegen.functions import build_functions
from osc_codegen.model import RobotSpec, load_robot
from osc_codegen.verify import compare_with_reference

from helpers import ROBOTS
from urdfs import random_chain


def _ops(chain, **options) -> dict[str, int]:
    return {b.spec.key: b.ops for b in build_functions(chain, GenerationOptions(**options), "x")}


@pytest.fixture(scope="module")
def chains(tmp_path_factory):
    folder = tmp_path_factory.mktemp("chains")
    out = {}
    for n in (12, 48):
        urdf = folder / f"chain{n}.urdf"
        urdf.write_text(random_chain(n, seed=n))
        out[n] = load_robot(RobotSpec(urdf, "tip")).chain
    return out


@pytest.mark.parametrize("robot", ROBOTS)
def test_naive_route_matches_pinocchio(generator, robot):
    g = generator.spec(EXAMPLES[robot].spec(), "world", f"{robot}_naive", algorithm="naive")
    assert g.package.manifest["algorithm"] == "naive"
    result = compare_with_reference(g.library, g.reference, 100, seed=51)
    assert not result.failed_calls
    assert max(result.max_error.values()) <= 1e-9, result.max_error


#: Operation counts of the default output today (a regression fails; an improvement
#: lowers them). At 6–7 joints the naive route still costs less for Panda's Ω in the world
#: frame (1,372 against 1,451; Λ costs less, 1,569 against 1,593), and the full set costs less
#: (Panda 0.89, UR5 0.80): BENCHMARKS.md.
CEILINGS = {
    "panda": {"lambda": 1569, "coriolis": 2390, "gravity": 1592, "jtf": 146, "dynamics": 2923, "osc": 2558},
    "ur5": {"lambda": 855, "coriolis": 1326, "gravity": 824, "jtf": 133, "dynamics": 1688, "osc": 1420},
}


@pytest.mark.parametrize("robot", ROBOTS)
def test_operation_counts_do_not_regress(robot):
    ops = _ops(load_robot(EXAMPLES[robot].spec()).chain)
    for key, ceiling in CEILINGS[robot].items():
        assert ops[key] <= ceiling, (key, ops[key], ceiling)


@pytest.mark.parametrize("robot", ROBOTS)
def test_no_function_costs_more_than_its_naive_twin_in_the_local_frame(robot):
    # The recursions work in body coordinates: in the world frame they pay for the last
    # body's rotation and the naive route does not (BENCHMARKS.md), so some of its
    # functions are cheaper there at 6-7 joints. Here, the full set: Panda 0.75, UR5 0.69.
    chain = load_robot(EXAMPLES[robot].spec()).chain
    recursive, naive = _ops(chain, frame="local"), _ops(chain, frame="local", algorithm="naive")
    assert all(recursive[key] <= naive[key] for key in recursive), {k: (recursive[k], naive[k]) for k in recursive}
    assert recursive["dynamics"] + recursive["jtf"] <= 0.85 * (naive["dynamics"] + naive["jtf"])


@pytest.mark.parametrize("robot", ROBOTS)
def test_full_set_costs_less_than_the_naive_route_in_the_world_frame(robot):
    # Panda 0.89, UR5 0.80 today.
    chain = load_robot(EXAMPLES[robot].spec()).chain
    recursive, naive = _ops(chain), _ops(chain, algorithm="naive")
    assert recursive["dynamics"] + recursive["jtf"] < naive["dynamics"] + naive["jtf"]


@pytest.mark.parametrize("robot", ROBOTS)
def test_world_frame_sweeps_end_before_the_last_joint_turn(robot, monkeypatch):
    # The tip point lies on the last joint's axis (Panda, UR5): eq. 58's last step, the
    # accelerations and the rotation to the root skip that joint's turn (55 and 71
    # operations of `lambda`), and no world-frame `lambda` costs more than its naive twin.
    from osc_codegen import recursions

    chain = load_robot(EXAMPLES[robot].spec()).chain
    keys = ("lambda", "dynamics")
    ended, naive = _ops(chain, functions=keys), _ops(chain, functions=keys, algorithm="naive")
    monkeypatch.setattr(recursions, "before_last_turn", lambda *args: None)
    turned = _ops(chain, functions=keys)
    assert all(ended[key] <= turned[key] - 50 for key in keys), (ended, turned)
    assert ended["lambda"] <= naive["lambda"], (ended, naive)


def test_a_tip_point_off_the_last_axis_turns_with_the_sweeps(monkeypatch):
    # SO-101's gripper frame is off its last joint's axis: the tip point turns with the
    # sweeps' axes (6 operations), and the turns it saves still pay (`lambda` 1,389 → 1,359).
    from osc_codegen import recursions

    chain = load_robot(EXAMPLES["so101"].spec()).chain
    options = {"task": ("x", "y", "z"), "functions": ("lambda", "dynamics")}
    ended = _ops(chain, **options)
    monkeypatch.setattr(recursions, "before_last_turn", lambda *args: None)
    turned = _ops(chain, **options)
    assert all(ended[key] <= turned[key] - 20 for key in ended), (ended, turned)


@pytest.mark.parametrize("robot", ROBOTS)
def test_mu_and_p_beside_lambda_go_through_its_rotated_factor(robot, monkeypatch):
    # World frame: where Λ = Nᵀ D⁻¹ N is computed too, R̂ Ω⁻¹ v = Nᵀ D⁻¹ L⁻¹ v costs less than
    # solving in the last body's axes and rotating (Panda's `dynamics` 24 fewer); alone, the
    # rotation after the solve costs less (`coriolis`, `gravity` keep it).
    from osc_codegen.linalg import solve
    from osc_codegen.taskspace import TipBasis

    chain = load_robot(EXAMPLES[robot].spec()).chain
    keys = ("coriolis", "dynamics")
    beside = _ops(chain, functions=keys)
    monkeypatch.setattr(TipBasis, "solve_beside_inverse", lambda self, factor, v: self.to_task(solve(factor, v)))
    apart = _ops(chain, functions=keys)
    assert beside["dynamics"] <= apart["dynamics"] - 10 and beside["coriolis"] == apart["coriolis"], (beside, apart)


@pytest.mark.parametrize("robot", ROBOTS)
def test_one_division_per_pivot(robot):
    # With the number 1 as numerator CasADi rewrites every x·(1/d) as x/d (Panda's `dynamics`
    # had 119 divisions for its 13 pivots, and ran 15% slower); the numerator is an input.
    import casadi as ca

    chain = load_robot(EXAMPLES[robot].spec()).chain
    pivots = chain.n + 6  # the joints' D_i, then the 6x6 factor of Omega
    for built in build_functions(chain, GenerationOptions(), "x"):
        f = built.function
        divisions = sum(f.instruction_id(k) in (ca.OP_DIV, ca.OP_INV) for k in range(f.n_instructions()))
        assert divisions <= pivots, (built.spec.key, divisions)


def test_right_angles_exact_to_round_off_save_operations():
    # Panda's 1.5707963267948966 (the double nearest pi/2) is a right angle by default; kept
    # as Pinocchio computes it (--snap-angles 0) its rotation entries of 2.2e-16 cost 434
    # operations of `lambda`.
    from dataclasses import replace

    spec = EXAMPLES["panda"].spec()
    default = _ops(load_robot(spec).chain, functions=("lambda", "dynamics"))
    as_pinocchio = _ops(load_robot(replace(spec, snap_tolerance=0.0)).chain, functions=("lambda", "dynamics"))
    assert all(default[key] < 0.85 * as_pinocchio[key] for key in default), (default, as_pinocchio)


def test_recursions_cost_fewer_operations_than_the_naive_route_from_twelve_joints(chains):
    # The product (both internal frames traced) against the baseline in the URDF's frames,
    # as benchmarks/run.py compares them: about 0.7 at 12 joints, 0.25 at 48.
    recursive, naive = _ops(chains[12]), _ops(chains[12], algorithm="naive", framing="urdf")
    for key in ("lambda", "coriolis", "gravity", "dynamics", "osc"):
        assert recursive[key] < 0.75 * naive[key], (key, recursive[key], naive[key])


def test_operations_grow_linearly_with_the_joints_and_the_naive_route_does_not(chains):
    recursive = {n: _ops(c, functions=("dynamics", "jtf")) for n, c in chains.items()}
    full = {n: r["dynamics"] + r["jtf"] for n, r in recursive.items()}
    # The bound aimed at, ops(96) / ops(12) <= 9 (9/8 of proportional), at 4 times the joints:
    # 4.24 today. Savings at the ends of the chain (eq. 58's columns) raise the ratio.
    assert full[48] / full[12] <= 4.5
    naive = {n: _ops(c, algorithm="naive", framing="urdf", functions=("lambda",)) for n, c in chains.items()}
    assert naive[48]["lambda"] / naive[12]["lambda"] > 8  # cubic


@pytest.mark.parametrize("seed", range(6))
def test_dh_frames_keep_the_kinematics_and_the_numbers(generator, tmp_path, seed):
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(random_chain(6 + seed, seed=100 + seed, kinds=("revolute", "prismatic", "continuous")))
    spec = RobotSpec(urdf, "tip")
    chain = load_robot(spec).chain
    framed = reframe(chain)
    assert framed != chain and same_kinematics(chain, framed)
    g = generator.spec(spec, "world", f"dh_chain_{seed}", framing="dh")
    assert g.package.manifest["frames"] == "dh"
    result = compare_with_reference(g.library, g.reference, 60, seed=seed)
    assert not result.failed_calls
    assert max(result.max_error.values()) <= 1e-9, result.max_error


def test_dh_frames_make_the_constant_rotations_sparse(tmp_path):
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(random_chain(8, seed=7))
    framed = reframe(load_robot(RobotSpec(urdf, "tip")).chain)
    for link in framed.links[1:]:
        R, _ = link.placement.arrays()
        assert R[0, 0] == 1.0 and np.count_nonzero(R) <= 5  # R_x(alpha)


def test_every_count_of_compliance_columns_gives_the_same_omega(tmp_path):
    # Eq. 58 unrolled into columns is exact: the generator keeps the cheapest count, and the
    # others must give the same numbers.
    import casadi as ca

    from osc_codegen import kinematics
    from osc_codegen import recursions as rec

    urdf = tmp_path / "chain.urdf"
    urdf.write_text(random_chain(9, seed=5, kinds=("revolute", "prismatic")))
    chain = load_robot(RobotSpec(urdf, "tip")).chain
    q = ca.SX.sym("q", chain.nq)
    kin = kinematics.link_transforms(chain, q)
    art = rec.articulated_inertias(chain, kin)
    omegas = ca.Function("omegas", [q], [rec.compliance_sweep(chain, kin, art, k).dense() for k in range(chain.n + 1)])
    for sample in np.random.default_rng(3).uniform(-3.0, 3.0, (5, chain.nq)):
        dense, *columns = (np.array(value) for value in omegas(sample))
        for value in columns:
            np.testing.assert_allclose(value, dense, rtol=0, atol=1e-12 * np.abs(dense).max())


def test_each_function_reports_its_frames_and_compliance_columns(generator):
    functions = generator.example("panda").package.manifest["functions"]
    assert {entry["frames"] for entry in functions.values()} <= {"urdf", "dh"}
    assert functions["lambda"]["compliance_columns"] > 0  # the cheapest count is never the dense sweep here
    assert functions["jtf"]["compliance_columns"] is None  # no Ω in it
