"""Pinocchio's numbers for the same quantities, the naive way (docs/design.md, "How each
number is checked against Pinocchio").

``J = computeFrameJacobian``, ``M = crba`` (symmetrised), ``J̇`` from
``computeJointJacobiansTimeVariation``, ``C q̇ = nonLinearEffects − gravity``,
then the formulas of docs/design.md, "Λ, μ and p from the factor of Ω (eqs. 12, 65)". Used only to check the generated code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from . import arith
from .model import frame_id

_FRAMES = {"world": "LOCAL_WORLD_ALIGNED", "local": "LOCAL"}


@dataclass(frozen=True)
class ReferenceValues:
    omega: np.ndarray
    lambda_: np.ndarray
    mu: np.ndarray
    p: np.ndarray
    jacobian: np.ndarray
    velocity_bias: np.ndarray  # J M⁻¹ C q̇ − J̇ q̇, so that μ = Λ velocity_bias
    gravity_bias: np.ndarray  # J M⁻¹ g, so that p = Λ gravity_bias
    mass_matrix: np.ndarray  # M
    nonlinear: np.ndarray  # h = C q̇ + g
    joint_gravity: np.ndarray  # g
    bias_acceleration: np.ndarray  # J̇ q̇
    position: np.ndarray  # the tip's position in the root frame
    rotation: np.ndarray  # root ← tip
    contact_rows: tuple[tuple[int, int], ...] = ()  # each contact frame's rows, (start, end), the first ones

    @property
    def contact_dim(self) -> int:
        """The contact frames' rows, the first of the stack."""
        return self.contact_rows[-1][1]

    def row_weights(self, stance: np.ndarray) -> np.ndarray:
        """Each contact row's weight: its contact's ``stance`` entry."""
        return np.concatenate([np.full(end - start, float(stance[k])) for k, (start, end) in enumerate(self.contact_rows)])

    def stance_gram(self, stance: np.ndarray) -> np.ndarray:
        """``J_c,bᵀ W J_c,b``: the contacts' base columns, weighted by the stance."""
        J_cb = self.jacobian[:self.contact_dim, :6]
        return J_cb.T @ (self.row_weights(stance)[:, None] * J_cb)

    def task_damping(self, damping: float) -> np.ndarray:
        """``damping·P``: the damping on the task rows, none on the contacts'."""
        m_c = self.contact_dim
        return np.diag(np.concatenate([np.zeros(m_c), np.full(self.omega.shape[0] - m_c, damping)]))

    def whole_body(self, stance: np.ndarray, a_des: np.ndarray, tau0_actuated: np.ndarray,
                   damping: float | None = None) -> tuple[np.ndarray, ...]:
        """The whole-body law from Pinocchio's numbers: ``Γ`` the law (osc) with ``τ₀ = [0; τ₀,a]``
        (with ``damping``, ``Γ = τ₀ + Jᵀ (Ω + damping·P)⁻¹ (a − J M⁻¹ (τ₀ − h) − J̇ q̇)``, P the task
        rows), ``f = W J_c,b (J_c,bᵀ W J_c,b)⁻¹ Γ_b``, ``τ = Γ_a − J_c,aᵀ f``."""
        tau0 = np.concatenate([np.zeros(6), tau0_actuated])
        if damping is None:
            gamma = self.osc(a_des, tau0)
        else:
            J = self.jacobian
            if J.shape[0] == J.shape[1]:  # no null space: τ₀ has no effect (the generated law leaves it out)
                tau0 = np.zeros_like(tau0)
            free = J @ np.linalg.solve(self.mass_matrix, tau0 - self.nonlinear) + self.bias_acceleration
            gamma = tau0 + J.T @ np.linalg.solve(self.omega + self.task_damping(damping), a_des - free)
        m_c = self.contact_dim
        J_cb = self.jacobian[:m_c, :6]
        force = self.row_weights(stance) * (J_cb @ np.linalg.solve(self.stance_gram(stance), gamma[:6]))
        return gamma[6:] - self.jacobian[:m_c, 6:].T @ force, force

    def jtf(self, f: np.ndarray) -> np.ndarray:
        """``Jᵀ F``."""
        return matvec(self.jacobian.T, f)

    def damped(self, damping: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Ω + damping·1)⁻¹`` and the μ and p it gives."""
        lam = np.linalg.inv(self.omega + damping * np.eye(self.omega.shape[0]))
        lam = 0.5 * (lam + lam.T)
        return lam, lam @ self.velocity_bias, lam @ self.gravity_bias

    def osc(self, a_des: np.ndarray, tau0: np.ndarray, damping: float | None = None) -> np.ndarray:
        """The law as README.md writes it, ``Jᵀ (Λ a + μ + p) + (1 − Jᵀ J̄ᵀ) τ₀`` with
        ``J̄ᵀ = Λ J M⁻¹`` (Λ damped where ``damping`` is given)."""
        lam, mu, p = (self.lambda_, self.mu, self.p) if damping is None else self.damped(damping)
        J = self.jacobian
        if J.shape[0] == J.shape[1]:  # no null space: 1 − Jᵀ J̄ᵀ = 0 exactly
            return J.T @ (lam @ a_des + mu + p)
        JbarT = lam @ np.linalg.solve(self.mass_matrix, J.T).T
        return J.T @ (lam @ a_des + mu + p) + tau0 - J.T @ (JbarT @ tau0)

    def task_acceleration(self, tau: np.ndarray) -> np.ndarray:
        """``J M⁻¹ (τ − h) + J̇ q̇``: the task acceleration the plant shows under ``τ``."""
        return self.jacobian @ np.linalg.solve(self.mass_matrix, tau - self.nonlinear) + self.bias_acceleration


class Reference:
    """Pinocchio evaluated on the reduced model of a :class:`~osc_codegen.model.LoadedRobot`."""

    def __init__(self, model, tip: "str | tuple[str, ...]", frame: str, task_rows: list | None = None,
                 joint_order: tuple[str, ...] | None = None, precise: bool = False,
                 contact_rows: tuple[tuple[int, int], ...] = ()):
        """``tip``: the task frame, or several (a tuple, with ``task_rows`` one list each), stacked
        in that order. ``joint_order``: the names of the moving joints in osc-codegen's q (the
        chain's, then free branches'; a floating base is always first); Pinocchio's order if None.
        ``precise``: the operational-space quantities solved at PRECISE_DIGITS (PreciseValues).
        ``contact_rows``: the contact frames' rows of the stacked task, for the whole-body law."""
        import pinocchio as pin

        self._pin = pin
        self.precise = precise
        self.contact_rows = tuple(contact_rows)
        self.model = model
        self.data = model.createData()
        self.several = not isinstance(tip, str)
        tips = tuple(tip) if self.several else (tip,)
        self.frame_ids = [frame_id(model, name) for name in tips]
        self.frame_id = self.frame_ids[0]
        self.rf = getattr(pin.ReferenceFrame, _FRAMES[frame])
        rows = [list(range(6))] * len(tips) if task_rows is None else \
            [list(r) for r in (task_rows if self.several else [task_rows])]
        self.rows_per_frame = rows
        self.rows = rows[0]
        self.floating = model.njoints > 1 and model.joints[1].shortname() == "JointModelFreeFlyer"
        self._layout = self._coordinates(joint_order)
        #: The size of osc-codegen's q: Pinocchio's, less a continuous joint's second coordinate.
        self.nq = sum(_width(model.joints[j]) for j in self._layout)
        # perm[k]: Pinocchio's velocity index of osc-codegen's velocity k
        self.perm = np.empty(model.nv, dtype=int)
        for j, (_, iv) in self._layout.items():
            joint = model.joints[j]
            self.perm[iv:iv + joint.nv] = np.arange(joint.idx_v, joint.idx_v + joint.nv)

    def _coordinates(self, joint_order: tuple[str, ...] | None) -> dict[int, tuple[int, int]]:
        """Pinocchio joint id → (index in osc-codegen's q, index in its q̇)."""
        model = self.model
        offset = 1 if self.floating else 0
        ids = list(range(1 + offset, model.njoints)) if joint_order is None \
            else [model.getJointId(name) for name in joint_order]
        layout = {1: (0, 0)} if self.floating else {}
        iq, iv = 7 * offset, 6 * offset
        for j in ids:
            layout[j] = (iq, iv)
            joint = model.joints[j]
            iq, iv = iq + _width(joint), iv + joint.nv
        return layout

    @staticmethod
    def of(robot, options, precise: bool = False) -> "Reference":
        """The reference for a :class:`~osc_codegen.model.LoadedRobot` generated with ``options``."""
        return Reference(*Reference.arguments(robot, options), precise, tuple(options.contact_rows))

    @staticmethod
    def arguments(robot, options) -> tuple:
        """The constructor's model, task frame(s), frame, rows and joint order for ``robot``."""
        if robot.reference_frames:
            return (robot.reference, robot.reference_frames, options.frame, options.rows_per_tip,
                    robot.chain.joints)
        return robot.reference, robot.reference_frame, options.frame, options.task_indices, robot.chain.joints

    def pinocchio_q(self, q: np.ndarray) -> np.ndarray:
        """osc-codegen's q (one coordinate per joint, a floating base's 7 first) →
        Pinocchio's, where a continuous joint has two: ``(cos θ, sin θ)``."""
        out = np.empty(self.model.nq)
        for j, (iq, _) in self._layout.items():
            joint = self.model.joints[j]
            if _width(joint) > 1:  # a ball joint's quaternion, a free-flyer's pose: Pinocchio's order
                out[joint.idx_q:joint.idx_q + joint.nq] = q[iq:iq + joint.nq]
            elif joint.nq == 2:  # libm's, as the traced and compiled functions' (numpy's dispatch on the CPU)
                out[joint.idx_q], out[joint.idx_q + 1] = math.cos(q[iq]), math.sin(q[iq])
            else:
                out[joint.idx_q] = q[iq]
        return out

    def pinocchio_v(self, v: np.ndarray) -> np.ndarray:
        """A velocity (or torque) vector in osc-codegen's order → Pinocchio's."""
        out = np.empty(self.model.nv)
        out[self.perm] = v
        return out

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The task rows of the tip frame's Jacobian in the task frame (``[linear; angular]`` order)."""
        q = self.pinocchio_q(q)
        return np.vstack([self._columns(self._pin.computeFrameJacobian(self.model, self.data, q, f, self.rf))[rows]
                          for f, rows in zip(self.frame_ids, self.rows_per_frame)])[:, self.perm]

    def _columns(self, J) -> np.ndarray:
        """A 6 × nv array (Pinocchio returns a 6 × 1 Jacobian as a vector)."""
        return np.asarray(J).reshape(6, self.model.nv)

    def values(self, q: np.ndarray, qd: np.ndarray, payload: np.ndarray | None = None) -> ReferenceValues:
        """Every reference quantity at ``(q, q̇)``; with ``payload`` (the generated code's
        layout, in the tip frame) added to the body that carries the tip for this call."""
        if payload is None:
            return self._values(q, qd)
        saved = {}
        payload = np.asarray(payload, dtype=float).reshape(-1, order="F")
        for k, f in enumerate(self.frame_ids):  # ten numbers per frame, each on its frame's body
            frame = self.model.frames[f]
            joint = frame.parentJoint
            saved.setdefault(joint, self.model.inertias[joint].copy())
            m, c, I = payload[10 * k], payload[10 * k + 1:10 * k + 4], payload[10 * k + 4:10 * k + 10]
            inertia = np.array([[I[0], I[1], I[2]], [I[1], I[3], I[4]], [I[2], I[4], I[5]]])
            self.model.inertias[joint] = self.model.inertias[joint] + frame.placement.act(
                self._pin.Inertia(m, np.asarray(c), inertia))
        try:
            return self._values(q, qd)
        finally:
            for joint, inertia in saved.items():
                self.model.inertias[joint] = inertia

    def _values(self, q: np.ndarray, qd: np.ndarray) -> ReferenceValues:
        values = (assemble_precise if self.precise else assemble)(*self.joint_space(q, qd))
        return replace(values, contact_rows=self.contact_rows) if self.contact_rows else values

    def joint_space(self, q: np.ndarray, qd: np.ndarray):
        """``(J, M, J̇ q̇, h, g, position, rotation)`` at ``(q, q̇)`` in osc-codegen's order: the
        task rows of the Jacobian, the mass matrix, the bias acceleration, ``h = C q̇ + g``,
        ``g``, and the task frame's placement in the root frame."""
        pin, model, data = self._pin, self.model, self.data
        J = self.jacobian(q)
        q, v = self.pinocchio_q(q), self.pinocchio_v(qd)
        perm = self.perm
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        M = M[np.ix_(perm, perm)]
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        dJ = np.vstack([self._columns(pin.getFrameJacobianTimeVariation(model, data, f, self.rf))[rows]
                        for f, rows in zip(self.frame_ids, self.rows_per_frame)])[:, perm]
        h = pin.nonLinearEffects(model, data, q, v)[perm]
        g = pin.computeGeneralizedGravity(model, data, q)[perm]
        pin.updateFramePlacements(model, data)
        if not self.several:
            placement = data.oMf[self.frame_id]
            return J, M, matvec(dJ, qd), h, g, placement.translation.copy(), placement.rotation.copy()
        # Several frames: positions (3, k) and rotations (3, 3, k), as the generated pose lays them out.
        positions = np.stack([data.oMf[f].translation for f in self.frame_ids], axis=-1)
        rotations = np.stack([data.oMf[f].rotation for f in self.frame_ids], axis=-1)
        return J, M, matvec(dJ, qd), h, g, positions, rotations

    def random_payload(self, rng: np.random.Generator) -> np.ndarray:
        """A physical payload per task frame (ten numbers each, frame after frame): see
        random_box."""
        return np.concatenate([self.random_box(rng) for _ in self.frame_ids])

    @staticmethod
    def random_box(rng: np.random.Generator) -> np.ndarray:
        """A physical payload: a box of 0.5–3 kg and 2–15 cm sides, turned at random, its
        centre within 10 cm of the tip."""
        mass = rng.uniform(0.5, 3.0)
        a, b, c = (float(v) for v in rng.uniform(0.02, 0.15, 3))
        principal = tuple(mass / 12.0 * v for v in (b * b + c * c, a * a + c * c, a * a + b * b))
        R = arith.quaternion_rotation(*(float(v) for v in unit(rng.normal(size=4))))
        diagonal = arith.matrix([[principal[i] if i == j else 0.0 for j in range(3)] for i in range(3)])
        I = arith.congruence(arith.transpose(R), diagonal)  # R diag Rᵀ
        return np.array([mass, *rng.uniform(-0.1, 0.1, 3), I[0][0], I[0][1], I[0][2], I[1][1], I[1][2], I[2][2]])

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """osc-codegen's q, uniform within the joint limits (clipped to ±π where a limit is
        wider or absent, as for a continuous joint or a URDF's ``lower="0" upper="0"``); a
        floating base anywhere in the unit cube with a uniformly random orientation, a ball
        joint in a uniformly random one."""
        lo, hi = np.full(self.nq, -np.pi), np.full(self.nq, np.pi)
        for j, (iq, _) in self._layout.items():
            joint = self.model.joints[j]
            low, high = self.model.lowerPositionLimit[joint.idx_q], self.model.upperPositionLimit[joint.idx_q]
            if joint.nq == 1 and low < high:
                lo[iq], hi[iq] = max(low, -np.pi), min(high, np.pi)
        q = rng.uniform(lo, hi)
        if self.floating:
            q[0:3], q[3:7] = rng.uniform(-1.0, 1.0, 3), unit(rng.normal(size=4))
        for j, (iq, _) in self._layout.items():
            if self.model.joints[j].nq == 4:  # a ball joint: a uniformly random orientation
                q[iq:iq + 4] = unit(rng.normal(size=4))
        return q


