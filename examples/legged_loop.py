"""Go2 standing on MuJoCo's ground, its trunk swaying under the generated whole-body law.

    python examples/legged_loop.py [--duration 5] [--plot docs/legged_loop.png]

The package is ``osc-codegen --example go2`` (four point feet FL_foot ... RR_foot, then the
trunk frame ``base``: 18 rows) with only the functions used here. MuJoCo simulates the same
URDF: its importer makes the bodies (visuals and collisions dropped, fixed links kept as
bodies, so the inertias are the URDF's, as Pinocchio's are), to which this script adds a free
joint under the trunk, a sphere at each foot frame, a ground plane and a motor on each joint;
``model_check`` confirms that MuJoCo's inverse dynamics agree with the law's model.

The controller calls only ``pose``, ``jacobian`` and ``wbc`` through the binding: all four
feet in stance; after a 0.5 s stand the trunk's height follows z0 + 3 cm sin, its roll and
pitch 0.1 rad sinusoids a quarter period apart, all at 0.5 Hz (their amplitude grown over
0.5 s, so the sway starts at rest). ``a_des`` for the trunk is the reference's acceleration
plus a PD on its pose error (world frame); for each foot a small PD on its drift from where it
stood, which keeps the law's picture of a rigid contact close to the soft one. The torques go
to MuJoCo's motors at 1 kHz; MuJoCo steps at 2 kHz.

Measured: the trunk's tracking error after the stand; each foot's slip over the whole run, the
horizontal travel of the foot's material point at MuJoCo's contact point (a sphere on a plane
rolls: its centre moves a few millimetres while nothing slips, so the centre is reported apart,
as drift); the law's and MuJoCo's contact forces against the friction cone.
"""

from __future__ import annotations

import argparse
import math
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

import osc_codegen
from osc_codegen.examples import example_urdf

URDF = "go2_description/urdf/go2.urdf"
FEET = ("FL_foot", "FR_foot", "RL_foot", "RR_foot")
TRUNK = "base"
#: The controller calls wbc, pose and jacobian (for the velocities); model_check also J̇ q̇.
FUNCTIONS = "wbc,pose,jacobian,bias_acceleration"
#: Each leg's hip, thigh and calf angle when standing.
STAND = (0.0, 0.8, -1.5)


@dataclass(frozen=True)
class LoopSettings:
    duration: float = 5.0  # s
    timestep: float = 5e-4  # s, MuJoCo's step
    control_period: float = 1e-3  # s, the law's rate
    settle: float = 0.5  # s, standing still before the sway; the errors are measured after it
    frequency: float = 0.5  # Hz, of every sinusoid
    height_amplitude: float = 0.03  # m
    angle_amplitude: float = 0.1  # rad, roll and pitch
    ramp: float = 0.5  # s, how fast the sway's amplitude grows (a Gaussian envelope)
    kp: float = 400.0  # 1/s^2, trunk stiffness (per unit of Λ)
    kd: float = 40.0  # 1/s, trunk damping
    foot_kp: float = 100.0  # 1/s^2, a stance foot's pull back to where it stood
    foot_kd: float = 20.0  # 1/s
    foot_radius: float = 0.022  # m, Go2's foot sphere
    friction: float = 1.0  # MuJoCo's sliding friction, also the cone the forces are checked against
    solref: tuple[float, float] = (0.004, 1.0)  # the contact's time constant [s] and damping ratio
    feedforward: bool = True  # the reference's acceleration in the trunk's a_des (off: PD alone)


