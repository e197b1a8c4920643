"""``osc-codegen``: parse the arguments, run the stages in order, write the folder last."""

from __future__ import annotations

import argparse
import contextlib
import json
import re
import sys
import time
import warnings
from pathlib import Path

from . import __version__
from .examples import EXAMPLES
from .functions import ALGORITHMS, GenerationOptions, build_functions, parse_task
from .split import STAGE_OPERATIONS
from .model import ROUND_OFF, ModelError, RobotSpec, c_identifier, list_frames, load_robot
from .output import OutputError, diff_folder, write_folder
from .render import render_package


#: Pivot thresholds relative to Ω's largest diagonal entry: well above rounding
#: (1e-16 in double, 6e-8 in float), well below any usable pose.
DEFAULT_PIVOT_THRESHOLD = {"double": 1e-12, "float": 1e-6}


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="osc-codegen",
        description="Generate dependency-free C99 for the operational-space inertia, Coriolis and "
        "gravity forces and J^T F of one robot, by O(n) recursions.",
        epilog="Subcommands: `osc-codegen verify DIR --urdf URDF` re-checks a generated folder "
        "against Pinocchio; `osc-codegen demo panda|ur5` runs the closed-loop demo. "
        "`osc-codegen verify --help` and `osc-codegen demo --help` say more.",
    )
    p.add_argument("urdf", nargs="?", type=Path, help="the robot's URDF file (or MJCF: a file whose top element is <mujoco>)")
    p.add_argument("--example", choices=sorted(EXAMPLES), help="use a robot from example-robot-data")
    p.add_argument("--list-frames", action="store_true", help="list the frames a tip can be, and exit")
    p.add_argument("--out", type=Path, help="output folder (default: generated/NAME)")
    p.add_argument("--name", help="C prefix of every symbol (default: the URDF's robot name)")
    _model_options(p, defaults=True)
    p.add_argument("--frame", choices=("world", "local"), default="world",
                   help="task frame: world = tip origin, root axes (Pinocchio's LOCAL_WORLD_ALIGNED); "
                   "local = the tip frame (LOCAL)")
    p.add_argument("--pivot-threshold", type=float, default=None,
                   help="a Cholesky pivot of Omega below this times its largest diagonal entry makes the "
                   "functions return 1 (default 1e-12; 1e-6 with --real float)")
    p.add_argument("--real", choices=("double", "float"), default="double",
                   help="the C type of every number: float for single-precision targets such as "
                   "microcontrollers (default double)")
    p.add_argument("--task", default=None,
                   help="task axes: a comma-separated subset of x,y,z,rx,ry,rz (kept in that order), or "
                   "position, orientation, all (default all, or the example's)")
    p.add_argument("--payload", action="store_true",
                   help="make a tip payload a runtime input of every function, right after q: 10 numbers, "
                   "mass [kg], centre of mass x y z [m] and inertia about it Ixx Ixy Ixz Iyy Iyz Izz "
                   "[kg m^2], in the task frame (zero gives the numbers of a build without it)")
    p.add_argument("--algorithm", choices=ALGORITHMS, default="recursive",
                   help="recursive: the paper's O(n) recursions (default, the product); naive: the usual "
                   "route (M by CRBA, its Cholesky factor, J M^-1 J^T), as a baseline and cross-check")
    p.add_argument("--functions", default=None, metavar="F,F,...",
                   help="generate only these functions (e.g. osc,pose,jacobian,joint_gravity for a "
                   "controller): smaller C that compiles faster (default: all)")
    p.add_argument("--stage-operations", type=int, default=STAGE_OPERATIONS, metavar="N",
                   help=f"cut a function of more than N operations into equal stages of at most N "
                   f"(default {STAGE_OPERATIONS}; 0: never): the compiler's time then grows linearly with "
                   "the robot instead of quadratically, at some 10%% of run time (only long chains and "
                   "trees reach it)")
    p.add_argument("--report", action="store_true",
                   help="also write REPORT.md: robot, options, conventions and each function's operations "
                   "(deterministic, so --check with the same options stays clean)")
    p.add_argument("--quiet", action="store_true",
                   help="print nothing but warnings and errors (stage times show only on a terminal anyway)")
    p.add_argument("--check", action="store_true",
                   help="regenerate in memory and compare with the output folder instead of writing: "
                   "print a unified diff and exit 1 when they differ, 0 when not")
    p.add_argument("--version", action="version", version=f"osc-codegen {__version__}")
    return p


