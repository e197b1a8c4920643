"""The command-line options shared by ``osc-codegen`` and its ``verify`` subcommand,
and their parsing into the model's and the generator's inputs."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .errors import UsageError
from .examples import EXAMPLES
from .model import ROUND_OFF, RobotSpec


def model_options(p: argparse.ArgumentParser, defaults: bool) -> None:
    """The options that shape the robot model; without ``defaults`` an option left out is
    None (``verify`` then takes it from the folder's manifest)."""
    p.add_argument("--tip", action=TipOption,
                   help="the frame (link, joint or other frame) whose task space is computed; give it "
                   "several times for several task frames at once (a --task or --tip-offset after a --tip "
                   "applies to that tip)")
    p.add_argument("--contact", action=TipOption, metavar="FRAME",
                   help="a frame that touches the ground (a foot), for the whole-body law (wbc): repeatable; a "
                   "--task (position for a point foot; default all six rows, a flat foot) or --tip-offset after "
                   "it applies to it. Contact frames come first in the stacked task vector, in the order given; "
                   "needs a floating base")
    p.add_argument("--lock", nargs="+", action="extend", default=[], metavar="J[=V]",
                   help="joints held rigid at 0 or at V (rad or m); joints off the chain are locked too, "
                   "unless --free-branches")
    p.add_argument("--gravity", nargs=3, type=float, default=None, metavar=("GX", "GY", "GZ"),
                   help="gravity in the root frame [m/s^2] (default: an MJCF file's <option gravity>, else "
                   "0 0 -9.81" + ("" if defaults else "; for verify, the folder's manifest") + ")")
    p.add_argument("--snap-angles", type=float, nargs="?", const=1e-9, default=ROUND_OFF if defaults else None,
                   metavar="TOL",
                   help="replace constant rotations whose entries are all within TOL (default 1e-9) of "
                   "0, ±1/2, ±√2/2, ±√3/2, ±1 by the exact rotation, and translations below TOL by 0: "
                   "saves operations where a URDF writes right angles with a truncated pi; changes the "
                   "model by at most TOL. " + (
                       f"Without the option TOL is {ROUND_OFF:.2g} (64 units in the last place of 1), and "
                       "entries of a placement, centre of mass or inertia within that of the object's "
                       "largest are exact zeros (round-off, not geometry); 0 keeps every constant as "
                       "Pinocchio computes it" if defaults else "Default: the tolerance in the folder's manifest"))
    p.add_argument("--tip-offset", nargs=6, type=float, action=TipOption, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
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


def function_keys(text: str | None) -> tuple[str, ...]:
    if text is None:
        return ()
    keys = tuple(k.strip() for k in text.split(",") if k.strip())
    if not keys:
        raise UsageError("--functions needs at least one function name")
    return keys


class TipOption(argparse.Action):
    """``--tip``, ``--task`` and ``--tip-offset`` in the order given: each ``--tip`` starts a
    task frame, and a ``--task`` or ``--tip-offset`` belongs to the ``--tip`` before it (or,
    given before any, to the first). The last value is also kept as usual (``args.tip``...)."""

    def __call__(self, parser, namespace, values, option_string=None):
        events = list(getattr(namespace, "tip_events", None) or [])
        events.append((self.dest, values))
        namespace.tip_events = events
        setattr(namespace, self.dest, values)


def tip_groups(args: argparse.Namespace) -> list[dict]:
    """Each task frame's ``tip``, ``task`` and ``tip_offset`` as given (missing keys: defaults)."""
    groups: list[dict] = []
    before: dict = {}
    for kind, value in getattr(args, "tip_events", None) or []:
        if kind in ("tip", "contact"):
            groups.append({"tip": value, "contact": kind == "contact"})
            continue
        target = groups[-1] if groups else before
        if kind in target:
            where = f"--{'contact' if target.get('contact') else 'tip'} {target['tip']}" if "tip" in target \
                else "the first tip"
            raise UsageError(f"--{kind.replace('_', '-')} given twice for {where}")
        target[kind] = value
    tips = [group for group in groups if not group["contact"]]
    if not tips:
        tips = [{"contact": False}]
    for kind, value in before.items():
        if kind in tips[0]:
            raise UsageError(f"--{kind.replace('_', '-')} given twice for --tip {tips[0]['tip']}")
        tips[0][kind] = value
    # The stacked order: the contact frames, then the task frames.
    return [group for group in groups if group["contact"]] + tips


def frame_groups(args: argparse.Namespace) -> list[dict]:
    """Every task frame in the stacked order, the contacts first: ``tip`` (None where no
    ``--tip`` names one and no example does), ``task`` (text), ``tip_offset`` and ``contact``.
    With ``--example``, its contact frames stand unless a ``--contact`` is given, and its task
    frames unless a ``--tip`` is; a ``--task`` or ``--tip-offset`` given before any ``--tip``
    belongs to the first task frame, the example's included."""
    groups = tip_groups(args)
    contacts = [g for g in groups if g["contact"]]
    tips = [g for g in groups if not g["contact"]]
    if args.example:
        example = EXAMPLES[args.example]
        if not contacts:
            contacts = [{"tip": frame, "task": task, "contact": True} for frame, task in example.contacts]
        if "tip" not in tips[0]:  # the example's own task frames, the options given apply to the first
            first = {"tip": example.tip, "task": example.task, "contact": False, **tips[0]}
            tips = [first, *({"tip": tip, "task": task, "contact": False} for tip, task in example.more_tips)]
    return [{"task": "all", "tip_offset": None, **g, "tip": g.get("tip")} for g in contacts + tips]


def task_texts(args: argparse.Namespace) -> list[str]:
    """Each task frame's ``--task`` (default all, or the example's), in the stacked order."""
    return [group["task"] for group in frame_groups(args)]


def robot_spec(args: argparse.Namespace) -> RobotSpec:
    locks = tuple(parse_lock(item) for item in args.lock)
    gravity = tuple(float(g) for g in args.gravity) if args.gravity is not None else None
    groups = frame_groups(args)
    contacts = tuple((g["tip"], tuple(g["tip_offset"] or ())) for g in groups if g["contact"])
    groups = [g for g in groups if not g["contact"]]
    offset = tuple(groups[0]["tip_offset"] or ())
    extra = tuple((g["tip"], tuple(g["tip_offset"] or ())) for g in groups[1:])
    tip = groups[0]["tip"]
    armature = parse_armature(args.armature)
    snap = float(args.snap_angles)
    if not 0.0 <= snap < 1e-3:
        raise UsageError(f"--snap-angles {snap}: the tolerance must be in [0, 1e-3)")
    if args.example:
        if args.urdf is not None:
            raise UsageError("give either a URDF file or --example, not both")
        example = EXAMPLES[args.example].spec()
        return RobotSpec(example.urdf, tip, example.locks + locks, gravity, snap, offset, armature,
                         args.free_branches or example.free_branches, args.floating_base or example.floating_base,
                         extra, contacts)
    if args.urdf is None:
        raise UsageError("a URDF file (or --example NAME) is required")
    return RobotSpec(args.urdf, tip or "", locks, gravity, snap, offset, armature, args.free_branches,
                     args.floating_base, extra, contacts)


def parse_armature(items: list[str]) -> tuple[tuple[str, float], ...]:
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


def parse_lock(item: str) -> tuple[str, float | None]:
    joint, sep, value = item.partition("=")
    if not joint:
        raise UsageError(f"--lock '{item}': no joint name")
    if not sep:
        return joint, None
    try:
        return joint, float(value)
    except ValueError as err:
        raise UsageError(f"--lock '{item}': '{value}' is not a number") from err
