"""An MJCF file as MuJoCo's compiler makes it, as a Pinocchio model.

A robot file written for MuJoCo means what MuJoCo's compiler makes of it: inertias
from geoms (``inertiafromgeom``, densities, meshes), ``<default>`` classes,
``<include>``, every orientation form, ``fromto``, ``angle="degree"``,
``autolimits``, joint ``armature`` defaults. Pinocchio's own MJCF parser reads a
subset, so the model here is built from MuJoCo's compiled ``mjModel`` instead:
per body its placement in its parent, its inertial frame, mass and principal
inertia; per joint its kind, position, axis, reference angle, range and armature;
sites as frames. The rest of the pipeline (locks, reduction, the chain) then works
on that model as on a URDF's.

Several joints in one body are a chain of joints with massless frames between them,
in MuJoCo's order (each moves the body as the joints before it left it); a ball joint is
Pinocchio's spherical joint (three links on the chain, model._ball_link). What MuJoCo
models and these dynamics do not is said once by name: tendons, actuator gears,
joint damping, friction loss and springs are ignored with a warning; equality
constraints are refused where they couple joints that move (validate.coupled_joints).
"""

from __future__ import annotations

import contextlib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import arith
from .errors import ModelError

#: MuJoCo's joint types (mjtJoint).
FREE, BALL, SLIDE, HINGE = 0, 1, 2, 3


@dataclass(frozen=True)
class CompiledMjcf:
    """Pinocchio's model of the compiled file, the file's gravity, and MuJoCo's model itself
    (for the comparison with MuJoCo's own dynamics)."""

    model: object  # pinocchio.Model
    gravity: tuple[float, float, float]
    mujoco_model: object  # mujoco.MjModel
    armature: tuple[tuple[str, float], ...]  # (joint, armature) where MuJoCo's is non-zero
    rest: tuple[tuple[str, tuple[float, ...]], ...] = ()  # (joint, its Pinocchio q at MuJoCo's qpos0)


def compile_mjcf(path: Path):
    """MuJoCo's compiled model of ``path``; a one-line refusal where MuJoCo is missing or
    its compiler refuses the file (a missing mesh or include names the file it needs)."""
    try:
        import mujoco
    except ImportError as err:
        raise ModelError(f"{path}: an MJCF file is read by MuJoCo's compiler, and the mujoco package is "
                         "not installed: pip install 'osc-codegen[mjcf]'") from err
    try:
        with mujoco_warnings(path, "MuJoCo's compiler"):
            return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as err:
        message = " ".join(str(err).split())
        raise ModelError(f"{path}: MuJoCo's compiler refuses it: {message[:300]}") from err


@contextlib.contextmanager
def mujoco_warnings(path: Path, who: str):
    """MuJoCo's warnings inside, each as our own one-line warning (``path: who: message``),
    and none written to ``MUJOCO_LOG.TXT`` in the working directory, where MuJoCo's default
    handler puts them: no file is written outside ``--out``. The previous handler is restored."""
    import mujoco

    said: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda message: said.append(" ".join(str(message).split())))
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)
        for message in said:
            warnings.warn(f"{path}: {who}: {message[:300]}", stacklevel=3)