@dataclass
class LoopResult:
    time: np.ndarray  # (steps,) control instants
    height: np.ndarray  # (steps, 2) trunk height reached, wanted
    roll: np.ndarray  # (steps, 2) rad
    pitch: np.ndarray  # (steps, 2) rad
    slip: np.ndarray  # (steps, 4, 2) each foot's material point at the contact: horizontal travel, m
    drift: np.ndarray  # (steps, 4, 2) each foot centre's horizontal travel (slip plus rolling), m
    law_force: np.ndarray  # (steps, 4, 3) the law's ground forces, world axes
    contact_force: np.ndarray  # (steps, 4, 3) MuJoCo's, [normal, tangential 1, tangential 2]
    tau: np.ndarray  # (steps, 12)
    sink: np.ndarray  # (steps, 4) each foot's penetration into the ground, m
    lost_contacts: int = 0  # MuJoCo steps at which a foot had no contact
    settings: LoopSettings = field(default_factory=LoopSettings)

    def measurements(self) -> dict[str, float | list[float]]:
        """The trunk's errors after the stand (RMS and max: height [m], roll and pitch [rad]);
        per foot the largest horizontal slip and drift over the whole run [m]; after the stand,
        the smallest normal force and the largest tangential to normal ratio [N, 1], the
        law's and MuJoCo's, the largest torque [N m] and penetration [m]."""
        after = self.time >= self.settings.settle
        out: dict[str, float | list[float]] = {}
        for name, series in (("height", self.height), ("roll", self.roll), ("pitch", self.pitch)):
            e = series[after, 0] - series[after, 1]
            out[f"{name}_rms"] = float(np.sqrt(np.mean(e ** 2)))
            out[f"{name}_max"] = float(np.max(np.abs(e)))
        for name, series in (("slip", self.slip), ("drift", self.drift)):
            out[name] = [float(v) for v in np.max(np.linalg.norm(series, axis=2), axis=0)]
        f = self.law_force[after]
        out["law_normal_min"] = float(f[..., 2].min())
        out["law_ratio_max"] = float((np.linalg.norm(f[..., :2], axis=2) / f[..., 2]).max())
        c = self.contact_force[after]
        out["contact_normal_min"] = float(c[..., 0].min())
        out["contact_ratio_max"] = float((np.linalg.norm(c[..., 1:], axis=2) / c[..., 0]).max())
        out["tau_max"] = float(np.abs(self.tau[after]).max())
        out["sink_max"] = float(self.sink[after].max())
        out["lost_contacts"] = self.lost_contacts
        return out


def generate(out: Path) -> Path:
    """``osc-codegen --example go2`` into ``out``, with only the functions this script calls."""
    subprocess.run([sys.executable, "-m", "osc_codegen.cli", "--example", "go2", "--out", str(out),
                    "--functions", FUNCTIONS, "--quiet"], check=True)
    return out


