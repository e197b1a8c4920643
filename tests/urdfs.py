"""Small URDFs written by the tests: random chains and deliberately odd robots."""

from __future__ import annotations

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
