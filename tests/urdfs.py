"""Small URDFs written by the tests: random chains and deliberately odd robots."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_INERTIAL = """    <inertial>
      <origin xyz="{c}" rpy="0 0 0"/>
      <mass value="{m}"/>
      <inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/>
    </inertial>
"""


def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _inertial(rng: np.random.Generator) -> str:
    # A physical inertia: principal moments obeying the triangle inequality, rotated.
    a, b = rng.uniform(0.01, 0.1, 2)
    moments = np.array([a, b, rng.uniform(abs(a - b) + 1e-3, a + b)])
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    I = Q @ np.diag(moments) @ Q.T
    return _INERTIAL.format(c=_fmt(rng.uniform(-0.1, 0.1, 3)), m=repr(float(rng.uniform(0.5, 3.0))),
                            ixx=I[0, 0], ixy=I[0, 1], ixz=I[0, 2], iyy=I[1, 1], iyz=I[1, 2], izz=I[2, 2])


def random_chain(n: int, seed: int, kinds: tuple[str, ...] = ("revolute",), name: str = "random_chain") -> str:
    """A serial chain ``base → link1 … linkN → tip`` with random axes (aligned, negative
    and unaligned), placements, inertias and a fixed tip link; joints cycle through ``kinds``."""
    rng = np.random.default_rng(seed)
    parts = [f'<?xml version="1.0"?>\n<robot name="{name}">\n  <link name="base"/>\n']
    axes = [np.eye(3)[k % 3] * (1 if k % 2 == 0 else -1) for k in range(3)]
    for i in range(1, n + 1):
        axis = axes[i % 3] if i % 2 else rng.normal(size=3)
        parts.append(_moving_link(rng, i, "base" if i == 1 else f"link{i - 1}", kinds[(i - 1) % len(kinds)], axis))
    parts.append(_tip(rng, f"link{n}"))
    return "".join(parts)


def _moving_link(rng: np.random.Generator, i: int, parent: str, kind: str, axis: np.ndarray) -> str:
    """``link<i>`` with a random inertia, on a ``kind`` joint ``joint<i>`` about ``axis``
    at a random placement in ``parent``."""
    limit = '    <limit lower="-2.5" upper="2.5" effort="100" velocity="2"/>\n' if kind != "continuous" else ""
    return (
        f'  <link name="link{i}">\n{_inertial(rng)}  </link>\n'
        f'  <joint name="joint{i}" type="{kind}">\n'
        f'    <parent link="{parent}"/>\n    <child link="link{i}"/>\n'
        f'    <origin xyz="{_fmt(rng.uniform(-0.3, 0.3, 3))}" rpy="{_fmt(rng.uniform(-np.pi, np.pi, 3))}"/>\n'
        f'    <axis xyz="{_fmt(axis / np.linalg.norm(axis))}"/>\n{limit}  </joint>\n'
    )


def _tip(rng: np.random.Generator, parent: str) -> str:
    """The fixed ``tip`` link with a random inertia on ``parent``, and the end of the file."""
    return (
        f'  <link name="tip">\n{_inertial(rng)}  </link>\n'
        f'  <joint name="tip_joint" type="fixed">\n    <parent link="{parent}"/>\n    <child link="tip"/>\n'
        f'    <origin xyz="0.05 0.02 0.1" rpy="0.3 -0.2 0.1"/>\n  </joint>\n'
        "</robot>\n"
    )


def with_branch(chain: str, kind: str = "continuous") -> str:
    """``chain`` plus a side link on link1 through a joint of ``kind`` (off the chain to the tip)."""
    branch = (
        '  <link name="side"><inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="2.0"/>'
        '<inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial></link>\n'
        f'  <joint name="side_joint" type="{kind}"><parent link="link1"/><child link="side"/>'
        '<origin xyz="0 0.2 0" rpy="0 0 0"/><axis xyz="1 0 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n'
    )
    return chain.replace("</robot>\n", branch + "</robot>\n")


def random_tree(n: int, seed: int, kinds: tuple[str, ...] = ("revolute",), name: str = "random_tree",
                floating_root: bool = False, path: int = 6) -> str:
    """A tree of ``n`` moving links: ``link1 … link<path>`` a chain to the tip, each further
    link hung on a random earlier one (so Pinocchio's depth-first order interleaves the
    branches with the chain), with random axes, placements and inertias. With
    ``floating_root``, a ``world`` link holds the base through a URDF ``floating`` joint."""
    rng = np.random.default_rng(seed)
    parts = [f'<?xml version="1.0"?>\n<robot name="{name}">\n']
    if floating_root:
        parts.append('  <link name="world"/>\n')
        parts.append('  <joint name="base_free" type="floating">\n    <parent link="world"/>\n'
                     '    <child link="base"/>\n  </joint>\n')
        parts.append(f'  <link name="base">\n{_inertial(rng)}  </link>\n')
    else:
        parts.append('  <link name="base"/>\n')
    for i in range(1, n + 1):
        parent = "base" if i == 1 else f"link{i - 1 if i <= path else rng.integers(1, i)}"
        axis = rng.normal(size=3) if i % 2 else np.eye(3)[i % 3]
        parts.append(_moving_link(rng, i, parent, kinds[(i - 1) % len(kinds)], axis))
    parts.append(_tip(rng, f"link{path}"))
    return "".join(parts)


def mjcf_from_urdf(urdf_text: str, path) -> None:
    """Write the MJCF that MuJoCo's own URDF importer makes of ``urdf_text`` (meshes
    dropped, fixed links kept as bodies so that their frames survive) to ``path``."""
    import re

    import mujoco

    text = re.sub(r"<visual>.*?</visual>|<collision>.*?</collision>", "", urdf_text, flags=re.S)
    text = text.replace("</robot>", '<mujoco><compiler fusestatic="false" discardvisual="false" '
                        'balanceinertia="false"/></mujoco></robot>')
    mujoco.mj_saveLastXML(str(path), mujoco.MjModel.from_xml_string(text))


FLOATING_MJCF = """<mujoco model="floating_arm">
  <compiler angle="radian"/>
  <worldbody>
    <body name="torso" pos="0 0 0.5">
      <freejoint name="free"/>
      <inertial pos="0.01 0 0" mass="8" diaginertia="0.2 0.3 0.25"/>
      <body name="upper" pos="0.1 0 0.2" quat="0.9 0.1 0.3 0.2">
        <joint name="shoulder" type="hinge" axis="0.2 1 0.1" range="-2 2"/>
        <inertial pos="0 0 0.15" mass="2" diaginertia="0.03 0.03 0.004"/>
        <body name="lower" pos="0 0 0.3">
          <joint name="slide" type="slide" axis="0 0 1" range="-0.1 0.1"/>
          <inertial pos="0 0.02 0.1" quat="1 0.2 0 0" mass="1.2" diaginertia="0.01 0.012 0.003"/>
          <body name="wrist" pos="0 0 0.25">
            <joint name="wrist" type="hinge" axis="1 0 0" range="-2 2"/>
            <inertial pos="0.03 0 0.04" mass="0.6" diaginertia="0.002 0.003 0.0025"/>
            <site name="tool" pos="0 0.01 0.08"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


