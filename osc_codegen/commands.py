"""The subcommands beside the main form: ``osc-codegen verify`` and ``osc-codegen demo``."""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from .cli_options import model_options, parse_armature, parse_lock
from .errors import UsageError
from .examples import EXAMPLES


def verify(argv: list[str]) -> int:
    """Re-run the Pinocchio comparison on an existing generated folder; exit 1 on any miss."""
    p = argparse.ArgumentParser(
        prog="osc-codegen verify",
        description="Compile a generated folder and compare every function with Pinocchio at random "
        "configurations, velocities and inputs. The model options default to what the folder's "
        "manifest recorded; give them to override.",
    )
    p.add_argument("folder", type=Path, help="a folder written by osc-codegen")
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument("--urdf", type=Path, help="the robot's URDF (or MJCF) file")
    source.add_argument("--example", choices=sorted(EXAMPLES), help="a robot from example-robot-data")
    model_options(p, defaults=False)
    p.add_argument("--samples", type=int, default=500, help="random configurations (default 500)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random configurations (default 0)")
    p.add_argument("--tolerance", type=float, default=None,
                   help="largest relative error allowed (default 1e-9; 1e-4 for a float build)")
    p.add_argument("--cond-max", type=float, default=None,
                   help="poses with cond(Omega) above this are left out of the undamped factoring "
                   "functions (default 1e6; 1e3 for a float build)")
    p.add_argument("--compiler", default=None, help="C compiler (default $CC, else cc)")
    args = p.parse_args(argv)

    from .catalog import GenerationOptions
    from .model import load_robot
    from .runtime import GeneratedLibrary, build_library, read_manifest
    from .verify import COND_MAX, TOLERANCE, compare_with_reference, reference_for

    manifest = read_manifest(args.folder)
    spec = _spec_from_manifest(args, manifest)
    robot = load_robot(spec)
    if robot.urdf_sha256 != manifest["urdf"]["sha256"]:
        print(f"osc-codegen: note: {spec.urdf} is not the file {args.folder} was generated from "
              f"(sha256 differs from the manifest's)", file=sys.stderr)
    if list(robot.chain.joints) != manifest["joints"]:
        raise UsageError(f"{args.folder} was generated for the joints {', '.join(manifest['joints'])}; "
                         f"this model has {', '.join(robot.chain.joints)}")
    real = manifest.get("real", "double")
    tolerance = args.tolerance if args.tolerance is not None else TOLERANCE[real]
    cond_max = args.cond_max if args.cond_max is not None else COND_MAX[real]
    if args.samples < 1:
        raise UsageError("--samples must be at least 1")
    blocks = manifest.get("tips", [])
    options = GenerationOptions(frame=manifest["frame"], task=tuple(blocks[0]["task"] if blocks else manifest["task"]),
                                extra_tasks=tuple(tuple(block["task"]) for block in blocks[1:]),
                                contacts=len(spec.contacts))
    library = GeneratedLibrary(build_library(args.folder.resolve(), manifest, args.compiler), manifest)
    reference, against = reference_for(robot, options, bool(manifest.get("payload")))
    result = compare_with_reference(library, reference, args.samples, args.seed, cond_max)
    return _print_verification(args.folder, spec.urdf, manifest, result, tolerance, cond_max, against)


def _spec_from_manifest(args: argparse.Namespace, manifest: dict):
    """The model options: each one given on the command line, else the manifest's."""
    from .model import RobotSpec

    urdf = args.urdf if args.urdf is not None else EXAMPLES[args.example].spec().urdf
    locks = tuple(parse_lock(item) for item in args.lock) if args.lock else \
        tuple((entry["joint"], _locked_value(entry["value"])) for entry in manifest["locked"])
    armature = parse_armature(args.armature) if args.armature else \
        tuple((entry["joint"], float(entry["value"])) for entry in manifest["armature"])
    # Several task frames: the manifest's blocks (tip, axes, offset), in task order, the contacts first.
    blocks = manifest.get("tips", [])
    if getattr(args, "contact", None):
        raise UsageError("verify reads the contact frames from the folder's manifest: leave out --contact")
    flags = [bool(block.get("contact")) for block in blocks]
    if flags != sorted(flags, reverse=True):
        raise UsageError(f"{args.folder}: the manifest's contact frames are not the first task frames")
    contacts = tuple((block["tip"], tuple(block["tip_offset"])) for block in blocks if block.get("contact"))
    tips = [block for block in blocks if not block.get("contact")]
    extra = tuple((block["tip"], tuple(block["tip_offset"])) for block in tips[1:])
    return RobotSpec(
        urdf=urdf,
        extra_tips=extra,
        contacts=contacts,
        tip=args.tip or (tips[0]["tip"] if tips else manifest["tip"]),
        locks=locks,
        gravity=tuple(args.gravity) if args.gravity is not None else tuple(manifest["gravity"]),
        snap_tolerance=args.snap_angles if args.snap_angles is not None else float(manifest["snap_tolerance"]),
        tip_offset=tuple(args.tip_offset) if args.tip_offset else
        tuple(tips[0]["tip_offset"] if tips else manifest["tip_offset"]),
        armature=armature,
        free_branches=bool(manifest.get("free_branches")) if args.free_branches is None else args.free_branches,
        floating_base=manifest.get("floating_base") is not None if args.floating_base is None else args.floating_base,
    )


