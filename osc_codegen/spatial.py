"""Spatial algebra on CasADi SX, in Featherstone's notation, angular part first.

Transforms are structured (a rotation ``E`` and a translation ``r``), never
dense 6×6 matrices; symmetric 6×6 operators (inertias, compliances) are built
from their upper triangle so that the mirrored entries are one expression.
CasADi folds ``x*0``, ``x*1`` and ``x+0`` as it goes, so the zeros of a unit
joint axis or an exact rotation cost nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Turn:
    """A rotation about coordinate axis ``k``, ``E = R_k(θ)ᵀ`` for ``σ = 1`` (``R_k(θ)``
    for ``σ = −1``), given by ``c = cos θ``, ``s = sin θ`` and the double angle
    ``c₂ = c² − s²``, ``s₂ = 2cs``. With ``(i, j)`` the other two axes in cyclic
    order, ``E`` maps ``(x_i, x_j)`` to ``(c x_i + σ s x_j, c x_j − σ s x_i)``.

    A symmetric 3×3 turned so changes in its ``i-j`` block by the double angle only,
    ``a' = m + h c₂ + σ b s₂`` with ``m, h = (a ± d)/2`` (11 operations instead of 21),
    the antisymmetric part of a general block does not change at all, and the
    ``k`` row and column turn as plane vectors."""

    axis: int
    c: ca.SX
    s: ca.SX
    c2: ca.SX
    s2: ca.SX
    half_c2: ca.SX
    half_s2: ca.SX
    sign: int = 1

    @staticmethod
    def of(axis: int, c, s, one=1.0) -> "Turn":
        """``one``: 1, or in a float build the float input 1 (see recursions'
        ``articulated_inertias``): CasADi prints ``2 x`` as ``2.*x``, a double literal, and
        ``x + x·one`` is the same sum in single precision."""
        c2, half_s2 = c * c - s * s, c * s
        return Turn(axis, c, s, c2, half_s2 + half_s2 * one, 0.5 * c2, half_s2)

    def transposed(self) -> "Turn":
        return replace(self, sign=-self.sign)

    def _plus(self, a, b):
        """``a + σ b``."""
        return a + b if self.sign > 0 else a - b

    def _minus(self, a, b):
        """``a − σ b``."""
        return a - b if self.sign > 0 else a + b

    def plane(self, x, y) -> tuple:
        """The ``(i, j)`` entries of ``E v`` from ``(v_i, v_j) = (x, y)``."""
        return self._plus(self.c * x, self.s * y), self._minus(self.c * y, self.s * x)

    def _block(self, a, b, d) -> tuple:
        """The symmetric ``i-j`` block ``[[a, b], [b, d]]`` turned: ``(a', b', d')``."""
        diff, m = a - d, 0.5 * (a + d)
        x = self._plus(diff * self.half_c2, b * self.s2)
        return m + x, self._minus(b * self.c2, diff * self.half_s2), m - x

    def symmetric(self, A: ca.SX) -> ca.SX:
        """``E A Eᵀ`` for a symmetric ``A``."""
        k, (i, j) = self.axis, self._pair()
        a, b, d = self._block(A[i, i], A[i, j], A[j, j])
        x, y = self.plane(A[i, k], A[j, k])
        out = ca.SX.zeros(3, 3)
        out[i, i], out[j, j], out[k, k] = a, d, A[k, k]
        out[i, j], out[i, k], out[j, k] = b, x, y
        out[j, i], out[k, i], out[k, j] = b, x, y
        return out

    def general(self, B: ca.SX) -> ca.SX:
        """``E B Eᵀ``: the ``i-j`` block's symmetric part turns by the double angle, its
        antisymmetric part is unchanged."""
        k, (i, j) = self.axis, self._pair()
        half_sum, half_diff = 0.5 * (B[i, j] + B[j, i]), 0.5 * (B[i, j] - B[j, i])
        a, b, d = self._block(B[i, i], half_sum, B[j, j])
        out = ca.SX.zeros(3, 3)
        out[i, i], out[j, j], out[k, k] = a, d, B[k, k]
        out[i, j], out[j, i] = b + half_diff, b - half_diff
        out[i, k], out[j, k] = self.plane(B[i, k], B[j, k])
        out[k, i], out[k, j] = self.plane(B[k, i], B[k, j])
        return out

    def _pair(self) -> tuple[int, int]:
        return (self.axis + 1) % 3, (self.axis + 2) % 3


def axis_turn(E) -> "Turn | None":
    """``E`` (numbers) as a :class:`Turn` where it is a rotation about a coordinate axis
    by an angle whose sine and cosine are both non-zero (a quarter or half turn is a
    signed permutation, already free as a matrix)."""
    E = np.asarray(E, dtype=float)
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        unit = np.zeros(3)
        unit[k] = 1.0
        if np.array_equal(E[k, :], unit) and np.array_equal(E[:, k], unit) and E[i, i] == E[j, j] \
                and E[i, j] == -E[j, i] and E[i, i] != 0.0 and E[i, j] != 0.0:
            return Turn.of(k, ca.SX(float(E[i, i])), ca.SX(float(E[i, j])))
    return None


@dataclass(frozen=True)
class Transform:
    """Plücker transform ``ᵇX_a``: ``E`` rotates a-coordinates into b-coordinates,
    ``r`` is b's origin in a-coordinates. ``X = [[E, 0], [-E r×, E]]`` on motions.
    ``turn``, where ``E`` is a rotation about a coordinate axis: the same, structured."""

    E: ca.SX
    r: ca.SX
    turn: Turn | None = None


@dataclass(frozen=True)
class Composite:
    """``X = X_k ⋯ X_1`` kept as its factors (``factors[0]`` applied first), so that a
    constant transform and a joint rotation each keep their zeros."""

    factors: tuple[Transform, ...]

    @property
    def E(self) -> ca.SX:
        E = ca.SX.eye(3)
        for X in self.factors:
            E = ca.mtimes(X.E, E)
        return E


AnyTransform = Transform | Composite


@dataclass(frozen=True)
class Vec6:
    """A spatial vector ``[angular; linear]`` (motion ``[ω; v]`` or force ``[n; f]``)."""

    ang: ca.SX
    lin: ca.SX

    def __add__(self, other: "Vec6") -> "Vec6":
        return Vec6(self.ang + other.ang, self.lin + other.lin)

    def __sub__(self, other: "Vec6") -> "Vec6":
        return Vec6(self.ang - other.ang, self.lin - other.lin)

    def scaled(self, k) -> "Vec6":
        return Vec6(self.ang * k, self.lin * k)

    def dot(self, other: "Vec6") -> ca.SX:
        return ca.dot(self.ang, other.ang) + ca.dot(self.lin, other.lin)

    def stacked(self) -> ca.SX:
        return ca.vertcat(self.ang, self.lin)


def zero6() -> Vec6:
    return Vec6(ca.SX.zeros(3), ca.SX.zeros(3))


def vec6(v: ca.SX) -> Vec6:
    return Vec6(v[0:3], v[3:6])


def unit_z_angular(k=1) -> Vec6:
    """``S = [e_z; 0]`` times ``k``: a revolute joint about ``z``."""
    return Vec6(ca.vertcat(0, 0, k), ca.SX.zeros(3))


def unit_z_linear(k=1) -> Vec6:
    """``S = [0; e_z]`` times ``k``: a prismatic joint along ``z``."""
    return Vec6(ca.SX.zeros(3), ca.vertcat(0, 0, k))


def rotation_z_transpose(c, s) -> ca.SX:
    """``Rz(q)ᵀ``: rotates coordinates of the joint frame into the body frame."""
    return ca.vertcat(ca.horzcat(c, s, 0), ca.horzcat(-s, c, 0), ca.horzcat(0, 0, 1))


def symmetric(entry, size: int) -> ca.SX:
    """A symmetric matrix from ``entry(i, j)`` evaluated on the upper triangle only."""
    m = ca.SX.zeros(size, size)
    for i in range(size):
        for j in range(i, size):
            m[i, j] = entry(i, j)
            m[j, i] = m[i, j]
    return m


def rotate_symmetric(E: ca.SX, A: ca.SX) -> ca.SX:
    """``E A Eᵀ`` for a symmetric ``A``."""
    EA = ca.mtimes(E, A)
    return symmetric(lambda i, j: ca.dot(EA[i, :].T, E[j, :].T), 3)


# --- transforms -------------------------------------------------------------


def compose(second: Transform, first: Transform) -> Transform:
    """``second · first`` (apply ``first``, then ``second``)."""
    return Transform(ca.mtimes(second.E, first.E), first.r + ca.mtimes(first.E.T, second.r))


def transform_motion(X: AnyTransform, m: Vec6) -> Vec6:
    """``X m = [E ω; E (v − r × ω)]``."""
    if isinstance(X, Composite):
        for factor in X.factors:
            m = transform_motion(factor, m)
        return m
    return Vec6(ca.mtimes(X.E, m.ang), ca.mtimes(X.E, m.lin - ca.cross(X.r, m.ang)))


def transform_force(X: AnyTransform, f: Vec6) -> Vec6:
    """``X* f = [E (n − r × f); E f]``: a force in a-coordinates moved to b."""
    if isinstance(X, Composite):
        for factor in X.factors:
            f = transform_force(factor, f)
        return f
    return Vec6(ca.mtimes(X.E, f.ang - ca.cross(X.r, f.lin)), ca.mtimes(X.E, f.lin))


def transform_point_back(X: AnyTransform, p: ca.SX) -> ca.SX:
    """``r + Eᵀ p``: a point in b-coordinates expressed in a-coordinates."""
    if isinstance(X, Composite):
        for factor in reversed(X.factors):
            p = transform_point_back(factor, p)
        return p
    return X.r + ca.mtimes(X.E.T, p)


def transform_force_back(X: AnyTransform, f: Vec6) -> Vec6:
    """``Xᵀ f = [Eᵀ n + r × Eᵀ f; Eᵀ f]``: a force in b-coordinates moved to a."""
    if isinstance(X, Composite):
        for factor in reversed(X.factors):
            f = transform_force_back(factor, f)
        return f
    lin = ca.mtimes(X.E.T, f.lin)
    return Vec6(ca.mtimes(X.E.T, f.ang) + ca.cross(X.r, lin), lin)


# --- cross products -----------------------------------------------------------


def cross_motion(v: Vec6, m: Vec6) -> Vec6:
    """``v × m`` on motions."""
    return Vec6(ca.cross(v.ang, m.ang), ca.cross(v.ang, m.lin) + ca.cross(v.lin, m.ang))


def cross_force(v: Vec6, f: Vec6) -> Vec6:
    """``v ×* f`` on forces."""
    return Vec6(ca.cross(v.ang, f.ang) + ca.cross(v.lin, f.lin), ca.cross(v.ang, f.lin))


# --- symmetric 6×6 operators ----------------------------------------------------


@dataclass(frozen=True)
class Sym6:
    """A symmetric 6×6 operator ``[[A, B], [Bᵀ, C]]`` (inertia: motion → force;
    compliance: force → motion)."""

    A: ca.SX
    B: ca.SX
    C: ca.SX

    def apply(self, v: Vec6) -> Vec6:
        return Vec6(
            ca.mtimes(self.A, v.ang) + ca.mtimes(self.B, v.lin),
            ca.mtimes(self.B.T, v.ang) + ca.mtimes(self.C, v.lin),
        )

    def __add__(self, other: "Sym6") -> "Sym6":
        return Sym6(self.A + other.A, self.B + other.B, self.C + other.C)

    def plus_outer(self, a: Vec6, b: Vec6, null: int | None = None) -> "Sym6":
        """``self + a bᵀ`` for a symmetric rank-one ``a bᵀ`` (``a`` a multiple of ``b`` off the
        ``null`` index), from its upper triangle. ``null``: an index whose row and column of
        the result are zero in exact arithmetic; they are made structural zeros instead of
        rounding residues."""
        M, x, y = self.dense(), a.stacked(), b.stacked()
        N = symmetric(lambda i, j: 0 if null in (i, j) else M[i, j] + x[i] * y[j], 6)
        return sym6(N)

    def dense(self) -> ca.SX:
        return ca.vertcat(ca.horzcat(self.A, self.B), ca.horzcat(self.B.T, self.C))

    def bias_force(self, v: Vec6) -> Vec6:
        """``v ×* I v``, the velocity-product force of an inertia ``I`` moving at ``v``."""
        return cross_force(v, self.apply(v))


@dataclass(frozen=True, kw_only=True)
class RigidInertia(Sym6):
    """A rigid body's spatial inertia (rigid_body_inertia) that keeps its mass, centre of
    mass ``c`` and rotational inertia ``Ī_c`` about it; a sum with another is a Sym6."""

    mass: float | ca.SX
    com: ca.SX
    inertia_com: ca.SX

    def bias_force(self, v: Vec6) -> Vec6:
        """``v ×* I v`` at the centre of mass, ``[ω × Ī_c ω; f]`` with ``f = m ω × (v + ω × c)``
        (the centre of mass's velocity), moved to the origin (``+ c × f``): fewer operations
        than through the 6×6 (UR5 `dynamics` 52 fewer)."""
        w = v.ang
        f = self.mass * ca.cross(w, v.lin + ca.cross(w, self.com))
        return Vec6(gyroscopic_torque(self.inertia_com, w) + ca.cross(self.com, f), f)


def constant_values(x: ca.SX) -> np.ndarray:
    """A constant expression as numbers (a vector comes out flat)."""
    values = np.array(ca.DM(x))
    return values.ravel() if 1 in values.shape else values


def gyroscopic_torque(inertia: ca.SX, w: ca.SX) -> ca.SX:
    """``ω × Ī ω``. For a constant diagonal ``Ī`` (principal axes along the body's, as many
    URDFs give them) Euler's form ``(I_z − I_y) ω_y ω_z, …``: 6 multiplications instead of 12
    and 6 subtractions (UR5 `dynamics` 36 operations fewer)."""
    if inertia.is_constant():
        values = constant_values(inertia)
        if not (values - np.diag(np.diag(values))).any():
            d = np.diag(values)
            return ca.vertcat(*[float(d[(k + 2) % 3] - d[(k + 1) % 3]) * (w[(k + 1) % 3] * w[(k + 2) % 3])
                                for k in range(3)])
    return ca.cross(w, ca.mtimes(inertia, w))


def sym6(M: ca.SX) -> Sym6:
    return Sym6(M[0:3, 0:3], M[0:3, 3:6], M[3:6, 3:6])


def rigid_body_inertia(mass, com, inertia_com) -> RigidInertia:
    """Spatial inertia at the body origin: ``[[Ī_c + m c× c×ᵀ, m c×], [m c×ᵀ, m 1]]``
    (numbers, or expressions for a runtime payload)."""
    c = com if isinstance(com, ca.SX) else ca.SX(ca.DM(com))
    cx = ca.skew(c)
    Ic = inertia_com if isinstance(inertia_com, ca.SX) else ca.SX(ca.DM(inertia_com))
    A = Ic - mass * ca.mtimes(cx, cx)
    return RigidInertia(symmetric(lambda i, j: A[i, j], 3), mass * cx, mass * ca.SX.eye(3), mass=mass, com=c, inertia_com=Ic)


def inertia_congruence(X: AnyTransform, I: Sym6) -> Sym6:
    """``Xᵀ I X``: an inertia in b-coordinates expressed in a-coordinates (eq. 37's
    ``φ P φ*``). Rotate, then shift by ``r``."""
    if isinstance(X, Composite):
        for factor in reversed(X.factors):
            I = inertia_congruence(factor, I)
        return I
    A, B, C = _rotate_blocks(X.E.T, X.turn.transposed() if X.turn is not None else None, I)
    rx = ca.skew(X.r)
    rxC = ca.mtimes(rx, C)
    rxBt = ca.mtimes(rx, B.T)
    A2 = symmetric(lambda i, j: A[i, j] + rxBt[i, j] + rxBt[j, i] - ca.dot(rxC[i, :].T, rx[:, j]), 3)
    return Sym6(A2, B + rxC, C)


def compliance_congruence(X: AnyTransform, W: Sym6) -> Sym6:
    """``X Ω Xᵀ``: a compliance in a-coordinates expressed in b-coordinates (eq. 58's
    ``ψ* Ω ψ`` before the projection). Shift by ``r``, then rotate."""
    if isinstance(X, Composite):
        for factor in X.factors:
            W = compliance_congruence(factor, W)
        return W
    rx = ca.skew(X.r)
    Prx = ca.mtimes(W.A, rx)
    Q = Prx + W.B  # P r× + Q
    rxQ = ca.mtimes(rx, W.B)
    rxPrx = ca.mtimes(rx, Prx)
    C = symmetric(lambda i, j: W.C[i, j] - rxQ[i, j] - rxQ[j, i] - rxPrx[i, j], 3)
    return Sym6(*_rotate_blocks(X.E, X.turn, Sym6(W.A, Q, C)))


def rotate_sym6(E: ca.SX, W: Sym6) -> Sym6:
    """``diag(E, E) W diag(E, E)ᵀ``: the same operator in rotated axes."""
    return Sym6(*_rotate_blocks(E, None, W))


def _rotate_blocks(E: ca.SX, turn: Turn | None, W: Sym6) -> tuple[ca.SX, ca.SX, ca.SX]:
    """``E A Eᵀ, E B Eᵀ, E C Eᵀ`` for W's blocks; by the double angle where ``turn`` is ``E``."""
    if turn is not None:
        return turn.symmetric(W.A), turn.general(W.B), turn.symmetric(W.C)
    return rotate_symmetric(E, W.A), ca.mtimes(ca.mtimes(E, W.B), E.T), rotate_symmetric(E, W.C)


def quaternion_rotation(x, y, z, w) -> ca.SX:
    """The rotation of the quaternion ``w + x i + y j + z k`` (Pinocchio's ``[x y z w]``)
    divided by its squared norm: a proper rotation for any non-zero quaternion, the
    usual formula for a unit one."""
    s = 2.0 / (x * x + y * y + z * z + w * w)
    return ca.vertcat(
        ca.horzcat(1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)),
        ca.horzcat(s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)),
        ca.horzcat(s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)),
    )
