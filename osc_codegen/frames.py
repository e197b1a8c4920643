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
import random
from dataclasses import replace

from . import arith
from .arith import Vector3
from .model import Chain, Placement, exact_rotation, exact_tensor, exact_vector

#: Axes whose angle has a sine below this are treated as parallel (the common
#: normal's foot is then ill-conditioned; the slide stays 0).
PARALLEL = 1e-6

#: A common normal whose foot lies farther along the axis than this many times the body's
#: size (the larger of its centre of mass's and the next joint's distance from its origin) is
#: not used: the slide would re-express the body's inertia, and everything beyond it, about a
#: point far from any mass, where ``m d²`` swamps small inertias and cancels in the sweeps.
#: The error grows as (|d| / size)²: two axes 1.4e-4 rad apart and 0.12 m off meet 836 m
#: away, 7,000 sizes, and Λ loses seven digits (tests/urdfs.py, ``ginger_like``); at 10 sizes
#: it loses one or two, at 3 none. The frame is then laid out as for nearly parallel axes
#: (d = 0, the same operations). Every serial example's foot is within one size.
FAR_FOOT = 4.0

_Z = (0.0, 0.0, 1.0)


def _slide_and_turn(axis_point: Vector3, axis: Vector3, size: float) -> tuple[float, float, bool]:
    """``(φ, d, parallel)`` for body ``i`` from the next joint axis (a point on it and
    its direction, in body ``i``'s frame): the common normal's foot on ``z`` is at
    ``d e_z`` and its direction at angle ``φ`` from ``x``. ``size``: the body's size
    (see FAR_FOOT); a foot farther than FAR_FOOT times it is not used (d = 0)."""
    p, u = axis_point, axis
    w = arith.cross(_Z, u)
    sine = arith.norm(w)
    if sine > PARALLEL:
        sigma = (p[2] * u[2] - arith.dot(p, u)) / (sine * sine)
        d = _rounded(p[2] + sigma * u[2], p)
        if abs(d) <= FAR_FOOT * size:
            return _nearest_turn(w), d, False
    if sine > 0.0:  # nearly parallel, or a far foot: x on the (well-defined) direction of z × u
        return _nearest_turn(w), 0.0, True
    # Exactly parallel: x towards the next axis, if it is off this one.
    return (_nearest_turn(p) if math.hypot(p[0], p[1]) > 0.0 else 0.0), 0.0, True


def _nearest_turn(direction: Vector3) -> float:
    """The turn about z that puts x on ``±direction`` (projected on the x-y plane), the
    sign that turns least: frames a URDF already lays out this way stay as they are."""
    phi = arith.atan2(direction[1], direction[0])
    if phi > math.pi / 2:
        phi -= math.pi
    elif phi <= -math.pi / 2:
        phi += math.pi
    return 0.0 if abs(phi) < 1e-15 else phi


def _rounded(value: float, scale_of: Vector3) -> float:
    """0 where ``value`` is rounding noise next to the lengths it came from."""
    return 0.0 if abs(value) <= 1e-15 * (1.0 + arith.largest(scale_of)) else value


def _rotation_x_from(u: Vector3) -> arith.Matrix3:
    """``R_x(α)`` with ``R_x(α) e_z = u`` for a unit ``u`` with ``u_x = 0``: exact zeros off the x block."""
    c, s = u[2], -u[1]
    norm = math.hypot(c, s)
    c, s = c / norm, s / norm
    return ((1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c))