def _locked_value(value) -> float | None:
    """A manifest's locked value as ``--lock`` takes it: a ball or free joint's coordinates
    (a list) are the pose the file draws, which ``--lock J`` without a value gives."""
    return None if isinstance(value, list) else float(value)


def _print_verification(folder: Path, urdf: Path, manifest: dict, result, tolerance: float, cond_max: float,
                        against: str) -> int:
    print(f"verify {folder} against {against} ({urdf.name}): "
          f"{result.samples} random configurations")
    print(f"  tip {manifest['tip']}, frame {manifest['frame']}, task {','.join(manifest['task'])}, "
          f"{manifest.get('real', 'double')}; {result.ill_conditioned} poses with cond(Omega) > {cond_max:g} "
          "left out of the undamped factoring functions")
    print(f"  conditioning over the samples: {_spread('cond(M)', [m for m, _ in result.conditioning])}, "
          f"{_spread('cond(Omega)', [o for _, o in result.conditioning])}")
    print(f"  {'function':<28} {'ops':>6} {'compared':>9} {'failed':>7} {'max rel. error':>15} "
          f"{'at generation':>14}  result")
    bad = 0
    for key, entry in manifest["functions"].items():
        compared = result.compared.get(key, 0)
        failed = result.failed_calls.get(key, 0)
        error = result.max_error.get(key)
        ok = compared > 0 and failed == 0 and error is not None and error <= tolerance
        bad += not ok
        shown = "-" if error is None else f"{error:.2e}"
        at_generation = entry.get("error_at_generation")
        recorded = "-" if at_generation is None else f"{at_generation:.1e}"
        verdict = "ok" if ok else ("not compared" if compared == 0 else "FAIL")
        print(f"  {entry['symbol']:<28} {entry['ops']:>6} {compared:>9} {failed:>7} {shown:>15} {recorded:>14}  "
              f"{verdict}")
    if bad:
        print(f"{bad} of {len(manifest['functions'])} functions outside {tolerance:g}", file=sys.stderr)
        return 1
    print(f"all {len(manifest['functions'])} functions within {tolerance:g}")
    return 0


def _spread(name: str, values: list[float]) -> str:
    """``name`` median M, largest L (over the samples)."""
    if not values:
        return f"{name} -"
    ordered = sorted(values)
    return f"{name} median {ordered[len(ordered) // 2]:.1e}, largest {ordered[-1]:.1e}"


def demo(argv: list[str]) -> int:
    """The closed-loop demo: simulate, print the RMS errors, write the plot."""
    from . import demo as closed_loop

    p = argparse.ArgumentParser(
        prog="osc-codegen demo",
        description="Simulate the robot with Pinocchio's forward dynamics at 1 kHz, controlled only "
        "through the generated law: the tip follows a figure-eight, its orientation held, with a "
        "null-space posture torque. Prints the RMS errors and writes a PNG.",
    )
    p.add_argument("robot", choices=sorted(closed_loop.START))
    p.add_argument("--duration", type=float, default=closed_loop.DemoSettings.duration, help="seconds (default 4)")
    p.add_argument("--out", type=Path, default=None, help="the PNG (default demo_ROBOT.png)")
    p.add_argument("--no-plot", action="store_true", help="print the errors only")
    args = p.parse_args(argv)
    if not 0.0 < args.duration <= 60.0:
        raise UsageError("--duration must be in (0, 60] seconds")
    settings = closed_loop.DemoSettings(duration=args.duration)
    with tempfile.TemporaryDirectory() as workdir:
        robot, plant, reference = closed_loop.prepare(args.robot, Path(workdir))
        result = closed_loop.simulate(robot, plant, reference, closed_loop.START[args.robot], settings)
    print(f"{args.robot}: {args.duration:g} s at {1 / settings.dt:g} Hz, figure-eight of {2 * settings.amplitude:g} m "
          f"in {settings.period:g} s")
    print(f"  RMS position error    {result.rms_position_error * 1e3:.4f} mm (max {result.position_error.max() * 1e3:.4f})")
    print(f"  RMS orientation error {result.rms_orientation_error * 1e3:.4f} mrad "
          f"(max {result.orientation_error.max() * 1e3:.4f})")
    if not args.no_plot:
        out = args.out if args.out is not None else Path(f"demo_{args.robot}.png")
        try:
            closed_loop.plot(result, f"osc-codegen demo: {args.robot}, {robot.name}_osc at 1 kHz", out)
        except RuntimeError as err:
            raise UsageError(str(err)) from err
        print(f"  plot: {out}")
    return 0
