"""The model stage on its own: names, frames, merged inertias."""

from __future__ import annotations

import numpy as np
import pytest

from osc_codegen.model import axis_alignment, c_identifier


@pytest.mark.parametrize("raw,ident", [("panda", "panda"), ("UR5 robot", "ur5_robot"), ("2link", "robot_2link"),
                                       ("a-b/c*/", "a_b_c__"), ("", "robot")])
def test_robot_name_becomes_a_c_identifier(raw, ident):
    assert c_identifier(raw) == ident


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 0, 0), (0, -1, 0), (0, 0, -1),
                                  (0.6, 0.0, 0.8), (0.0, 0.0, -0.9999999), (1, 2, 3)])
def test_axis_alignment_is_a_rotation_taking_z_onto_the_axis(axis):
    R = np.array(axis_alignment(np.array(axis, dtype=float)))
    a = np.array(axis, dtype=float) / np.linalg.norm(axis)
    np.testing.assert_allclose(R @ [0, 0, 1], a, atol=1e-12)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_coordinate_axes_align_exactly():
    for k in range(3):
        for sign in (1, -1):
            R = np.array(axis_alignment(sign * np.eye(3)[k]))
            assert set(np.unique(R)) <= {-1.0, 0.0, 1.0}


def test_panda_chain_is_seven_links_with_merged_hand(generator):
    chain = generator.example("panda").robot.chain
    assert chain.joints == tuple(f"panda_joint{i}" for i in range(1, 8))
    # Link 7 carries the hand and both fingers (example-robot-data's masses).
    import pinocchio as pin

    from osc_codegen.examples import EXAMPLES, example_urdf

    full = pin.buildModelFromUrdf(str(example_urdf(EXAMPLES["panda"].urdf)))
    expected = full.inertias[7].mass + full.inertias[8].mass + full.inertias[9].mass
    assert chain.links[-1].mass == pytest.approx(expected)


def _rotation_entries(chain) -> np.ndarray:
    return np.concatenate([np.ravel(link.placement.rotation) for link in chain.links])


def test_constants_within_round_off_are_exact_by_default():
    from dataclasses import replace

    from osc_codegen.examples import EXAMPLES
    from osc_codegen.model import ROUND_OFF, load_robot

    spec = EXAMPLES["panda"].spec()
    default = _rotation_entries(load_robot(spec).chain)
    as_pinocchio = _rotation_entries(load_robot(replace(spec, snap_tolerance=0.0)).chain)
    # Panda writes its right angles as 1.5707963267948966, the double nearest pi/2:
    # Pinocchio's entries of 2.2e-16 become exact zeros, and nothing moves by more.
    assert np.any((as_pinocchio != 0) & (np.abs(as_pinocchio) < ROUND_OFF))
    assert not np.any((default != 0) & (np.abs(default) < 1e-6))
    assert np.max(np.abs(default - as_pinocchio)) <= ROUND_OFF


def test_a_truncated_pi_is_kept_by_default():
    from osc_codegen.examples import EXAMPLES
    from osc_codegen.model import load_robot

    # UR5's 1.57079632679 is 4.9e-12 short of pi/2: a change of the model, only --snap-angles makes it.
    entries = np.abs(_rotation_entries(load_robot(EXAMPLES["ur5"].spec()).chain))
    assert np.any((entries > 1e-13) & (entries < 1e-10))


def _objects(chain) -> list[tuple[tuple[float, ...], float | None]]:
    """Each constant object of a chain: its entries, and its scale where fixed (1 for a rotation)."""
    objects = []
    for link in chain.links:
        objects += [(np.ravel(link.placement.rotation), 1.0), (link.placement.translation, None), (link.com, None),
                    (np.ravel(link.inertia_com), None)]
    return objects + [(np.ravel(chain.tip_placement.rotation), 1.0), (chain.tip_placement.translation, None)]


def test_round_off_residues_of_every_constant_are_exact():
    from dataclasses import replace

    from osc_codegen.arith import EPSILON
    from osc_codegen.examples import EXAMPLES
    from osc_codegen.frames import reframe
    from osc_codegen.model import RESIDUE, load_robot

    # SO-101's exporter wrote rpy="4.02456e-15 8.67362e-16 -1.5708" (18 and 4 ulps of 1) on wrist_flex.
    spec = EXAMPLES["so101"].spec()
    default, raw = load_robot(spec).chain, load_robot(replace(spec, snap_tolerance=0.0)).chain
    assert default.exact_residues and not raw.exact_residues
    bound = RESIDUE * EPSILON
    changed = 0
    for (exact, scale), (parsed, _) in zip(_objects(default) + _objects(reframe(default)),
                                           _objects(raw) + _objects(reframe(replace(default, exact_residues=False)))):
        exact, parsed = np.asarray(exact), np.asarray(parsed)
        size = scale or np.max(np.abs(parsed))
        moved = exact != parsed
        assert np.all(np.abs(exact - parsed)[moved] <= bound * size)
        assert np.all(np.isin(np.abs(exact[moved]), (0.0, 1.0)))
        assert not np.any((exact != 0) & (np.abs(exact) <= bound * size))
        changed += int(moved.sum())
    assert changed >= 4


def test_the_manifest_records_the_residue_bound(generator):
    from osc_codegen.arith import EPSILON
    from osc_codegen.model import RESIDUE

    assert generator.package("panda").manifest["residue_bound"] == RESIDUE * EPSILON