# ---------------------------------------------------------------------------
# Ill-conditioned robots: masses and inertias spread over many orders of magnitude, where a
# careless choice of frames or order of operations loses digits that Pinocchio keeps. They
# are checked against a 40-digit reference (osc_codegen.reference.assemble_precise).


def serial_urdf(name: str, bodies: list[dict], tip_xyz: tuple[float, float, float]) -> str:
    """A serial chain ``base → link1 … linkN → tip`` from ``bodies``: each a dict with the
    joint's ``xyz`` (and ``rpy``), ``axis`` and ``kind``, and the link's ``mass``, ``com``
    and principal ``inertia`` (zero allowed: a point mass); ``tip`` is a massless frame."""
    parts = [f'<?xml version="1.0"?>\n<robot name="{name}">\n  <link name="base"/>\n']
    for i, b in enumerate(bodies, start=1):
        ixx, iyy, izz = b.get("inertia", (0.0, 0.0, 0.0))
        inertial = _INERTIAL.format(c=_fmt(b.get("com", (0.0, 0.0, 0.0))), m=repr(float(b["mass"])),
                                    ixx=repr(ixx), ixy="0", ixz="0", iyy=repr(iyy), iyz="0", izz=repr(izz))
        kind = b.get("kind", "revolute")
        limit = '    <limit lower="-2.5" upper="2.5" effort="100" velocity="2"/>\n' if kind == "revolute" else ""
        parts.append(
            f'  <link name="link{i}">\n{inertial}  </link>\n'
            f'  <joint name="joint{i}" type="{kind}">\n'
            f'    <parent link="{"base" if i == 1 else f"link{i - 1}"}"/>\n    <child link="link{i}"/>\n'
            f'    <origin xyz="{_fmt(b["xyz"])}" rpy="{_fmt(b.get("rpy", (0.0, 0.0, 0.0)))}"/>\n'
            f'    <axis xyz="{_fmt(b["axis"])}"/>\n{limit}  </joint>\n')
    parts.append(f'  <link name="tip"/>\n  <joint name="tip_joint" type="fixed">\n'
                 f'    <parent link="link{len(bodies)}"/>\n    <child link="tip"/>\n'
                 f'    <origin xyz="{_fmt(tip_xyz)}" rpy="0 0 0"/>\n  </joint>\n</robot>\n')
    return "".join(parts)


