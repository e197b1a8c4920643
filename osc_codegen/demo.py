"""``osc-codegen demo ROBOT``: the generated law closing the loop on a simulated robot.

The plant is Pinocchio's forward dynamics (ABA) on the reduced model, integrated at
1 kHz by semi-implicit Euler. The controller sees only the generated functions,
through the binding: ``pose`` and ``jacobian`` for the task error, ``joint_gravity``
for the posture torque, ``osc`` for the joint torques. Task: the tip follows a
figure-eight in the root frame's y-z plane around its start point, its orientation
held, with a PD law ``a_des = ẍ_ref + K_d (ẋ_ref − J q̇) + K_p e``; posture: a joint PD
towards the start configuration plus gravity, applied through the law's null space.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: The start configuration of each demo robot (away from singularities).
START = {
    "panda": (0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785),
    "ur5": (0.0, -1.4, 1.6, -1.8, -1.57, 0.0),
}


@dataclass(frozen=True)
class DemoSettings:
    duration: float = 4.0  # s
    dt: float = 1e-3  # s, the control and integration step
    amplitude: float = 0.12  # m, half the figure-eight's width
    period: float = 2.0  # s, one figure-eight
    ramp: float = 0.3  # s, the time constant of the smooth start
    kp: float = 400.0  # 1/s^2, task stiffness (per unit of Λ)
    kd: float = 40.0  # 1/s, task damping
    posture_kp: float = 25.0  # N m / rad
    posture_kd: float = 10.0  # N m s / rad


@dataclass
class DemoResult:
    time: np.ndarray
    reference: np.ndarray  # (steps, 3) tip position wanted
    position: np.ndarray  # (steps, 3) tip position reached
    position_error: np.ndarray  # (steps,) m
    orientation_error: np.ndarray  # (steps,) rad
    torque: np.ndarray  # (steps, nv)
    joints: tuple[str, ...] = field(default_factory=tuple)

    @property
    def rms_position_error(self) -> float:
        return float(np.sqrt(np.mean(self.position_error ** 2)))

    @property
    def rms_orientation_error(self) -> float:
        return float(np.sqrt(np.mean(self.orientation_error ** 2)))


def figure_eight(t: float, centre: np.ndarray, s: DemoSettings) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration of the reference at ``t``. The phase
    ``φ = ω (t − T (1 − e^{−t/T}))`` starts at rest and reaches the rate ω smoothly."""
    w = 2.0 * math.pi / s.period
    decay = math.exp(-t / s.ramp)
    phi = w * (t - s.ramp * (1.0 - decay))
    dphi = w * (1.0 - decay)
    ddphi = w * decay / s.ramp
    A = s.amplitude
    # y = A sin φ, z = (A/2) sin 2φ
    pos = centre + np.array([0.0, A * math.sin(phi), 0.5 * A * math.sin(2 * phi)])
    vel = np.array([0.0, A * math.cos(phi) * dphi, A * math.cos(2 * phi) * dphi])
    acc = np.array([0.0,
                    -A * math.sin(phi) * dphi ** 2 + A * math.cos(phi) * ddphi,
                    -2 * A * math.sin(2 * phi) * dphi ** 2 + A * math.cos(2 * phi) * ddphi])
    return pos, vel, acc