def pinocchio_model(path: Path, free_flyer: bool = False) -> CompiledMjcf:
    """The Pinocchio model of MuJoCo's compiled ``path``; with ``free_flyer`` a free joint
    ``root_joint`` under the world carries every top-level body (as Pinocchio's own
    ``buildModelFromMJCFAndRootJoint``)."""
    m = compile_mjcf(path)  # first: it says what to install where MuJoCo is missing
    import mujoco
    import pinocchio as pin

    _say_what_is_ignored(m, path)
    model = pin.Model()
    model.name = Path(path).stem
    # Per MuJoCo body: the Pinocchio joint that moves it and its placement in that joint's frame.
    carrier: dict[int, tuple[int, object, int]] = {0: (0, pin.SE3.Identity(), 0)}  # body -> (joint, placement, frame)
    if free_flyer:
        joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
        model.addJointFrame(joint, 0)
        carrier[0] = (joint, pin.SE3.Identity(), len(model.frames) - 1)
    armature, rest = [], []
    for body in range(1, m.nbody):
        name = _name(m, mujoco.mjtObj.mjOBJ_BODY, body, f"body{body}")
        parent_joint, parent_placement, parent_frame = carrier[int(m.body_parentid[body])]
        placement = parent_placement * _se3(m.body_pos[body], m.body_quat[body])
        joints = [int(j) for j in range(m.body_jntadr[body], m.body_jntadr[body] + m.body_jntnum[body])]
        # Several joints in one body: each moves the body frame as the joints before it left it
        # (mj_kinematics), so they are a chain of joints with massless frames between them, and
        # the body's inertia and frame ride on the last.
        for j in joints:
            joint_name = joint_name_of(m, j)
            joint_model, joint_placement, offset = _joint(m, j, body, joint_name, path, free_flyer)
            parent_joint = model.addJoint(parent_joint, joint_model, placement * joint_placement, joint_name)
            _set_limits(model, parent_joint, m, j)
            model.addJointFrame(parent_joint, parent_frame)
            parent_frame = len(model.frames) - 1
            placement = offset
            rest.append((joint_name, _rest(m, j, body)))
            for dof in range(m.jnt_dofadr[j], m.jnt_dofadr[j] + dofs(int(m.jnt_type[j]))):
                if m.dof_armature[dof] != 0.0 and int(m.jnt_type[j]) in (HINGE, SLIDE, BALL):
                    armature.append((joint_name, float(m.dof_armature[dof])))
                    break  # a ball joint's three DOFs have one armature
        inertial = placement * _se3(m.body_ipos[body], m.body_iquat[body])
        inertia = pin.Inertia(float(m.body_mass[body]), np.zeros(3), np.diag(m.body_inertia[body]))
        model.appendBodyToJoint(parent_joint, inertial.act(inertia), pin.SE3.Identity())
        frame = model.addFrame(pin.Frame(name, parent_joint, parent_frame, placement, pin.FrameType.BODY))
        carrier[body] = (parent_joint, placement, frame)
    for site in range(m.nsite):
        joint, placement, frame = carrier[int(m.site_bodyid[site])]
        name = _name(m, mujoco.mjtObj.mjOBJ_SITE, site, f"site{site}")
        model.addFrame(pin.Frame(name, joint, frame, placement * _se3(m.site_pos[site], m.site_quat[site]),
                                 pin.FrameType.OP_FRAME))
    gravity = tuple(float(g) for g in m.opt.gravity)
    model.gravity.linear = np.array(gravity)
    return CompiledMjcf(model, gravity, m, tuple(armature), tuple(rest))


