"""Talos standing on MuJoCo's ground on two flat feet, its left hand drawing a circle under the
generated whole-body law.

    python examples/humanoid_loop.py [--duration 5] [--plot docs/humanoid_loop.png]

The package is Talos (talos_full_v2.urdf) with a floating base, the two soles as flat contacts
(six rows each), then three task frames: the left gripper's position, the upper trunk's
(``torso_2_link``) orientation and the pelvis' (``base_link``) position: 21 rows on 27 DOFs.
The trunk's orientation and the pelvis' position together fix the robot's stance over its feet
(the centre of mass moves only with the arm); the six DOFs left (the arm's redundancy and the
pelvis' tilt under the trunk) are held by a posture PD plus their share of gravity through
``tau0_actuated``, which acts in the null space of every row. The right arm is locked at its
half-sitting angles, the head and the grippers' fingers (mimic joints) at 0: they are off
every chain, so the law sees them as rigid. Only ``wbc``, ``pose``, ``jacobian`` and ``joint_gravity`` (for the posture torque's
gravity share) are generated.

MuJoCo simulates the same URDF, edited in its spec as for Go2 (examples/mujoco_legs.py):
meshes dropped, every joint the package locked removed (its child body turned by the locked
angle, the mimic equalities on it dropped), the URDF's joint damping and dry friction zeroed
(Pinocchio's model, hence the law's, has neither), a free joint under the pelvis, a box under
each sole (condim 3, friction 1) on a ground plane, a motor on each joint. ``model_check`` confirms
that MuJoCo's forward dynamics, under the law's torques and contact forces, give every row its
``a_des``.

After a 0.5 s stand the gripper follows a circle of 5 cm radius in the vertical plane across
the robot's front (lateral and vertical axes) at 0.5 Hz, its phase rate grown from rest over
0.5 s so the motion starts smoothly; the trunk and the pelvis hold where they stood. ``a_des``
is the reference's acceleration plus a PD on each task's error (world frame); for each sole a
small PD on its drift from where it stood, which keeps the law's picture of a rigid contact
close to the soft one. The torques go to MuJoCo's motors at 1 kHz; MuJoCo steps at 2 kHz.

Measured: the hand's tracking error, the trunk's orientation error and the pelvis' position
error after the stand; each sole's slip (its origin's horizontal travel) and rotation over the
whole run; the centre of pressure of each foot, from MuJoCo's contact forces and from the law's
``force`` (moment over normal force), against the sole's rectangle; the normal forces and the
tangential to normal ratios.
"""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from osc_codegen.examples import example_urdf

sys.path.insert(0, str(Path(__file__).resolve().parent))  # mujoco_legs.py, beside this file
import mujoco_legs  # noqa: E402
from mujoco_legs import rotation_vector  # noqa: E402

URDF = "talos_data/robots/talos_full_v2.urdf"
FEET = ("left_sole_link", "right_sole_link")
HAND = "gripper_left_base_link"
TORSO = "torso_2_link"
BASE = "base_link"
#: The controller calls nothing else: joint_gravity for the posture torque's gravity share
#: (null_space_gravity); model_check takes J̇ q̇ from MuJoCo.
FUNCTIONS = "wbc,pose,jacobian,joint_gravity"
#: The half-sitting pose of Talos' SRDF for the legs and the torso, but the ankles' roll 0
#: (half-sitting's -0.0017 rad would start the soles tilted on the flat ground); the left arm
#: raised so that the gripper is in front of the robot, the forearm forward, the elbow well
#: bent (far from the arm's singular stretch); the right arm as in half-sitting, locked.
LEG = (0.0, 0.0, -0.411354, 0.859395, -0.448041, 0.0)
POSTURE = dict(zip(
    [f"leg_left_{i}_joint" for i in range(1, 7)] + [f"leg_right_{i}_joint" for i in range(1, 7)]
    + ["torso_1_joint", "torso_2_joint"] + [f"arm_left_{i}_joint" for i in range(1, 8)],
    (*LEG, *LEG, 0.0, 0.006761, -0.3, 0.3, 0.0, -1.6, 0.0, 0.0, 0.1)))