def rotation_error(R_ref: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The rotation vector ``e`` (root axes) with ``exp(e) R = R_ref``."""
    import pinocchio as pin

    return pin.log3(R_ref @ R.T)


def simulate(robot, plant, reference, q0: np.ndarray, settings: DemoSettings = DemoSettings(),
             law=None) -> DemoResult:
    """Run the closed loop. ``robot`` is a binding :class:`~osc_codegen.binding.Robot` (a
    6-D task in the world frame), ``plant`` the Pinocchio model, ``reference`` the
    :class:`~osc_codegen.reference.Reference` that maps q to Pinocchio's coordinates.
    ``law(robot, q, qd, a_des, tau0)`` replaces ``robot.osc`` (the tests drop a term
    with it, to show the bound they check can fail)."""
    import pinocchio as pin

    if robot.task_dim != 6 or robot.frame != "world":
        raise ValueError("the demo needs a 6-D task in the world frame")
    law = law or (lambda r, q, qd, a, t0: r.osc(q, qd, a, t0))
    data = plant.createData()
    s = settings
    q, qd = np.array(q0, dtype=float), np.zeros(robot.nv)
    centre, R_ref = robot.pose(q)
    steps = int(round(s.duration / s.dt))
    out = {k: [] for k in ("t", "ref", "pos", "ep", "eo", "tau")}
    for k in range(steps):
        t = k * s.dt
        p_ref, v_ref, a_ref = figure_eight(t, centre, s)
        pos, R = robot.pose(q)
        twist = robot.jacobian(q) @ qd
        e = np.concatenate([p_ref - pos, rotation_error(R_ref, R)])
        de = np.concatenate([v_ref, np.zeros(3)]) - twist
        a_des = np.concatenate([a_ref, np.zeros(3)]) + s.kd * de + s.kp * e
        tau0 = s.posture_kp * (q0 - q) - s.posture_kd * qd + robot.joint_gravity(q)
        tau = law(robot, q, qd, a_des, tau0)
        qdd = pin.aba(plant, data, reference.pinocchio_q(q), qd, tau)
        qd = qd + s.dt * qdd  # semi-implicit Euler: velocity first,
        q = q + s.dt * qd  # then position with the new velocity
        out["t"].append(t)
        out["ref"].append(p_ref)
        out["pos"].append(pos)
        out["ep"].append(np.linalg.norm(e[:3]))
        out["eo"].append(np.linalg.norm(e[3:]))
        out["tau"].append(tau)
    return DemoResult(np.array(out["t"]), np.array(out["ref"]), np.array(out["pos"]), np.array(out["ep"]),
                      np.array(out["eo"]), np.array(out["tau"]), robot.joints)


def plot(result: DemoResult, title: str, path: Path) -> None:
    """Tip path, errors and torques in one PNG."""
    try:
        import matplotlib
    except ImportError as err:
        raise RuntimeError("the demo's plot needs matplotlib: pip install 'osc-codegen[demo]' "
                           "(or run with --no-plot)") from err
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    ax = axes[0, 0]
    ax.plot(result.reference[:, 1], result.reference[:, 2], "k--", lw=1, label="reference")
    ax.plot(result.position[:, 1], result.position[:, 2], "C0", lw=1.5, label="tip")
    ax.set(xlabel="y [m]", ylabel="z [m]", title="tip path (root frame)", aspect="equal")
    ax.legend(loc="upper right")
    ax = axes[0, 1]
    ax.plot(result.time, result.position_error * 1e3, "C0")
    ax.set(xlabel="t [s]", ylabel="|e_p| [mm]", title=f"position error (RMS {result.rms_position_error * 1e3:.3f} mm)")
    ax = axes[1, 0]
    ax.plot(result.time, result.orientation_error * 1e3, "C1")
    ax.set(xlabel="t [s]", ylabel="|e_o| [mrad]",
           title=f"orientation error (RMS {result.rms_orientation_error * 1e3:.3f} mrad)")
    ax = axes[1, 1]
    for j, name in enumerate(result.joints):
        ax.plot(result.time, result.torque[:, j], lw=1, label=name)
    ax.set(xlabel="t [s]", ylabel="tau [N m]", title="joint torques")
    ax.legend(fontsize=7, ncol=2)
    for a in axes.flat:
        a.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def prepare(example: str, workdir: Path):
    """Generate the example's package into ``workdir`` and load it: ``(robot, plant, reference)``."""
    from .binding import load
    from .catalog import GenerationOptions
    from .examples import EXAMPLES
    from .model import c_identifier, load_robot
    from .output import write_folder
    from .reference import Reference
    from .render import generate_package

    if example not in START:
        raise ValueError(f"demo robots: {', '.join(START)}")
    loaded = load_robot(EXAMPLES[example].spec())
    options = GenerationOptions(frame="world")
    name = c_identifier(loaded.chain.name)
    package = generate_package(loaded, options, name)
    folder = workdir / name
    write_folder(folder, package.files)
    return load(folder), loaded.reference, Reference.of(loaded, options)
