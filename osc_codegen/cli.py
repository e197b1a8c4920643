"""``osc-codegen``: parse the arguments, run the stages in order, write the folder last."""

from __future__ import annotations

import argparse
import contextlib
import re
import sys
import time
import traceback
import warnings
from pathlib import Path

from . import __version__
from .catalog import (
    ALGORITHMS,
    COMPACT_OPERATIONS,
    FORMS,
    REALS,
    STAGE_OPERATIONS,
    TASK_FRAMES,
    GenerationOptions,
    parse_task,
)
from .cli_options import TipOption, function_keys, model_options, robot_spec, task_texts
from .errors import OscCodegenError, UsageError
from .examples import EXAMPLES
from .functions import build_functions
from .model import c_identifier, list_frames, load_robot
from .output import diff_folder, write_folder
from .render import render_package
from .verify import check_at_generation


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
    model_options(p, defaults=True)
    p.add_argument("--frame", choices=TASK_FRAMES, default="world",
                   help="task frame: world = tip origin, root axes (Pinocchio's LOCAL_WORLD_ALIGNED); "
                   "local = the tip frame (LOCAL)")
    p.add_argument("--pivot-threshold", type=float, default=None,
                   help="a Cholesky pivot of Omega below this times its largest diagonal entry makes the "
                   "functions return 1 (default 1e-12; 1e-6 with --real float)")
    p.add_argument("--real", choices=REALS, default="double",
                   help="the C type of every number: float for single-precision targets such as "
                   "microcontrollers (default double)")
    p.add_argument("--task", default=None, action=TipOption,
                   help="task axes: a comma-separated subset of x,y,z,rx,ry,rz (kept in that order), or "
                   "position, orientation, all (default all, or the example's)")
    p.add_argument("--payload", action="store_true",
                   help="make a tip payload a runtime input of every function, right after q: 10 numbers, "
                   "mass [kg], centre of mass x y z [m] and inertia about it Ixx Ixy Ixz Iyy Iyz Izz "
                   "[kg m^2], in the tip frame whatever --frame (zero gives the numbers of a build without it)")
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
    p.add_argument("--form", choices=FORMS, default="auto",
                   help="straight: every operation a statement of its own; compact: the sweeps' regular "
                   "steps (a task map through a body, a block of the stacked Omega or of its factor) as "
                   "small functions called again and again, a fraction of the C and of the compile time "
                   f"for a humanoid; auto (default): compact for a function of more than {COMPACT_OPERATIONS:,} "
                   "operations (docs/generated-c.md)")
    p.add_argument("--batch", action="store_true",
                   help="also generate NAME_F_batch(count, ..., status) for every function F: count robots "
                   "per call, block k of every array robot k's, several robots per SIMD vector (GNU C "
                   "vectors, or plain C99 with -DNAME_PORTABLE), each robot's numbers bitwise those of NAME_F")
    p.add_argument("--allow-inaccurate", action="store_true",
                   help="write the folder even where the generated functions, checked against Pinocchio "
                   "(MuJoCo for MJCF) at a few random states before anything is written, are off by more "
                   "than 1e-9: a warning names them and the manifest records each error (default: refuse)")
    p.add_argument("--report", action="store_true",
                   help="also write REPORT.md: robot, options, conventions and each function's operations "
                   "(deterministic, so --check with the same options stays clean)")
    p.add_argument("--quiet", action="store_true",
                   help="print nothing but warnings and errors (stage times show only on a terminal anyway)")
    p.add_argument("--check", action="store_true",
                   help="regenerate in memory and compare with the output folder instead of writing: "
                   "print a unified diff and exit 1 when they differ, 0 when not")
    p.add_argument("--debug", action="store_true",
                   help="show the Python traceback of an internal error (a bug: please report it)")
    p.add_argument("--version", action="version", version=f"osc-codegen {__version__}")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv  # any form, subcommands too
    argv = [a for a in argv if a != "--debug"]
    if argv and argv[0] in SUBCOMMANDS:
        from . import commands

        run = getattr(commands, argv[0])
        return _guarded(lambda: run(argv[1:]), debug)
    args = parser().parse_args(argv)
    return _guarded(lambda: _run(args), debug)


#: A first argument naming one of these selects it (the function of that name in ``commands``).
SUBCOMMANDS = ("verify", "demo")


def _guarded(run, debug: bool = False) -> int:
    """Run a command: warnings printed, a refusal as one line and exit 1. Any other
    exception is a bug of ours, said as one line too (the traceback with ``--debug``)."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            code = run()
        for w in caught:
            print(f"osc-codegen: warning: {w.message}", file=sys.stderr)
        return code
    except OscCodegenError as err:
        print(f"osc-codegen: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("osc-codegen: interrupted; nothing written", file=sys.stderr)
        return 130
    except Exception as err:  # noqa: BLE001 - the last line of defence: never a traceback by default
        if debug:
            traceback.print_exc()
        first = str(err).splitlines()[0] if str(err) else ""
        print(f"osc-codegen: internal error: {type(err).__name__}{': ' + first if first else ''}. This is a bug "
              "of osc-codegen: please report it with the command and the robot file "
              "(run with --debug for the traceback)", file=sys.stderr)
        return 1


def _run(args: argparse.Namespace) -> int:
    spec = robot_spec(args)
    if args.list_frames:
        for frame in list_frames(spec.urdf):
            print(frame)
        return 0
    if not args.tip and not args.example:
        raise UsageError("--tip FRAME is required (see --list-frames)")
    tasks = task_texts(args)
    options = GenerationOptions(frame=args.frame, pivot_threshold=args.pivot_threshold, real=args.real,
                                task=parse_task(tasks[0]), extra_tasks=tuple(parse_task(t) for t in tasks[1:]),
                                payload=args.payload,
                                algorithm=args.algorithm, functions=function_keys(args.functions),
                                stage_operations=args.stage_operations, batch=args.batch, form=args.form,
                                contacts=len(spec.contacts))
    say = (lambda *a, **k: None) if args.quiet else print
    progress = Progress(enabled=not args.quiet and sys.stderr.isatty())
    start = time.perf_counter()
    with progress.stage("loading and validating the model"):
        robot = load_robot(spec)
    name = args.name if args.name is not None else c_identifier(robot.chain.name)
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise UsageError(f"--name '{name}' is not a C identifier")
    with progress.stage(f"tracing the recursions ({len(robot.chain.joints)} joints)"):
        built = build_functions(robot.chain, options, name)
    with progress.stage("checking the functions against the reference"):
        accuracy = check_at_generation(robot, built, options, args.allow_inaccurate)
    with progress.stage("rendering C"):
        package = render_package(robot, built, options, name, report=args.report, accuracy=accuracy)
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
    tips = ", ".join(tip for tip, _ in robot.spec.tips)
    say(f"{out}/: {', '.join(sorted(package.files))} ({len(robot.chain.joints)} joints, tip{'s' if robot.chain.tips else ''} {tips}, "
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


if __name__ == "__main__":
    sys.exit(main())