_Y, _Z, _X = (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)

#: name → (bodies, tip position in the last link, task): see serial_urdf.
ILL_CONDITIONED: dict[str, tuple[list[dict], tuple[float, float, float], str]] = {
    # Every link a point mass (no rotational inertia at all), off its joint's axis.
    "point_masses": ([{"xyz": (0.0, 0.0, 0.1), "axis": _Z, "mass": 3.0, "com": (0.05, 0.02, 0.1)},
                      {"xyz": (0.0, 0.0, 0.2), "axis": _Y, "mass": 2.0, "com": (0.25, 0.0, 0.03)},
                      {"xyz": (0.3, 0.0, 0.0), "axis": _Y, "mass": 1.5, "com": (0.2, 0.01, 0.0)},
                      {"xyz": (0.3, 0.0, 0.0), "axis": _X, "mass": 0.8, "com": (0.05, 0.04, 0.02)},
                      {"xyz": (0.1, 0.0, 0.0), "axis": _Y, "mass": 0.5, "com": (0.06, 0.0, 0.03)},
                      {"xyz": (0.08, 0.0, 0.0), "axis": _X, "mass": 0.2, "com": (0.03, 0.02, 0.01)}],
                     (0.05, 0.01, 0.0), "all"),
    # A 40 kg base link beside 2 g distal links with inertias of 1e-9 kg m^2 (mass ratio 2e4).
    "heavy_base_tiny_tip": ([{"xyz": (0.0, 0.0, 0.3), "axis": _Z, "mass": 40.0, "com": (0.05, 0.0, 0.2),
                              "inertia": (0.8, 0.9, 0.5)},
                             {"xyz": (0.1, 0.0, 0.5), "axis": _Y, "mass": 1.0, "com": (0.15, 0.0, 0.0),
                              "inertia": (1e-3, 4e-3, 4e-3)},
                             {"xyz": (0.3, 0.0, 0.0), "axis": _Y, "mass": 0.002, "com": (0.01, 0.0, 0.0),
                              "inertia": (1e-9, 2e-9, 2e-9)},
                             {"xyz": (0.02, 0.0, 0.0), "axis": _X, "mass": 0.002, "com": (0.008, 0.002, 0.0),
                              "inertia": (1e-9, 1.5e-9, 2e-9)},
                             {"xyz": (0.015, 0.0, 0.0), "axis": _Z, "mass": 0.002, "com": (0.006, 0.0, 0.001),
                              "inertia": (1e-9, 1e-9, 1.5e-9)}],
                            (0.012, 0.0, 0.0), "position"),
    # A 2.4 m arm of 5 kg links ending in a 1 g, 1 mm fingertip.
    "millimetre_fingertip": ([{"xyz": (0.0, 0.0, 0.2), "axis": _Z, "mass": 5.0, "com": (0.0, 0.0, 0.1),
                               "inertia": (0.05, 0.05, 0.01)},
                              {"xyz": (0.0, 0.0, 0.2), "axis": _Y, "mass": 5.0, "com": (0.5, 0.0, 0.0),
                               "inertia": (0.01, 0.4, 0.4)},
                              {"xyz": (1.0, 0.0, 0.0), "axis": _Y, "mass": 4.0, "com": (0.5, 0.0, 0.0),
                               "inertia": (0.01, 0.35, 0.35)},
                              {"xyz": (1.0, 0.0, 0.0), "axis": _X, "mass": 1.0, "com": (0.1, 0.0, 0.0),
                               "inertia": (2e-3, 3e-3, 3e-3)},
                              {"xyz": (0.2, 0.0, 0.0), "axis": _Y, "mass": 0.001, "com": (0.0005, 0.0, 0.0),
                               "inertia": (1e-10, 1e-10, 1e-10)}],
                             (0.001, 0.0, 0.0), "position"),
    # Ginger's structure: a heavy trunk, point-mass arm links, and a 4 g finger whose axis is
    # 1.4e-4 rad off the wrist's and 0.12 m from it (their common normal lies 836 m away).
    "ginger_like": ([{"xyz": (0.0, 0.0, 0.4), "axis": _Y, "mass": 37.5, "com": (0.0, 0.05, 0.27),
                      "inertia": (1.7e-5, 0.21, 0.21), "kind": "continuous"},
                     {"xyz": (0.0, 0.0, 0.46), "axis": _Z, "mass": 0.36, "com": (0.0, 0.02, 0.01),
                      "inertia": (0.0, 8e-4, 8e-4), "kind": "continuous"},
                     {"xyz": (0.0, 0.0, 0.05), "axis": _Y, "mass": 18.0, "com": (0.0, 0.0, 0.18),
                      "inertia": (0.058, 0.2, 0.24), "kind": "continuous"},
                     {"xyz": (0.0, 0.2, 0.25), "axis": _X, "mass": 0.27, "com": (0.0, 0.05, -0.02),
                      "kind": "continuous"},
                     {"xyz": (0.0, 0.05, -0.22), "axis": _Z, "mass": 0.18, "com": (0.02, 0.0, -0.1),
                      "kind": "continuous"},
                     {"xyz": (0.0, 0.0, -0.21), "axis": _X, "mass": 0.034, "com": (0.01, 0.0, -0.05),
                      "kind": "continuous"},
                     {"xyz": (0.0, 0.0, -0.05), "axis": _Z, "mass": 0.082, "com": (-0.0048, -0.0999, 0.0029),
                      "inertia": (4.9e-5, 1.4e-4, 1.8e-4), "kind": "continuous"},
                     {"xyz": (0.00327, -0.1164, 0.0255), "axis": (0.0, 0.000139239466279231, -0.999999990306185),
                      "mass": 0.0042, "com": (0.006, -0.003, 0.0), "inertia": (5e-9, 1.2e-8, 1.65e-8),
                      "kind": "continuous"},
                     {"xyz": (0.02, 0.0, 0.0), "axis": _Z, "mass": 0.004, "com": (0.008, 0.0, 0.0),
                      "inertia": (1e-9, 5.9e-9, 5.9e-9), "kind": "continuous"},
                     {"xyz": (0.018, 0.0, 0.0), "axis": _Z, "mass": 0.0023, "com": (0.007, 0.0, 0.0),
                      "kind": "continuous"}],
                    (0.015, 0.0, 0.0), "position"),
}


