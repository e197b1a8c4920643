"""The spatial algebra's structured shortcuts agree with the dense products they
replace; the end-to-end numbers are checked against Pinocchio elsewhere."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from osc_codegen import kinematics, operations
from osc_codegen import recursions as rec
from osc_codegen.examples import EXAMPLES
from osc_codegen.model import load_robot
from osc_codegen.spatial import (
    Composite,
    Transform,
    Turn,
    Vec6,
    axis_turn,
    compose,
    cross_force,
    gyroscopic_torque,
    rigid_body_inertia,
    transform_force,
    transform_force_back,
    transform_point_back,
)


def _rotation(axis: int, angle: float) -> np.ndarray:
    """``R_axis(angle)``."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def _numbers(x: ca.SX) -> np.ndarray:
    return np.array(ca.DM(x))


@pytest.mark.parametrize("axis", range(3))
def test_turn_equals_the_dense_rotation_of_symmetric_and_general_blocks(axis):
    rng = np.random.default_rng(axis)
    A = rng.normal(size=(3, 3))
    A = A + A.T
    B = rng.normal(size=(3, 3))
    angle = rng.uniform(-np.pi, np.pi)
    E = _rotation(axis, angle).T
    turn = Turn.of(axis, ca.SX(np.cos(angle)), ca.SX(np.sin(angle)))
    for t, M in ((turn, E), (turn.transposed(), E.T)):
        assert np.abs(_numbers(t.symmetric(ca.SX(A))) - M @ A @ M.T).max() < 1e-14
        assert np.abs(_numbers(t.general(ca.SX(B))) - M @ B @ M.T).max() < 1e-14


def test_axis_turn_takes_rotations_about_one_axis_and_leaves_signed_permutations_as_matrices():
    for axis in range(3):
        turn = axis_turn(_rotation(axis, 0.3).T)
        assert turn is not None and turn.axis == axis
        assert axis_turn(_rotation(axis, np.pi / 2).round()) is None  # free as a matrix
    assert axis_turn(_rotation(0, 0.3) @ _rotation(2, 0.4)) is None


def test_force_transforms_both_ways_invert_each_other_and_points_move_like_composition():
    rng = np.random.default_rng(3)
    X1 = Transform(ca.SX(_rotation(0, 0.4).T), ca.SX(rng.normal(size=3)))
    X2 = Transform(ca.SX(_rotation(2, -1.1).T), ca.SX(rng.normal(size=3)))
    X = Composite((X1, X2))
    f = Vec6(ca.SX(rng.normal(size=3)), ca.SX(rng.normal(size=3)))
    back = transform_force(X, transform_force_back(X, f))
    assert np.abs(_numbers(back.stacked() - f.stacked())).max() < 1e-14
    p = ca.SX(rng.normal(size=3))
    both = compose(X2, X1)
    assert np.abs(_numbers(transform_point_back(X, p) - (both.r + ca.mtimes(both.E.T, p)))).max() < 1e-14


def test_articulated_inertia_has_a_structural_zero_row_along_the_joint_axis_only_without_armature():
    chain = load_robot(EXAMPLES["ur5"].spec()).chain
    kin = kinematics.link_transforms(chain, ca.SX.sym("q", chain.nq))
    art = rec.articulated_inertias(chain, kin)
    for i, link in enumerate(chain.links):
        k = kinematics.subspace_index(link)
        Ia = art.Ia[i].dense()
        assert all(Ia[k, j].is_zero() and Ia[j, k].is_zero() for j in range(6))
    from dataclasses import replace

    geared = replace(chain, links=tuple(replace(link, armature=0.1) for link in chain.links))
    Ia = rec.articulated_inertias(geared, kin).Ia[0].dense()
    assert not Ia[2, 2].is_zero()


def test_rigid_bias_force_equals_the_product_through_the_spatial_inertia():
    rng = np.random.default_rng(4)
    A = rng.normal(size=(3, 3))
    I = rigid_body_inertia(2.5, rng.normal(size=3).tolist(), (A @ A.T + np.eye(3)).tolist())
    v = Vec6(ca.SX(ca.DM(rng.normal(size=3))), ca.SX(ca.DM(rng.normal(size=3))))
    through_com, through_6x6 = I.bias_force(v), cross_force(v, I.apply(v))
    np.testing.assert_allclose(_numbers(through_com.stacked()), _numbers(through_6x6.stacked()), rtol=1e-13, atol=1e-13)
    assert type(I + I).bias_force is not type(I).bias_force  # a sum (a payload) is a plain Sym6


def test_gyroscopic_torque_of_principal_axes_is_eulers_form_and_cheaper():
    rng = np.random.default_rng(5)
    w = ca.SX.sym("w", 3)
    diagonal = ca.SX(ca.DM(np.diag([0.03, 0.011, 0.02])))
    A = rng.normal(size=(3, 3))
    general = ca.SX(ca.DM(A @ A.T + np.eye(3)))
    for inertia in (diagonal, general):
        f = ca.Function("f", [w], [gyroscopic_torque(inertia, w)])
        for value in rng.normal(size=(5, 3)):
            I = _numbers(inertia)
            np.testing.assert_allclose(_numbers(f(value)).ravel(), np.cross(value, I @ value), rtol=1e-14, atol=1e-15)
    cross = operations.expression_operations(ca.cross(w, ca.mtimes(diagonal, w)))
    assert operations.expression_operations(gyroscopic_torque(diagonal, w)) <= cross - 6
