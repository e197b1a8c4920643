"""Internal frames: a Denavit–Hartenberg-like re-parametrisation of the chain.

Each body's internal frame may be turned about its joint axis ``z`` and slid
along it, ``F_i' = F_i C_i`` with ``C_i = (R_z(φ_i), d_i e_z)``: ``C_i`` commutes
with the joint's motion (a rotation about or a translation along ``z``), so the
chain's kinematics and dynamics are unchanged, only the coordinates inside it.
The choice here puts body ``i``'s ``x`` axis on the common normal of joint axes
``i`` and ``i+1`` and its origin at the normal's foot (modified DH), so that the
constant part of the next transform becomes ``R_x(α)`` (five non-zero entries,
two exact zeros per row and column) and a translation ``a e_x`` (one entry),
followed by a screw ``(R_z(θ), d e_z)`` about the next joint axis, folded into
the joint transform (``q + θ`` for a revolute joint). Nearly parallel axes
(sine of their angle below ``PARALLEL``) keep ``d = 0`` and a translation
orthogonal to the axis. The constant transforms of a generic chain go from 9 + 3
dense entries to 5 + 1. Everything is re-expressed in double precision from the
original numbers; nothing is rounded beyond that.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .model import Chain, Placement

#: Axes whose angle has a sine below this are treated as parallel (the common
#: normal's foot is then ill-conditioned; the slide stays 0).
PARALLEL = 1e-6


def _rz(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _slide_and_turn(axis_point: np.ndarray, axis: np.ndarray) -> tuple[float, float, bool]:
    """``(φ, d, parallel)`` for body ``i`` from the next joint axis (a point on it and
    its direction, in body ``i``'s frame): the common normal's foot on ``z`` is at
    ``d e_z`` and its direction at angle ``φ`` from ``x``."""
    p, u = axis_point, axis
    w = np.cross([0.0, 0.0, 1.0], u)
    sine = float(np.linalg.norm(w))
    if sine > PARALLEL:
        sigma = (p[2] * u[2] - p @ u) / (sine * sine)
        return _nearest_turn(w), _rounded(float(p[2] + sigma * u[2]), p), False
    if sine > 0.0:  # nearly parallel: x on the (well-defined) direction of z × u
        return _nearest_turn(w), 0.0, True
    # Exactly parallel: x towards the next axis, if it is off this one.
    return (_nearest_turn(p) if math.hypot(p[0], p[1]) > 0.0 else 0.0), 0.0, True


def _nearest_turn(direction: np.ndarray) -> float:
    """The turn about z that puts x on ``±direction`` (projected on the x-y plane), the
    sign that turns least: frames a URDF already lays out this way stay as they are."""
    phi = math.atan2(direction[1], direction[0])
    if phi > math.pi / 2:
        phi -= math.pi
    elif phi <= -math.pi / 2:
        phi += math.pi
    return 0.0 if abs(phi) < 1e-15 else phi


def _rounded(value: float, scale_of: np.ndarray) -> float:
    """0 where ``value`` is rounding noise next to the lengths it came from."""
    return 0.0 if abs(value) <= 1e-15 * (1.0 + float(np.abs(scale_of).max())) else value


def _rotation_x_from(u: np.ndarray) -> np.ndarray:
    """``R_x(α)`` with ``R_x(α) e_z = u`` for a unit ``u`` with ``u_x = 0``: exact zeros off the x block."""
    c, s = float(u[2]), float(-u[1])
    norm = math.hypot(c, s)
    c, s = c / norm, s / norm
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def reframe(chain: Chain) -> Chain:
    """The same chain in DH-like internal frames (see the module's docstring); a tree
    (free branches) keeps its frames: a body with two children has no one next axis."""
    if not chain.serial:
        return chain
    links = chain.links
    n = len(links)
    turns: list[tuple[float, float]] = []  # (φ_i, d_i) of C_i
    exact_normal: list[bool] = []
    for i in range(n):
        if i + 1 < n:
            R, p = links[i + 1].placement.arrays()
            phi, d, parallel = _slide_and_turn(p, R[:, 2])
        else:  # the last body: put the tip's origin on the x axis
            _, p = chain.tip_placement.arrays()
            phi = math.atan2(p[1], p[0]) if math.hypot(p[0], p[1]) > 0.0 else 0.0
            d, parallel = float(p[2]), True
        turns.append((phi, d))
        exact_normal.append(not parallel)

    new_links = []
    previous = (0.0, 0.0)  # the root frame is not turned
    for i, link in enumerate(links):
        phi, d = turns[i]
        R, p = link.placement.arrays()
        # The joint frame in the re-turned parent frame: C_{i−1}⁻¹ (R, p).
        Rp = _rz(-previous[0])
        rotation = Rp @ R
        translation = Rp @ (p - np.array([0.0, 0.0, previous[1]]))
        u = rotation[:, 2]
        if i > 0:
            # rotation = R_x(α) R_z(β) exactly in real arithmetic (x' ⟂ u); rebuild R_x(α)
            # with its zeros, and take β from what is left.
            Rx = _rotation_x_from(u)
            rest = Rx.T @ rotation
            beta = math.atan2(rest[1, 0], rest[0, 0])
            along = float(translation @ u)
            offset = translation - along * u
            if exact_normal[i - 1] and np.abs(offset[1:]).max() <= 1e-12 * (1.0 + abs(offset[0])):
                offset = np.array([float(offset[0]), 0.0, 0.0])  # on the common normal
            fixed = Placement.from_arrays(Rx, offset)
        else:
            # The first joint frame stays where the root puts it; only its screw changes.
            beta, along = 0.0, 0.0
            fixed = Placement.from_arrays(R, p)
        theta = beta + phi
        slide = _rounded(along + d, translation)
        C_rot = _rz(phi)
        com = C_rot.T @ (np.array(link.com) - np.array([0.0, 0.0, d]))
        inertia = C_rot.T @ np.array(link.inertia_com) @ C_rot
        new_links.append(replace(
            link, placement=fixed, theta=_wrap(theta), slide=slide,
            com=tuple(float(v) for v in com), inertia_com=tuple(tuple(float(v) for v in row) for row in inertia),
        ))
        previous = (phi, d)

    R, p = chain.tip_placement.arrays()
    phi, d = turns[-1]
    tip_translation = _rz(-phi) @ (p - np.array([0.0, 0.0, d]))
    tip_translation[2] = 0.0  # d is the tip's height on the last axis
    if abs(tip_translation[1]) <= 1e-12 * (1.0 + abs(tip_translation[0])):
        tip_translation[1] = 0.0  # φ points x at the tip
    tip = Placement.from_arrays(_rz(-phi) @ R, tip_translation)
    reframed = replace(chain, links=tuple(new_links), tip_placement=tip)
    return reframed if same_kinematics(chain, reframed) else chain


def tip_pose(chain: Chain, q: np.ndarray) -> np.ndarray:
    """The tip's homogeneous pose in the root frame, in numpy (for the check below)."""
    T = np.eye(4)
    for link, angle in zip(chain.links, q):
        R, p = link.placement.arrays()
        T = T @ _homogeneous(R, p) @ _homogeneous(_rz(link.theta), np.array([0.0, 0.0, link.slide]))
        motion = _homogeneous(np.eye(3), np.array([0.0, 0.0, angle])) if link.prismatic \
            else _homogeneous(_rz(angle), np.zeros(3))
        T = T @ motion
    R, p = chain.tip_placement.arrays()
    return T @ _homogeneous(R, p)


def _homogeneous(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def same_kinematics(a: Chain, b: Chain, samples: int = 4) -> bool:
    """Whether two chains put the tip at the same pose (to 1e-12 relative) at a few poses."""
    rng = np.random.default_rng(1)
    scale = 1.0 + sum(float(np.linalg.norm(link.placement.arrays()[1])) + abs(link.slide) for link in a.links)
    for _ in range(samples):
        q = rng.uniform(-np.pi, np.pi, len(a.links))
        if np.abs(tip_pose(a, q) - tip_pose(b, q)).max() > 1e-12 * scale:
            return False
    return True


def _wrap(angle: float) -> float:
    """``angle`` in (−π, π]; exactly 0 where it is 0 to rounding (no ``q + θ`` then)."""
    wrapped = math.atan2(math.sin(angle), math.cos(angle))
    return 0.0 if abs(wrapped) < 1e-15 else wrapped
