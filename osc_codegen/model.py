"""Stage 1: load the robot model.

The only module that talks to Pinocchio's URDF parser. It turns a URDF, a tip
frame and the joints to lock into a :class:`Chain`: a frozen, plain
description of the serial chain from the root to the tip (per link: the
constant placement before the joint, the joint axis, the spatial inertia with
locked and fixed bodies merged), in internal link frames whose joint axis is
``+z``. Nothing here knows about CasADi.

Validation of what the generator will use lives here too: every failure is a
:class:`ModelError` whose message names the culprit.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import re
import sys
import tempfile
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from . import arith, validate
from . import mjcf as mjcf_model
from .errors import ModelError, UsageError

Matrix3 = arith.Matrix3
Vector3 = arith.Vector3

#: Pinocchio joint models this version can put on the chain, by what they are in URDF:
#: one coordinate each (an angle, or a displacement for a prismatic joint).
JOINT_KINDS = {
    "JointModelRX": "revolute",
    "JointModelRY": "revolute",
    "JointModelRZ": "revolute",
    "JointModelRevoluteUnaligned": "revolute",
    "JointModelRUBX": "continuous",
    "JointModelRUBY": "continuous",
    "JointModelRUBZ": "continuous",
    "JointModelRevoluteUnboundedUnaligned": "continuous",
    "JointModelPX": "prismatic",
    "JointModelPY": "prismatic",
    "JointModelPZ": "prismatic",
    "JointModelPrismaticUnaligned": "prismatic",
}

#: What a link's joint can be: one of JOINT_KINDS' values, or one of a ball joint's three
#: links (a turn about the child's x, y or z axis through the joint's centre; docs/design.md).
LINK_KINDS = ("revolute", "continuous", "prismatic", "ball")

#: Pinocchio's ball joint, three links on the chain.
BALL_JOINT = "JointModelSpherical"

#: Joint models that cannot be on the chain yet, in words for the message.
_UNSUPPORTED_WORDS = {
    "JointModelPlanar": "planar",
    "JointModelFreeFlyer": "floating",
    "JointModelSphericalZYX": "spherical",
    "JointModelTranslation": "a 3-D translation",
}


@dataclass(frozen=True)
class Placement:
    """A rigid placement ``(R, p)``: ``x_parent = R x_child + p`` (Pinocchio's SE3)."""

    rotation: Matrix3
    translation: Vector3

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.rotation, dtype=float), np.array(self.translation, dtype=float)


@dataclass(frozen=True)
class Link:
    """One moving body of the chain, in its internal frame (joint axis on ``+z``).

    ``placement`` locates the joint frame (before the joint's motion) in the
    parent body's internal frame. The body frame is that frame turned by
    ``theta`` about ``z`` and shifted by ``slide`` along it (both constant, from the
    DH-like frames of :mod:`osc_codegen.frames`; 0 otherwise), then rotated by the
    joint angle about ``z`` (revolute, continuous) or moved along ``z`` by the
    joint displacement (prismatic). ``mass``, ``com`` and ``inertia_com`` are the
    merged rigid-body inertia in the body frame (inertia about the centre of mass).
    """

    joint: str
    kind: str  # "revolute", "continuous" (a revolute joint without limits) or "prismatic"
    placement: Placement
    mass: float
    com: Vector3
    inertia_com: Matrix3
    lower: float
    upper: float
    armature: float = 0.0  # reflected rotor inertia added to D_i (Pinocchio's model.armature)
    theta: float = 0.0  # a constant turn about z between the joint frame and the joint's motion
    slide: float = 0.0  # a constant shift along z there (see frames.reframe)
    urdf_links: tuple[str, ...] = ()  # the URDF links (MJCF bodies) merged into this body, in file order
    ball_axis: int = 0  # of a ball joint's three links (kind "ball"): which child axis, x y z = 0 1 2

    def __post_init__(self) -> None:
        if self.kind not in LINK_KINDS:
            raise ValueError(f"link kind {self.kind!r} is none of {LINK_KINDS}")
        if self.ball_axis not in ((0, 1, 2) if self.kind == "ball" else (0,)):
            raise ValueError(f"ball_axis {self.ball_axis} of a {self.kind} link")

    @property
    def prismatic(self) -> bool:
        return self.kind == "prismatic"

    @property
    def coordinates(self) -> int:
        """The link's entries in q: one, but a ball joint's quaternion (four, x y z w) on the
        first of its three links and none on the other two."""
        if self.kind != "ball":
            return 1
        return 4 if self.ball_axis == 0 else 0


@dataclass(frozen=True)
class FloatingBase:
    """A free 6-DOF joint under the root body (Pinocchio's free-flyer).

    The base pose is ``placement · (R(quat), p)`` with ``q = [x y z qx qy qz qw]``;
    its velocity ``[v; ω]`` in base coordinates. ``mass``, ``com`` and ``inertia_com``
    are the root body's inertia (with what is welded to it) in its frame."""

    joint: str
    placement: Placement  # the joint's constant placement (identity unless a URDF floating joint has an origin)
    mass: float
    com: Vector3
    inertia_com: Matrix3


@dataclass(frozen=True)
class TipFrame:
    """One task frame of several: its name, its placement in the internal frame of the
    body that carries it, and the links from the root to that body."""

    name: str
    placement: Placement
    path: tuple[int, ...]