def reframe(chain: Chain) -> Chain:
    """The same chain in DH-like internal frames (see the module's docstring); a tree
    (free branches) keeps its frames: a body with two children has no one next axis, and
    nor has a chain with a ball joint.
    The new constants follow the chain's residue rule (model.RESIDUE)."""
    if not chain.serial or any(link.kind == "ball" for link in chain.links):
        return chain  # a ball joint's axes move with it: no one next axis either
    residues = chain.exact_residues
    links = chain.links
    n = len(links)
    turns: list[tuple[float, float]] = []  # (φ_i, d_i) of C_i
    exact_normal: list[bool] = []
    for i in range(n):
        if i + 1 < n:
            placement = links[i + 1].placement
            size = max(arith.norm(placement.translation), arith.norm(links[i].com))
            phi, d, parallel = _slide_and_turn(placement.translation, arith.column(placement.rotation, 2), size)
        else:  # the last body: put the tip's origin on the x axis
            p = chain.tip_placement.translation
            phi = arith.atan2(p[1], p[0]) if math.hypot(p[0], p[1]) > 0.0 else 0.0
            d, parallel = p[2], True
        turns.append((phi, d))
        exact_normal.append(not parallel)

    new_links = []
    previous = (0.0, 0.0)  # the root frame is not turned
    for i, link in enumerate(links):
        phi, d = turns[i]
        R, p = link.placement.rotation, link.placement.translation
        # The joint frame in the re-turned parent frame: C_{i−1}⁻¹ (R, p).
        Rp = arith.rotation_z(-previous[0])
        rotation = arith.product(Rp, R)
        translation = arith.apply(Rp, arith.sub(p, (0.0, 0.0, previous[1])))
        u = arith.column(rotation, 2)
        if i > 0:
            # rotation = R_x(α) R_z(β) exactly in real arithmetic (x' ⟂ u); rebuild R_x(α)
            # with its zeros, and take β from what is left.
            Rx = exact_rotation(_rotation_x_from(u), residues)
            rest = arith.product(arith.transpose(Rx), rotation)
            beta = arith.atan2(rest[1][0], rest[0][0])
            along = arith.dot(translation, u)
            offset = arith.sub(translation, arith.scale(along, u))
            if exact_normal[i - 1] and max(abs(offset[1]), abs(offset[2])) <= 1e-12 * (1.0 + abs(offset[0])):
                offset = (offset[0], 0.0, 0.0)  # on the common normal
            fixed = Placement(Rx, exact_vector(offset, residues))
        else:
            # The first joint frame stays where the root puts it; only its screw changes.
            beta, along = 0.0, 0.0
            fixed = Placement(R, p)
        theta = beta + phi
        slide = _rounded(along + d, translation)
        C_rot = arith.rotation_z(phi)
        com = arith.apply_transposed(C_rot, arith.sub(link.com, (0.0, 0.0, d)))
        inertia = arith.congruence(C_rot, link.inertia_com)
        new_links.append(replace(
            link, placement=fixed, theta=_wrap(theta), slide=slide,
            com=exact_vector(com, residues), inertia_com=exact_tensor(inertia, residues),
        ))
        previous = (phi, d)

    R, p = chain.tip_placement.rotation, chain.tip_placement.translation
    phi, d = turns[-1]
    x, y, _ = arith.apply(arith.rotation_z(-phi), arith.sub(p, (0.0, 0.0, d)))
    # d is the tip's height on the last axis; φ points x at the tip
    tip_translation = (x, 0.0 if abs(y) <= 1e-12 * (1.0 + abs(x)) else y, 0.0)
    tip = Placement(exact_rotation(arith.product(arith.rotation_z(-phi), R), residues),
                    exact_vector(tip_translation, residues))
    reframed = replace(chain, links=tuple(new_links), tip_placement=tip)
    return reframed if same_kinematics(chain, reframed) else chain


def _tip_placement_at(chain: Chain, q: list[float]) -> tuple[arith.Matrix3, arith.Vector3]:
    """The tip's pose ``(R, p)`` in the root frame at ``q`` (for the check below)."""
    R, p = arith.IDENTITY, (0.0, 0.0, 0.0)

    def then(rotation: arith.Matrix3, translation: arith.Vector3) -> None:
        nonlocal R, p
        R, p = arith.product(R, rotation), arith.add(p, arith.apply(R, translation))

    for link, angle in zip(chain.links, q):
        then(link.placement.rotation, link.placement.translation)
        then(arith.rotation_z(link.theta), (0.0, 0.0, link.slide))
        if link.prismatic:
            then(arith.IDENTITY, (0.0, 0.0, angle))
        else:
            then(arith.rotation_z(angle), (0.0, 0.0, 0.0))
    then(chain.tip_placement.rotation, chain.tip_placement.translation)
    return R, p


def same_kinematics(a: Chain, b: Chain, samples: int = 4) -> bool:
    """Whether two chains put the tip at the same pose (to 1e-12 relative) at a few poses."""
    rng = random.Random(1)
    scale = 1.0 + sum(arith.norm(link.placement.translation) + abs(link.slide) for link in a.links)
    for _ in range(samples):
        q = [rng.uniform(-math.pi, math.pi) for _ in a.links]
        (Ra, pa), (Rb, pb) = _tip_placement_at(a, q), _tip_placement_at(b, q)
        differences = [x - y for x, y in zip(arith.entries(Ra) + pa, arith.entries(Rb) + pb)]
        if arith.largest(differences) > 1e-12 * scale:
            return False
    return True


def _wrap(angle: float) -> float:
    """``angle`` in (−π, π]; exactly 0 where it is 0 to rounding (no ``q + θ`` then)."""
    wrapped = arith.atan2(arith.sin(angle), arith.cos(angle))
    return 0.0 if abs(wrapped) < 1e-15 else wrapped