def _joint(m, j: int, body: int, name: str, path: Path, free_flyer: bool):
    """Pinocchio's joint model for MuJoCo joint ``j``, the joint frame in the body's (before
    the motion) and the body's frame in the joint's: the body turns (slides) about its axis
    through ``jnt_pos`` by ``q − ref`` (MuJoCo's ``qpos0``)."""
    import pinocchio as pin

    kind = int(m.jnt_type[j])
    position, axis = np.array(m.jnt_pos[j], dtype=float), np.array(m.jnt_axis[j], dtype=float)
    if kind == FREE:
        if int(m.body_parentid[body]) != 0 or free_flyer:
            raise ModelError(f"{path}: joint '{name}' is a free joint below the root: only a top-level body's "
                             "<freejoint> (a floating base, or a free object) is supported")
        # MuJoCo's qpos0 of a free joint is the body's pose in the world: q is that pose itself.
        return pin.JointModelFreeFlyer(), _se3(m.body_pos[body], m.body_quat[body]).inverse(), pin.SE3.Identity()
    if kind == BALL:
        return pin.JointModelSpherical(), pin.SE3(np.eye(3), position), pin.SE3(np.eye(3), -position)
    # Pinocchio's joints as its URDF reader makes them (an axis-aligned joint where the axis is
    # a coordinate axis), so that the internal frames and their costs are a URDF chain's.
    unit = arith.vector(x / arith.norm(arith.vector(axis)) for x in axis)
    aligned = {(1.0, 0.0, 0.0): "X", (0.0, 1.0, 0.0): "Y", (0.0, 0.0, 1.0): "Z"}.get(unit)
    ref = float(m.qpos0[m.jnt_qposadr[j]])
    back = pin.SE3(np.eye(3), -position)  # the body's frame in the joint's
    if kind == HINGE:
        bounded = bool(m.jnt_limited[j])
        if aligned:
            joint = getattr(pin, f"JointModelR{aligned}" if bounded else f"JointModelRUB{aligned}")()
        elif bounded:
            joint = pin.JointModelRevoluteUnaligned(np.array(unit))
        else:  # Pinocchio's Python has no unaligned unbounded joint with an axis: about z of a frame turned onto it
            A = _onto_z(unit)
            At = arith.transpose(A)
            return (pin.JointModelRUBZ(), pin.SE3(np.array(arith.product(A, arith.rotation_z(-ref))), position),
                    pin.SE3(np.array(At), -np.array(arith.apply(At, arith.vector(position)))))
        return joint, pin.SE3(np.array(arith.rotation_about(unit, -ref)), position), back
    joint = getattr(pin, f"JointModelP{aligned}")() if aligned else pin.JointModelPrismaticUnaligned(np.array(unit))
    return joint, pin.SE3(np.eye(3), np.array(arith.sub(arith.vector(position), arith.scale(ref, unit)))), back


def _rest(m, j: int, body: int) -> tuple[float, ...]:
    """Pinocchio's coordinates of joint ``j`` at MuJoCo's ``qpos0`` (the pose the file draws):
    a hinge's or slide's ``ref``; a ball's identity; a free body's drawn pose, whose
    quaternion Pinocchio orders (x, y, z, w)."""
    kind, adr = int(m.jnt_type[j]), int(m.jnt_qposadr[j])
    if kind == FREE:
        x, y, z, w, qx, qy, qz = (float(v) for v in m.qpos0[adr:adr + 7])
        return (x, y, z, qx, qy, qz, w)
    if kind == BALL:
        return (0.0, 0.0, 0.0, 1.0)
    return (float(m.qpos0[adr]),)


def _onto_z(axis: arith.Vector3) -> arith.Matrix3:
    """A rotation whose third column is the unit vector ``axis`` (the shortest turn from z)."""
    c = axis[2]
    if c < -1.0 + 1e-15:
        return ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, -1.0))
    v = arith.cross((0.0, 0.0, 1.0), axis)
    K = ((0.0, -v[2], v[1]), (v[2], 0.0, -v[0]), (-v[1], v[0], 0.0))
    KK = arith.product(K, K)
    r0, r1, r2 = (tuple(arith.IDENTITY[i][j] + K[i][j] + KK[i][j] / (1.0 + c) for j in range(3)) for i in range(3))
    return (r0, r1, r2)  # type: ignore[return-value]


#: How a MuJoCo joint's qpos and qvel become the package's q and q̇ (docs/conventions.md).
STATE_MAPS = {HINGE: "copy", SLIDE: "copy", BALL: "quaternion", FREE: "free"}
_KINDS = {FREE: "free", BALL: "ball", SLIDE: "slide", HINGE: "hinge"}