@dataclass(frozen=True)
class Chain:
    """What the recursions need: the moving bodies, the tip, gravity.

    ``links[:path]`` is the chain from the root to the body that carries the tip,
    in that order; further links (free branches) follow in the URDF's depth-first
    order. ``parents[i]`` is the index of link i's parent, ``-1`` for the root (the
    fixed world, or the floating base); empty for a serial chain.

    With several task frames, ``tips`` lists them all (``tip``, ``tip_placement`` and
    ``path`` are then the first's): the links that carry any of them come first, in the
    URDF's depth-first order, then the free branches. One tip leaves ``tips`` empty, unless
    it is on the floating base (its path is empty: the several frames' sweeps take it)."""

    name: str
    links: tuple[Link, ...]
    tip: str
    tip_placement: Placement  # tip frame in the tip body's internal frame
    gravity: Vector3  # in the root frame
    locked: tuple[tuple[str, "float | tuple[float, ...]"], ...]  # (joint, value) for every rigid joint, URDF order
    parents: tuple[int, ...] = ()  # () for a serial chain
    base: FloatingBase | None = None
    tips: tuple[TipFrame, ...] = ()  # several task frames (or one on the floating base), in task order; () for one
    path_indices: tuple[int, ...] | None = None  # the links from the root to the tip; None: all of them (serial)
    exact_residues: bool = True  # constants within RESIDUE·ε made exact (False: --snap-angles 0)

    @property
    def n(self) -> int:
        return len(self.links)

    @property
    def serial(self) -> bool:
        return not self.parents

    @property
    def path(self) -> "range | tuple[int, ...]":
        """The links from the root to the tip body: none where the tip is on the floating base."""
        return range(self.n) if self.path_indices is None else self.path_indices

    @property
    def carrying(self) -> frozenset[int]:
        """The links that carry a task frame (the path, for one tip); the others are free branches."""
        return frozenset().union(*[tip.path for tip in self.tips]) if self.tips else frozenset(self.path)

    def for_tip(self, k: int) -> "Chain":
        """The chain seen from task frame ``k`` of several: its tip and path."""
        tip = self.tips[k]
        return replace(self, tip=tip.name, tip_placement=tip.placement, path_indices=tip.path, tips=())

    def parent(self, i: int) -> int:
        return self.parents[i] if self.parents else i - 1

    @property
    def q_offset(self) -> int:
        """Where the joints' coordinates start in q (after the base's 7, if floating)."""
        return 7 if self.base is not None else 0

    @property
    def v_offset(self) -> int:
        """Where the joints' rates start in q̇ and τ (after the base's 6, if floating)."""
        return 6 if self.base is not None else 0

    @property
    def nq(self) -> int:
        return self.q_offset + sum(link.coordinates for link in self.links)

    def q_index(self, i: int) -> int:
        """Where link i's coordinates start in q (a ball joint's quaternion on its first link)."""
        return self.q_offset + sum(link.coordinates for link in self.links[:i])

    @property
    def nv(self) -> int:
        return self.n + self.v_offset

    @property
    def joint_links(self) -> tuple[Link, ...]:
        """One link per moving joint, in q's order: the links with coordinates (a ball joint's first of three)."""
        return tuple(link for link in self.links if link.coordinates)

    @property
    def joints(self) -> tuple[str, ...]:
        """The moving joints in q's order, each once (a ball joint has three links)."""
        return tuple(link.joint for link in self.joint_links)

    @property
    def joint_kinds(self) -> tuple[str, ...]:
        """Each of ``joints``' kind."""
        return tuple(link.kind for link in self.joint_links)


#: The residue rule: an entry of a constant placement, centre of mass or rotational inertia
#: within RESIDUE·ε (ε = 2⁻⁵², so 1.4e-14) of the largest entry of the same object (1 for a
#: rotation) is an exact zero, and a rotation entry that near ±1 is ±1. Such entries are
#: round-off, not geometry: Pinocchio turns ``1.5707963267948966``, the double nearest π/2,
#: into entries of 6e-17 and, composed, 2.2e-16; exporters write their own (SO-101's file has
#: ``rpy="4.02456e-15 8.67362e-16 -1.5708"``, 18ε and 4ε). Each would cost a multiplication and
#: an addition wherever it enters the trace. The bound stays far below any truncated π a
#: file writes (UR5's ``1.57079632679`` is 4.9e-12 short, 22,000ε), which is geometry and only
#: ``--snap-angles`` snaps (docs/conventions.md).
RESIDUE = 64

#: The default ``--snap-angles`` tolerance, the same bound in absolute terms: a constant
#: rotation whose entries are all this near 0, ±1/2, ±√2/2, ±√3/2 or ±1 is that exact
#: rotation (snap_rotation), and a translation entry below it (in metres) is 0.
ROUND_OFF = RESIDUE * arith.EPSILON


@dataclass(frozen=True)
class RobotSpec:
    """The user's request: which file, which tip, what to lock."""

    urdf: Path
    tip: str
    locks: tuple[tuple[str, float | None], ...] = ()
    gravity: Vector3 | None = None  # None: an MJCF file's own, else STANDARD_GRAVITY
    snap_tolerance: float = ROUND_OFF  # constants this near exact are exact (snap_rotation); 0: as parsed
    tip_offset: tuple[float, ...] = ()  # x y z roll pitch yaw of the task frame in the tip frame
    armature: tuple[tuple[str, float], ...] = ()  # (joint, reflected rotor inertia)
    free_branches: bool = False  # keep the joints off the chain free (after the chain's in q)
    floating_base: bool = False  # a free-flyer joint under the root body
    extra_tips: tuple[tuple[str, tuple[float, ...]], ...] = ()  # (frame, tip offset) of the 2nd, 3rd, ... task frame
    contacts: tuple[tuple[str, tuple[float, ...]], ...] = ()  # (frame, offset) of each contact frame (--contact)

    def __post_init__(self) -> None:
        tips = {name for name, _ in ((self.tip, self.tip_offset), *self.extra_tips)}
        both = [name for name, _ in self.contacts if name in tips]
        if both:
            raise UsageError(f"'{both[0]}' is given as --contact and as --tip: a frame is one or the other "
                             "(both would make Omega singular)")
        names = [name for name, _ in self.contacts]
        if len(set(names)) != len(names):
            raise UsageError(f"--contact {next(n for n in names if names.count(n) > 1)} is given twice")

    @property
    def tips(self) -> tuple[tuple[str, tuple[float, ...]], ...]:
        """Every task frame and its offset, in task order: the contact frames first."""
        return (*self.contacts, (self.tip, self.tip_offset), *self.extra_tips)


