"""Validation of a URDF (or an MJCF file) before and after Pinocchio parses it.

Pinocchio's URDF parser (through urdfdom) accepts many broken files without a
word: an unparsable number becomes 0, a link with two parents is added twice,
an axis ``0 0 0`` loads. The checks here refuse what would make wrong code,
each with one :class:`~osc_codegen.model.ModelError` naming the file, line and
element, and warn (without failing) about oddities that real robots carry.

Only the given file is read: no entity expansion, no external entities, no
meshes, no URLs, no ``package://`` resolution.
"""

from __future__ import annotations

import math
import warnings
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Files larger than this are refused before parsing.
MAX_FILE_BYTES = 10 * 1024 * 1024
#: Files with more joints than this are refused before Pinocchio parses them.
MAX_JOINTS = 1000

JOINT_KINDS = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
MOVING_KINDS = ("revolute", "continuous", "prismatic")

#: Numeric attributes of URDF elements, and how many numbers each holds.
_NUMERIC = {
    "origin": {"xyz": 3, "rpy": 3},
    "axis": {"xyz": 3},
    "mass": {"value": 1},
    "inertia": {k: 1 for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")},
    "limit": {k: 1 for k in ("lower", "upper", "effort", "velocity")},
    "dynamics": {"damping": 1, "friction": 1},
    "mimic": {"multiplier": 1, "offset": 1},
    "safety_controller": {k: 1 for k in ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity")},
    "calibration": {"rising": 1, "falling": 1, "reference_position": 1},
    "box": {"size": 3},
    "cylinder": {"radius": 1, "length": 1},
    "capsule": {"radius": 1, "length": 1},
    "sphere": {"radius": 1},
    "mesh": {"scale": 3},
    "color": {"rgba": 4},
}


def _error(message: str) -> Exception:
    from .model import ModelError

    return ModelError(message)


@dataclass
class Node:
    """An XML element with the line it starts on."""

    tag: str
    attrib: dict[str, str]
    line: int
    parent: "Node | None" = None
    children: list["Node"] = field(default_factory=list)

    def find(self, tag: str) -> "Node | None":
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag: str) -> list["Node"]:
        return [c for c in self.children if c.tag == tag]

    def iter(self):
        yield self
        for c in self.children:
            yield from c.iter()

    def owner(self) -> str:
        """``joint 'j1'`` or ``link 'l2'``: the named element this one sits in."""
        node: Node | None = self
        while node is not None:
            if node.tag in ("joint", "link") and node.parent is not None and node.parent.tag == "robot":
                return f"{node.tag} '{node.attrib.get('name', '?')}'"
            node = node.parent
        return f"<{self.tag}>"


def read_urdf(path: Path) -> str:
    """The file's text, refused if missing, unreadable or over :data:`MAX_FILE_BYTES`."""
    if not path.is_file():
        raise _error(f"{path}: no such file")
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise _error(f"{path}: {size} bytes, over the limit of {MAX_FILE_BYTES} for a robot file")
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise _error(f"{path}: cannot be read ({err})") from err


def parse_xml(text: str, path: Path) -> Node:
    """Parse with expat, keeping line numbers; refuse DOCTYPE and entity declarations."""
    parser = xml.parsers.expat.ParserCreate()
    root: list[Node] = []
    stack: list[Node] = []

    def start(tag, attrib):
        node = Node(tag, dict(attrib), parser.CurrentLineNumber, stack[-1] if stack else None)
        (stack[-1].children if stack else root).append(node)
        stack.append(node)

    def end(tag):
        stack.pop()

    def refuse(what):
        def handler(*args):
            raise _error(f"{path}:{parser.CurrentLineNumber}: {what} is refused "
                         "(no entity expansion, no external entities)")
        return handler

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = refuse("a DOCTYPE declaration")
    parser.EntityDeclHandler = refuse("an entity declaration")
    parser.ExternalEntityRefHandler = refuse("an external entity")
    try:
        parser.Parse(text, True)
    except xml.parsers.expat.ExpatError as err:
        raise _error(f"{path}:{err.lineno}: not well-formed XML ({xml.parsers.expat.errors.messages[err.code]})") from err
    if not root or root[0].tag not in ("robot", "mujoco"):
        raise _error(f"{path}: the top element is <{root[0].tag if root else ''}>, not <robot> (URDF) "
                     "or <mujoco> (MJCF)")
    return root[0]


def is_mjcf(root: Node) -> bool:
    """Whether the file is MuJoCo's MJCF (top element ``<mujoco>``) rather than URDF."""
    return root.tag == "mujoco"


def check_structure(root: Node, path: Path) -> None:
    """Everything the file must satisfy before Pinocchio sees it."""
    if is_mjcf(root):
        _check_mjcf(root, path)
        return
    if not root.attrib.get("name"):
        raise _error(f"{path}:{root.line}: <robot> has no name attribute (URDF requires one)")
    _check_xacro(root, path)
    _check_numbers(root, path)
    links = root.findall("link")
    joints = root.findall("joint")
    if len(joints) > MAX_JOINTS:
        raise _error(f"{path}: {len(joints)} joints, over the limit of {MAX_JOINTS}")
    link_names = _unique_names(links, "link", path)
    _unique_names(joints, "joint", path)
    parent_of: dict[str, Node] = {}
    children: dict[str, list[str]] = {name: [] for name in link_names}
    for joint in joints:
        name = joint.attrib["name"]
        kind = joint.attrib.get("type", "")
        if kind not in JOINT_KINDS:
            raise _error(f"{path}:{joint.line}: joint '{name}' has unknown type '{kind}' "
                         f"(URDF types: {', '.join(JOINT_KINDS)})")
        ends = {}
        for end in ("parent", "child"):
            node = joint.find(end)
            link = node.attrib.get("link") if node is not None else None
            if link is None:
                raise _error(f"{path}:{joint.line}: joint '{name}' has no <{end} link=...>")
            if link not in link_names:
                raise _error(f"{path}:{node.line}: joint '{name}' names unknown {end} link '{link}'")
            ends[end] = link
        if ends["child"] in parent_of:
            first = parent_of[ends["child"]].attrib["name"]
            raise _error(f"{path}:{joint.line}: link '{ends['child']}' has two parent joints, "
                         f"'{first}' and '{name}'")
        parent_of[ends["child"]] = joint
        children[ends["parent"]].append(ends["child"])
    roots = [name for name in link_names if name not in parent_of]
    if len(roots) != 1:
        if not roots:
            raise _error(f"{path}: no root link: the joints form a cycle")
        raise _error(f"{path}: several root links ({', '.join(roots)}); a URDF has exactly one")
    reached, todo = set(), [roots[0]]
    while todo:
        link = todo.pop()
        reached.add(link)
        todo.extend(c for c in children[link] if c not in reached)
    unreached = [name for name in link_names if name not in reached]
    if unreached:
        raise _error(f"{path}: links {', '.join(unreached)} are not reachable from the root "
                     f"'{roots[0]}': the joints form a cycle")


def coupled_joints(root: Node) -> dict[str, str]:
    """Joints whose motion another joint dictates, with how, in words: URDF ``<mimic>``
    joints and MJCF ``<equality><joint joint1=…>`` couplings. Pinocchio's parsers make
    each an independent joint, so none may move."""
    if is_mjcf(root):
        return {node.attrib["joint1"]: f"coupled to '{node.attrib.get('joint2', '?')}' by an MJCF "
                f"<equality><joint> constraint (line {node.line})"
                for equality in root.iter() if equality.tag == "equality"
                for node in equality.findall("joint") if "joint1" in node.attrib}
    return {j.attrib["name"]: "a <mimic> joint" for j in root.findall("joint") if j.find("mimic") is not None}


#: Numeric attributes of MJCF elements the model is built from, and how many numbers each holds.
_MJCF_NUMERIC = {
    "body": {"pos": 3, "quat": 4, "euler": 3, "axisangle": 4},
    "joint": {"pos": 3, "axis": 3, "range": 2, "armature": 1, "ref": 1},
    "inertial": {"pos": 3, "quat": 4, "euler": 3, "mass": 1, "diaginertia": 3, "fullinertia": 6},
}


def _check_mjcf(root: Node, path: Path) -> None:
    """The numbers of bodies, joints and inertias are finite; a hinge or slide axis is not
    zero; the joint count is within :data:`MAX_JOINTS`. (Pinocchio's MJCF parser reads
    the rest; ``<include>`` files are read by it, not checked here.)"""
    joints = [node for node in root.iter() if node.tag in ("joint", "freejoint") and node.parent is not None
              and node.parent.tag == "body"]
    if len(joints) > MAX_JOINTS:
        raise _error(f"{path}: {len(joints)} joints, over the limit of {MAX_JOINTS}")
    for node in root.iter():
        if node.parent is None or (node.tag == "joint" and node.parent.tag != "body"):
            continue
        for key, count in _MJCF_NUMERIC.get(node.tag, {}).items():
            if key in node.attrib:
                _check_number_list(node, key, count, path, f"of <{node.parent.tag} name='{node.parent.attrib.get('name', '?')}'>"
                                   if node.tag == "inertial" else f"'{node.attrib.get('name', '?')}'")
    for node in joints:
        if node.tag == "joint" and node.attrib.get("type", "hinge") in ("hinge", "slide") and "axis" in node.attrib:
            axis = np.array([float(v) for v in node.attrib["axis"].split()])
            if not np.linalg.norm(axis) > 1e-12:
                raise _error(f"{path}:{node.line}: joint '{node.attrib.get('name', '?')}' has a zero axis "
                             f"'{node.attrib['axis']}'")


def _check_number_list(node: Node, key: str, count: int, path: Path, owner: str) -> None:
    raw = node.attrib[key]
    words = raw.split()
    where = f"{path}:{node.line}: <{node.tag}> {key}='{raw}' {owner}"
    if len(words) != count:
        raise _error(f"{where} needs {count} number{'s' if count > 1 else ''}")
    for word in words:
        try:
            value = float(word)
        except ValueError:
            raise _error(f"{where}: '{word}' is not a number") from None
        if not math.isfinite(value):
            raise _error(f"{where}: '{word}' is not finite")


def check_axes(root: Node, path: Path, names: set[str]) -> None:
    """Each moving joint in ``names`` needs a finite, non-zero axis (urdfdom accepts ``0 0 0``;
    an MJCF file's axes are checked with its structure)."""
    for joint in root.findall("joint"):
        name = joint.attrib["name"]
        if name not in names or joint.attrib.get("type") not in MOVING_KINDS:
            continue
        axis_node = joint.find("axis")
        if axis_node is None:
            continue  # URDF's default axis, 1 0 0
        axis = np.array([float(v) for v in axis_node.attrib.get("xyz", "1 0 0").split()])
        if not np.linalg.norm(axis) > 1e-12:
            raise _error(f"{path}:{axis_node.line}: joint '{name}' has a zero axis "
                         f"'{axis_node.attrib.get('xyz')}'")


def check_bodies(chain, path: Path) -> None:
    """The merged bodies the generator uses: mass ≥ 0 and a positive semi-definite
    inertia (errors); zero mass and a broken triangle inequality (warnings)."""
    for link in chain.links:
        where = f"{path}: the body moved by joint '{link.joint}' (merged with what it carries)"
        if not link.mass >= 0.0:
            raise _error(f"{where} has negative mass {link.mass}")
        inertia = np.array(link.inertia_com)
        moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
        scale = max(1e-12, float(np.abs(moments).max()))
        if moments.min() < -1e-9 * scale:
            raise _error(f"{where} has an inertia that is not positive semi-definite "
                         f"(principal moments {', '.join(f'{m:.6g}' for m in moments)})")
        if link.mass == 0.0:
            warnings.warn(f"{where} has zero mass", stacklevel=3)
        a, b, c = sorted(moments)
        if c > a + b + 1e-9 * scale:
            warnings.warn(f"{where}: its principal moments {a:.6g}, {b:.6g}, {c:.6g} break the "
                          "triangle inequality (no rigid body has such an inertia)", stacklevel=3)


def _check_xacro(root: Node, path: Path) -> None:
    for node in root.iter():
        if node.tag.startswith("xacro:"):
            raise _error(f"{path}:{node.line}: <{node.tag}> is xacro, not URDF: run xacro first")
        for key, value in node.attrib.items():
            if "${" in value or "$(" in value:
                raise _error(f"{path}:{node.line}: {key}='{value}' of {node.owner()} is an unexpanded "
                             "xacro expression: run xacro first")


def _check_numbers(root: Node, path: Path) -> None:
    for node in root.iter():
        for key, count in _NUMERIC.get(node.tag, {}).items():
            if key in node.attrib:
                _check_number_list(node, key, count, path, f"of {node.owner()}")


def _unique_names(nodes: list[Node], kind: str, path: Path) -> set[str]:
    seen: dict[str, Node] = {}
    for node in nodes:
        name = node.attrib.get("name")
        if not name:
            raise _error(f"{path}:{node.line}: a <{kind}> without a name")
        if name in seen:
            raise _error(f"{path}:{node.line}: duplicate {kind} name '{name}' (first at line {seen[name].line})")
        seen[name] = node
    return set(seen)
