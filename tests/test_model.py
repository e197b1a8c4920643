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
    R = axis_alignment(np.array(axis, dtype=float))
    a = np.array(axis, dtype=float) / np.linalg.norm(axis)
    np.testing.assert_allclose(R @ [0, 0, 1], a, atol=1e-12)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_coordinate_axes_align_exactly():
    for k in range(3):
        for sign in (1, -1):
            R = axis_alignment(sign * np.eye(3)[k])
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