@dataclass(frozen=True)
class LoadedRobot:
    """A chain for the generator, plus the reduced Pinocchio model it came from.

    ``reference`` is the reduced Pinocchio model (locked joints welded, same
    tip frame, same gravity); only the verification stage uses it.
    """

    chain: Chain
    reference: object
    reference_frame: str  # the task frame's name in ``reference`` (the tip, or the offset tip)
    spec: RobotSpec
    urdf_name: str
    urdf_sha256: str
    reference_frames: tuple[str, ...] = ()  # with several task frames, each one's name in ``reference``
    gravity_source: str = "default"  # "option", "file" (an MJCF <option gravity>) or "default"
    mujoco: object = None  # mjcf.CompiledMjcf for an MJCF file (its MuJoCo model, for verify), else None


def c_identifier(name: str) -> str:
    """The robot name as a C identifier: lower case, ``[a-z0-9_]``, never a leading digit."""
    ident = re.sub(r"[^a-z0-9_]", "_", name.lower())
    if not ident:
        ident = "robot"
    if ident[0].isdigit():
        ident = "robot_" + ident
    return ident


def load_robot(spec: RobotSpec) -> LoadedRobot:
    """Read the URDF and reduce it to the chain from the root to ``spec.tip`` (with the
    free branches and the floating base where the spec asks for them)."""
    text = validate.read_urdf(spec.urdf)
    root = validate.parse_xml(text, spec.urdf)
    validate.check_structure(root, spec.urdf)
    coupled = validate.coupled_joints(root)
    mjcf = validate.is_mjcf(root)
    parser_text = validate.parser_text(text, root, spec.urdf)
    model, compiled = _read_model(parser_text, spec.urdf, root, mjcf)
    gravity, gravity_source = _gravity(spec, compiled)
    rest = dict(compiled.rest) if compiled is not None else {}
    tip_frames = _find_frames(model, spec)
    base_id = _floating_base_of(model, tip_frames, spec)  # Pinocchio's id of the floating base's joint (0: none)
    if spec.floating_base and not base_id:
        if model.existJointName(FREE_FLYER):
            raise ModelError(f"{spec.urdf}: --floating-base adds a free joint named '{FREE_FLYER}', and the file has a "
                             "joint of that name: rename it")
        # A free joint the file does not have: MuJoCo's model of the file is then not this robot.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # said once, on the first reading
            model, again = _read_model(parser_text, spec.urdf, root, mjcf, free_flyer=True)
            tip_frames = _find_frames(model, spec)
        compiled = None
        rest = dict(again.rest) if again is not None else {}
        base_id = _floating_base_of(model, tip_frames, spec)
    model.gravity.linear = np.array(gravity, dtype=float)
    floating = base_id != 0
    if spec.contacts and not floating:
        raise ModelError(f"{spec.urdf}: --contact {spec.contacts[0][0]}: contact frames balance a floating base "
                         "(--floating-base, a URDF floating joint or an MJCF free joint); a fixed robot has none")
    supports = [[j for j in model.supports[model.frames[f].parentJoint].tolist() if j not in (0, base_id)]
                for f in tip_frames]
    for (name, _), support in zip(spec.tips, supports):
        if not support and not floating:
            raise ModelError(f"tip frame '{name}' is attached to the root: no moving joint between them")
    chain_ids = sorted(set().union(*supports))  # Pinocchio's ids are depth-first: the URDF's order

    locks = _resolve_locks(model, spec.locks, base_id)
    welded = _welded(model, base_id)
    joints = [j for j in range(1, model.njoints) if j != base_id]
    locked_ids = [j for j in joints if j in locks or j in welded or (j not in chain_ids and not spec.free_branches)]
    free_ids = [j for j in joints if j not in locked_ids]
    for (name, _), support in zip(spec.tips, supports):
        if not [j for j in support if j in free_ids] and not floating:
            raise ModelError(f"every joint between the root and '{name}' is locked: nothing moves")
    validate.check_axes(root, spec.urdf, {model.names[j] for j in chain_ids + free_ids}
                        | {model.names[j] for j, v in locks.items() if v not in (None, 0.0)})
    for j in free_ids:
        _check_free_joint(model, j, coupled, on_chain=j in chain_ids)

    q_ref = _locked_configuration(model, locked_ids, locks, rest)
    _rename_shadowed_frames(model)
    tips = [model.frames[f].name for f in tip_frames]  # the user's names, or with '#body' where a joint shares one
    reduced = _reduce(model, locked_ids, q_ref)
    reduced.gravity.linear = np.array(gravity, dtype=float)
    if compiled is not None:  # MuJoCo's armature of the joints that stay free; --armature may override it
        _set_armature(reduced, tuple((j, v) for j, v in compiled.armature if reduced.existJointName(j)))
    _set_armature(reduced, spec.armature)
    reference_frames = tuple(_add_tip_offset(reduced, tip, offset, k) for k, (tip, (_, offset))
                             in enumerate(zip(tips, spec.tips)))
    locked = tuple((model.names[j], _locked_value(model, j, q_ref, locks, rest)) for j in locked_ids)
    chain = _chain_from_reduced(reduced, reference_frames, gravity, locked, spec.snap_tolerance, floating)
    chain = replace(chain, tip=spec.tips[0][0])
    if chain.tips:
        chain = replace(chain, tips=tuple(replace(t, name=name) for t, (name, _) in zip(chain.tips, spec.tips)))
    validate.check_bodies(chain, spec.urdf, root)
    return LoadedRobot(
        chain=chain,
        reference=reduced,
        reference_frame=reference_frames[0],
        reference_frames=reference_frames if len(reference_frames) > 1 else (),
        spec=spec,
        urdf_name=spec.urdf.name,
        urdf_sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(),
        gravity_source=gravity_source,
        mujoco=compiled,
    )


#: Gravity where neither the option nor the file gives one [m/s^2].
STANDARD_GRAVITY = (0.0, 0.0, -9.81)