def _model_options(p: argparse.ArgumentParser, defaults: bool) -> None:
    """The options that shape the robot model; without ``defaults`` an option left out is
    None (``verify`` then takes it from the folder's manifest)."""
    p.add_argument("--tip", help="the frame (link, joint or other frame) whose task space is computed")
    p.add_argument("--lock", nargs="+", action="extend", default=[], metavar="J[=V]",
                   help="joints held rigid at 0 or at V (rad or m); joints off the chain are locked too, "
                   "unless --free-branches")
    p.add_argument("--gravity", nargs=3, type=float, default=(0.0, 0.0, -9.81) if defaults else None,
                   metavar=("GX", "GY", "GZ"), help="gravity in the root frame [m/s^2] (default 0 0 -9.81)")
    p.add_argument("--snap-angles", type=float, nargs="?", const=1e-9, default=ROUND_OFF if defaults else None,
                   metavar="TOL",
                   help="replace constant rotations whose entries are all within TOL (default 1e-9) of "
                   "0, ±1/2, ±√2/2, ±√3/2, ±1 by the exact rotation, and translations below TOL by 0: "
                   "saves operations where a URDF writes right angles with a truncated pi; changes the "
                   "model by at most TOL. " + (
                       f"Without the option TOL is {ROUND_OFF:g}, the round-off of the URDF's own numbers "
                       "(pi/2 written to full precision is exact); 0 keeps every constant as Pinocchio "
                       "computes it" if defaults else "Default: the tolerance in the folder's manifest"))
    p.add_argument("--tip-offset", nargs=6, type=float, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
                   help="a task frame fixed to the tip frame: translation [m] and roll-pitch-yaw [rad] "
                   "in the tip frame (a tool centre point not in the URDF)")
    p.add_argument("--armature", nargs="+", action="extend", default=[], metavar="J=V|FILE.json",
                   help="reflected rotor inertia [kg m^2, or kg for a prismatic joint] added to each "
                   "named joint (Pinocchio's model.armature); or a JSON file {joint: value}")
    p.add_argument("--free-branches", action="store_true", default=False if defaults else None,
                   help="keep the joints off the chain to the tip free (default: locked at 0): they "
                   "follow the chain's joints in q, qd and tau, in the URDF's depth-first order")
    p.add_argument("--floating-base", action="store_true", default=False if defaults else None,
                   help="put a free 6-DOF joint under the root link (Pinocchio's free-flyer): q starts "
                   "with x y z qx qy qz qw, qd with the base's linear and angular velocity in its axes; "
                   "a URDF floating joint at the root does the same")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in SUBCOMMANDS:
        from . import commands

        run = getattr(commands, argv[0])
        return _guarded(lambda: run(argv[1:]))
    args = parser().parse_args(argv)
    return _guarded(lambda: _run(args))


#: A first argument naming one of these selects it (the function of that name in ``commands``).
SUBCOMMANDS = ("verify", "demo")


def _guarded(run) -> int:
    """Run a command: warnings printed, the tool's own errors as one line and exit 1."""
    from .binding import OscError
    from .verify import CompileError

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            code = run()
        for w in caught:
            print(f"osc-codegen: warning: {w.message}", file=sys.stderr)
        return code
    except (ModelError, OutputError, UsageError, CompileError, OscError, FileNotFoundError) as err:
        print(f"osc-codegen: error: {err}", file=sys.stderr)
        return 1


class UsageError(ValueError):
    pass


