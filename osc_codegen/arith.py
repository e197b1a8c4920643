"""Reproducible arithmetic on the model's constants: 3-vectors and 3×3 matrices of Python floats.

Every number that reaches a trace (a placement, a centre of mass, an inertia, a DH-like
turn) is computed here, or by Pinocchio's and MuJoCo's compiled parsers, never by numpy.
numpy hands a matrix product (``@``, ``dot``, ``linalg.norm``) to OpenBLAS, and OpenBLAS
picks its kernel by the processor it finds at run time: the same 3×3 product then sums in
another order on another machine, a residue of an exact zero changes in its last bits, and
the generated C changes with it (docs/conventions.md, "Reproducible output"). numpy's own
transcendental functions dispatch on the processor too (its AVX-512 ``sin`` and ``cos``).

The rule, then: a model constant is made of Python float operations (each one IEEE double,
correctly rounded, never fused), in the fixed order these functions spell out, and of the
trigonometric functions below, which are correctly rounded by mpmath (pure Python integer
arithmetic) rather than taken from the C library, whose x86-64 variants (with and without
fused multiply-adds, chosen by the processor) differ in the last bit of about one argument
in 1,500. numpy arrays may come in (Pinocchio's matrices); tuples go out.
"""

from __future__ import annotations

import math
from typing import Iterable

Vector3 = tuple[float, float, float]
Matrix3 = tuple[Vector3, Vector3, Vector3]  # rows

IDENTITY: Matrix3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
EPSILON = 2.0 ** -52  # the spacing of doubles at 1


def vector(v: Iterable) -> Vector3:
    """A 3-vector of Python floats from any sequence (a numpy array included)."""
    x, y, z = (float(e) for e in v)
    return (x, y, z)


def matrix(m: Iterable) -> Matrix3:
    """A 3×3 matrix of Python floats, by rows, from any nested sequence."""
    a, b, c = (vector(row) for row in m)
    return (a, b, c)


def dot(u: Vector3, v: Vector3) -> float:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def norm(v: Vector3) -> float:
    return math.sqrt(dot(v, v))


def add(u: Vector3, v: Vector3) -> Vector3:
    return (u[0] + v[0], u[1] + v[1], u[2] + v[2])


def sub(u: Vector3, v: Vector3) -> Vector3:
    return (u[0] - v[0], u[1] - v[1], u[2] - v[2])


def scale(s: float, v: Vector3) -> Vector3:
    return (s * v[0], s * v[1], s * v[2])


def cross(u: Vector3, v: Vector3) -> Vector3:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def transpose(m: Matrix3) -> Matrix3:
    return ((m[0][0], m[1][0], m[2][0]), (m[0][1], m[1][1], m[2][1]), (m[0][2], m[1][2], m[2][2]))


def column(m: Matrix3, k: int) -> Vector3:
    return (m[0][k], m[1][k], m[2][k])


def apply(m: Matrix3, v: Vector3) -> Vector3:
    """``m v``."""
    return (dot(m[0], v), dot(m[1], v), dot(m[2], v))


def apply_transposed(m: Matrix3, v: Vector3) -> Vector3:
    """``mᵀ v``."""
    return apply(transpose(m), v)


def product(a: Matrix3, b: Matrix3) -> Matrix3:
    """``a b``."""
    columns = [column(b, k) for k in range(3)]
    r0, r1, r2 = (tuple(dot(row, c) for c in columns) for row in a)
    return (r0, r1, r2)  # type: ignore[return-value]


def chain(*factors: Matrix3) -> Matrix3:
    """The product of the factors, from the left."""
    out = factors[0]
    for f in factors[1:]:
        out = product(out, f)
    return out


def congruence(r: Matrix3, m: Matrix3) -> Matrix3:
    """``rᵀ m r``: a tensor (an inertia) given in a frame, re-expressed in the frame ``r`` turns it to."""
    return chain(transpose(r), m, r)


def column_stack(x: Vector3, y: Vector3, z: Vector3) -> Matrix3:
    return transpose((x, y, z))


def largest(values: Iterable[float]) -> float:
    """The largest magnitude (0 for none)."""
    return max((abs(v) for v in values), default=0.0)


def entries(m: Matrix3) -> tuple[float, ...]:
    return m[0] + m[1] + m[2]


# ---------------------------------------------------------------------------
# Correctly rounded trigonometry (mpmath works in integers: no libm, no processor dispatch)

_GUARD_BITS = 64


def _mp():
    import mpmath

    return mpmath


def cos(x: float) -> float:
    if x == 0.0:
        return 1.0
    mp = _mp()
    with mp.workprec(53 + _GUARD_BITS):
        return float(mp.cos(mp.mpf(x)))


def sin(x: float) -> float:
    if x == 0.0:
        return x
    mp = _mp()
    with mp.workprec(53 + _GUARD_BITS):
        return float(mp.sin(mp.mpf(x)))


def atan2(y: float, x: float) -> float:
    if y == 0.0 or x == 0.0:
        return math.atan2(y, x)  # 0, ±π/2 or ±π, signed zeros as libm: constants, not computed
    mp = _mp()
    with mp.workprec(53 + _GUARD_BITS):
        return float(mp.atan2(mp.mpf(y), mp.mpf(x)))


def rotation_z(phi: float) -> Matrix3:
    c, s = cos(phi), sin(phi)
    return ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))


def rotation_about(axis: Vector3, phi: float) -> Matrix3:
    """The turn by ``phi`` about the unit vector ``axis`` (Rodrigues: c 1 + s [a]× + (1 − c) a aᵀ);
    the identity exactly where ``phi`` is 0."""
    c, s = cos(phi), sin(phi)
    x, y, z = axis
    K = ((0.0, -z, y), (z, 0.0, -x), (-y, x, 0.0))
    r0, r1, r2 = (tuple(IDENTITY[i][j] * c + s * K[i][j] + (1.0 - c) * axis[i] * axis[j] for j in range(3))
                  for i in range(3))
    return (r0, r1, r2)  # type: ignore[return-value]


def quaternion_rotation(x: float, y: float, z: float, w: float) -> Matrix3:
    """The rotation of the unit quaternion ``w + x i + y j + z k`` (Pinocchio's order x y z w)."""
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
            (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
            (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)))


def rotation_rpy(roll: float, pitch: float, yaw: float) -> Matrix3:
    """``R_z(yaw) R_y(pitch) R_x(roll)``, URDF's and Pinocchio's roll-pitch-yaw."""
    cr, sr, cp, sp, cy, sy = cos(roll), sin(roll), cos(pitch), sin(pitch), cos(yaw), sin(yaw)
    rz = ((cy, -sy, 0.0), (sy, cy, 0.0), (0.0, 0.0, 1.0))
    ry = ((cp, 0.0, sp), (0.0, 1.0, 0.0), (-sp, 0.0, cp))
    rx = ((1.0, 0.0, 0.0), (0.0, cr, -sr), (0.0, sr, cr))
    return chain(rz, ry, rx)
