"""What the MuJoCo closed loops on legs share (examples/legged_loop.py, examples/humanoid_loop.py):
MuJoCo's model of an example URDF edited in its spec, the maps between MuJoCo's state and the
package's, the rotation vector, the measurements, summary lines and plots that both make of
a run, and their command line. Each example imports it from beside itself (``sys.path``), so that it runs from any
folder and loads by path in the tests."""

from __future__ import annotations

import argparse
import contextlib
import math
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

import osc_codegen
from osc_codegen.examples import example_urdf

#: What a loop's ``main`` reports in one line: the generator's run failing, the build's, the law's.
LOOP_ERRORS = (subprocess.CalledProcessError, osc_codegen.OscError, osc_codegen.OscCodegenError)


def main(example, folder: str, plot_help: str, argv: list[str] | None, times: bool = False) -> int:
    """A loop example's command line (``--duration``, ``--plot``): its package generated into a
    temporary ``folder``, loaded, MuJoCo's model checked against it, the loop run, the summary
    printed (and how long each stage took, with ``times``), the plot written where asked.
    ``example`` is the example's module: its LoopSettings, generate, model_check, simulate,
    summary and plot."""
    p = argparse.ArgumentParser(description=example.__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=example.LoopSettings.duration)
    p.add_argument("--plot", type=Path, default=None, help=plot_help)
    args = p.parse_args(argv)
    settings = example.LoopSettings(duration=args.duration)
    try:
        with tempfile.TemporaryDirectory() as workdir:
            start = time.perf_counter()
            package = example.generate(Path(workdir) / folder)
            generated = time.perf_counter()
            robot = osc_codegen.load(package)
            compiled = time.perf_counter()
            residual = example.model_check(robot, settings)
            result = example.simulate(robot, settings)
            simulated = time.perf_counter()
    except LOOP_ERRORS as err:
        print(f"{Path(example.__file__).stem}: {err}", file=sys.stderr)
        return 1
    print(example.summary(result.measurements(), settings, residual))
    if times:
        print(f"  times: generation {generated - start:.1f} s, compile (or cache) {compiled - generated:.1f} s, "
              f"check and simulation {simulated - compiled:.1f} s")
    if args.plot:
        example.plot(result, args.plot)
        print(f"  plot: {args.plot}")
    return 0


# --- MuJoCo's model ------------------------------------------------------------------


def imported_spec(urdf: str, timestep: float) -> mujoco.MjSpec:
    """The example URDF ``urdf`` as MuJoCo's importer makes it, meshes dropped, fixed links kept
    as bodies and the inertias as written (the package's model, Pinocchio's, has them so), in a
    spec to edit rather than a saved MJCF, which would round the inertias to six digits; stepped
    by Euler at ``timestep``, its friction cones elliptic."""
    text = re.sub(r"<visual>.*?</visual>|<collision>.*?</collision>", "", example_urdf(urdf).read_text(),
                  flags=re.S)
    text = text.replace("</robot>", '<mujoco><compiler fusestatic="false" discardvisual="false" '
                        'balanceinertia="false"/></mujoco></robot>')
    spec = mujoco.MjSpec.from_string(text)
    spec.option.timestep = timestep
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    return spec


def free_joints(spec: mujoco.MjSpec) -> list[str]:
    """Every joint's limits, torque limits, damping and dry friction off (the law knows none of
    them; the importer takes the last two from the URDF's ``<dynamics>``, which Pinocchio's model
    leaves out). Returns the joints' names."""
    for joint in spec.joints:
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        joint.damping = np.zeros_like(joint.damping)
        joint.frictionloss = 0.0
    return [j.name for j in spec.joints]


def float_over_ground(spec: mujoco.MjSpec, base: str, height: float, friction: float,
                      solref: tuple[float, float]) -> dict:
    """A free joint ``root`` under the body ``base``, raised to ``height``, and the ground plane.
    Returns the contact settings (condim 3, sliding ``friction``, ``solref``) for the feet's geoms."""
    body = spec.body(base)
    body.pos = [0.0, 0.0, height]
    body.add_freejoint(name="root")
    contact = {"condim": 3, "friction": [friction, 0.0, 0.0], "solref": list(solref)}
    spec.worldbody.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0], **contact)
    return contact