RIGHT_ARM = (-0.25847, -0.173046, 0.0002, -0.525366, 0.0, 0.0, 0.1)
LOCKS = tuple(f"arm_right_{i}_joint={v:g}" for i, v in enumerate(RIGHT_ARM, start=1) if v)
#: The sole's rectangle in its frame [m] (x from heel to toe, y across), from the ankle's
#: collision mesh (x -0.116 ... 0.105, y +-0.067, its underside 0.4 mm below the sole frame).
SOLE_X = (-0.115, 0.105)
SOLE_Y = 0.067


@dataclass(frozen=True)
class LoopSettings:
    duration: float = 5.0  # s
    timestep: float = 5e-4  # s, MuJoCo's step
    control_period: float = 1e-3  # s, the law's rate
    settle: float = 0.5  # s, standing still before the circle; the errors are measured after it
    radius: float = 0.05  # m, the hand's circle
    frequency: float = 0.5  # Hz, the hand's turns
    ramp: float = 0.5  # s, how fast the phase rate grows to 2π·frequency (a Gaussian envelope)
    kp: float = 400.0  # 1/s^2, every task's stiffness (per unit of Λ)
    kd: float = 40.0  # 1/s, every task's damping
    foot_kp: float = 100.0  # 1/s^2, a stance sole's pull back to where it stood
    foot_kd: float = 20.0  # 1/s
    posture_kp: float = 100.0  # N m/rad, the null-space posture PD's stiffness (critically damped)
    friction: float = 1.0  # MuJoCo's sliding friction, also the cone the forces are checked against
    solref: tuple[float, float] = (0.004, 1.0)  # the contact's time constant [s] and damping ratio
    feedforward: bool = True  # the circle's acceleration in the hand's a_des (off: PD alone)


@dataclass
class LoopResult:
    time: np.ndarray  # (steps,) control instants
    hand: np.ndarray  # (steps, 3, 2) the gripper's position reached, wanted (world)
    torso_error: np.ndarray  # (steps, 3) the trunk's orientation error, a rotation vector [rad]
    base_error: np.ndarray  # (steps, 3) the pelvis' position error [m]
    slip: np.ndarray  # (steps, 2, 2) each sole origin's horizontal travel since the start [m]
    foot_rotation: np.ndarray  # (steps, 2) each sole's rotation since the start [rad]
    cop: np.ndarray  # (steps, 2, 2) each foot's centre of pressure from MuJoCo's contacts, sole frame [m]
    law_cop: np.ndarray  # (steps, 2, 2) the same from the law's force: (-n_y, n_x) / f_z in sole axes
    law_force: np.ndarray  # (steps, 2, 6) the law's ground wrench on each sole, world axes
    contact_force: np.ndarray  # (steps, 2, 3) MuJoCo's, summed over the foot's contacts, world axes
    tau: np.ndarray  # (steps, 21)
    joint_travel: np.ndarray  # (steps, 21) each joint's distance from the posture [rad]
    sink: np.ndarray  # (steps, 2) each foot's deepest penetration into the ground [m]
    lost_contacts: int = 0  # MuJoCo steps at which a foot had no contact
    joints: tuple[str, ...] = ()  # joint_travel's columns
    stood: np.ndarray | None = None  # (2, 2) each sole origin's starting x, y (world) [m]
    settings: LoopSettings = field(default_factory=LoopSettings)

    def measurements(self) -> dict[str, float | list[float]]:
        """After the stand, RMS and max of the hand's position error [m], of the trunk's
        orientation error [rad] and of the pelvis' position error [m]; over the whole run, per
        foot, the largest slip [m] and rotation [rad]; after the stand, the centre of pressure's
        smallest distance to the sole's edge (negative: outside), MuJoCo's and the law's, the
        smallest normal force and the largest tangential to normal ratio, the law's and
        MuJoCo's, the largest torque [N m], the largest travel of a leg or torso joint and of an
        arm joint from the posture [rad] (the arm's is what the circle asks of it) and the
        deepest penetration [m]."""
        after = self.time >= self.settings.settle
        out: dict[str, float | list[float]] = {}
        hand = np.linalg.norm(self.hand[after, :, 0] - self.hand[after, :, 1], axis=1)
        for name, e in (("hand", hand), ("torso", np.linalg.norm(self.torso_error[after], axis=1)),
                        ("base", np.linalg.norm(self.base_error[after], axis=1))):
            out.update(mujoco_legs.rms_max(name, e))
        out["slip"] = mujoco_legs.largest_per_foot(self.slip)
        out["foot_rotation"] = [float(v) for v in np.max(self.foot_rotation, axis=0)]
        for name, cop in (("cop", self.cop), ("law_cop", self.law_cop)):
            c = cop[after]
            margin = np.minimum.reduce([c[..., 0] - SOLE_X[0], SOLE_X[1] - c[..., 0], SOLE_Y - np.abs(c[..., 1])])
            out[f"{name}_margin"] = float(margin.min())
            out[f"{name}_x"] = [float(c[..., 0].min()), float(c[..., 0].max())]
            out[f"{name}_y"] = [float(c[..., 1].min()), float(c[..., 1].max())]
        c = self.contact_force[after]
        out.update(mujoco_legs.force_measurements(self.law_force[after], c[..., 2], c[..., :2], self.tau[after],
                                                  self.sink[after], self.lost_contacts))
        arm = np.array([i for i, joint in enumerate(self.joints) if joint.startswith("arm_")])
        travel = np.abs(self.joint_travel[after])
        out["lower_body_travel"] = float(np.delete(travel, arm, axis=1).max())
        out["arm_travel"] = float(travel[:, arm].max())
        return out