def _gravity(spec: RobotSpec, compiled) -> tuple[Vector3, str]:
    """The gravity to generate with, and where it came from: ``--gravity`` (``option``), an
    MJCF file's ``<option gravity>`` as MuJoCo compiled it (``file``), or the standard (``default``)."""
    if spec.gravity is not None:
        return tuple(float(g) for g in spec.gravity), "option"
    if compiled is not None:
        return compiled.gravity, "file"
    return STANDARD_GRAVITY, "default"


def _read_model(text: str, path: Path, root, mjcf: bool, free_flyer: bool = False):
    """Pinocchio's model of the file and, for MJCF, MuJoCo's compiled model it was built from
    (mjcf.py: an MJCF file means what MuJoCo's compiler makes of it)."""
    if not mjcf:
        return _parse(text, path, free_flyer=free_flyer, root=root), None
    with _captured_output():  # MuJoCo's compiler may print warnings of its own
        compiled = mjcf_model.pinocchio_model(path, free_flyer=free_flyer)
    return compiled.model, compiled


#: The name of the free joint that --floating-base puts under the root body.
FREE_FLYER = "root_joint"


def _free_roots(model) -> list[int]:
    """The free-flyer joints right under the world: a URDF's ``floating`` root joint, an MJCF
    top-level body's ``<freejoint>`` (a robot's base, or a free object beside it)."""
    return [j for j in range(1, model.njoints)
            if model.parents[j] == 0 and model.joints[j].shortname() == "JointModelFreeFlyer"]


def _floating_base_of(model, tip_frames: list[int], spec: RobotSpec) -> int:
    """The floating base: the free root that carries the task frames (0 where none does).
    A scene's other free bodies are welded where the file puts them (_welded)."""
    roots = _free_roots(model)
    bases = []
    for f in tip_frames:
        support = model.supports[model.frames[f].parentJoint].tolist()
        bases.append(next((j for j in roots if j in support), 0))
    if len(set(bases)) > 1:
        which = ", ".join(f"'{name}' on " + (f"'{model.names[b]}'" if b else "the fixed world")
                          for (name, _), b in zip(spec.tips, bases))
        raise ModelError(f"{spec.urdf}: the task frames are on different free bodies ({which}): they must "
                         "share one floating base")
    return bases[0]


def _welded(model, base_id: int) -> set[int]:
    """Joints that stay locked whatever the options: with a floating base, every joint not
    below it (the chain's root is the base, not the world); without one, every free body and
    what hangs from it. Each is held at the pose the file draws (MJCF's qpos0)."""
    below = {j: set(model.supports[j].tolist()) for j in range(1, model.njoints)}
    if base_id:
        return {j for j in below if base_id not in below[j]}
    roots = _free_roots(model)
    return {j for j in below if any(r in below[j] for r in roots)}


def list_frames(urdf: Path) -> list[str]:
    """Every frame a tip can be (links, joints and other frames), in the model's order."""
    text = validate.read_urdf(urdf)
    root = validate.parse_xml(text, urdf)
    validate.check_structure(root, urdf)
    model, _ = _read_model(validate.parser_text(text, root, urdf), urdf, root, validate.is_mjcf(root))
    return [f.name for f in model.frames if f.name != "universe"]


# ---------------------------------------------------------------------------
# Reading and checking


def _parse(text: str, path: Path, free_flyer: bool = False, root=None):
    """Pinocchio's model of a URDF (from the checked text); with ``free_flyer``, under a free
    joint named ``root_joint``.

    What the C++ parsers print (urdfdom's ``Error:`` lines on stderr) is captured at the
    file-descriptor level and never reaches the terminal; an ``Error:`` line is a refusal
    even where Pinocchio still returns a model (urdfdom then leaves out what it could not
    read), with urdfdom's first message folded into ours."""
    import pinocchio as pin

    def build():
        return pin.buildModelFromXML(text, pin.JointModelFreeFlyer()) if free_flyer else pin.buildModelFromXML(text)

    failure: Exception | None = None
    with _captured_output() as printed:
        try:
            model = build()
        except (RuntimeError, ValueError) as err:
            failure = err
    errors = _parser_errors(printed.text)
    if failure is None and not errors:
        return model
    where = _culprit_line(errors, root, path) if errors else f"{path}"
    if errors:
        reader = "urdfdom, Pinocchio's URDF reader,"
        raise ModelError(f"{where}: {reader} refuses it: {errors[0]}") from failure
    first = str(failure).strip().splitlines()[0] if str(failure).strip() else type(failure).__name__
    raise ModelError(f"{where}: Pinocchio cannot parse it ({validate.shown(first, 200)})") from failure


class _Printed:
    text = ""


@contextlib.contextmanager
def _captured_output():
    """Everything written to file descriptors 1 and 2 inside (by C++ as much as by Python),
    kept in ``.text`` instead of reaching the terminal; both restored on the way out."""
    printed = _Printed()
    _flush()
    with tempfile.TemporaryFile() as sink:
        try:
            saved = [os.dup(1), os.dup(2)]
        except OSError:  # no such descriptors (an embedding host): nothing to capture
            saved = None
        if saved is None:
            yield printed
            return
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            yield printed
        finally:
            try:
                _flush()
            finally:
                os.dup2(saved[0], 1)
                os.dup2(saved[1], 2)
                os.close(saved[0])
                os.close(saved[1])
            sink.seek(0)
            printed.text = sink.read(1 << 16).decode("utf-8", "replace")


def _flush() -> None:
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            stream.flush()


#: urdfdom (console_bridge) writes ``Error:   message`` and, on the next line, ``at line N in
#: /path/file.cpp``: the C++ source's line, never the robot file's.
_PARSER_ERROR = re.compile(r"^\s*Error:\s*(.*?)\s*$")
_SOURCE_LINE = re.compile(r"^\s*at line \d+ in \S+\s*$")


def _parser_errors(printed: str) -> list[str]:
    """urdfdom's error messages, in order, without its source locations."""
    found = []
    for line in printed.splitlines():
        match = _PARSER_ERROR.match(line)
        if match and match.group(1):
            found.append(validate.shown(match.group(1), 200))
    return found


