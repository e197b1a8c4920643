"""Poses, velocities and Jacobians of the chain's bodies: the kinematics every sweep reads.

Each body's transform from its parent ``X_i = X_J(q_i) X_T,i`` (Featherstone's notation;
docs/design.md, "Conventions and notation"), the floating base's pose, the bodies'
velocities and velocity products (the first half of the paper's eqs. 62-68), the frames'
poses in the root, and the task Jacobian by forward kinematics. Spatial vectors are
``[angular; linear]`` in each body's internal frame (joint axis on ``z``); task rows are
``[linear; angular]``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from . import arith
from .model import BALL_ALIGNMENTS, Chain, FloatingBase, Link, Placement
from .spatial import (
    Composite,
    Transform,
    Turn,
    Vec6,
    axis_turn,
    compose,
    cross_motion,
    quaternion_rotation,
    rotation_z_transpose,
    transform_motion,
    unit_z_angular,
    unit_z_linear,
    zero6,
)


def motion_subspace(link: Link) -> Vec6:
    """``S_i``: internal frames put every joint axis on ``+z``, so ``S_i = [e_z; 0]`` for a
    revolute joint and ``[0; e_z]`` for a prismatic one."""
    return unit_z_linear() if link.prismatic else unit_z_angular()


def subspace_index(link: Link) -> int:
    """The entry of ``[angular; linear]`` that ``S_i`` picks: 2 (revolute) or 5 (prismatic)."""
    return 5 if link.prismatic else 2


def constant_transform(placement: Placement) -> Transform:
    """The Plücker transform for a Pinocchio placement ``(R, p)``: ``E = Rᵀ``, ``r = p``."""
    R, p = placement.arrays()
    return Transform(ca.SX(ca.DM(R.T)), ca.SX(ca.DM(p)), axis_turn(R.T))


@dataclass(frozen=True)
class Kinematics:
    """``X_i = X_J(q_i) X_T,i`` (parent → body i), the tip transform, and the
    rotation of the tip frame into root axes (only where the world frame needs it)."""

    X: tuple[Composite, ...]
    X_tip: Transform
    base: Transform | None = None  # root → floating base, where there is one


def link_transforms(chain: Chain, q: ca.SX, one=1.0) -> Kinematics:
    """Base → tip: each body's transform from its parent, ``X_i = X_J(q_i) X_T,i``; each
    sin and cos once. Where the constant part is sparse (a turn about one axis, a signed
    permutation) the two factors are applied in turn, so that each keeps its zeros and the
    joint's turn its structure; where it is dense they are multiplied out
    (_dense_rotation). Chosen per body, this beat tracing every body one way or the other
    and keeping the cheaper on every robot and random chain tried.
    ``q`` is the whole coordinate vector (the floating base's 7 first, where there is
    one); ``one`` as in articulated_inertias."""
    X = []
    for i, link in enumerate(chain.links):
        fixed = constant_transform(link.placement)
        if link.kind == "ball" and link.ball_axis > 0:  # a constant turn from the ball's link before
            X.append(Composite((fixed,)))
            continue
        k = chain.q_index(i)
        joint = ball_transform(link, q[k:k + 4]) if link.kind == "ball" else joint_transform(link, q[k], one)
        X.append(Composite((compose(joint, fixed),) if _dense_rotation(link.placement) else (fixed, joint)))
    base = base_transform(chain.base, q[0:7]) if chain.base is not None else None
    return Kinematics(tuple(X), constant_transform(chain.tip_placement), base)


def _dense_rotation(placement: Placement) -> bool:
    """More non-zero entries than a turn about one axis has (5): then the joint's turn is
    folded into the constant rotation (one dense symbolic rotation, instead of a dense
    constant one and a turn in turn, which costs more: Baxter's URDF frames)."""
    R, _ = placement.arrays()
    return int(np.count_nonzero(R)) > 5


def base_transform(base: FloatingBase, q: ca.SX) -> Transform:
    """Root → floating base for ``q = [x y z qx qy qz qw]``: the pose ``(R(quat), p)`` after
    the joint's constant placement (the identity, unless a URDF floating joint has an origin)."""
    R = quaternion_rotation(q[3], q[4], q[5], q[6])
    Rc, pc = base.placement.arrays()
    R, p = ca.mtimes(ca.DM(Rc), R), ca.DM(pc) + ca.mtimes(ca.DM(Rc), q[0:3])
    return Transform(R.T, p)


def base_velocity(chain: Chain, qd: ca.SX | None) -> Vec6:
    """The floating base's spatial velocity ``[ω; v]`` from ``q̇ = [v ω ...]`` (zero
    where there is no base or no ``qd``)."""
    if chain.base is None or qd is None:
        return zero6()
    return Vec6(qd[3:6], qd[0:3])


def joint_transform(link: Link, q, one=1.0) -> Transform:
    """``X_J(q)`` with the link's constant screw ``(R_z(θ), slide·e_z)`` (frames.reframe)
    folded in: a rotation by ``q + θ`` about ``z`` (each sin and cos once) after the
    shift, or a shift by ``q + slide`` along ``z`` after the turn."""
    if link.prismatic:
        E = ca.SX.eye(3) if link.theta == 0.0 else rotation_z_transpose(arith.cos(link.theta), arith.sin(link.theta))
        return Transform(E, ca.vertcat(0, 0, q + link.slide if link.slide else q))
    angle = q + link.theta if link.theta else q
    c, s = ca.cos(angle), ca.sin(angle)
    return Transform(rotation_z_transpose(c, s), ca.vertcat(0, 0, link.slide), Turn.of(2, c, s, one))


def ball_transform(link: Link, q) -> Transform:
    """A ball joint's motion, on its first link: the child turned by the quaternion
    ``q = [x y z w]`` (any non-zero norm: quaternion_rotation divides by it), then the turn of
    the link's internal frame, whose z is the child's x (model._ball_link). That turn is a
    signed permutation, so ``E = A_xᵀ R(q)ᵀ`` only reorders R's entries."""
    R = quaternion_rotation(q[0], q[1], q[2], q[3])
    A = np.array(BALL_ALIGNMENTS[0])
    rows = [int(np.flatnonzero(A[:, r])[0]) for r in range(3)]  # (Aᵀ Rᵀ) row r = Rᵀ row rows[r]
    E = ca.vertcat(*[R[:, rows[r]].T for r in range(3)])
    return Transform(E, ca.SX.zeros(3))


def link_velocities(chain: Chain, kin: Kinematics, qd: ca.SX | None) -> tuple[list[Vec6], list[Vec6]]:
    """Root → leaves: each body's spatial velocity ``v_i = X_i v_{λ(i)} + S_i q̇_i`` and its
    velocity-product acceleration ``c_i = v_i × S_i q̇_i`` (zero where ``qd`` is None)."""
    v: list[Vec6] = []
    c: list[Vec6] = []
    root = base_velocity(chain, qd)
    before = zero6()  # in a ball joint's links: the velocity its parent gives the child, in the link's axes
    for i in range(chain.n):
        parent, link = chain.parent(i), chain.links[i]
        vJ = motion_subspace(link).scaled(qd[chain.v_offset + i]) if qd is not None else zero6()
        carried = transform_motion(kin.X[i], v[parent] if parent >= 0 else root)
        v_i = carried + vJ
        v.append(v_i)
        if link.kind != "ball":
            c.append(cross_motion(v_i, vJ))
            continue
        # A ball joint's rate is the child's angular velocity ω, whose axes do not move with
        # it: c = v_child × S ω = v_before × S ω. Its three links, each c_k = v_k × S_k ω_k,
        # would add the cross terms (S_a ω_a) × (S_b ω_b) of three hinges (docs/design.md).
        before = carried if link.ball_axis == 0 else transform_motion(kin.X[i], before)
        c.append(cross_motion(before, vJ))
    return v, c


def frame_poses(chain: Chain, kin: Kinematics) -> list[tuple[ca.SX, ca.SX]]:
    """Root → tip along the path: ``(⁰p, ⁰R)`` of every body frame and, last, of the tip
    frame (from the floating base's pose, where there is one)."""
    R, p = ca.SX.eye(3), ca.SX.zeros(3)
    if kin.base is not None:
        R, p = kin.base.E.T, kin.base.r
    poses = []
    for X in tuple(kin.X[i] for i in chain.path) + (kin.X_tip,):
        for step in (X.factors if isinstance(X, Composite) else (X,)):
            p = p + ca.mtimes(R, step.r)
            R = ca.mtimes(R, step.E.T)
        poses.append((p, R))
    return poses


def tip_kinematics(chain: Chain, kin: Kinematics) -> Kinematics:
    """``kin`` with the tip transform of ``chain``'s tip (one of several: Chain.for_tip)."""
    return replace(kin, X_tip=constant_transform(chain.tip_placement))


def at_tip_point(kin: Kinematics) -> Kinematics:
    """The same kinematics with a tip frame at the tip point in the last body's axes
    (``X_tip`` without its rotation), for quantities that are rotated to the root anyway."""
    return replace(kin, X_tip=Transform(ca.SX.eye(3), kin.X_tip.r))


def tip_pose(chain: Chain, kin: Kinematics) -> tuple[ca.SX, ca.SX]:
    """``(⁰p_tip, ⁰R_tip)``: the tip's position and axes in the root frame (base → tip)."""
    return frame_poses(chain, kin)[-1]


def task_jacobian(chain: Chain, kin: Kinematics, frame: str, rows: list[int]) -> ca.SX:
    """J by forward kinematics, ``[linear; angular]``: in root axes, column i is
    ``[z_i × (p_tip − p_i); z_i]`` for a revolute joint and ``[z_i; 0]`` for a prismatic
    one (body i's ``z`` axis is its joint axis and its origin lies on it), zero off the
    path; a floating base's six columns are ``[R_b; 0]`` (its linear velocity in its
    axes) and ``[−(p_tip − p_b)× R_b; R_b]`` (its angular velocity). The local frame
    rotates it into the tip's axes. The selected rows."""
    poses = frame_poses(chain, kin)
    p_tip, R_tip = poses[-1]
    columns = [ca.SX.zeros(6)] * chain.n
    for i, (p, R) in zip(chain.path, poses[:-1]):
        z = R[:, 2]
        columns[i] = ca.vertcat(z, ca.SX.zeros(3)) if chain.links[i].prismatic \
            else ca.vertcat(ca.cross(z, p_tip - p), z)
    if kin.base is not None:
        R_b = kin.base.E.T
        base_columns = [ca.vertcat(R_b, ca.SX.zeros(3, 3)),
                        ca.vertcat(-ca.mtimes(ca.skew(p_tip - kin.base.r), R_b), R_b)]
        columns = base_columns + columns
    J = ca.horzcat(*columns)
    if frame == "local":
        J = ca.vertcat(ca.mtimes(R_tip.T, J[0:3, :]), ca.mtimes(R_tip.T, J[3:6, :]))
    return J[rows, :]