def generate(out: Path) -> Path:
    """The package into ``out``: the two soles' contacts, then the hand, trunk and pelvis rows,
    with only the functions this script calls."""
    command = [sys.executable, "-m", "osc_codegen.cli", str(example_urdf(URDF)), "--name", "talos",
               "--floating-base", "--contact", FEET[0], "--contact", FEET[1], "--tip", HAND, "--task", "position",
               "--tip", TORSO, "--task", "rx,ry,rz", "--tip", BASE, "--task", "position",
               "--lock", *LOCKS, "--functions", FUNCTIONS, "--out", str(out), "--quiet"]
    subprocess.run(command, check=True)
    return out


def _axis_angle_quat(axis, angle: float) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_axisAngle2Quat(quat, np.asarray(axis, dtype=float), angle)
    return quat


def mujoco_model(robot, s: LoopSettings, base_height: float) -> mujoco.MjModel:
    """Talos from the URDF as MuJoCo's importer makes it (meshes dropped, fixed links kept as
    bodies, inertias as written), edited in its spec: every joint the package locked removed
    and its child body turned by the locked angle about the joint's axis (the importer puts
    a joint at its body's origin), so both models are one rigid body there; the mimic
    equalities dropped with their joints; the joints' damping and dry friction (the URDF's
    ``<dynamics>``, which Pinocchio's model leaves out) zeroed; a free joint under the pelvis
    at ``base_height``, a box under each sole, the ground, and a motor on each joint that
    moves."""
    spec = mujoco_legs.imported_spec(URDF, s.timestep)
    locked = {entry["joint"]: entry["value"] for entry in robot.manifest["locked"]}
    for equality in list(spec.equalities):
        if equality.name1 in locked or equality.name2 in locked:
            spec.delete(equality)
    for name, value in locked.items():
        joint = spec.joint(name)
        if np.any(joint.pos != 0.0):
            raise ValueError(f"{name}: a joint away from its body's origin")
        body = joint.parent
        turned = np.empty(4)
        mujoco.mju_mulQuat(turned, np.asarray(body.quat, dtype=float), _axis_angle_quat(joint.axis, value))
        body.quat = turned
        spec.delete(joint)
    joints = mujoco_legs.free_joints(spec)
    contact = mujoco_legs.float_over_ground(spec, BASE, base_height, s.friction, s.solref)
    thickness = 0.01  # half; the box's underside is the sole frame's xy plane
    for foot in FEET:  # the feet touch the ground only, not each other
        spec.body(foot).add_geom(name=foot, type=mujoco.mjtGeom.mjGEOM_BOX, contype=0, conaffinity=1,
                                 size=[0.5 * (SOLE_X[1] - SOLE_X[0]), SOLE_Y, thickness],
                                 pos=[0.5 * (SOLE_X[0] + SOLE_X[1]), 0.0, thickness], **contact)
    mujoco_legs.add_motors(spec, joints)
    return spec.compile()