def _culprit_line(errors: list[str], root, path: Path) -> str:
    """``path:line`` of the first link or joint that urdfdom's messages name in brackets
    (``Link [wrist_3_link]``), or ``path`` alone."""
    if root is None:
        return f"{path}"
    lines = {}
    for node in root.children:
        if node.tag in ("link", "joint") and node.attrib.get("name"):
            lines.setdefault(validate.shown(node.attrib["name"], 200), (node.tag, node.line))
    for message in errors:
        for name in re.findall(r"\[([^\]]*)\]", message):
            if name in lines:
                tag, line = lines[name]
                return f"{path}:{line}: {tag} '{name}'"
    return f"{path}"


def _find_frames(model, spec: RobotSpec) -> list[int]:
    """Every task frame's id, in task order (the contact frames first), each named as given."""
    return [_find_frame(model, name, spec.urdf, "contact" if k < len(spec.contacts) else "tip")
            for k, (name, _) in enumerate(spec.tips)]


def _find_frame(model, tip: str, path: Path, what: str = "tip") -> int:
    if not model.existFrame(tip):
        names = [f.name for f in model.frames]
        close = [n for n in names if tip.lower() in n.lower() or n.lower() in tip.lower()]
        hint = f"; similar: {', '.join(close[:5])}" if close else ""
        raise ModelError(f"unknown {what} frame '{tip}' in {path.name} (see --list-frames){hint}")
    return frame_id(model, tip, warn=True)


#: Where several frames share a name (a URDF link and a joint may), the first kind here wins.
_FRAME_PREFERENCE = ("BODY", "OP_FRAME", "FIXED_JOINT", "JOINT", "SENSOR")


def _frame_kind(frame) -> str:
    """``BODY``, ``JOINT``, ``FIXED_JOINT``, ``OP_FRAME`` or ``SENSOR``."""
    return str(frame.type).rsplit(".", 1)[-1]


def frame_id(model, name: str, warn: bool = False) -> int:
    """The id of the frame ``name``; where several frames have it, the link's (a URDF link
    and joint of one name usually share their pose; with ``warn``, say so where they do not)."""
    import pinocchio as pin

    ids = [i for i, f in enumerate(model.frames) if f.name == name]
    if len(ids) <= 1:
        return ids[0] if ids else int(model.getFrameId(name))

    def kind(i: int) -> str:
        return _frame_kind(model.frames[i])

    ids.sort(key=lambda i: _FRAME_PREFERENCE.index(kind(i)) if kind(i) in _FRAME_PREFERENCE else len(_FRAME_PREFERENCE))
    if warn:
        data = model.createData()
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        chosen = data.oMf[ids[0]]
        others = [i for i in ids[1:] if not np.allclose(data.oMf[i].homogeneous, chosen.homogeneous, atol=1e-12)]
        if others:
            warnings.warn(f"'{name}' names frames of kinds {', '.join(kind(i) for i in ids)} at different places; "
                          f"the {kind(ids[0]).lower()} frame is used", stacklevel=3)
    return ids[0]


def _resolve_locks(model, locks: tuple[tuple[str, float | None], ...], base_id: int) -> dict[int, float | None]:
    """Joint id → locked value, for the joints the user named (None: the file's rest pose)."""
    resolved: dict[int, float | None] = {}
    for name, value in locks:
        if not model.existJointName(name):
            raise ModelError(f"unknown joint '{name}' in --lock")
        j = model.getJointId(name)
        if j == base_id and base_id:
            raise ModelError(f"--lock names '{name}', the floating base: it cannot be locked "
                             "(without --floating-base, a URDF floating root joint is the base)")
        resolved[j] = None if value is None else float(value)
        if value is not None and not math.isfinite(float(value)):
            raise ModelError(f"locked value of joint '{name}' is not finite")
    return resolved


def _check_free_joint(model, j: int, coupled: dict[str, str], on_chain: bool = True) -> None:
    name = model.names[j]
    kind = model.joints[j].shortname()
    where = "on the chain" if on_chain else "on a free branch (--free-branches)"
    if name in coupled:
        raise ModelError(
            f"joint '{name}' {where} is {coupled[name]}: mimic coupling is not supported, so it would "
            f"move independently; lock it with --lock {name}[=VALUE]"
        )
    if kind not in JOINT_KINDS and kind != BALL_JOINT:
        words = _UNSUPPORTED_WORDS.get(kind, kind)
        value = "[=VALUE]" if model.joints[j].nq == 1 else " (at the pose the file draws)"
        raise ModelError(
            f"joint '{name}' {where} is {words} ({kind}); only revolute, continuous, prismatic and ball joints "
            f"can move in this version (a floating joint only at the root): lock it with --lock {name}{value}"
        )


def _set_armature(reduced, armature: tuple[tuple[str, float], ...]) -> None:
    """Rotor inertia reflected through each joint's gear, as Pinocchio's ``model.armature``."""
    for name, value in armature:
        if not reduced.existJointName(name):
            raise ModelError(f"--armature names joint '{name}', which is not a free joint of the chain")
        if not (math.isfinite(value) and value >= 0.0):
            raise ModelError(f"--armature of joint '{name}' is {value}: it must be finite and >= 0")
        joint = reduced.joints[reduced.getJointId(name)]
        reduced.armature[joint.idx_v:joint.idx_v + joint.nv] = value  # a ball joint's three alike


TIP_FRAME = "osc_codegen_tip"