def matvec(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``A x``, each entry a correctly rounded sum (math.fsum): the same on every processor,
    where numpy's would follow the BLAS kernel (docs/conventions.md, "Reproducible output")."""
    x = np.asarray(x, dtype=float)
    return np.array([math.fsum(row * x) for row in np.atleast_2d(np.asarray(A, dtype=float))])


def unit(v: np.ndarray) -> np.ndarray:
    """``v / |v|``, the norm a correctly rounded sum."""
    v = np.asarray(v, dtype=float)
    return v / math.sqrt(math.fsum(v * v))


def _width(joint) -> int:
    """A Pinocchio joint's entries in osc-codegen's q: a free-flyer's pose (7) and a ball
    joint's quaternion (4) as Pinocchio's, a continuous joint's one angle, others as Pinocchio's (1)."""
    return joint.nq if joint.nq in (4, 7) else 1


def assemble(J: np.ndarray, M: np.ndarray, bias_acceleration: np.ndarray, h: np.ndarray, g: np.ndarray,
             position: np.ndarray, rotation: np.ndarray) -> ReferenceValues:
    """The operational-space quantities from the joint-space ones, the textbook way:
    ``Ω = J M⁻¹ Jᵀ``, ``Λ = Ω⁺``, ``μ = Λ (J M⁻¹ (h − g) − J̇ q̇)``, ``p = Λ J M⁻¹ g``."""
    Minv_JT = np.linalg.solve(M, J.T)
    omega = J @ Minv_JT
    omega = 0.5 * (omega + omega.T)
    lam = np.linalg.pinv(omega, hermitian=True)
    lam = 0.5 * (lam + lam.T)
    JMinv = Minv_JT.T
    velocity_bias = JMinv @ (h - g) - bias_acceleration
    gravity_bias = JMinv @ g
    return ReferenceValues(omega, lam, lam @ velocity_bias, lam @ gravity_bias, J, velocity_bias, gravity_bias,
                           M, h, g, bias_acceleration, position, rotation)


#: Decimal digits of the high-precision reference: far beyond what double loses at any
#: cond(Ω) a double-precision route can be asked about.
PRECISE_DIGITS = 40


@dataclass(frozen=True)
class PreciseValues(ReferenceValues):
    """The reference quantities solved at PRECISE_DIGITS from the very double-precision J, M,
    h, g and J̇ q̇ Pinocchio computes: what any double route should give for those inputs,
    so that where two double routes disagree (an ill-conditioned robot) it says which is right.
    The damped quantities, the law and Jᵀ F are solved the same way. Every step is mpmath's
    (integers underneath), so the numbers are the same on every processor."""

    exact: dict = field(default_factory=dict, compare=False, repr=False)  # J, J M⁻¹, Ω, biases as mpf rows

    def jtf(self, f: np.ndarray) -> np.ndarray:
        with _digits():
            return _floats(_product(_transpose(self.exact["J"]), _rows(np.reshape(f, (-1, 1))))).reshape(-1)

    def damped(self, damping: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        with _digits():
            lam, mu, p = self._solved(damping)
            return _floats(lam), _floats(mu).reshape(-1), _floats(p).reshape(-1)

    def osc(self, a_des: np.ndarray, tau0: np.ndarray, damping: float | None = None) -> np.ndarray:
        with _digits():
            J, JMinv = self.exact["J"], self.exact["JMinv"]
            lam, mu, p = self._solved(damping)
            JT, t0 = _transpose(J), _rows(np.reshape(tau0, (-1, 1)))
            force = _sum(_product(lam, _rows(np.reshape(a_des, (-1, 1)))), mu, p)
            tau = _product(JT, force)
            if len(J) != len(JT):  # 1 − Jᵀ J̄ᵀ, J̄ᵀ = Λ J M⁻¹
                tau = _sum(tau, t0, _negated(_product(JT, _product(lam, _product(JMinv, t0)))))
            return _floats(tau).reshape(-1)

    def _solved(self, damping: float | None):
        """``(Λ, μ, p)`` as mpf rows, Λ = (Ω + damping·1)⁻¹ where damping is given; each
        damping's once (kept in ``exact``: the catalogue asks for them function by function)."""
        e = self.exact
        if damping not in e["solved"]:
            omega = [list(row) for row in e["omega"]]
            if damping is not None:
                for i, row in enumerate(omega):
                    row[i] += damping
            lam = _solve(omega, _identity(len(omega)))
            e["solved"][damping] = (lam, _product(lam, e["velocity_bias"]), _product(lam, e["gravity_bias"]))
        return e["solved"][damping]


# Linear algebra on lists of mpmath numbers (mpmath's matrices spend their time indexing).


def _digits():
    import mpmath

    return mpmath.workdps(PRECISE_DIGITS)


def _rows(a: np.ndarray) -> list[list]:
    import mpmath

    return [[mpmath.mpf(float(x)) for x in row] for row in np.atleast_2d(np.asarray(a, dtype=float))]


def _floats(m: list[list]) -> np.ndarray:
    return np.array([[float(x) for x in row] for row in m])


def _transpose(m: list[list]) -> list[list]:
    return [list(column) for column in zip(*m)]


def _product(a: list[list], b: list[list]) -> list[list]:
    import mpmath

    columns = _transpose(b)
    return [[mpmath.fdot(row, column) for column in columns] for row in a]


def _sum(*terms: list[list]) -> list[list]:
    return [[sum(values) for values in zip(*rows)] for rows in zip(*terms)]


def _negated(m: list[list]) -> list[list]:
    return [[-x for x in row] for row in m]


def _identity(n: int) -> list[list]:
    import mpmath

    return [[mpmath.mpf(1 if i == j else 0) for j in range(n)] for i in range(n)]


def _solve(a: list[list], b: list[list]) -> list[list]:
    """``a⁻¹ b`` by Gaussian elimination with partial pivoting (the first largest pivot)."""
    import mpmath

    n, k = len(a), len(b[0])
    m = [list(a[i]) + list(b[i]) for i in range(n)]
    for c in range(n):
        pivot = max(range(c, n), key=lambda i: abs(m[i][c]))
        m[c], m[pivot] = m[pivot], m[c]
        top = m[c]
        if not top[c]:  # singular (an exactly singular Ω): no solution, as NaN
            return [[mpmath.mpf("nan")] * k for _ in range(n)]
        for row in m[c + 1:]:
            factor = row[c] / top[c]
            if factor:
                for j in range(c + 1, n + k):
                    row[j] -= factor * top[j]
    x = [[mpmath.mpf(0)] * k for _ in range(n)]
    for i in reversed(range(n)):
        for j in range(k):
            x[i][j] = (m[i][n + j] - mpmath.fdot(m[i][i + 1:n], [x[r][j] for r in range(i + 1, n)])) / m[i][i]
    return x


def assemble_precise(J: np.ndarray, M: np.ndarray, bias_acceleration: np.ndarray, h: np.ndarray, g: np.ndarray,
                     position: np.ndarray, rotation: np.ndarray) -> PreciseValues:
    """:func:`assemble`'s quantities solved at PRECISE_DIGITS (see PreciseValues)."""
    with _digits():
        Jm = _rows(J)
        JMinv = _transpose(_solve(_rows(M), _transpose(Jm)))  # J M⁻¹ = (M⁻¹ Jᵀ)ᵀ, M symmetric
        omega = _product(JMinv, _transpose(Jm))
        h_, g_ = _rows(np.reshape(h, (-1, 1))), _rows(np.reshape(g, (-1, 1)))
        velocity_bias = _sum(_product(JMinv, _sum(h_, _negated(g_))), _negated(_rows(np.reshape(bias_acceleration,
                                                                                             (-1, 1)))))
        e = {"J": Jm, "JMinv": JMinv, "omega": omega, "solved": {}, "velocity_bias": velocity_bias,
             "gravity_bias": _product(JMinv, g_)}
        values = PreciseValues(omega=np.zeros(0), lambda_=np.zeros(0), mu=np.zeros(0), p=np.zeros(0), jacobian=J,
                               velocity_bias=np.zeros(0), gravity_bias=np.zeros(0), mass_matrix=M, nonlinear=h,
                               joint_gravity=g, bias_acceleration=bias_acceleration, position=position,
                               rotation=rotation, exact=e)
        lam, mu, p = values._solved(None)
        return PreciseValues(_floats(omega), _floats(lam), _floats(mu).reshape(-1), _floats(p).reshape(-1), J,
                             _floats(velocity_bias).reshape(-1), _floats(e["gravity_bias"]).reshape(-1), M, h, g,
                             bias_acceleration, position, rotation, exact=e)