def posture_q(robot) -> np.ndarray:
    """The package's q at the posture, the pelvis at the origin, upright."""
    q = np.zeros(robot.nq)
    q[6] = 1.0
    q[7:] = [POSTURE[j] for j in robot.joints]
    return q


class TalosScene(mujoco_legs.Scene):
    """MuJoCo's model and data of Talos at the posture, the maps between its state and the
    package's, and its task frames' bodies (``frames``, the manifest's order)."""

    def __init__(self, robot, s: LoopSettings):
        positions, _ = robot.pose(posture_q(robot))
        m = mujoco_model(robot, s, -positions[2, :2].mean())  # the soles on the ground
        super().__init__(robot, m, FEET, posture_q(robot)[7:])
        self.frames = [m.body(tip["tip"]).id for tip in robot.manifest["tips"]]

    def frame_jacobian(self, k: int, dot: bool = False) -> np.ndarray:
        """The 6 x nv Jacobian [linear; angular] of task frame ``k`` (its body's origin, world
        axes), or its time derivative."""
        jacp, jacr = np.zeros((3, self.m.nv)), np.zeros((3, self.m.nv))
        body = self.frames[k]
        (mujoco.mj_jacDot if dot else mujoco.mj_jac)(self.m, self.d, jacp, jacr, self.d.xpos[body], body)
        return np.vstack([jacp, jacr])


def _task_rows(robot) -> list[tuple[int, list[int]]]:
    """Per task frame, its first row and which of [x y z rx ry rz] its rows are."""
    axes = ("x", "y", "z", "rx", "ry", "rz")
    return [(tip["rows"][0], [axes.index(a) for a in tip["task"]]) for tip in robot.manifest["tips"]]


def model_check(robot, s: LoopSettings = LoopSettings(), samples: int = 5, seed: int = 0) -> float:
    """How well MuJoCo's model matches the one the C was generated from: at random states, the
    law's torques (with a random posture torque) and its contact wrenches applied to MuJoCo's
    model with its contacts off, MuJoCo's forward dynamics must give every row its ``a_des``
    (the rows' accelerations J q̈ + J̇ q̇ from MuJoCo's own Jacobians and their derivatives), and
    ``pose`` must put every task frame where MuJoCo does. Returns the largest residual, each
    relative to the largest entry it is compared with."""
    scene = TalosScene(robot, s)
    m, d = scene.m, scene.d
    rng = np.random.default_rng(seed)
    rows = _task_rows(robot)
    worst = 0.0
    with scene.contacts_off():
        for _ in range(samples):
            q, qd, a_des = mujoco_legs.random_state(rng, robot, posture_q(robot)[7:])
            tau, force = robot.wbc(q, qd, np.ones(2), a_des, rng.uniform(-5.0, 5.0, robot.nv - 6))
            scene.set_state(q, qd)
            d.ctrl[:] = 0.0
            mujoco.mj_forward(m, d)
            applied = np.zeros(m.nv)
            applied[scene.dofadr] = tau
            for k in range(len(FEET)):
                applied += scene.frame_jacobian(k).T @ force[6 * k:6 * k + 6]
            d.qfrc_applied[:] = applied
            mujoco.mj_forward(m, d)
            achieved = np.zeros(robot.task_dim)
            for k, (first, axes) in enumerate(rows):
                a = scene.frame_jacobian(k) @ d.qacc + scene.frame_jacobian(k, dot=True) @ d.qvel
                achieved[first:first + len(axes)] = a[axes]
            worst = max(worst, np.abs(achieved - a_des).max() / np.abs(a_des).max())
            positions, rotations = robot.pose(q)
            for k, body in enumerate(scene.frames):
                worst = max(worst, np.abs(positions[:, k] - d.xpos[body]).max() / np.abs(d.xpos[body]).max(),
                            np.abs(rotations[:, :, k] - d.xmat[body].reshape(3, 3)).max())
    return float(worst)