def _add_tip_offset(reduced, tip: str, offset: tuple[float, ...], index: int = 0) -> str:
    """With ``offset`` (x y z roll pitch yaw, in the tip frame), add the task frame to the
    reduced model and return its name (``index``: which task frame, of several); without,
    the tip's own name."""
    if not offset:
        return tip
    import pinocchio as pin

    if len(offset) != 6 or not all(math.isfinite(v) for v in offset):
        raise ModelError(f"--tip-offset needs six finite numbers (x y z roll pitch yaw), got {list(offset)}")
    frame = reduced.frames[frame_id(reduced, tip)]
    local = pin.SE3(np.array(arith.rotation_rpy(*offset[3:])), np.array(offset[:3], dtype=float))
    name = TIP_FRAME if index == 0 else f"{TIP_FRAME}_{index}"
    reduced.addFrame(pin.Frame(name, frame.parentJoint, frame_id(reduced, tip), frame.placement * local,
                               pin.FrameType.OP_FRAME))
    return name


def _locked_configuration(model, locked_ids: list[int], locks: dict[int, float | None],
                          rest: dict[str, tuple[float, ...]]) -> np.ndarray:
    """The configuration locked joints are welded at: the user's value, else the file's rest
    pose (an MJCF joint's qpos0: a hinge's ``ref``, a free body where it is drawn), else
    Pinocchio's neutral one (a URDF joint at 0); a warning outside the limits."""
    import pinocchio as pin

    q = pin.neutral(model)
    for j in locked_ids:
        joint, name = model.joints[j], model.names[j]
        iq = joint.idx_q
        value = locks.get(j)
        if value is None and name in rest and joint.nq == len(rest[name]):
            q[iq:iq + joint.nq] = rest[name]
            continue
        if value is None and name in rest:
            value = rest[name][0]  # an unlimited hinge: Pinocchio's (cos, sin) of its angle
        if value is None:
            continue
        if joint.nq == 1:
            q[iq] = value
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            if not lo <= value <= hi:
                warnings.warn(
                    f"locked value {value} of joint '{name}' is outside its limits "
                    f"[{lo}, {hi}]",
                    stacklevel=3,
                )
        elif joint.nq == 2 and joint.nv == 1:  # continuous: (cos, sin)
            q[iq], q[iq + 1] = arith.cos(value), arith.sin(value)
        elif j in locks:
            raise ModelError(
                f"--lock {name}={value}: joint '{name}' has {joint.nq} coordinates (a quaternion): it is "
                f"locked at the pose the file draws, with --lock {name} and no value"
            )
    return q


def _locked_value(model, j: int, q: np.ndarray, locks: dict[int, float | None],
                  rest: dict[str, tuple[float, ...]]) -> float | tuple[float, ...]:
    """A locked joint's value as the manifest records it: the angle or displacement, or for a
    ball or free joint its coordinates (Pinocchio's order, quaternion x y z w)."""
    joint, name = model.joints[j], model.names[j]
    if joint.nv == 1:
        value = locks.get(j)
        return value if value is not None else rest.get(name, (0.0,))[0]
    return tuple(float(v) for v in q[joint.idx_q:joint.idx_q + joint.nq])


def _reduce(model, locked_ids: list[int], q_ref: np.ndarray):
    import pinocchio as pin

    if not locked_ids:
        return model.copy()
    return pin.buildReducedModel(model, locked_ids, q_ref)


def _rename_shadowed_frames(model) -> None:
    """Pinocchio's buildReducedModel fails where a URDF link and joint share a name ("Several
    frames match the filter"): welding the joint adds a frame of the joint's name beside the
    link's. Each frame that shares a name and is not a joint's gets its kind appended
    (``LF_HAA`` → ``LF_HAA#body``; ``#`` never occurs in a URDF name Pinocchio reads here,
    and names reach C only inside comments)."""
    count: dict[str, int] = {}
    for frame in model.frames:
        count[frame.name] = count.get(frame.name, 0) + 1
    for i, frame in enumerate(model.frames):
        kind = _frame_kind(frame)
        if count[frame.name] > 1 and kind not in ("JOINT", "FIXED_JOINT"):
            model.frames[i].name = f"{frame.name}#{kind.lower()}"


# ---------------------------------------------------------------------------
# From the reduced model to internal frames with the joint axis on +z


def _path_indices(several: tuple[TipFrame, ...], serial: bool, length: int) -> tuple[int, ...] | None:
    """Chain.path_indices: the first tip's path with several tips; on a tree, the path's
    links (depth-first order puts them first); None for a serial chain (all links)."""
    if several:
        return several[0].path
    return None if serial else tuple(range(length))


