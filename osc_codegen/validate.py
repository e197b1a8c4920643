"""Validation of a URDF (or an MJCF file) before and after Pinocchio parses it.

Pinocchio's URDF parser (through urdfdom) accepts many broken files without a
word: an unparsable number becomes 0, a link with two parents is added twice,
an axis ``0 0 0`` loads. The checks here refuse what would make wrong code,
each with one :class:`~osc_codegen.errors.ModelError` naming the file, line and
element, and warn (without failing) about oddities that real robots carry.

Only the given file is read: no entity expansion, no external entities, no
meshes, no URLs, no ``package://`` resolution.
"""

from __future__ import annotations

import math
import re
import unicodedata
import warnings
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import ModelError

#: Files larger than this are refused before parsing.
MAX_FILE_BYTES = 10 * 1024 * 1024
#: Files with more joints than this are refused before Pinocchio parses them.
MAX_JOINTS = 1000

#: A number as URDF writes it (ASCII digits only); a list of numbers is separated by spaces.
#: Python's ``float()`` reads more (``8_393``, ``١``, full-width digits, ``nan``, ``inf``) and
#: urdfdom reads other things again: this is what both read alike.
NUMBER = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")

#: Bounds on the numbers the dynamics is computed from, checked before any arithmetic:
#: generous (example-robot-data's largest are 1.57 m, 4.7 rad, 116 kg and 9.2 kg m²), and
#: far enough from a double's range that no product or sum downstream overflows.
MAX_LENGTH = 1e3  # |x|, |y|, |z| of any <origin xyz>, in m
MAX_ANGLE = 1e3  # |roll|, |pitch|, |yaw| of any <origin rpy>, in rad
MAX_AXIS = 1e3  # |x|, |y|, |z| of a joint <axis xyz> (a direction: Pinocchio normalises it)
MAX_MASS = 1e6  # <mass value>, in kg (and at least 0)
MAX_INERTIA = 1e6  # |ixx| ... |izz| of an <inertia>, in kg m²

INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")

#: (element, attribute) → (bound, unit, what it is) for the checks above.
_BOUNDS = {
    ("origin", "xyz"): (MAX_LENGTH, "m", "a position"),
    ("origin", "rpy"): (MAX_ANGLE, "rad", "an angle"),
    ("axis", "xyz"): (MAX_AXIS, "", "an axis entry"),
    ("mass", "value"): (MAX_MASS, "kg", "a mass"),
    **{("inertia", k): (MAX_INERTIA, "kg m^2", "an inertia entry") for k in INERTIA_KEYS},
    # MJCF (its <body>, <joint> and <inertial> attributes; URDF's elements have other names)
    ("body", "pos"): (MAX_LENGTH, "m", "a position"),
    ("joint", "pos"): (MAX_LENGTH, "m", "a position"),
    ("inertial", "pos"): (MAX_LENGTH, "m", "a position"),
    ("body", "quat"): (MAX_AXIS, "", "a quaternion entry"),
    ("inertial", "quat"): (MAX_AXIS, "", "a quaternion entry"),
    ("body", "axisangle"): (MAX_ANGLE, "", "an axis-angle entry"),
    ("body", "euler"): (MAX_ANGLE, "", "an angle"),
    ("inertial", "euler"): (MAX_ANGLE, "", "an angle"),
    ("joint", "axis"): (MAX_AXIS, "", "an axis entry"),
    ("inertial", "mass"): (MAX_MASS, "kg", "a mass"),
    ("inertial", "diaginertia"): (MAX_INERTIA, "kg m^2", "an inertia entry"),
    ("inertial", "fullinertia"): (MAX_INERTIA, "kg m^2", "an inertia entry"),
}

URDF_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
MOVING_KINDS = ("revolute", "continuous", "prismatic")