def _run(args: argparse.Namespace) -> int:
    spec = _spec(args)
    if args.list_frames:
        for frame in list_frames(spec.urdf):
            print(frame)
        return 0
    if not args.tip and not args.example:
        raise UsageError("--tip FRAME is required (see --list-frames)")
    threshold = args.pivot_threshold
    if threshold is None:
        threshold = DEFAULT_PIVOT_THRESHOLD[args.real]
    if not 0.0 <= threshold < 1.0:
        raise UsageError(f"--pivot-threshold {threshold} must be in [0, 1)")
    say = (lambda *a, **k: None) if args.quiet else print
    progress = Progress(enabled=not args.quiet and sys.stderr.isatty())
    start = time.perf_counter()
    with progress.stage("loading and validating the model"):
        robot = load_robot(spec)
    name = args.name if args.name is not None else c_identifier(robot.chain.name)
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise UsageError(f"--name '{name}' is not a C identifier")
    options = GenerationOptions(frame=args.frame, pivot_threshold=threshold, real=args.real,
                                task=parse_task(_task(args)), payload=args.payload,
                                algorithm=args.algorithm, functions=_functions(args.functions),
                                stage_operations=_stage_operations(args.stage_operations))
    with progress.stage(f"tracing the recursions ({robot.chain.n} joints)"):
        built = build_functions(robot.chain, options, name)
    with progress.stage("rendering C"):
        package = render_package(robot, built, options, name, report=args.report)
    out = args.out if args.out is not None else Path("generated") / name
    if args.check:
        diff = diff_folder(out, package.files)
        if diff:
            sys.stdout.write(diff)
            print(f"osc-codegen: {out} differs from what the generator makes now", file=sys.stderr)
            return 1
        say(f"{out}/: up to date")
        return 0
    write_folder(out, package.files)
    elapsed = time.perf_counter() - start
    say(f"{out}/: {', '.join(sorted(package.files))} ({robot.chain.n} joints, tip {robot.chain.tip}, "
        f"frame {args.frame}, {elapsed:.1f} s)")
    for b in built:
        say(f"  {name}_{b.spec.key:<18} {b.ops:6d} operations")
    return 0


class Progress:
    """Stage names and times on stderr, only where it is a terminal (never in CI logs)."""

    def __init__(self, enabled: bool):
        self.enabled = enabled

    @contextlib.contextmanager
    def stage(self, what: str):
        if not self.enabled:
            yield
            return
        print(f"osc-codegen: {what} ...", end="", file=sys.stderr, flush=True)
        start = time.perf_counter()
        try:
            yield
        finally:
            print(f" {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)


def _functions(text: str | None) -> tuple[str, ...]:
    if text is None:
        return ()
    keys = tuple(k.strip() for k in text.split(",") if k.strip())
    if not keys:
        raise UsageError("--functions needs at least one function name")
    return keys


def _stage_operations(value: int) -> int:
    if value < 0 or 0 < value < 1000:
        raise UsageError(f"--stage-operations {value}: give 0 (never cut) or at least 1000")
    return value


def _task(args: argparse.Namespace) -> str:
    if args.task is not None:
        return args.task
    return EXAMPLES[args.example].task if args.example else "all"


def _spec(args: argparse.Namespace) -> RobotSpec:
    locks = tuple(_parse_lock(item) for item in args.lock)
    gravity = tuple(float(g) for g in args.gravity)
    offset = tuple(args.tip_offset) if args.tip_offset else ()
    armature = _parse_armature(args.armature)
    snap = float(args.snap_angles)
    if not 0.0 <= snap < 1e-3:
        raise UsageError(f"--snap-angles {snap}: the tolerance must be in [0, 1e-3)")
    if args.example:
        if args.urdf is not None:
            raise UsageError("give either a URDF file or --example, not both")
        example = EXAMPLES[args.example].spec()
        return RobotSpec(example.urdf, args.tip or example.tip, example.locks + locks, gravity, snap,
                         offset, armature, args.free_branches or example.free_branches,
                         args.floating_base or example.floating_base)
    if args.urdf is None:
        raise UsageError("a URDF file (or --example NAME) is required")
    return RobotSpec(args.urdf, args.tip or "", locks, gravity, snap, offset, armature, args.free_branches,
                     args.floating_base)


def _parse_armature(items: list[str]) -> tuple[tuple[str, float], ...]:
    """``J=V`` pairs and JSON files ``{"joint": value}``, in the order given."""
    pairs: list[tuple[str, float]] = []
    for item in items:
        if "=" not in item:
            path = Path(item)
            try:
                table = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as err:
                raise UsageError(f"--armature {item}: not J=VALUE and not a readable JSON file ({err})") from err
            if not isinstance(table, dict):
                raise UsageError(f"--armature {item}: the JSON file must hold an object {{joint: value}}")
            entries = list(table.items())
        else:
            entries = [tuple(item.split("=", 1))]
        for joint, value in entries:
            try:
                pairs.append((str(joint), float(value)))
            except (TypeError, ValueError) as err:
                raise UsageError(f"--armature {joint}: '{value}' is not a number") from err
    return tuple(pairs)


def _parse_lock(item: str) -> tuple[str, float | None]:
    joint, sep, value = item.partition("=")
    if not joint:
        raise UsageError(f"--lock '{item}': no joint name")
    if not sep:
        return joint, None
    try:
        return joint, float(value)
    except ValueError as err:
        raise UsageError(f"--lock '{item}': '{value}' is not a number") from err


if __name__ == "__main__":
    sys.exit(main())