def _chain_from_reduced(reduced, tips: tuple[str, ...], gravity: Vector3, locked, snap_tolerance: float,
                        floating: bool = False) -> Chain:
    """The reduced model in internal frames: the links that carry the task frames ``tips``
    first (the path to the one tip), then the free branches, each part in Pinocchio's (the
    URDF's depth-first) order, each body's frame turned so that its joint axis is ``+z``."""
    import pinocchio as pin

    base_id = 1 if floating else 0
    residues = snap_tolerance > 0.0  # exact_vector, exact_tensor
    tip_frames = [reduced.frames[frame_id(reduced, tip)] for tip in tips]
    paths = [[j for j in reduced.supports[f.parentJoint].tolist() if j not in (0, base_id)] for f in tip_frames]
    tip_frame, path = tip_frames[0], paths[0]
    carrying = sorted(set().union(*paths))
    order = carrying + [j for j in range(base_id + 1, reduced.njoints) if j not in carrying]
    # Links: one per joint, three per ball joint (about its child's x, y, z, in that order).
    entries = [(j, axis) for j in order for axis in ((0, 1, 2) if _is_ball(reduced, j) else (None,))]
    index = {j: k for k, (j, _) in enumerate(entries)}  # the link that carries joint j's body (its last)
    links_of = {j: tuple(k for k, (i, _) in enumerate(entries) if i == j) for j in order}
    parents = [k - 1 if axis else index.get(int(reduced.parents[j]), -1) for k, (j, axis) in enumerate(entries)]
    data = reduced.createData()
    pin.forwardKinematics(reduced, data, pin.neutral(reduced))
    bodies = _merged_links(reduced)
    alignments: list[Matrix3] = []
    links = []
    for k, (j, axis) in enumerate(entries):
        parent_alignment = alignments[parents[k]] if parents[k] >= 0 else arith.IDENTITY
        if axis is not None:
            link, alignment = _ball_link(reduced, j, axis, parent_alignment, bodies, snap_tolerance, residues)
            links.append(link)
            alignments.append(alignment)
            continue
        kind = JOINT_KINDS[reduced.joints[j].shortname()]
        motion = np.asarray(data.joints[j].S).reshape(6)  # Pinocchio's motion subspace is [linear; angular]
        alignment = axis_alignment(motion[:3] if kind == "prismatic" else motion[3:])
        placement = reduced.jointPlacements[j]
        inertia = reduced.inertias[j]
        rotation, translation = arith.matrix(placement.rotation), arith.vector(placement.translation)
        lo, hi = -math.inf, math.inf
        if kind != "continuous":
            lo = float(reduced.lowerPositionLimit[reduced.joints[j].idx_q])
            hi = float(reduced.upperPositionLimit[reduced.joints[j].idx_q])
        links.append(
            Link(
                joint=reduced.names[j],
                kind=kind,
                armature=float(reduced.armature[reduced.joints[j].idx_v]),
                placement=_placement(
                    arith.chain(arith.transpose(parent_alignment), rotation, alignment),
                    arith.apply_transposed(parent_alignment, translation),
                    snap_tolerance,
                ),
                mass=float(inertia.mass),
                com=exact_vector(arith.apply_transposed(alignment, arith.vector(inertia.lever)), residues),
                inertia_com=exact_tensor(arith.congruence(alignment, arith.matrix(inertia.inertia)), residues),
                lower=lo,
                upper=hi,
                urdf_links=bodies.get(j, ()),
            )
        )
        alignments.append(alignment)
    def in_internal_frame(frame) -> Placement:
        """The frame in its body's internal frame; a frame on the floating base in the base's own."""
        turn = arith.transpose(alignments[index[frame.parentJoint]]) if frame.parentJoint in index else arith.IDENTITY
        return _placement(arith.product(turn, arith.matrix(frame.placement.rotation)),
                          arith.apply(turn, arith.vector(frame.placement.translation)), snap_tolerance)

    tip_placement = in_internal_frame(tip_frame)
    path_links = [k for j in path for k in links_of[j]]
    serial = parents == list(range(-1, len(entries) - 1)) and len(path_links) == len(entries)
    several = ()
    if len(tips) > 1 or not path_links:  # a frame on the floating base takes the several frames' sweeps
        several = tuple(TipFrame(tip, in_internal_frame(f), tuple(k for j in p for k in links_of[j]))
                        for tip, f, p in zip(tips, tip_frames, paths))
    return Chain(
        name=reduced.name,
        links=tuple(links),
        tip=tips[0],
        tip_placement=tip_placement,
        gravity=tuple(float(g) for g in gravity),
        locked=tuple(locked),
        parents=() if serial else tuple(parents),
        base=_floating_base(reduced, snap_tolerance) if floating else None,
        tips=several,
        path_indices=_path_indices(several, serial, len(path_links)),
        exact_residues=residues,
    )


def _is_ball(reduced, j: int) -> bool:
    return reduced.joints[j].shortname() == BALL_JOINT


def _ball_link(reduced, j: int, axis: int, parent_alignment: Matrix3, bodies, snap_tolerance: float,
               residues: bool) -> tuple[Link, Matrix3]:
    """Link ``axis`` of ball joint j and its internal frame's turn from the child's frame. All
    three sit at the joint's centre and coincide with the child's frame turned by the
    quaternion: the first carries the joint's placement (its motion, the quaternion's turn, is
    kinematics.ball_transform's), the next two a constant turn from the link before; only the
    last carries the child's body. Their rates are the child's angular velocity in its own axes."""
    alignment = BALL_ALIGNMENTS[axis]
    if axis == 0:
        placement = reduced.jointPlacements[j]
        fixed = _placement(arith.product(arith.transpose(parent_alignment), arith.matrix(placement.rotation)),
                           arith.apply_transposed(parent_alignment, arith.vector(placement.translation)),
                           snap_tolerance)
    else:
        fixed = Placement(arith.product(arith.transpose(BALL_ALIGNMENTS[axis - 1]), alignment), (0.0, 0.0, 0.0))
    last = axis == 2
    inertia = reduced.inertias[j]
    return Link(
        joint=reduced.names[j],
        kind="ball",
        ball_axis=axis,
        placement=fixed,
        armature=float(reduced.armature[reduced.joints[j].idx_v + axis]),
        mass=float(inertia.mass) if last else 0.0,
        com=exact_vector(arith.vector(inertia.lever), residues) if last else (0.0, 0.0, 0.0),
        inertia_com=exact_tensor(arith.matrix(inertia.inertia), residues) if last else
        ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
        lower=-math.inf,
        upper=math.inf,
        urdf_links=bodies.get(j, ()) if last else (),
    ), alignment


def _merged_links(reduced) -> dict[int, tuple[str, ...]]:
    """Joint id → the names of the URDF links (MJCF bodies) its body is made of: the body
    frames on that joint, in the file's order (without the ``#body`` of a renamed frame)."""
    merged: dict[int, list[str]] = {}
    for frame in reduced.frames:
        if _frame_kind(frame) == "BODY":
            name = frame.name[:-len("#body")] if frame.name.endswith("#body") else frame.name
            merged.setdefault(int(frame.parentJoint), []).append(name)
    return {j: tuple(names) for j, names in merged.items()}


def _floating_base(reduced, snap_tolerance: float) -> FloatingBase:
    """The root body under the free-flyer joint (Pinocchio's joint 1)."""
    inertia = reduced.inertias[1]
    placement = reduced.jointPlacements[1]
    return FloatingBase(
        joint=reduced.names[1],
        placement=_placement(placement.rotation, placement.translation, snap_tolerance),
        mass=float(inertia.mass),
        com=exact_vector(arith.vector(inertia.lever), snap_tolerance > 0.0),
        inertia_com=exact_tensor(arith.matrix(inertia.inertia), snap_tolerance > 0.0),
    )