#: Numeric attributes of URDF elements, and how many numbers each holds.
_NUMERIC = {
    "origin": {"xyz": 3, "rpy": 3},
    "axis": {"xyz": 3},
    "mass": {"value": 1},
    "inertia": {k: 1 for k in INERTIA_KEYS},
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


@dataclass
class Node:
    """An XML element with the line it starts on."""

    tag: str
    attrib: dict[str, str]
    line: int
    parent: "Node | None" = None
    children: list["Node"] = field(default_factory=list)
    #: attribute → the first tab, newline or carriage return written literally in its value
    #: (XML turns those into spaces before anyone sees them; urdfdom does not).
    raw_space: dict[str, str] = field(default_factory=dict)
    end_offset: int = -1  # the byte offset of its end tag in the file (parser_text inserts there)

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
        raise ModelError(f"{path}: no such file")
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ModelError(f"{path}: {size} bytes, over the limit of {MAX_FILE_BYTES} for a robot file")
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ModelError(f"{path}: cannot be read ({err})") from err


#: A start tag's attributes as written, to see the whitespace XML normalises away.
_START_TAG = re.compile(rb"""<[^\s/>]+((?:\s+[^\s=/>]+\s*=\s*(?:"[^"]*"|'[^']*'))*)\s*/?>""")
_RAW_ATTRIBUTE = re.compile(rb"""([^\s=/>]+)\s*=\s*(?:"([^"]*)"|'([^']*)')""")


def parse_xml(text: str, path: Path) -> Node:
    """Parse with expat, keeping line numbers; refuse DOCTYPE and entity declarations."""
    parser = xml.parsers.expat.ParserCreate()
    data = text.encode("utf-8")  # what expat's byte offsets count (a str is parsed as UTF-8)
    root: list[Node] = []
    stack: list[Node] = []

    def start(tag, attrib):
        node = Node(tag, dict(attrib), parser.CurrentLineNumber, stack[-1] if stack else None)
        if tag in _NUMERIC:
            node.raw_space = _raw_space(data, parser.CurrentByteIndex)
        (stack[-1].children if stack else root).append(node)
        stack.append(node)

    def end(tag):
        stack.pop().end_offset = parser.CurrentByteIndex

    def refuse(what):
        def handler(*args):
            raise ModelError(f"{path}:{parser.CurrentLineNumber}: {what} is refused "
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
        raise ModelError(f"{path}:{err.lineno}: not well-formed XML ({xml.parsers.expat.errors.messages[err.code]})") from err
    if not root or root[0].tag not in ("robot", "mujoco"):
        raise ModelError(f"{path}: the top element is <{shown(root[0].tag) if root else ''}>, not <robot> (URDF) "
                         "or <mujoco> (MJCF)")
    return root[0]


def _raw_space(data: bytes, offset: int) -> dict[str, str]:
    """Attribute → the first tab, newline or carriage return its value holds as written."""
    match = _START_TAG.match(data, offset)
    if match is None:
        return {}
    found = {}
    for key, double, single in _RAW_ATTRIBUTE.findall(match.group(1)):
        value = double or single
        odd = next((c for c in (b"\t", b"\n", b"\r") if c in value), None)
        if odd is not None:
            found[key.decode("utf-8", "replace")] = odd.decode()
    return found


def shown(text: str, limit: int = 60) -> str:
    """``text`` safe for a terminal line: control and invisible characters escaped, cut at ``limit``."""
    visible = "".join(c if c.isprintable() and c not in "\u200e\u200f\u202a\u202b\u202c\u202d\u202e"
                    else f"\\x{ord(c):02x}" if ord(c) < 0x100 else f"\\u{ord(c):04x}" for c in text)
    return visible if len(visible) <= limit else visible[:limit] + "..."


def is_mjcf(root: Node) -> bool:
    """Whether the file is MuJoCo's MJCF (top element ``<mujoco>``) rather than URDF."""
    return root.tag == "mujoco"


def check_structure(root: Node, path: Path) -> None:
    """Everything the file must satisfy before Pinocchio sees it."""
    if is_mjcf(root):
        _check_mjcf(root, path)
        return
    if not root.attrib.get("name"):
        raise ModelError(f"{path}:{root.line}: <robot> has no name attribute (URDF requires one)")
    _check_xacro(root, path)
    _check_numbers(root, path)
    links = root.findall("link")
    joints = root.findall("joint")
    if len(joints) > MAX_JOINTS:
        raise ModelError(f"{path}: {len(joints)} joints, over the limit of {MAX_JOINTS}")
    link_names = _unique_names(links, "link", path) | ({"world"} if _needs_world(root) else set())  # parser_text
    _unique_names(joints, "joint", path)
    for link in links:
        _check_inertial(link, path)
    parent_of: dict[str, Node] = {}
    children: dict[str, list[str]] = {name: [] for name in link_names}
    for joint in joints:
        name = joint.attrib["name"]
        kind = joint.attrib.get("type", "")
        if name == "universe" and kind != "fixed":
            raise ModelError(f"{path}:{joint.line}: a {shown(kind)} joint named 'universe': Pinocchio gives that name to "
                             "the world's joint, so the two would be confused; rename the joint")
        if kind not in URDF_JOINT_TYPES:
            raise ModelError(f"{path}:{joint.line}: joint '{shown(name)}' has unknown type '{shown(kind)}' "
                             f"(URDF types: {', '.join(URDF_JOINT_TYPES)})")
        _check_joint_elements(joint, path)
        ends = {}
        for end in ("parent", "child"):
            node = joint.find(end)
            link = node.attrib.get("link") if node is not None else None
            if link is None:
                raise ModelError(f"{path}:{(node or joint).line}: joint '{shown(name)}' has no <{end} link=...>: "
                                 f"a joint names its {end} link")
            if link not in link_names:
                raise ModelError(f"{path}:{node.line}: joint '{shown(name)}' names unknown {end} link '{shown(link)}'"
                                 + _look_alike(link, link_names))
            ends[end] = link
        if ends["child"] in parent_of:
            first = parent_of[ends["child"]].attrib["name"]
            raise ModelError(f"{path}:{joint.line}: link '{ends['child']}' has two parent joints, "
                             f"'{first}' and '{name}'")
        parent_of[ends["child"]] = joint
        children[ends["parent"]].append(ends["child"])
    roots = [name for name in link_names if name not in parent_of]
    if len(roots) != 1:
        if not roots:
            raise ModelError(f"{path}: no root link: the joints form a cycle")
        raise ModelError(f"{path}: several root links ({', '.join(roots)}); a URDF has exactly one")
    reached, todo = set(), [roots[0]]
    while todo:
        link = todo.pop()
        reached.add(link)
        todo.extend(c for c in children[link] if c not in reached)
    unreached = [name for name in link_names if name not in reached]
    if unreached:
        raise ModelError(f"{path}: links {', '.join(unreached)} are not reachable from the root "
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
    zero; the joint count is within :data:`MAX_JOINTS`. (MuJoCo's compiler reads the rest,
    mjcf.py; ``<include>`` files are read by it, not checked here.)"""
    joints = [node for node in root.iter() if node.tag in ("joint", "freejoint") and node.parent is not None
              and node.parent.tag == "body"]
    if len(joints) > MAX_JOINTS:
        raise ModelError(f"{path}: {len(joints)} joints, over the limit of {MAX_JOINTS}")
    for node in root.iter():
        if node.parent is None or (node.tag == "joint" and node.parent.tag != "body"):
            continue
        for key, count in _MJCF_NUMERIC.get(node.tag, {}).items():
            if key in node.attrib:
                _check_number_list(node, key, count, path,
                                   f"of <{node.parent.tag} name='{shown(node.parent.attrib.get('name', '?'))}'>"
                                   if node.tag == "inertial" else f"'{shown(node.attrib.get('name', '?'))}'",
                                   any_space=True)
    for node in joints:
        if node.tag == "joint" and node.attrib.get("type", "hinge") in ("hinge", "slide") and "axis" in node.attrib:
            axis = np.array([float(v) for v in node.attrib["axis"].split()])
            if not np.linalg.norm(axis) > 1e-12:
                raise ModelError(f"{path}:{node.line}: joint '{node.attrib.get('name', '?')}' has a zero axis "
                                 f"'{node.attrib['axis']}'")


def _check_number_list(node: Node, key: str, count: int, path: Path, owner: str,
                       any_space: bool = False) -> list[float]:
    """The ``count`` numbers of ``node``'s attribute ``key``, refused unless each matches
    :data:`NUMBER` and is finite, and (unless ``any_space``, for MJCF) they are separated
    by spaces alone; then within :data:`_BOUNDS` where the attribute has a bound."""
    raw = node.attrib[key]
    where = f"{path}:{node.line}: <{node.tag}> {key}='{shown(raw)}' {owner}"
    if not any_space:
        odd = node.raw_space.get(key) or next((c for c in raw if c.isspace() and c != " "), None)
        if odd is not None:
            raise ModelError(f"{where}: holds {_character(odd)}: separate numbers with spaces")
    words = raw.split() if any_space else [w for w in raw.split(" ") if w]
    if not any_space and count == 1 and len(words) == 1 and raw.endswith(" "):
        raise ModelError(f"{where}: a space after the number, which urdfdom does not read: remove it")
    if len(words) != count:
        raise ModelError(f"{where} needs {count} number{'s' if count > 1 else ''}")
    values = []
    for word in words:
        values.append(_number(word, where))
    bound = _BOUNDS.get((node.tag, key))
    if bound is not None:
        _check_bound(node, key, words, values, bound, where)
    return values


def _number(word: str, where: str) -> float:
    if NUMBER.fullmatch(word):
        value = float(word)
        if not math.isfinite(value):
            raise ModelError(f"{where}: '{word}' is not finite (beyond the range of a double)")
        return value
    try:
        value = float(word)
    except ValueError:
        odd = next((c for c in word if not (c.isascii() and c.isprintable())), None)
        why = f" ({_character(odd)} has no place in one)" if odd is not None else ""
        raise ModelError(f"{where}: '{shown(word)}' is not a number{why}") from None
    if not math.isfinite(value):
        raise ModelError(f"{where}: '{shown(word)}' is not finite")
    odd = next((c for c in word if c not in "0123456789+-.eE"), None)
    why = f"{_character(odd)} has no place in one" if odd is not None else "the parts are out of order"
    raise ModelError(f"{where}: '{shown(word)}' is not a number as URDF writes them: {why} "
                     "([+-]digits[.digits][e[+-]digits], in ASCII digits)")


def _character(c: str) -> str:
    """A character in words: ``'_'``, ``a tab``, ``U+0661 (ARABIC-INDIC DIGIT ONE)``."""
    names = {"\t": "a tab", "\n": "a line break", "\r": "a carriage return", " ": "a space"}
    if c in names:
        return names[c]
    if c.isascii() and c.isprintable():
        return f"'{c}'"
    return f"U+{ord(c):04X} ({unicodedata.name(c, 'unnamed')})"


def _amount(x: float) -> str:
    """``1e3`` and ``1e6`` as this module's documentation writes them."""
    return f"{x:.0e}".replace("e+0", "e").replace("e+", "e")


def _check_bound(node: Node, key: str, words: list[str], values: list[float], bound, where: str) -> None:
    limit, unit, what = bound
    units = f" {unit}" if unit else ""
    if what == "a mass" and values[0] < 0.0:
        raise ModelError(f"{where}: negative mass; a mass is at least 0 (and at most {_amount(limit)} kg)")
    if what == "a mass" and values[0] > limit:
        raise ModelError(f"{where}: {words[0]} is out of range: a mass must be within 0 and {_amount(limit)} kg "
                         "(see docs/validation.md)")
    for word, value in zip(words, values):
        if abs(value) > limit:
            raise ModelError(f"{where}: {word} is out of range: {what} must be within ±{_amount(limit)}{units} "
                             "(see docs/validation.md)")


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
            raise ModelError(f"{path}:{axis_node.line}: joint '{name}' has a zero axis "
                             f"'{axis_node.attrib.get('xyz')}'")


def check_bodies(chain, path: Path, root: Node | None = None) -> None:
    """The merged bodies the generator uses: mass ≥ 0 and a positive semi-definite
    inertia (errors); zero mass and a broken triangle inequality (warnings). Each message
    names the URDF links (or MJCF bodies) of the body, with their lines, where ``root`` is
    given and the chain records them (``Link.urdf_links``)."""
    _check_some_inertia(chain, path)
    lines = _body_lines(root)
    mjcf = root is not None and is_mjcf(root)
    for link in chain.links:
        names = tuple(getattr(link, "urdf_links", ()) or ())
        where = _body_words(link.joint, names, lines, path)
        subject = f"{where}:" if len(names) > 1 else where  # "links a, b, merged into ...: it has"
        if not link.mass >= 0.0:
            raise ModelError(f"{subject} has negative mass {link.mass}")
        inertia = np.array(link.inertia_com)
        moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
        if _not_positive_semi_definite(moments):
            culprit = _non_physical_link(root, names, path)
            if culprit:
                raise ModelError(f"{culprit}, so the body moved by joint '{shown(link.joint)}' is not either")
            raise ModelError(f"{subject} has an inertia that is not positive semi-definite "
                             f"(principal moments {', '.join(f'{m:.6g}' for m in moments)})")
        if link.mass == 0.0 and (names or not mjcf):  # an MJCF body's inner joints carry no body of their own
            if len(names) > 1:
                warnings.warn(f"{where}, all have zero mass (no <inertial>, or mass 0)", stacklevel=3)
            else:
                warnings.warn(f"{where} has zero mass (no <inertial>, or mass 0)", stacklevel=3)
        a, b, c = sorted(moments)
        if _breaks_triangle(moments) and (root is None or is_mjcf(root)):  # a URDF's: each link's own, below
            warnings.warn(f"{where}: its principal moments {a:.6g}, {b:.6g}, {c:.6g} break the "
                          "triangle inequality (no rigid body has such an inertia)", stacklevel=3)
    if root is not None and not is_mjcf(root):
        _warn_impossible_link_inertias(chain, root, path)


def _breaks_triangle(moments) -> bool:
    """Whether principal moments break ``a + b ≥ c`` beyond round-off."""
    a, b, c = sorted(float(m) for m in moments)
    return c > a + b + 1e-9 * max(1e-12, abs(c))


def _warn_impossible_link_inertias(chain, root: Node, path: Path) -> None:
    """One warning per URDF link, on the chain or off it, whose own ``<inertia>`` breaks the
    triangle inequality: no rigid body has such moments (Drake rewrites them, MuJoCo's
    compiler refuses them), but Pinocchio takes them as written and so does the generator."""
    moved_by = {name: link.joint for link in chain.links for name in (getattr(link, "urdf_links", ()) or ())}
    for link in root.findall("link"):
        inertia, moments = _own_inertia(link)
        if inertia is not None and moments.min() >= 0.0 and _breaks_triangle(moments):
            name = link.attrib.get("name", "")
            joint = moved_by.get(name)
            where = f"moved by joint '{shown(joint)}'" if joint else "not moved by the chain"
            a, b, c = sorted(moments)
            warnings.warn(f"{path}:{inertia.line}: the <inertia> of link '{shown(name)}' ({where}) has principal "
                          f"moments {a:.6g}, {b:.6g}, {c:.6g}, which break the triangle inequality (no rigid body "
                          "has them); used as written", stacklevel=4)


def _own_inertia(link: Node | None) -> tuple[Node | None, np.ndarray]:
    """A URDF link's ``<inertia>`` element and its principal moments (None where it has none
    that reads)."""
    inertial = link.find("inertial") if link is not None else None
    inertia = inertial.find("inertia") if inertial is not None else None
    if inertia is None:
        return None, np.zeros(3)
    try:
        e = {k: float(inertia.attrib[k]) for k in INERTIA_KEYS}
    except (KeyError, ValueError):
        return None, np.zeros(3)
    matrix = np.array([[e["ixx"], e["ixy"], e["ixz"]], [e["ixy"], e["iyy"], e["iyz"]], [e["ixz"], e["iyz"], e["izz"]]])
    return inertia, np.linalg.eigvalsh(matrix)


def _not_positive_semi_definite(moments: np.ndarray) -> bool:
    """Principal moments below zero beyond round-off."""
    return bool(moments.min() < -1e-9 * max(1e-12, float(np.abs(moments).max())))


def _check_some_inertia(chain, path: Path) -> None:
    """A file whose moving links have no mass at all describes kinematics only (ROS-Industrial's
    support packages, older franka_description): said first, rather than the first joint
    whose D is zero, which sends the user looking for one bad link."""
    bodies = [(link.mass, link.inertia_com) for link in chain.links]
    if chain.base is not None:
        bodies.append((chain.base.mass, chain.base.inertia_com))
    if all(mass == 0.0 and not any(any(row) for row in inertia) for mass, inertia in bodies):
        raise ModelError(
            f"{path}: no moving link has a mass or an inertia (no <inertial>): the file describes the robot's "
            "kinematics only, and operational-space dynamics need each link's mass, centre of mass and inertia. "
            "They usually come with the robot's simulation description (a *_description or *_gazebo package "
            "with <inertial> elements, the maker's MuJoCo or Drake model), or from its CAD model")


#: At most this many links are named in one message about a merged body.
_NAMED_LINKS = 6


def _body_lines(root: Node | None) -> dict[str, int]:
    """URDF link (or MJCF body) name → the line it starts on."""
    if root is None:
        return {}
    nodes = root.findall("link") if not is_mjcf(root) else [n for n in root.iter() if n.tag == "body"]
    return {n.attrib["name"]: n.line for n in nodes if "name" in n.attrib}


def _body_words(joint: str, names: tuple[str, ...], lines: dict[str, int], path: Path) -> str:
    """``robot.urdf:166: link 'wrist_2_link' (moved by joint 'wrist_2_joint')`` or, for a
    merged body, ``robot.urdf:191: links 'a' (line 191), 'b' (line 213), merged into the body
    moved by joint 'j'``."""
    joint_words = f"joint '{shown(joint)}'"
    if not names:
        return f"{path}: the body moved by {joint_words} (merged with what it carries)"
    first = lines.get(names[0])
    head = f"{path}:{first}" if first is not None else f"{path}"
    if len(names) == 1:
        return f"{head}: link '{shown(names[0])}' (moved by {joint_words})"
    listed = [f"'{shown(n)}'" + (f" (line {lines[n]})" if n in lines else "") for n in names[:_NAMED_LINKS]]
    more = f" and {len(names) - _NAMED_LINKS} more" if len(names) > _NAMED_LINKS else ""
    return f"{head}: links {', '.join(listed)}{more}, merged into the body moved by {joint_words}"


def _non_physical_link(root: Node | None, names: tuple[str, ...], path: Path) -> str:
    """The first URDF link of ``names`` whose own <inertia> is not positive semi-definite,
    in words with its line (empty where none is, or for MJCF)."""
    if root is None or is_mjcf(root):
        return ""
    by_name = {n.attrib.get("name"): n for n in root.findall("link")}
    for name in names:
        inertia, moments = _own_inertia(by_name.get(name))
        if inertia is not None and _not_positive_semi_definite(moments):
            return (f"{path}:{inertia.line}: the <inertia> of link '{shown(name)}' is not positive semi-definite "
                    f"(principal moments {', '.join(f'{m:.6g}' for m in moments)}; a rigid body's are all >= 0)")
    return ""


def _check_inertial(link: Node, path: Path) -> None:
    """An <inertial> holds a <mass value> and an <inertia> with its six entries (urdfdom
    requires them; without, Pinocchio may still return a model, without that inertia)."""
    inertial = link.find("inertial")
    if inertial is None:
        return
    name = shown(link.attrib["name"])
    mass = inertial.find("mass")
    if mass is None or "value" not in mass.attrib:
        line = (mass if mass is not None else inertial).line
        raise ModelError(f"{path}:{line}: the <inertial> of link '{name}' has no <mass value=...>: give the mass in kg, "
                         "or remove the <inertial> for a massless link")
    inertia = inertial.find("inertia")
    if inertia is None:
        raise ModelError(f"{path}:{inertial.line}: the <inertial> of link '{name}' has no <inertia>: give "
                         "<inertia ixx= ixy= ixz= iyy= iyz= izz=> in kg m^2 about the centre of mass, or remove the "
                         "<inertial> for a massless link")
    missing = [k for k in INERTIA_KEYS if k not in inertia.attrib]
    if missing:
        raise ModelError(f"{path}:{inertia.line}: the <inertia> of link '{name}' has no {', '.join(missing)}: "
                         "URDF needs all six of ixx ixy ixz iyy iyz izz")


def _check_joint_elements(joint: Node, path: Path) -> None:
    """What urdfdom requires of a joint's elements: a <limit> (with effort and velocity) on a
    revolute or prismatic joint, lower ≤ upper; <mimic joint>; <dynamics> with damping or
    friction; <safety_controller k_velocity>."""
    name = shown(joint.attrib["name"])
    kind = joint.attrib.get("type", "")
    limit = joint.find("limit")
    if limit is None and kind in ("revolute", "prismatic"):
        raise ModelError(f"{path}:{joint.line}: {kind} joint '{name}' has no <limit>: URDF requires "
                         "<limit lower= upper= effort= velocity=> on it (a revolute joint without limits is 'continuous')")
    if limit is not None:
        missing = [k for k in ("effort", "velocity") if k not in limit.attrib]
        if missing:
            raise ModelError(f"{path}:{limit.line}: the <limit> of joint '{name}' has no {' and no '.join(missing)}: "
                             "URDF requires both (the generated code does not use them; any finite value will do)")
        if float(limit.attrib["effort"]) < 0.0:  # an exporter's "no limit" (Halodi's EVE writes -1)
            warnings.warn(f"{path}:{limit.line}: the <limit> of joint '{name}' has effort {limit.attrib['effort']}: "
                          "taken as no limit (effort does not enter these dynamics)", stacklevel=4)
        if float(limit.attrib["velocity"]) < 0.0:
            raise ModelError(f"{path}:{limit.line}: the <limit> of joint '{name}' has a negative velocity "
                             f"{limit.attrib['velocity']}: it is a bound on |velocity|, at least 0")
        if kind in ("revolute", "prismatic"):
            lower, upper = (float(limit.attrib.get(k, "0")) for k in ("lower", "upper"))
            if lower > upper:
                bounds = {k: limit.attrib.get(k, "0 (the default)") for k in ("lower", "upper")}
                raise ModelError(f"{path}:{limit.line}: the <limit> of joint '{name}' has lower {bounds['lower']} "
                                 f"above upper {bounds['upper']}")
    mimic = joint.find("mimic")
    if mimic is not None and "joint" not in mimic.attrib:
        raise ModelError(f"{path}:{mimic.line}: the <mimic> of joint '{name}' names no joint=...")
    dynamics = joint.find("dynamics")
    if dynamics is not None and "damping" not in dynamics.attrib and "friction" not in dynamics.attrib:
        raise ModelError(f"{path}:{dynamics.line}: the <dynamics> of joint '{name}' has neither damping nor friction: "
                         "give one, or remove the element")
    safety = joint.find("safety_controller")
    if safety is not None and "k_velocity" not in safety.attrib:
        raise ModelError(f"{path}:{safety.line}: the <safety_controller> of joint '{name}' has no k_velocity "
                         "(URDF requires it)")


def _check_xacro(root: Node, path: Path) -> None:
    for node in root.iter():
        if node.tag.startswith("xacro:"):
            raise ModelError(f"{path}:{node.line}: <{node.tag}> is xacro, not URDF: run xacro first")
        for key, value in node.attrib.items():
            if "${" in value or "$(" in value:
                raise ModelError(f"{path}:{node.line}: {key}='{value}' of {node.owner()} is an unexpanded "
                                 "xacro expression: run xacro first")


def _check_numbers(root: Node, path: Path) -> None:
    for node in root.iter():
        for key, count in _NUMERIC.get(node.tag, {}).items():
            if key in node.attrib:
                _check_number_list(node, key, count, path, f"of {node.owner()}")


def _look_alike(name: str, names: set[str]) -> str:
    """``; a link is named 'x '`` where one of ``names`` differs from ``name`` only in case,
    spaces or invisible characters (empty otherwise)."""
    def key(text: str) -> str:
        return "".join(c for c in text if c.isprintable() and not c.isspace() and c != "\u200b").casefold()

    alike = sorted(n for n in names if n != name and key(n) == key(name))
    return f"; a link is named '{shown(alike[0])}' (case, spaces or invisible characters differ)" if alike else ""


def _unique_names(nodes: list[Node], kind: str, path: Path) -> set[str]:
    seen: dict[str, Node] = {}
    for node in nodes:
        name = node.attrib.get("name")
        if not name:
            raise ModelError(f"{path}:{node.line}: a <{kind}> without a name")
        if name in seen:
            raise ModelError(f"{path}:{node.line}: duplicate {kind} name '{name}' (first at line {seen[name].line})")
        seen[name] = node
    return set(seen)


#: A ``<limit>``'s negative effort (and the quote around it): rewritten for Pinocchio's parser,
#: which refuses it ("min_effort greater than max_effort").
_NEGATIVE_EFFORT = re.compile(r"(<limit\b[^>]*?\beffort\s*=\s*)([\"'])\s*-[^\"']*\2")


def parser_text(text: str, root: Node, path: Path) -> str:
    """The URDF text as Pinocchio's parser is given it, with what osc-codegen reads more
    kindly than urdfdom made explicit, on the same lines (every message's line stays the
    file's): a negative ``effort`` (no limit; it never enters these dynamics) becomes 0, and
    a joint whose parent is an undeclared link ``world`` (Drake's and Gazebo's convention)
    gets that link, just before ``</robot>``, so that its child is welded to the world as
    Drake does."""
    if is_mjcf(root):
        return text
    if _needs_world(root):  # first: the offsets are the file's
        data = text.encode("utf-8")
        at = root.end_offset
        if at < 0 or not data.startswith(b"</", at):
            raise ModelError(f"{path}: a joint's parent is the undeclared link 'world', and the file's <robot> "
                             "element has no end tag to declare it before: add <link name=\"world\"/>")
        text = (data[:at] + b'<link name="world"/>' + data[at:]).decode("utf-8")
    negative = [limit for joint in root.findall("joint") for limit in joint.findall("limit")
                if "effort" in limit.attrib and float(limit.attrib["effort"]) < 0.0]
    text, rewritten = _NEGATIVE_EFFORT.subn(lambda m: f"{m.group(1)}{m.group(2)}0{m.group(2)}", text)
    if rewritten < len(negative):  # one written with a character reference, say: not rewritten in place
        joint = shown(negative[0].parent.attrib.get("name", "?"))
        raise ModelError(f"{path}:{negative[0].line}: the <limit> of joint '{joint}' has a negative effort written "
                         "in a form osc-codegen cannot hand to Pinocchio's parser: write it as a plain number "
                         "(a negative effort is taken as no limit)")
    return text


def _needs_world(root: Node) -> bool:
    """Whether a joint's parent is a link named ``world`` that the file does not declare."""
    links = {link.attrib.get("name") for link in root.findall("link")}
    parents = {(j.find("parent").attrib.get("link") if j.find("parent") is not None else None)
               for j in root.findall("joint")}
    return "world" in parents and "world" not in links