def circle(t: float, p0: np.ndarray, lateral: np.ndarray, s: LoopSettings):
    """The hand's position, velocity and acceleration at ``t``: a circle through ``p0`` in the
    vertical plane spanned by ``lateral`` and the world's up axis, its centre ``radius`` below
    ``p0``. The phase is θ(τ) = ω (τ − T √π/2 erf(τ/T)), τ the time since the stand, so its
    rate ω (1 − exp(−(τ/T)²)) and its second derivative start at zero: the hand starts at rest."""
    tau = t - s.settle
    if tau <= 0.0:
        return p0.copy(), np.zeros(3), np.zeros(3)
    w, big_t = 2.0 * math.pi * s.frequency, s.ramp
    g = math.exp(-(tau / big_t) ** 2)
    theta = w * (tau - big_t * math.sqrt(math.pi) / 2.0 * math.erf(tau / big_t))
    dtheta, ddtheta = w * (1.0 - g), w * 2.0 * tau / big_t ** 2 * g
    up = np.array([0.0, 0.0, 1.0])
    c, sn, r = math.cos(theta), math.sin(theta), s.radius
    # p = p0 + r ((cos θ − 1) up + sin θ lateral): at θ = 0 the top of the circle
    p = p0 + r * ((c - 1.0) * up + sn * lateral)
    v = r * dtheta * (-sn * up + c * lateral)
    a = r * (ddtheta * (-sn * up + c * lateral) - dtheta ** 2 * (c * up + sn * lateral))
    return p, v, a


def _posture_gains(scene: TalosScene, s: LoopSettings) -> tuple[np.ndarray, np.ndarray]:
    """Per joint, the posture PD's stiffness (``posture_kp``, the same for every joint) and a
    critically damped damping on the joint's own inertia at the starting pose (the diagonal of
    MuJoCo's mass matrix, read once: a fixed scale per joint, the wrist's a hundredth of the
    hip's). A stiffness proportional to the inertia would settle the null space where the
    inertia-weighted solution is, which swings the light wrist to move the hand; the same
    stiffness everywhere keeps the wrist near its posture and moves the arm instead."""
    dense = np.zeros((scene.m.nv, scene.m.nv))
    mujoco.mj_fullM(scene.m, scene.d, dense)
    inertia = np.diag(dense)[scene.dofadr]
    kp = np.full(inertia.shape, s.posture_kp)
    return kp, 2.0 * np.sqrt(kp * inertia)