def _placement(rotation, translation, snap_tolerance: float) -> Placement:
    """A constant placement with its residues exact (see RESIDUE) and, with ``snap_tolerance``,
    its rotation snapped (snap_rotation) and its translation entries below it zero."""
    rotation, translation = arith.matrix(rotation), exact_vector(arith.vector(translation), snap_tolerance > 0.0)
    if snap_tolerance > 0.0:
        rotation = snap_rotation(exact_rotation(rotation), snap_tolerance)
        translation = arith.vector(0.0 if abs(t) < snap_tolerance else t for t in translation)
    return Placement(rotation, translation)


def residue_bound(on: bool = True) -> float:
    """Relative size below which an entry is a residue: RESIDUE·ε, 0 when off (``--snap-angles 0``)."""
    return RESIDUE * arith.EPSILON if on else 0.0


def exact_rotation(rotation: Matrix3, on: bool = True) -> Matrix3:
    """Rotation entries within RESIDUE·ε of 0 or ±1 made exact, entry by entry. A row may
    then be off unit length by up to RESIDUE·ε (a turn under 1.7e-7 rad keeps its sine
    beside a cosine of 1), the bound the rule promises; snapping ±1 only where the rest of
    the row is 0 would keep Tiago's 1 + 2ε beside its truncated π, a multiplication each."""
    bound = residue_bound(on)

    def exact(x: float) -> float:
        if abs(x) <= bound:
            return 0.0
        return math.copysign(1.0, x) if abs(abs(x) - 1.0) <= bound else x

    r0, r1, r2 = (arith.vector(exact(x) for x in row) for row in rotation)
    return (r0, r1, r2)


def exact_vector(v: Vector3, on: bool = True) -> Vector3:
    """Entries within RESIDUE·ε of the vector's largest made exact zeros (a translation, a centre of mass)."""
    bound = residue_bound(on) * arith.largest(v)
    return arith.vector(0.0 if abs(x) <= bound else x for x in v)


def exact_tensor(m: Matrix3, on: bool = True) -> Matrix3:
    """Entries within RESIDUE·ε of the matrix's largest made exact zeros (a rotational inertia)."""
    bound = residue_bound(on) * arith.largest(arith.entries(m))
    r0, r1, r2 = (arith.vector(0.0 if abs(x) <= bound else x for x in row) for row in m)
    return (r0, r1, r2)


def _exact_candidates():
    import sympy

    values = [sympy.Integer(0), sympy.Rational(1, 2), sympy.sqrt(2) / 2, sympy.sqrt(3) / 2, sympy.Integer(1)]
    return [(float(v), v) for v in values] + [(-float(v), -v) for v in values[1:]]


def snap_rotation(rotation: Matrix3, tolerance: float) -> Matrix3:
    """A constant rotation with every entry within ``tolerance`` of 0, ±1/2, ±√2/2, ±√3/2
    or ±1 (a multiple of 30° or 45° about the axes, as URDFs write it with a
    truncated π) replaced by that exact rotation.

    sympy keeps the candidate exact and proves, in exact arithmetic, that it is a
    proper rotation (``R Rᵀ = 1``, ``det R = 1``); only then is it used, rounded
    once to the nearest doubles, so a structural zero is a true zero and costs no
    operation. Any other rotation is returned unchanged. This changes the model
    by at most ``tolerance`` per entry: by default ROUND_OFF, the round-off of the
    URDF's own numbers; anything looser is an option (``--snap-angles``), never a default.
    """
    import sympy

    candidates = _exact_candidates()
    exact = []
    for value in arith.entries(arith.matrix(rotation)):
        match = [e for f, e in candidates if abs(value - f) <= tolerance]
        if not match:
            return rotation
        exact.append(match[0])
    R = sympy.Matrix(3, 3, exact)
    if sympy.simplify(R * R.T - sympy.eye(3)) != sympy.zeros(3, 3) or sympy.simplify(R.det() - 1) != 0:
        return rotation
    return arith.matrix([[float(R[i, j]) for j in range(3)] for i in range(3)])


def axis_alignment(axis) -> Matrix3:
    """A rotation ``R`` with ``R @ e_z = axis``; exact (entries 0, ±1) for the coordinate axes."""
    a = arith.vector(axis)
    norm = arith.norm(a)
    if not math.isfinite(norm) or norm == 0.0:
        raise ModelError(f"joint axis {list(a)} is zero or not finite")
    a = arith.vector(x / norm for x in a)
    for k in range(3):
        for sign in (1.0, -1.0):
            if a[k] == sign:
                return _signed_axis_rotation(k, sign)
    # Rodrigues' rotation taking e_z onto a, about e_z × a.
    v = arith.cross((0.0, 0.0, 1.0), a)
    s, c = arith.norm(v), a[2]
    if s == 0.0:  # ±z to rounding
        return _signed_axis_rotation(2, math.copysign(1.0, c))
    k = arith.vector(x / s for x in v)
    K = ((0.0, -k[2], k[1]), (k[2], 0.0, -k[0]), (-k[1], k[0], 0.0))
    KK = arith.product(K, K)
    r0, r1, r2 = (tuple(arith.IDENTITY[i][j] + s * K[i][j] + (1.0 - c) * KK[i][j] for j in range(3))
                  for i in range(3))
    return (r0, r1, r2)  # type: ignore[return-value]


def _signed_axis_rotation(k: int, sign: float) -> Matrix3:
    """Columns (x', y', z') of a right-handed frame whose z' is ``sign * e_k``."""
    z = arith.scale(sign, arith.IDENTITY[k])
    x = arith.IDENTITY[(k + 1) % 3]
    return arith.column_stack(x, arith.cross(z, x), z)


#: A ball joint's links turn about the child's x, then y, then z: each link's internal frame
#: is the child's turned so that its axis is z (signed permutations; e_z's is the identity).
BALL_ALIGNMENTS = tuple(axis_alignment(axis) for axis in arith.IDENTITY)