def mujoco_model(s: LoopSettings, base_height: float) -> mujoco.MjModel:
    """Go2 from the URDF as MuJoCo's importer makes it (meshes dropped, fixed links kept as
    bodies, inertias as written), edited in its spec rather than through a saved MJCF, which
    would round the inertias to six digits: a free joint under the trunk at ``base_height``,
    a sphere at each foot frame, the ground, and a motor on each joint."""
    text = re.sub(r"<visual>.*?</visual>|<collision>.*?</collision>", "", example_urdf(URDF).read_text(),
                  flags=re.S)
    text = text.replace("</robot>", '<mujoco><compiler fusestatic="false" discardvisual="false" '
                        'balanceinertia="false"/></mujoco></robot>')
    spec = mujoco.MjSpec.from_string(text)
    spec.option.timestep = s.timestep
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    contact = {"condim": 3, "friction": [s.friction, 0.0, 0.0], "solref": list(s.solref)}
    joints = [j.name for j in spec.joints]
    for joint in spec.joints:  # the law knows neither joint limits nor torque limits
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
    trunk = spec.body(TRUNK)
    trunk.pos = [0.0, 0.0, base_height]
    trunk.add_freejoint(name="root")
    spec.worldbody.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0], **contact)
    for foot in FEET:
        spec.body(foot).add_geom(name=foot, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[s.foot_radius, 0.0, 0.0],
                                 **contact)
    for joint in joints:
        spec.add_actuator(name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gear=[1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    return spec.compile()


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vector ``e`` with ``exp([e]×) = R``."""
    c = max(-1.0, min(1.0, 0.5 * (np.trace(R) - 1.0)))
    angle = math.acos(c)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return axis * (0.5 if angle < 1e-6 else angle / (2.0 * math.sin(angle)))


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def sway(t: float, s: LoopSettings) -> np.ndarray:
    """Height offset, roll and pitch at ``t`` (rows) and their first and second derivatives
    (columns). Each is ``A e(τ) sin(ω τ + δ)``, τ the time since the stand, with the envelope
    ``e = 1 − exp(−(τ/T)²)``, which starts at zero with zero slope: the sway starts at rest."""
    out = np.zeros((3, 3))
    tau = t - s.settle
    if tau <= 0.0:
        return out
    u, g = tau / s.ramp, math.exp(-(tau / s.ramp) ** 2)
    e = (1.0 - g, 2.0 * u * g / s.ramp, 2.0 * g * (1.0 - 2.0 * u * u) / s.ramp ** 2)
    w = 2.0 * math.pi * s.frequency
    for row, (amplitude, phase) in enumerate(((s.height_amplitude, 0.0), (s.angle_amplitude, 0.0),
                                              (s.angle_amplitude, 0.5 * math.pi))):
        sn, cs = math.sin(w * tau + phase), math.cos(w * tau + phase)
        out[row] = amplitude * np.array([e[0] * sn, e[1] * sn + e[0] * w * cs,
                                         e[2] * sn + 2.0 * e[1] * w * cs - e[0] * w * w * sn])
    return out


def trunk_reference(t: float, p0: np.ndarray, yaw: np.ndarray, s: LoopSettings):
    """The trunk's position, rotation, twist and acceleration ([linear; angular], world) at ``t``:
    ``p0`` raised by the height offset, rotation ``yaw · R_y(pitch) · R_x(roll)``."""
    x = sway(t, s)
    (dz, roll, pitch), (vz, droll, dpitch), (az, ddroll, ddpitch) = x[:, 0], x[:, 1], x[:, 2]
    Ry = _ry(pitch)
    R = yaw @ Ry @ _rx(roll)
    a_axis, b_axis = yaw[:, 1], yaw @ Ry[:, 0]  # pitch's axis (world y after yaw), roll's (x after pitch)
    omega = dpitch * a_axis + droll * b_axis
    alpha = ddpitch * a_axis + ddroll * b_axis + np.cross(dpitch * a_axis, droll * b_axis)
    up = np.array([0.0, 0.0, 1.0])
    return p0 + dz * up, R, np.concatenate([vz * up, omega]), np.concatenate([az * up, alpha])


def roll_pitch(R: np.ndarray) -> tuple[float, float]:
    """Roll and pitch of ``R = R_z R_y R_x``."""
    return math.atan2(R[2, 1], R[2, 2]), math.asin(max(-1.0, min(1.0, -R[2, 0])))


class Go2Scene:
    """MuJoCo's model and data of Go2 and the maps between its state and the package's."""

    def __init__(self, robot, s: LoopSettings):
        q = np.zeros(robot.nq)
        q[6] = 1.0
        q[7:] = np.tile(STAND, 4)
        positions, _ = robot.pose(q)
        self.m = mujoco_model(s, s.foot_radius - positions[2, :4].mean())  # the feet touching the ground
        self.d = mujoco.MjData(self.m)
        joints = [self.m.joint(j) for j in robot.joints]  # MuJoCo's joints in the manifest's order
        self.qposadr = np.array([j.qposadr[0] for j in joints])
        self.dofadr = np.array([j.dofadr[0] for j in joints])
        self.actuators = np.array([self.m.actuator(j).id for j in robot.joints])
        free = self.m.joint("root")
        self.fq, self.fv = free.qposadr[0], free.dofadr[0]
        self.feet = [self.m.geom(f).id for f in FEET]
        self.foot_bodies = [self.m.body(f).id for f in FEET]
        self.ground = self.m.geom("ground").id
        self.d.qpos[self.qposadr] = np.tile(STAND, 4)
        mujoco.mj_forward(self.m, self.d)

    def base_rotation(self) -> np.ndarray:
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, self.d.qpos[self.fq + 3:self.fq + 7])
        return R.reshape(3, 3)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The package's (q, qd) of MuJoCo's qpos and qvel: the quaternion's w last, the base's
        linear velocity turned from world into base axes, the joints by name."""
        qpos, qvel, fq, fv = self.d.qpos, self.d.qvel, self.fq, self.fv
        q = np.concatenate([qpos[fq:fq + 3], qpos[[fq + 4, fq + 5, fq + 6, fq + 3]], qpos[self.qposadr]])
        qd = np.concatenate([self.base_rotation().T @ qvel[fv:fv + 3], qvel[fv + 3:fv + 6], qvel[self.dofadr]])
        return q, qd

    def set_state(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray | None = None) -> None:
        """MuJoCo's qpos, qvel (and qacc) of the package's q, qd (and q̈, the derivative of qd:
        the base's world acceleration is R (v̇ + ω × v))."""
        d, fq, fv = self.d, self.fq, self.fv
        d.qpos[fq:fq + 3], d.qpos[fq + 3:fq + 7], d.qpos[self.qposadr] = q[:3], q[[6, 3, 4, 5]], q[7:]
        R = self.base_rotation()
        d.qvel[fv:fv + 3], d.qvel[fv + 3:fv + 6], d.qvel[self.dofadr] = R @ qd[:3], qd[3:6], qd[6:]
        if qdd is not None:
            d.qacc[fv:fv + 3] = R @ (qdd[:3] + np.cross(qd[3:6], qd[:3]))
            d.qacc[fv + 3:fv + 6], d.qacc[self.dofadr] = qdd[3:6], qdd[6:]

    def foot_contacts(self) -> list[int | None]:
        """Each foot's contact with the ground (its index in d.contact), None where it has none."""
        found: list[int | None] = [None] * len(self.feet)
        for c in range(self.d.ncon):
            con = self.d.contact[c]
            if self.ground in (con.geom1, con.geom2):
                other = con.geom2 if con.geom1 == self.ground else con.geom1
                if other in self.feet:
                    found[self.feet.index(other)] = c
        return found


def model_check(robot, s: LoopSettings = LoopSettings(), samples: int = 5, seed: int = 0) -> float:
    """How well MuJoCo's model matches the one the C was generated from: at random states the
    law's torques and forces, with every row at its ``a_des`` (q̈ = J⁻¹ (a_des − J̇ q̇): J is
    square), must be MuJoCo's inverse dynamics (contacts off). Returns the largest residual
    relative to the largest generalized force."""
    scene = Go2Scene(robot, s)
    m, d = scene.m, scene.d
    rng = np.random.default_rng(seed)
    jacp = np.zeros((3, m.nv))
    worst = 0.0
    saved = m.opt.disableflags
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    try:
        for _ in range(samples):
            quaternion = rng.normal(size=4)
            q = np.concatenate([rng.normal(size=3), quaternion / np.linalg.norm(quaternion),
                                np.tile(STAND, 4) + rng.uniform(-0.3, 0.3, 12)])
            qd, a_des = rng.uniform(-1.0, 1.0, robot.nv), rng.uniform(-2.0, 2.0, robot.task_dim)
            tau, force = robot.wbc(q, qd, np.ones(4), a_des)
            qdd = np.linalg.solve(robot.jacobian(q), a_des - robot.bias_acceleration(q, qd))
            scene.set_state(q, qd, qdd)
            mujoco.mj_inverse(m, d)
            expected = np.zeros(m.nv)
            expected[scene.dofadr] = tau
            for k, body in enumerate(scene.foot_bodies):
                mujoco.mj_jac(m, d, jacp, None, d.xpos[body], body)
                expected += jacp.T @ force[3 * k:3 * k + 3]
            worst = max(worst, np.abs(d.qfrc_inverse - expected).max() / np.abs(expected).max())
    finally:
        m.opt.disableflags = saved
    return float(worst)


def simulate(robot, s: LoopSettings = LoopSettings()) -> LoopResult:
    """Run the loop on the loaded package ``robot`` (a binding Robot of ``--example go2``)."""
    scene = Go2Scene(robot, s)
    m, d = scene.m, scene.d
    q, _ = scene.state()
    positions, rotations = robot.pose(q)
    stood = positions[:, :4].copy()  # where each foot stands, world
    p0, R0 = positions[:, 4].copy(), rotations[:, :, 4]
    yaw = math.atan2(R0[1, 0], R0[0, 0])
    yaw_R = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
    substeps = max(1, int(round(s.control_period / s.timestep)))
    stance = np.ones(4)
    slip = np.zeros((4, 2))
    jacp = np.zeros((3, m.nv))
    keys = ("t", "height", "roll", "pitch", "slip", "drift", "law", "contact", "tau", "sink")
    out = {k: [] for k in keys}
    centre0 = d.geom_xpos[scene.feet, :2].copy()
    lost = 0
    for k in range(int(round(s.duration / s.control_period))):
        t = k * s.control_period
        for sub in range(substeps):
            mujoco.mj_step1(m, d)  # positions, velocities and contacts of this instant
            if sub == 0:
                q, qd = scene.state()
                positions, rotations = robot.pose(q)
                twist = robot.jacobian(q) @ qd
                p_ref, R_ref, v_ref, a_ref = trunk_reference(t, p0, yaw_R, s)
                e = np.concatenate([p_ref - positions[:, 4], rotation_vector(R_ref @ rotations[:, :, 4].T)])
                a_trunk = (a_ref if s.feedforward else 0.0) + s.kd * (v_ref - twist[12:]) + s.kp * e
                a_feet = -s.foot_kp * (positions[:, :4] - stood).T.reshape(-1) - s.foot_kd * twist[:12]
                tau, force = robot.wbc(q, qd, stance, np.concatenate([a_feet, a_trunk]))
                d.ctrl[scene.actuators] = tau
            contacts = scene.foot_contacts()
            for i, c in enumerate(contacts):  # the foot's material point at MuJoCo's contact point
                if c is None:
                    lost += 1
                    continue
                mujoco.mj_jac(m, d, jacp, None, d.contact[c].pos, scene.foot_bodies[i])
                slip[i] += s.timestep * (jacp[:2] @ d.qvel)
            mujoco.mj_step2(m, d)  # forces, then the step
        contact = np.zeros((4, 3))
        sink = np.zeros(4)
        wrench = np.zeros(6)
        for i, c in enumerate(contacts):
            if c is not None:
                mujoco.mj_contactForce(m, d, c, wrench)
                contact[i], sink[i] = wrench[:3], -d.contact[c].dist
        roll, pitch = roll_pitch(rotations[:, :, 4])
        roll_ref, pitch_ref = roll_pitch(R_ref)
        for key, value in zip(keys, (t, (positions[2, 4], p_ref[2]), (roll, roll_ref), (pitch, pitch_ref),
                                     slip.copy(), d.geom_xpos[scene.feet, :2] - centre0, force.reshape(4, 3),
                                     contact, tau, sink)):
            out[key].append(value)
    return LoopResult(*(np.array(out[k]) for k in keys), lost_contacts=lost, settings=s)


def plot(result: LoopResult, path: Path) -> None:
    """Trunk height, roll and pitch against the reference, the feet's slip and the normal forces."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result.time
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5))
    for ax, (name, series, scale, unit) in zip(axes[0], (("height", result.height, 1e2, "cm"),
                                                        ("roll", result.roll, 1.0, "rad"),
                                                        ("pitch", result.pitch, 1.0, "rad"))):
        ax.plot(t, series[:, 1] * scale, "k--", lw=1, label="reference")
        ax.plot(t, series[:, 0] * scale, "C0", lw=1.2, label="trunk")
        ax2 = ax.twinx()
        ax2.plot(t, (series[:, 0] - series[:, 1]) * scale * (10 if unit == "cm" else 1e3), "C3", lw=0.8)
        ax2.set_ylabel("error [mm]" if unit == "cm" else "error [mrad]", color="C3")
        ax.set(xlabel="t [s]", ylabel=f"{name} [{unit}]", title=f"trunk {name}")
        ax.legend(loc="upper left", fontsize=8)
    r = result.measurements()
    ax = axes[1, 0]
    for i, foot in enumerate(FEET):
        ax.plot(t, np.linalg.norm(result.slip[:, i], axis=1) * 1e3, f"C{i}", lw=1.2, label=foot)
    ax.set(xlabel="t [s]", ylabel="slip [mm]",
           title=f"contact-point slip (max {max(r['slip']) * 1e3:.2f} mm, target < 2 mm)")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    for i, foot in enumerate(FEET):
        ax.plot(t, result.contact_force[:, i, 0], f"C{i}", lw=1.2, label=foot)
        ax.plot(t, result.law_force[:, i, 2], "k--", lw=0.6)
    after = t >= result.settings.settle  # the first contact's transient would set the scale
    low, high = result.contact_force[after, :, 0].min(), result.contact_force[after, :, 0].max()
    ax.set_ylim(low - 0.1 * (high - low), high + 0.1 * (high - low))
    ax.set(xlabel="t [s]", ylabel="normal force [N]", title="normal forces, MuJoCo's (dashed: the law's)")
    ax.legend(fontsize=8)
    ax = axes[1, 2]
    for i, foot in enumerate(FEET):
        ax.plot(t, np.linalg.norm(result.contact_force[:, i, 1:], axis=1), f"C{i}", lw=1.2, label=foot)
        ax.plot(t, np.linalg.norm(result.law_force[:, i, :2], axis=1), "k--", lw=0.6)
    ax.set_ylim(0.0, 1.2 * max(np.linalg.norm(result.contact_force[after, :, 1:], axis=2).max(),
                               np.linalg.norm(result.law_force[after, :, :2], axis=2).max()))
    ax.set(xlabel="t [s]", ylabel="|f_t| [N]",
           title=f"tangential forces: |f_t|/f_n <= {max(r['law_ratio_max'], r['contact_ratio_max']):.3f}, "
                 f"cone {result.settings.friction:g}")
    ax.legend(fontsize=8)
    for a in axes.flat:
        a.grid(alpha=0.3)
    fig.suptitle("Go2 in MuJoCo, the generated whole-body law at 1 kHz")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def summary(r: dict, s: LoopSettings, residual: float | None = None) -> str:
    """The measurements in a few lines."""
    feet = "  ".join(f"{foot[:2]} {v * 1e3:.3f}" for foot, v in zip(FEET, r["slip"]))
    rolled = "  ".join(f"{foot[:2]} {v * 1e3:.2f}" for foot, v in zip(FEET, r["drift"]))
    lines = [
        f"Go2 in MuJoCo, {s.duration:g} s (steps of {s.timestep * 1e3:g} ms, the law every "
        f"{s.control_period * 1e3:g} ms); after the {s.settle:g} s stand:",
        f"  trunk height error  RMS {r['height_rms'] * 1e3:.4f} mm, max {r['height_max'] * 1e3:.4f} mm",
        f"  roll error          RMS {r['roll_rms'] * 1e3:.4f} mrad, max {r['roll_max'] * 1e3:.4f} mrad",
        f"  pitch error         RMS {r['pitch_rms'] * 1e3:.4f} mrad, max {r['pitch_max'] * 1e3:.4f} mrad",
        f"  slip at the contact point [mm]: {feet} (target < 2)",
        f"  foot centres' travel, rolling [mm]: {rolled}; deepest sink {r['sink_max'] * 1e3:.3f} mm",
        f"  normal force >= {r['law_normal_min']:.1f} N (law), {r['contact_normal_min']:.1f} N (MuJoCo); "
        f"|f_t|/f_n <= {r['law_ratio_max']:.4f} (law), {r['contact_ratio_max']:.4f} (MuJoCo), "
        f"cone {s.friction:g}",
        f"  largest torque {r['tau_max']:.2f} N m; steps with a foot off the ground: {r['lost_contacts']}",
    ]
    if residual is not None:
        lines.append(f"  model check: MuJoCo's inverse dynamics against the law's, relative residual {residual:.1e}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=LoopSettings.duration)
    p.add_argument("--plot", type=Path, default=None, help="write the trunk, slip and force plots to this PNG")
    args = p.parse_args(argv)
    settings = LoopSettings(duration=args.duration)
    try:
        with tempfile.TemporaryDirectory() as workdir:
            robot = osc_codegen.load(generate(Path(workdir) / "go2"))
            residual = model_check(robot, settings)
            result = simulate(robot, settings)
    except (subprocess.CalledProcessError, osc_codegen.OscError, osc_codegen.OscCodegenError) as err:
        print(f"legged_loop: {err}", file=sys.stderr)
        return 1
    print(summary(result.measurements(), settings, residual))
    if args.plot:
        plot(result, args.plot)
        print(f"  plot: {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