def ill_conditioned(name: str) -> tuple[str, str]:
    """The URDF text of ``ILL_CONDITIONED[name]`` and its task."""
    bodies, tip, task = ILL_CONDITIONED[name]
    return serial_urdf(name, bodies, tip), task


@dataclass(frozen=True)
class SameRobot:
    """One robot written twice: ``mjcf`` with three hinges in one body, ``urdf`` with the
    same joints in a chain of two massless links (the tool frame named ``tool`` in both)."""

    mjcf: str
    urdf: str


def _urdf_joint(name: str, parent: str, child: str, xyz: str, axis: str) -> str:
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}"/><axis xyz="{axis}"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>\n')


def _urdf_inertial(xyz: str, mass: str, ixx: str, iyy: str, izz: str) -> str:
    return (f'<inertial><origin xyz="{xyz}"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial>')


MULTI_JOINT_BODY = SameRobot(
    mjcf="""<mujoco model="body">
  <compiler angle="radian" autolimits="true"/>
  <worldbody>
    <body name="upper" pos="0 0 0.3">
      <joint name="a" axis="0 1 0" range="-2 2"/>
      <joint name="b" axis="1 0 0" range="-2 2"/>
      <joint name="c" axis="0 0 1" range="-2 2"/>
      <inertial pos="0 0 0.15" mass="2" diaginertia="0.03 0.03 0.004"/>
      <body name="fore" pos="0 0 0.3">
        <joint name="d" axis="0 1 0" range="-2 2"/>
        <inertial pos="0 0 0.1" mass="1" diaginertia="0.01 0.01 0.002"/>
        <site name="tool" pos="0 0 0.2"/>
      </body>
    </body>
  </worldbody>
</mujoco>
""",
    urdf='<robot name="body">\n<link name="base"/>\n'
         + _urdf_joint("a", "base", "a_link", "0 0 0.3", "0 1 0") + '<link name="a_link"/>\n'
         + _urdf_joint("b", "a_link", "b_link", "0 0 0", "1 0 0") + '<link name="b_link"/>\n'
         + _urdf_joint("c", "b_link", "upper", "0 0 0", "0 0 1")
         + f'<link name="upper">{_urdf_inertial("0 0 0.15", "2", "0.03", "0.03", "0.004")}</link>\n'
         + _urdf_joint("d", "upper", "fore", "0 0 0.3", "0 1 0")
         + f'<link name="fore">{_urdf_inertial("0 0 0.1", "1", "0.01", "0.01", "0.002")}</link>\n'
         + '<joint name="tool_joint" type="fixed"><parent link="fore"/><child link="tool"/>'
           '<origin xyz="0 0 0.2"/></joint>\n<link name="tool"/>\n</robot>\n',
)