def add_motors(spec: mujoco.MjSpec, joints: list[str]) -> None:
    """A motor on each joint, named after it, of unit gear: its control is the joint's torque."""
    for joint in joints:
        spec.add_actuator(name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gear=[1.0, 0.0, 0.0, 0.0, 0.0, 0.0])


# --- MuJoCo's state and the package's ------------------------------------------------


class Scene:
    """MuJoCo's model ``m`` and data ``d`` of the package's robot on a free joint ``root``, with
    its joints set to ``joint_q`` (the manifest's order), and the maps between its state and the
    package's: the joints and the motors by name, the feet's geoms by ``feet``."""

    def __init__(self, robot, m: mujoco.MjModel, feet: tuple[str, ...], joint_q: np.ndarray):
        self.m = m
        self.d = mujoco.MjData(m)
        if m.nu != robot.nv - 6 or m.nv != robot.nv:
            raise ValueError(f"MuJoCo's model has {m.nv} DOFs, the package {robot.nv}")
        joints = [m.joint(j) for j in robot.joints]  # MuJoCo's joints in the manifest's order
        self.qposadr = np.array([j.qposadr[0] for j in joints])
        self.dofadr = np.array([j.dofadr[0] for j in joints])
        self.actuators = np.array([m.actuator(j).id for j in robot.joints])
        free = m.joint("root")
        self.fq, self.fv = free.qposadr[0], free.dofadr[0]
        self.feet = [m.geom(f).id for f in feet]
        self.ground = m.geom("ground").id
        self.d.qpos[self.qposadr] = joint_q
        mujoco.mj_forward(m, self.d)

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

    def ground_contacts(self) -> list[list[int]]:
        """Each foot's contacts with the ground (their indices in d.contact)."""
        found: list[list[int]] = [[] for _ in self.feet]
        for c in range(self.d.ncon):
            con = self.d.contact[c]
            if self.ground in (con.geom1, con.geom2):
                other = con.geom2 if con.geom1 == self.ground else con.geom1
                if other in self.feet:
                    found[self.feet.index(other)].append(c)
        return found

    @contextlib.contextmanager
    def contacts_off(self):
        """MuJoCo's contacts disabled while inside (the model checks apply the law's forces
        themselves); afterwards they are back and no force is left applied."""
        saved = self.m.opt.disableflags
        self.m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        try:
            yield
        finally:
            self.m.opt.disableflags = saved
            self.d.qfrc_applied[:] = 0.0