def null_space_gravity(jacobian: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """The actuated torque whose share in the null space of every row is gravity's there:
    ``g_a − J_c,aᵀ f`` with ``J_c,bᵀ f = g_b``, the base's gravity carried by the contacts.
    ``g − J_cᵀ f`` is then ``Sᵀ`` of it, and the null-space projector kills ``J_cᵀ f`` (the
    contacts are rows), so ``tau0_actuated`` = this holds the null space still against
    gravity (the task rows' share is the law's own ``p``). Without it the posture PD sags
    by gravity over its stiffness: at ``posture_kp`` 100 N m/rad the pelvis tilts 37 mrad
    under the upright trunk while the robot stands."""
    rows = 6 * len(FEET)
    f = np.linalg.lstsq(jacobian[:rows, :6].T, gravity[:6], rcond=None)[0]
    return gravity[6:] - jacobian[:rows, 6:].T @ f


def simulate(robot, s: LoopSettings = LoopSettings()) -> LoopResult:
    """Run the loop on the loaded package ``robot`` (generate()'s)."""
    if [tip["rows"] for tip in robot.manifest["tips"]] != [[0, 6], [6, 12], [12, 15], [15, 18], [18, 21]]:
        raise ValueError(f"{robot.name}: not the rows generate() makes (two soles, hand, trunk, pelvis)")
    scene = TalosScene(robot, s)
    m, d = scene.m, scene.d
    q, _ = scene.state()
    q_posture = q[7:].copy()
    kp0, kd0 = _posture_gains(scene, s)
    positions, rotations = robot.pose(q)
    feet_p0, feet_R0 = positions[:, :2].copy(), rotations[:, :, :2].copy()
    hand0, torso_R0, base0 = positions[:, 2].copy(), rotations[:, :, 3].copy(), positions[:, 4].copy()
    heading = torso_R0[:, 0] * np.array([1.0, 1.0, 0.0])
    heading /= np.linalg.norm(heading)
    lateral = np.cross([0.0, 0.0, 1.0], heading)  # the robot's left, horizontal
    substeps = max(1, int(round(s.control_period / s.timestep)))
    stance = np.ones(2)
    keys = ("t", "hand", "torso", "base", "slip", "rotation", "cop", "law_cop", "law", "contact", "tau",
            "travel", "sink")
    out = {k: [] for k in keys}
    sole0 = d.xpos[scene.frames[:2], :2].copy()
    sole_R0 = d.xmat[scene.frames[:2]].reshape(2, 3, 3).copy()
    lost = 0
    wrench = np.zeros(6)
    for k in range(int(round(s.duration / s.control_period))):
        t = k * s.control_period
        for sub in range(substeps):
            mujoco.mj_step1(m, d)  # positions, velocities and contacts of this instant
            if sub == 0:
                q, qd = scene.state()
                positions, rotations = robot.pose(q)
                jacobian = robot.jacobian(q)
                twist = jacobian @ qd
                a_feet = []  # the rows: each sole's six, then the hand's, the trunk's and the pelvis' three
                for i in range(2):
                    e = np.concatenate([positions[:, i] - feet_p0[:, i],
                                        rotation_vector(rotations[:, :, i] @ feet_R0[:, :, i].T)])
                    a_feet.append(-s.foot_kp * e - s.foot_kd * twist[6 * i:6 * i + 6])
                p_ref, v_ref, a_ref = circle(t, hand0, lateral, s)
                a_hand = ((a_ref if s.feedforward else 0.0) + s.kd * (v_ref - twist[12:15])
                          + s.kp * (p_ref - positions[:, 2]))
                torso_e = rotation_vector(torso_R0 @ rotations[:, :, 3].T)
                a_torso = -s.kd * twist[15:18] + s.kp * torso_e
                base_e = base0 - positions[:, 4]
                a_base = -s.kd * twist[18:21] + s.kp * base_e
                tau0 = null_space_gravity(jacobian, robot.joint_gravity(q)) + kp0 * (q_posture - q[7:]) - kd0 * qd[6:]
                tau, force = robot.wbc(q, qd, stance, np.concatenate([*a_feet, a_hand, a_torso, a_base]), tau0)
                d.ctrl[scene.actuators] = tau
            contacts = scene.ground_contacts()
            lost += sum(1 for c in contacts if not c)
            mujoco.mj_step2(m, d)  # forces, then the step
        # MuJoCo's contact forces of the last step's contacts, per foot: total and centre of pressure
        contact = np.zeros((2, 3))
        cop = np.full((2, 2), np.nan)
        law_cop = np.zeros((2, 2))
        sink = np.zeros(2)
        for i, found in enumerate(contacts):
            body = scene.frames[i]
            moment_point = np.zeros(3)
            normal = 0.0
            for c in found:
                con = d.contact[c]
                mujoco.mj_contactForce(m, d, c, wrench)
                frame = con.frame.reshape(3, 3)  # rows: normal, tangent 1, tangent 2 (from geom1 to geom2)
                world = frame.T @ wrench[:3]
                if con.geom1 != scene.ground:  # the force on the foot
                    world = -world
                contact[i] += world
                moment_point += world[2] * con.pos
                normal += world[2]
                sink[i] = max(sink[i], -con.dist)
            if normal > 0.0:  # in the sole's frame as MuJoCo has it at these contacts
                cop[i] = (d.xmat[body].reshape(3, 3).T @ (moment_point / normal - d.xpos[body]))[:2]
            R_sole = rotations[:, :, i]  # the law's wrench is about the sole's origin, where the law saw it
            f_sole, n_sole = R_sole.T @ force[6 * i:6 * i + 3], R_sole.T @ force[6 * i + 3:6 * i + 6]
            law_cop[i] = (-n_sole[1] / f_sole[2], n_sole[0] / f_sole[2])
        soles = d.xpos[scene.frames[:2]]
        turned = [np.linalg.norm(rotation_vector(d.xmat[scene.frames[i]].reshape(3, 3) @ sole_R0[i].T))
                  for i in range(2)]
        values = (t, np.stack([positions[:, 2], p_ref], axis=1), -torso_e, -base_e, soles[:, :2] - sole0, turned,
                  cop, law_cop, force.reshape(2, 6), contact, tau, q[7:] - q_posture, sink)
        for key, value in zip(keys, values):
            out[key].append(value)
    return LoopResult(*(np.array(out[k]) for k in keys), lost_contacts=lost, joints=robot.joints,
                      stood=sole0, settings=s)


def plot(result: LoopResult, path: Path) -> None:
    """The hand's circle and error, the trunk's and pelvis' errors, the soles' slip and
    rotation, the centres of pressure in the soles and the normal forces."""
    plt, fig, axes = mujoco_legs.figure((15, 8.5))
    t, s = result.time, result.settings
    after = t >= s.settle
    r = result.measurements()
    ax = axes[0, 0]
    start = result.hand[after][0, :, 1]
    for column, style, label in ((1, "k--", "reference"), (0, "C0", "gripper")):
        p = (result.hand[after, :, column] - start) * 1e2
        ax.plot(p[:, 1], p[:, 2], style, lw=1.0, label=label)
    ax.set(xlabel="world y, the robot's left [cm]", ylabel="up [cm]", aspect="equal",
           title="the gripper's circle (vertical plane in front)")
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    ax.plot(t, np.linalg.norm(result.hand[:, :, 0] - result.hand[:, :, 1], axis=1) * 1e3, "C0", lw=1.0,
            label=f"gripper (RMS {r['hand_rms'] * 1e3:.3f} mm after the stand)")
    ax.plot(t, np.linalg.norm(result.base_error, axis=1) * 1e3, "C2", lw=1.0,
            label=f"pelvis (RMS {r['base_rms'] * 1e3:.3f} mm)")
    ax.set(xlabel="t [s]", ylabel="position error [mm]", title="task errors")
    ax2 = ax.twinx()
    ax2.plot(t, np.linalg.norm(result.torso_error, axis=1) * 1e3, "C3", lw=0.8)
    ax2.set_ylabel(f"trunk orientation error [mrad] (RMS {r['torso_rms'] * 1e3:.3f})", color="C3")
    ax.set_ylim(0.0, 1.1 * max(r["hand_max"], r["base_max"]) * 1e3)
    ax2.set_ylim(0.0, 1.1 * r["torso_max"] * 1e3)
    ax.axvline(s.settle, color="0.6", lw=0.8)
    ax.legend(fontsize=8, loc="upper right")
    ax = axes[0, 2]
    for i, foot in enumerate(FEET):
        ax.plot(t, np.linalg.norm(result.slip[:, i], axis=1) * 1e3, f"C{i}", lw=1.2, label=f"{foot} slip")
    ax.set(xlabel="t [s]", ylabel="slip [mm]",
           title=f"soles' horizontal travel (max {max(r['slip']) * 1e3:.3f} mm, target < 2 mm)")
    ax2 = ax.twinx()
    for i in range(len(FEET)):
        ax2.plot(t, result.foot_rotation[:, i] * 1e3, f"C{i}", lw=0.8, ls=":")
    ax2.set_ylabel("rotation [mrad] (dotted)")
    ax.legend(fontsize=8, loc="upper left")
    ax = axes[1, 0]  # a top view: the soles where they stood (world x forward, y left), each at its CoP
    for i, foot in enumerate(FEET):
        x, y = result.stood[i]
        x0, x1 = SOLE_X
        ax.plot((y + np.array([SOLE_Y, SOLE_Y, -SOLE_Y, -SOLE_Y, SOLE_Y])) * 1e2,
                (x + np.array([x0, x1, x1, x0, x0])) * 1e2, "k", lw=1.0)
        ax.plot((y + result.cop[after, i, 1]) * 1e2, (x + result.cop[after, i, 0]) * 1e2, f"C{i}", lw=4.0,
                label=f"{foot}, MuJoCo's")
        ax.plot((y + result.law_cop[after, i, 1]) * 1e2, (x + result.law_cop[after, i, 0]) * 1e2, "k", lw=0.6)
    ax.set(xlabel="world y [cm] (the robot's left)", ylabel="world x [cm] (forward)", aspect="equal",
           title=f"centres of pressure in the soles (black: the law's)\n>= "
                 f"{min(r['cop_margin'], r['law_cop_margin']) * 1e2:.1f} cm from an edge")
    ax.invert_xaxis()  # seen from above, the robot's left on the left
    ax.legend(fontsize=8, loc="lower center")
    mujoco_legs.force_panels(axes[1, 1], axes[1, 2], result, result.contact_force[..., 2],
                             result.contact_force[..., :2], (0.2, 1.0), FEET)
    mujoco_legs.save(plt, fig, axes, "Talos in MuJoCo on two flat feet, the generated whole-body law at 1 kHz", path)


def summary(r: dict, s: LoopSettings, residual: float | None = None) -> str:
    """The measurements in a few lines."""
    slip = "  ".join(f"{foot.split('_')[0]} {v * 1e3:.3f}" for foot, v in zip(FEET, r["slip"]))
    turned = "  ".join(f"{foot.split('_')[0]} {v * 1e3:.3f}" for foot, v in zip(FEET, r["foot_rotation"]))
    lines = [
        mujoco_legs.summary_head("Talos", s),
        f"  gripper error (circle r {s.radius * 1e2:g} cm, {s.frequency:g} Hz)  RMS {r['hand_rms'] * 1e3:.4f} mm, "
        f"max {r['hand_max'] * 1e3:.4f} mm",
        f"  trunk orientation error  RMS {r['torso_rms'] * 1e3:.4f} mrad, max {r['torso_max'] * 1e3:.4f} mrad",
        f"  pelvis position error    RMS {r['base_rms'] * 1e3:.4f} mm, max {r['base_max'] * 1e3:.4f} mm",
        f"  soles' slip [mm]: {slip} (target < 2); rotation [mrad]: {turned}; deepest sink "
        f"{r['sink_max'] * 1e3:.3f} mm",
        f"  centre of pressure in the sole (x {SOLE_X[0]:g} ... {SOLE_X[1]:g}, y +-{SOLE_Y:g} m): MuJoCo's x "
        f"{r['cop_x'][0] * 1e3:.1f} ... {r['cop_x'][1] * 1e3:.1f} mm, y {r['cop_y'][0] * 1e3:.1f} ... "
        f"{r['cop_y'][1] * 1e3:.1f} mm; the law's x {r['law_cop_x'][0] * 1e3:.1f} ... {r['law_cop_x'][1] * 1e3:.1f} mm,"
        f" y {r['law_cop_y'][0] * 1e3:.1f} ... {r['law_cop_y'][1] * 1e3:.1f} mm; margin to the edge "
        f"{r['cop_margin'] * 1e3:.1f} mm (MuJoCo), {r['law_cop_margin'] * 1e3:.1f} mm (law)",
        mujoco_legs.force_line(r, s.friction),
        f"  largest torque {r['tau_max']:.1f} N m; joints' travel from the posture: legs and torso "
        f"{r['lower_body_travel'] * 1e3:.1f} mrad, arm {r['arm_travel'] * 1e3:.0f} mrad; "
        f"steps with a foot off the ground: {r['lost_contacts']}",
    ]
    if residual is not None:
        lines.append(f"  model check: MuJoCo's forward dynamics under the law's torques and forces, relative "
                     f"residual {residual:.1e}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    return mujoco_legs.main(sys.modules[__name__], "talos", "write the task, slip, pressure and force plots here", argv, times=True)


if __name__ == "__main__":
    raise SystemExit(main())