def state_layout(m, joints: tuple[tuple[str, int, int], ...]) -> dict:
    """The manifest's ``mujoco`` entry: MuJoCo's sizes and, per joint of the package's q (in
    its order, with where it starts in q and q̇: ``joints``), its kind, MuJoCo's ``qposadr``
    and ``dofadr``, where it starts in q and q̇, and
    its map: ``copy`` (a hinge, a slide), ``quaternion`` (a ball: MuJoCo's w x y z reordered
    x y z w, the angular velocity copied) or ``free`` (the position copied, the quaternion
    reordered, the linear velocity rotated from world to base axes)."""
    by_name = {joint_name_of(m, j): j for j in range(m.njnt)}
    coordinates = []
    for name, q, v in joints:
        j = by_name[name]
        kind = int(m.jnt_type[j])
        coordinates.append({"joint": name, "kind": _KINDS[kind], "qposadr": int(m.jnt_qposadr[j]),
                            "dofadr": int(m.jnt_dofadr[j]), "q": q, "v": v, "map": STATE_MAPS[kind]})
    return {"nq": int(m.nq), "nv": int(m.nv), "coordinates": coordinates}


def _set_limits(model, joint: int, m, j: int) -> None:
    """A limited hinge or slide keeps MuJoCo's range (the samples of the checks stay inside it)."""
    if int(m.jnt_type[j]) in (HINGE, SLIDE) and m.jnt_limited[j]:
        index = model.joints[joint].idx_q
        model.lowerPositionLimit[index] = float(m.jnt_range[j][0])
        model.upperPositionLimit[index] = float(m.jnt_range[j][1])


def dofs(kind: int) -> int:
    """The velocities of a MuJoCo joint of type ``kind``."""
    return {FREE: 6, BALL: 3, SLIDE: 1, HINGE: 1}[kind]


def _say_what_is_ignored(m, path: Path) -> None:
    """One warning per kind of thing MuJoCo models and these dynamics leave out."""
    import mujoco

    def names(kind, count: int, wanted) -> list[str]:
        return [_name(m, kind, i, f"#{i}") for i in range(count) if wanted(i)]

    joint = mujoco.mjtObj.mjOBJ_JOINT
    ignored = {
        "tendons": names(mujoco.mjtObj.mjOBJ_TENDON, m.ntendon, lambda i: True),
        "actuators (their gear and transmission)": names(mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu, lambda i: True),
        "joint damping": names(joint, m.njnt, lambda i: np.any(m.dof_damping[m.jnt_dofadr[i]:m.jnt_dofadr[i] + dofs(int(m.jnt_type[i]))] != 0)),
        "joint friction loss": names(joint, m.njnt, lambda i: np.any(m.dof_frictionloss[m.jnt_dofadr[i]:m.jnt_dofadr[i] + dofs(int(m.jnt_type[i]))] != 0)),
        "joint springs (stiffness)": names(joint, m.njnt, lambda i: m.jnt_stiffness[i] != 0),
    }
    for what, which in ignored.items():
        if which:
            shown = ", ".join(which[:5]) + (f" and {len(which) - 5} more" if len(which) > 5 else "")
            warnings.warn(f"{path}: ignored, not part of these dynamics: {what} ({shown})", stacklevel=3)


def joint_name_of(m, j: int) -> str:
    """MuJoCo joint ``j``'s name in the Pinocchio model: its own, or ``joint<j>`` (an unnamed
    ``<freejoint/>``)."""
    import mujoco

    return _name(m, mujoco.mjtObj.mjOBJ_JOINT, j, f"joint{j}")


def _name(m, kind, index: int, fallback: str) -> str:
    import mujoco

    return mujoco.mj_id2name(m, kind, index) or fallback


def _se3(position, quaternion_wxyz):
    """Pinocchio's placement of a MuJoCo ``pos`` and ``quat`` (w, x, y, z)."""
    import pinocchio as pin

    w, x, y, z = (float(v) for v in quaternion_wxyz)
    rotation = pin.Quaternion(w, x, y, z).normalized().matrix()
    return pin.SE3(rotation, np.array(position, dtype=float))
