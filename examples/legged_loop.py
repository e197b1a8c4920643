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

import math
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # mujoco_legs.py, beside this file
import mujoco_legs  # noqa: E402
from mujoco_legs import rotation_vector  # noqa: E402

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
            out.update(mujoco_legs.rms_max(name, series[after, 0] - series[after, 1]))
        out["slip"], out["drift"] = mujoco_legs.largest_per_foot(self.slip), mujoco_legs.largest_per_foot(self.drift)
        c = self.contact_force[after]
        out.update(mujoco_legs.force_measurements(self.law_force[after], c[..., 0], c[..., 1:], self.tau[after],
                                                  self.sink[after], self.lost_contacts))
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
    spec = mujoco_legs.imported_spec(URDF, s.timestep)
    joints = mujoco_legs.free_joints(spec)
    contact = mujoco_legs.float_over_ground(spec, TRUNK, base_height, s.friction, s.solref)
    for foot in FEET:
        spec.body(foot).add_geom(name=foot, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[s.foot_radius, 0.0, 0.0],
                                 **contact)
    mujoco_legs.add_motors(spec, joints)
    return spec.compile()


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


class Go2Scene(mujoco_legs.Scene):
    """MuJoCo's model and data of Go2, standing, and the maps between its state and the package's."""

    def __init__(self, robot, s: LoopSettings):
        q = np.zeros(robot.nq)
        q[6] = 1.0
        q[7:] = np.tile(STAND, 4)
        positions, _ = robot.pose(q)
        m = mujoco_model(s, s.foot_radius - positions[2, :4].mean())  # the feet touching the ground
        super().__init__(robot, m, FEET, np.tile(STAND, 4))
        self.foot_bodies = [m.body(f).id for f in FEET]

    def foot_contacts(self) -> list[int | None]:
        """Each foot's contact with the ground (its index in d.contact), None where it has none
        (a sphere on a plane touches it at one point)."""
        return [found[-1] if found else None for found in self.ground_contacts()]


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
    with scene.contacts_off():
        for _ in range(samples):
            q, qd, a_des = mujoco_legs.random_state(rng, robot, np.tile(STAND, 4))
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
    plt, fig, axes = mujoco_legs.figure((14, 7.5))
    t = result.time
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
    mujoco_legs.force_panels(axes[1, 1], axes[1, 2], result, result.contact_force[..., 0],
                             result.contact_force[..., 1:], (0.1, 0.0), FEET)
    mujoco_legs.save(plt, fig, axes, "Go2 in MuJoCo, the generated whole-body law at 1 kHz", path)


def summary(r: dict, s: LoopSettings, residual: float | None = None) -> str:
    """The measurements in a few lines."""
    feet = "  ".join(f"{foot[:2]} {v * 1e3:.3f}" for foot, v in zip(FEET, r["slip"]))
    rolled = "  ".join(f"{foot[:2]} {v * 1e3:.2f}" for foot, v in zip(FEET, r["drift"]))
    lines = [
        mujoco_legs.summary_head("Go2", s),
        f"  trunk height error  RMS {r['height_rms'] * 1e3:.4f} mm, max {r['height_max'] * 1e3:.4f} mm",
        f"  roll error          RMS {r['roll_rms'] * 1e3:.4f} mrad, max {r['roll_max'] * 1e3:.4f} mrad",
        f"  pitch error         RMS {r['pitch_rms'] * 1e3:.4f} mrad, max {r['pitch_max'] * 1e3:.4f} mrad",
        f"  slip at the contact point [mm]: {feet} (target < 2)",
        f"  foot centres' travel, rolling [mm]: {rolled}; deepest sink {r['sink_max'] * 1e3:.3f} mm",
        mujoco_legs.force_line(r, s.friction),
        f"  largest torque {r['tau_max']:.2f} N m; steps with a foot off the ground: {r['lost_contacts']}",
    ]
    if residual is not None:
        lines.append(f"  model check: MuJoCo's inverse dynamics against the law's, relative residual {residual:.1e}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    return mujoco_legs.main(sys.modules[__name__], "go2", "write the trunk, slip and force plots to this PNG", argv)


if __name__ == "__main__":
    raise SystemExit(main())
