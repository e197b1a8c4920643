"""The generated law closing the loop in MuJoCo, on an MJCF arm with a two-hinge body.

    python examples/mujoco_loop.py [ROBOT.xml --tip SITE --start Q1,Q2,...] [--plot PNG]

The package is generated from the file MuJoCo simulates (default: tests/data/mjcf_scene.xml,
an arm beside a free ball and an object on a table, contacts on). The controller uses only
the binding: ``from_mujoco`` for the state, ``pose`` and ``jacobian`` for the task error,
``joint_gravity`` for the posture, ``osc`` for the law and ``to_mujoco`` for MuJoCo's
``qfrc_applied``. Task: the tool follows a figure-eight in the world's y-z plane, its
orientation held (osc_codegen.demo's reference and gains); MuJoCo steps at 1 kHz.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import mujoco
import numpy as np

import osc_codegen
from osc_codegen.demo import DemoResult, DemoSettings, figure_eight, plot, rotation_error

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "tests" / "data" / "mjcf_scene.xml"
START = (0.0, -0.4, 0.0, 1.2, 0.0, 0.3)  # the scene arm's j1..j6, its elbow bent


def run(path: Path, tip: str, start: tuple[float, ...], duration: float, workdir: Path) -> DemoResult:
    """Generate the package for ``path``, then simulate ``duration`` seconds in MuJoCo."""
    out = workdir / "package"
    subprocess.run([sys.executable, "-m", "osc_codegen.cli", str(path), "--tip", tip, "--out", str(out), "--quiet"],
                   check=True)
    robot = osc_codegen.load(out)
    m = mujoco.MjModel.from_xml_path(str(path))
    m.opt.timestep = 1e-3
    d = mujoco.MjData(m)
    for c, value in zip(robot.manifest["mujoco"]["coordinates"], start):  # the start pose, in MuJoCo's qpos
        d.qpos[c["qposadr"]] = value
    mujoco.mj_forward(m, d)
    s = DemoSettings(duration=duration, amplitude=0.08)
    q0, _ = robot.from_mujoco(d.qpos, d.qvel)
    centre, R_ref = robot.pose(q0)
    out_ = {k: [] for k in ("t", "ref", "pos", "ep", "eo", "tau")}
    for k in range(int(round(duration / m.opt.timestep))):
        t = k * m.opt.timestep
        q, qd = robot.from_mujoco(d.qpos, d.qvel)
        p_ref, v_ref, a_ref = figure_eight(t, centre, s)
        pos, R = robot.pose(q)
        e = np.concatenate([p_ref - pos, rotation_error(R_ref, R)])
        de = np.concatenate([v_ref, np.zeros(3)]) - robot.jacobian(q) @ qd
        a_des = np.concatenate([a_ref, np.zeros(3)]) + s.kd * de + s.kp * e
        tau0 = s.posture_kp * (q0 - q) - s.posture_kd * qd + robot.joint_gravity(q)
        tau = robot.osc(q, qd, a_des, tau0)
        d.qfrc_applied[:] = robot.to_mujoco(tau, q)
        mujoco.mj_step(m, d)
        for key, value in zip(out_, (t, p_ref, pos, np.linalg.norm(e[:3]), np.linalg.norm(e[3:]), tau)):
            out_[key].append(value)
    return DemoResult(*(np.array(out_[k]) for k in out_), robot.joints)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("robot", nargs="?", type=Path, default=SCENE)
    p.add_argument("--tip", default="tool")
    p.add_argument("--start", default=",".join(map(str, START)), help="the moving joints' start values")
    p.add_argument("--duration", type=float, default=4.0)
    p.add_argument("--plot", type=Path, default=None, help="write the tip path, errors and torques to this PNG")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as workdir:
        result = run(args.robot, args.tip, tuple(float(v) for v in args.start.split(",")), args.duration,
                     Path(workdir))
    print(f"rms position error {result.rms_position_error * 1e3:.3f} mm, "
          f"rms orientation error {result.rms_orientation_error * 1e3:.3f} mrad over {args.duration} s")
    if args.plot:
        plot(result, f"{args.robot.name} in MuJoCo, the generated law at 1 kHz", args.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