def random_state(rng: np.random.Generator, robot, joint_q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A model check's random state (q, qd) and ``a_des``: the base anywhere, turned anyhow, the
    joints within 0.3 rad of ``joint_q``, the velocities within 1 and the rows' accelerations
    within 2."""
    quaternion = rng.normal(size=4)
    q = np.concatenate([rng.normal(size=3), quaternion / np.linalg.norm(quaternion),
                        joint_q + rng.uniform(-0.3, 0.3, robot.nv - 6)])
    qd = rng.uniform(-1.0, 1.0, robot.nv)
    a_des = rng.uniform(-2.0, 2.0, robot.task_dim)
    return q, qd, a_des


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vector ``e`` with ``exp([e]×) = R``."""
    c = max(-1.0, min(1.0, 0.5 * (np.trace(R) - 1.0)))
    angle = math.acos(c)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return axis * (0.5 if angle < 1e-6 else angle / (2.0 * math.sin(angle)))


# --- measurements and their report ---------------------------------------------------


def rms_max(name: str, error: np.ndarray) -> dict[str, float]:
    """``NAME_rms`` and ``NAME_max`` (the largest magnitude) of ``error``."""
    return {f"{name}_rms": float(np.sqrt(np.mean(error ** 2))), f"{name}_max": float(np.max(np.abs(error)))}


def largest_per_foot(series: np.ndarray) -> list[float]:
    """Per foot, the largest length of ``series`` (steps, feet, components) over the run."""
    return [float(v) for v in np.max(np.linalg.norm(series, axis=2), axis=0)]


def force_measurements(law_force: np.ndarray, normal: np.ndarray, tangential: np.ndarray, tau: np.ndarray,
                       sink: np.ndarray, lost_contacts: int) -> dict[str, float]:
    """The smallest normal force and the largest tangential to normal ratio, the law's (its
    forces' world z and x, y: ``law_force`` (steps, feet, 3 or more)) and MuJoCo's (``normal``
    (steps, feet), ``tangential`` (steps, feet, 2)); the largest torque, the deepest penetration
    and how many steps lost a contact."""
    return {
        "law_normal_min": float(law_force[..., 2].min()),
        "law_ratio_max": float((np.linalg.norm(law_force[..., :2], axis=2) / law_force[..., 2]).max()),
        "contact_normal_min": float(normal.min()),
        "contact_ratio_max": float((np.linalg.norm(tangential, axis=2) / normal).max()),
        "tau_max": float(np.abs(tau).max()),
        "sink_max": float(sink.max()),
        "lost_contacts": lost_contacts,
    }


def summary_head(robot: str, s) -> str:
    """The summary's first line: the run's length, MuJoCo's step and the law's rate."""
    return (f"{robot} in MuJoCo, {s.duration:g} s (steps of {s.timestep * 1e3:g} ms, the law every "
            f"{s.control_period * 1e3:g} ms); after the {s.settle:g} s stand:")


def force_line(r: dict, friction: float) -> str:
    """The summary's line on the forces against the friction cone."""
    return (f"  normal force >= {r['law_normal_min']:.1f} N (law), {r['contact_normal_min']:.1f} N (MuJoCo); "
            f"|f_t|/f_n <= {r['law_ratio_max']:.4f} (law), {r['contact_ratio_max']:.4f} (MuJoCo), cone {friction:g}")


# --- plots ---------------------------------------------------------------------------


def figure(size: tuple[float, float]):
    """matplotlib's pyplot (without a display) and a figure of 2 x 3 axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=size)
    return plt, fig, axes


def force_panels(ax_normal, ax_tangential, result, normal: np.ndarray, tangential: np.ndarray,
                 margin: tuple[float, float], feet: tuple[str, ...]) -> None:
    """The normal forces and the tangential forces' magnitudes, MuJoCo's (``normal`` (steps,
    feet), ``tangential`` (steps, feet, 2)) against the law's (dashed), each foot in its colour.
    The normal axis spans what comes after the stand (the first contact's transient would set
    the scale), widened by ``margin``: (a share of the span, newtons)."""
    t, s = result.time, result.settings
    after = t >= s.settle
    for i, foot in enumerate(feet):
        ax_normal.plot(t, normal[:, i], f"C{i}", lw=1.2, label=foot)
        ax_normal.plot(t, result.law_force[:, i, 2], "k--", lw=0.6)
    low, high = normal[after].min(), normal[after].max()
    share, newtons = margin
    ax_normal.set_ylim(low - share * (high - low) - newtons, high + share * (high - low) + newtons)
    ax_normal.set(xlabel="t [s]", ylabel="normal force [N]", title="normal forces, MuJoCo's (dashed: the law's)")
    ax_normal.legend(fontsize=8)
    for i, foot in enumerate(feet):
        ax_tangential.plot(t, np.linalg.norm(tangential[:, i], axis=1), f"C{i}", lw=1.2, label=foot)
        ax_tangential.plot(t, np.linalg.norm(result.law_force[:, i, :2], axis=1), "k--", lw=0.6)
    ax_tangential.set_ylim(0.0, 1.2 * max(np.linalg.norm(tangential[after], axis=2).max(),
                                          np.linalg.norm(result.law_force[after, :, :2], axis=2).max()))
    r = result.measurements()
    ax_tangential.set(xlabel="t [s]", ylabel="|f_t| [N]",
                      title=f"tangential forces: |f_t|/f_n <= {max(r['law_ratio_max'], r['contact_ratio_max']):.3f}"
                            f", cone {s.friction:g}")
    ax_tangential.legend(fontsize=8)


def save(plt, fig, axes, title: str, path) -> None:
    """Grids on every axes, the title, and the figure written to ``path``."""
    for a in axes.flat:
        a.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
