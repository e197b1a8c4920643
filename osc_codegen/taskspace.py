"""The operational-space assembly: Ω, μ, p, Jᵀ F and the law from the sweeps.

:func:`trace` runs the recursions of recursions.py (or the naive route of naive.py)
once for a chain and returns every quantity a catalogue entry can output, by the
names its arguments' ``traced`` give (catalog.py). The factor of Ω is shared: Λ, μ
and p come from it (docs/design.md, "Λ, μ and p from the factor of Ω (eqs. 12,
65)"), and so does the law (docs/design.md, "The control law without forming Λ").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from . import kinematics, linalg, naive
from . import recursions as rec
from .catalog import BASE_DOFS, TASK_AXES, GenerationOptions
from .model import Chain
from .spatial import Sym6, rotate_sym6, rotate_symmetric, vec6, zero6


@dataclass(frozen=True)
class Trace:
    """Every output expression by the rows of Ω its factor damps (catalog.FunctionSpec.damping):
    ``results["none"]`` with Ω itself, ``results["all"]`` with ``Ω + damping·1``, and, with
    contact frames, ``results["tasks"]`` with ``Ω + damping·P`` (P: 1 on the task rows only);
    and how many bodies eq. 58 carried as columns (None: naive route)."""

    results: dict[str, dict[str, ca.SX]]
    columns: int | None


def trace(chain: Chain, options: GenerationOptions, symbols: dict[str, ca.SX], one=1.0) -> Trace:
    """Every output expression, traced once (common subexpressions are shared); see Trace. ``one`` is the
    numerator of every reciprocal, the input ``one`` (functions.build_functions sets it); a float build also doubles
    by adding it (spatial.Turn.of).

    A task subspace keeps the selected rows of the task-frame quantities: Ω is the
    selected block of the full Ω (so Λ is its inverse, not a block of the full Λ),
    ``μ = −Λ S β̇``, and ``f`` fills the selected entries of the tip force.

    The law (docs/design.md, "The control law without forming Λ"): with ``β̇(τ₀) = J M⁻¹ (τ₀ − h) + J̇ q̇`` the tip
    acceleration that ``τ₀`` alone produces (one articulated-body sweep at ``τ = τ₀``),
    ``Jᵀ (Λ a + μ + p) + (1 − Jᵀ J̄ᵀ) τ₀ = τ₀ + Jᵀ Λ (a − S β̇(τ₀))``: one solve with
    the factor of Ω and one force sweep, Λ never formed."""
    if chain.tips:
        return _stacked_trace(chain, options, symbols, one)
    q, qd, frame = symbols["q"], symbols["qd"], options.frame
    rows, m = options.task_indices, options.task_dim
    kin = kinematics.link_transforms(chain, q, one if options.real == "float" else 1.0)
    poses = kinematics.frame_poses(chain, kin)
    position, R_tip = poses[-1]
    # A world-frame quantity needs the tip point, not the tip's axes: it is computed at the
    # point in the last body's axes, which R_task (root ← last body) takes to the root.
    task_kin, R_task = (kinematics.at_tip_point(kin), poses[-2][1]) if frame == "world" else (kin, None)
    # Where it can, a world-frame task also ends before the last joint's turn, and R_task is
    # then root ← those axes (recursions.before_last_turn): J̇ q̇ needs nothing else, the
    # sweeps also the last row of τ̄ turned (recursive_parts).
    ended = rec.before_last_turn(chain, task_kin) if frame == "world" else None
    sweep_kin, R_task = (task_kin, R_task) if ended is None else (ended.kin, ended.R)
    bias = rec.task_acceleration(rec.bias_tip_acceleration(chain, sweep_kin, qd), frame, R_task)[rows]
    # J by forward kinematics (for NAME_jacobian and the naive route): cheaper than
    # differentiating eq. 39's sweep (Panda 287 against 620 operations).
    jacobian = kinematics.task_jacobian(chain, kin, frame, rows)
    # Without a null space (as many task axes as velocities) τ₀ drops out of the law exactly,
    # 1 − Jᵀ J̄ᵀ = 0: it is left out, which saves the cancellation τ₀ − Jᵀ Λ J M⁻¹ τ₀.
    tau0 = symbols["tau0"] if m < chain.nv else None
    if options.algorithm == "recursive":
        tau = task_torques(chain, kin, rows, frame)(symbols["f"])
        parts = recursive_parts(chain, kin, task_kin, ended, options, symbols, one, R_task, tau0)
    else:
        parts = naive_parts(chain, kin, options, symbols, one, jacobian, bias, tau0)
        tau = parts.torques(symbols["f"])
    pose_outputs = {"tau": tau, "pos": position, "rot": ca.reshape(R_tip, 9, 1),
                  "J": ca.reshape(jacobian, m * chain.nv, 1), "a": bias}
    return _results(chain, kin, parts, pose_outputs, symbols, one, tau0, m)


def _results(chain: Chain, kin: kinematics.Kinematics, parts: "TaskParts", pose_outputs: dict[str, ca.SX],
             symbols: dict[str, ca.SX], one, tau0: ca.SX | None, m: int) -> Trace:
    """The outputs that combine the factor of Ω with the parts, undamped and damped, beside
    the kinematic ones (``tau``, ``pos``, ``rot``, ``J``, ``a``) and ``g``."""
    basis = parts.basis
    damping = symbols["damping"]
    traced = {}
    for damped in (False, True):
        factor = linalg.cholesky(parts.omega + damping * ca.SX.eye(m), min_pivot=damping, one=one,
                                 blocks=parts.blocks) if damped \
            else linalg.cholesky(parts.omega, one=one, blocks=parts.blocks)
        traced["all" if damped else "none"] = {
            "lambda": ca.reshape(basis.inverse_to_task(factor), m * m, 1),
            "omega": ca.reshape(basis.matrix_to_task(parts.omega), m * m, 1),
            "mu": -basis.to_task(linalg.solve(factor, parts.velocity)),
            "p": -basis.to_task(linalg.solve(factor, parts.gravity)),
            "mu_beside_lambda": -basis.solve_beside_inverse(factor, parts.velocity),
            "p_beside_lambda": -basis.solve_beside_inverse(factor, parts.gravity),
            "osc_tau": control_law(parts, factor, symbols["a_des"], tau0),
            "g": rec.joint_gravity_torques(chain, kin, parts.inertias),
            "pivots": factor.pivots,
            "omega_diag": ca.diag(parts.omega),
            **pose_outputs,
        }
    return Trace(traced, parts.columns)


def control_law(parts: "TaskParts", factor: linalg.Cholesky, a_des: ca.SX, tau0: ca.SX | None) -> ca.SX:
    """``τ = τ₀ + Jᵀ Ω⁻¹ (a_des − β̇(τ₀))`` with ``factor`` the factor of Ω (or of a damped Ω)
    (docs/design.md, "The control law without forming Λ"); no τ₀ where there is no null space."""
    return (tau0 if tau0 is not None else 0) + parts.torques(linalg.solve(factor, parts.basis.to_basis(a_des)
                                                                          - parts.posture))


@dataclass(frozen=True)
class TaskParts:
    """What the factor of Ω is combined with, all in the factor's coordinates (``basis``):
    Ω, the task accelerations ``S β̇`` without torques (velocity part, gravity part) and at
    ``τ = τ₀`` with both (the law's; ``τ = 0`` where there is no null space), the map
    ``f → (S J)ᵀ f``, and the body inertias."""

    omega: ca.SX
    velocity: ca.SX
    gravity: ca.SX
    posture: ca.SX
    torques: Callable[[ca.SX], ca.SX]
    inertias: list[Sym6]
    basis: "TaskBasis | TipBasis"
    columns: int | None = None  # bodies eq. 58 carried as columns (recursions.Columns)
    blocks: tuple[int, ...] = ()  # the rows of each task frame, Ω's blocks (factored by blocks); () one frame


def task_torques(chain: Chain, kin: kinematics.Kinematics, rows: list[int], frame: str) -> Callable[[ca.SX], ca.SX]:
    """``f ↦ (S J)ᵀ f`` by eq. 39: ``f`` fills the selected rows of the tip force."""

    def torques(task_force: ca.SX) -> ca.SX:
        force = ca.SX.zeros(len(TASK_AXES))
        for k, row in enumerate(rows):
            force[row] = task_force[k]
        return rec.joint_torques(chain, kin, force, frame)

    return torques


def recursive_parts(chain: Chain, kin: kinematics.Kinematics, task_kin: kinematics.Kinematics, ended: rec.BeforeLastTurn | None,
                     options: GenerationOptions, symbols: dict[str, ca.SX], one, R_task: ca.SX | None,
                     tau0: ca.SX | None) -> TaskParts:
    """The paper's sweeps. ``kin`` carries the payload (in tip axes) into the articulated
    inertias; the sweeps after them use ``task_kin``: a world-frame task ends them at the
    tip point in the last body's axes, never in the tip's, and, where ``ended`` is given,
    before the last joint's turn (recursions.before_last_turn); ``R_task`` is root ← the
    axes they end in. The bias forces stay in body axes (``task_kin``).
    For one of whole blocks (x,y,z and/or rx,ry,rz) the factor works in those axes:
    ``Ω_world = R̂ Ω R̂ᵀ`` with ``R̂ = diag(R_task, ..)`` orthogonal, so Ω's factor serves
    (``Ω + d·1`` alike), μ and p are rotated as vectors at the end, and the law never
    rotates at all."""
    rows, frame, qd = options.task_indices, options.frame, symbols["qd"]
    art = rec.articulated_inertias(chain, kin, one, symbols["payload"] if options.payload else None)
    kin = task_kin
    path = None if ended is None else (ended.kin, ended.articulated(art))
    swept = (kin, art) if path is None else path
    columns = rec.cheapest_columns(chain, *swept)
    W = rec.compliance_sweep(chain, *swept, columns)
    motions = (rec.free_tip_acceleration(chain, kin, art, qd, gravity=False, ended=path),
               rec.free_tip_acceleration(chain, kin, art, None, gravity=True, R_last=R_task, ended=path),
               rec.free_tip_acceleration(chain, kin, art, qd, gravity=True, tau=tau0, R_last=R_task, ended=path))
    kin = swept[0]
    rotated = tip_basis(rows, R_task) if frame == "world" else None
    if rotated is None:
        omega = rec.task_compliance(W, frame, R_task)[rows, rows]
        accelerations = [rec.task_acceleration(motion, frame, R_task)[rows] for motion in motions]
        torques, basis = task_torques(chain, kin, rows, frame), TaskBasis()
    else:
        omega = rec.task_compliance(W, "local", None)[rows, rows]
        accelerations = [rec.classical_acceleration(motion)[rows] for motion in motions]
        torques, basis = task_torques(chain, kin, rows, "local"), rotated
    return TaskParts(omega, *accelerations, torques, list(art.I), basis, columns)


def naive_parts(chain: Chain, kin: kinematics.Kinematics, options: GenerationOptions, symbols: dict[str, ca.SX],
                 one, jacobian: ca.SX, bias: ca.SX, tau0: ca.SX | None) -> TaskParts:
    """The naive route (naive.py), in the task's coordinates: J M⁻¹ Jᵀ with M's factor."""
    inertias = rec.body_inertias(chain, kin, symbols["payload"] if options.payload else None)
    joints = naive.joint_space(chain, kin, inertias, jacobian, symbols["qd"], one)
    return TaskParts(
        omega=joints.compliance(),
        velocity=joints.tip_acceleration(-joints.c, bias),
        gravity=-ca.mtimes(jacobian, joints.solve(joints.g)),
        posture=joints.tip_acceleration((tau0 if tau0 is not None else 0) - joints.c - joints.g, bias),
        torques=lambda task_force: ca.mtimes(jacobian.T, task_force),
        inertias=inertias,
        basis=TaskBasis(),
    )


class TaskBasis:
    """The factor works in the task's own coordinates: nothing to rotate."""

    @staticmethod
    def to_task(v: ca.SX) -> ca.SX:
        return v

    @staticmethod
    def to_basis(v: ca.SX) -> ca.SX:
        return v

    @staticmethod
    def matrix_to_task(M: ca.SX) -> ca.SX:
        return M

    @staticmethod
    def inverse_to_task(factor: linalg.Cholesky) -> ca.SX:
        return linalg.inverse(factor)

    @staticmethod
    def solve_beside_inverse(factor: linalg.Cholesky, v: ca.SX) -> ca.SX:
        return linalg.solve(factor, v)


@dataclass(frozen=True)
class TipBasis:
    """``R̂ = diag(R, ...)``, one ``R`` per selected whole block: the last body's axes (at
    the tip point) → root axes."""

    R: ca.SX
    blocks: int  # 1 or 2

    def to_task(self, v: ca.SX) -> ca.SX:
        return ca.vertcat(*[ca.mtimes(self.R, v[3 * b:3 * b + 3]) for b in range(self.blocks)])

    def to_basis(self, v: ca.SX) -> ca.SX:
        return ca.vertcat(*[ca.mtimes(self.R.T, v[3 * b:3 * b + 3]) for b in range(self.blocks)])

    def matrix_to_task(self, M: ca.SX) -> ca.SX:
        """``R̂ M R̂ᵀ`` for a symmetric ``M``."""
        if self.blocks == 1:
            return rotate_symmetric(self.R, M)
        return rotate_sym6(self.R, Sym6(M[0:3, 0:3], M[0:3, 3:6], M[3:6, 3:6])).dense()

    def inverse_to_task(self, factor: linalg.Cholesky) -> ca.SX:
        """``R̂ Ω⁻¹ R̂ᵀ = Nᵀ D⁻¹ N`` with ``N = L⁻¹ R̂ᵀ``: the rotation meets the triangular
        factor, not the full Λ."""
        return linalg.gram(self._rotated_factor(factor), factor.inv_diag)

    def solve_beside_inverse(self, factor: linalg.Cholesky, v: ca.SX) -> ca.SX:
        """``R̂ Ω⁻¹ v = Nᵀ D⁻¹ L⁻¹ v`` with inverse_to_task's ``N``: where Λ is computed too,
        ``Nᵀ`` (27 non-zeros) costs less than the back substitution and the rotation of
        ``to_task(solve(factor, v))`` (Panda's `dynamics`: 12 operations fewer per vector)."""
        y = linalg.divide_by_pivots(factor, linalg.forward_substitution(factor, v))
        return ca.mtimes(self._rotated_factor(factor).T, y)

    def _rotated_factor(self, factor: linalg.Cholesky) -> ca.SX:
        """``N = L⁻¹ R̂ᵀ`` by forward substitution on the columns of ``R̂ᵀ``, without forming
        ``L⁻¹`` (Panda's `lambda`: 19 operations fewer; built again where needed, CSE merges it)."""
        columns = ca.SX.eye(3 * self.blocks)  # R̂ᵀ's column c is to_basis(e_c)
        return ca.horzcat(*[linalg.forward_substitution(factor, self.to_basis(columns[:, c]))
                            for c in range(columns.shape[1])])


def tip_basis(rows: list[int], R_tip: ca.SX) -> TipBasis | None:
    """The tip basis where the task rows are whole blocks (``x,y,z`` and/or ``rx,ry,rz``)."""
    selected = set(rows)
    blocks = [b for b in (0, 3) if selected & {b, b + 1, b + 2}]
    if any(not {b, b + 1, b + 2} <= selected for b in blocks):
        return None
    return TipBasis(R_tip, len(blocks))


def _stacked_trace(chain: Chain, options: GenerationOptions, symbols: dict[str, ca.SX], one) -> Trace:
    """Several task frames (``chain.tips``): the task vector is the tips' blocks in order.
    Ω by recursions.stacked_compliance; per tip, its accelerations, Jacobian, pose and
    J̇ q̇ by the single-frame recursions on that tip's path (Chain.for_tip; common
    subexpressions are shared); ``Jᵀ f`` and the law's torques by one force sweep with each
    tip's ``E_aᵀ f_a`` on its body. The factor works in the task coordinates (TaskBasis)."""
    q, qd, frame = symbols["q"], symbols["qd"], options.frame
    m = options.task_dim
    kin = kinematics.link_transforms(chain, q, one if options.real == "float" else 1.0)
    art = rec.articulated_inertias(chain, kin, one, symbols["payload"] if options.payload else None)
    tau0 = symbols["tau0"] if m < chain.nv else None
    views = [chain.for_tip(k) for k in range(len(chain.tips))]
    # The bias forces of the three motions (velocity, gravity, the posture's τ₀): tree-wide,
    # the same for every tip.
    sweeps = (rec.bias_sweep(chain, kin, art, qd), rec.bias_sweep(chain, kin, art, None),
              rec.bias_sweep(chain, kin, art, qd, tau0))
    pieces = []
    for view, rows in zip(views, options.rows_per_tip):
        view_kin = kinematics.tip_kinematics(view, kin)
        position, R_tip = kinematics.tip_pose(view, view_kin)
        R = R_tip if frame == "world" else None
        motions = (rec.free_tip_acceleration(view, view_kin, art, qd, gravity=False, sweep=sweeps[0]),
                   rec.free_tip_acceleration(view, view_kin, art, None, gravity=True, sweep=sweeps[1]),
                   rec.free_tip_acceleration(view, view_kin, art, qd, gravity=True, tau=tau0, sweep=sweeps[2]))
        pieces.append({
            "path": tuple(view.path), "E": rec.task_map(view_kin, frame, rows, R),
            "accelerations": [rec.task_acceleration(motion, frame, R)[rows] for motion in motions],
            "J": kinematics.task_jacobian(view, view_kin, frame, rows), "pos": position, "rot": R_tip,
            "a": rec.task_acceleration(rec.bias_tip_acceleration(view, view_kin, qd), frame, R)[rows],
        })
    offsets = [0]
    for piece in pieces:
        offsets.append(offsets[-1] + piece["E"].shape[0])

    def torques(task_force: ca.SX) -> ca.SX:
        forces = [zero6() for _ in range(chain.n)]
        base = zero6() if kin.base is not None else None
        for piece, start, end in zip(pieces, offsets, offsets[1:]):
            wrench = vec6(ca.mtimes(piece["E"].T, task_force[start:end]))
            if not piece["path"]:  # a frame on the floating base: the wrench is on the base
                base = base + wrench
                continue
            body = piece["path"][-1]
            forces[body] = forces[body] + wrench
        return rec.torques_of_body_forces(chain, kin, forces, base)

    omega = rec.stacked_compliance(chain, kin, art, [(piece["path"], piece["E"]) for piece in pieces])
    velocity, gravity, posture = (ca.vertcat(*[piece["accelerations"][k] for piece in pieces]) for k in range(3))
    parts = TaskParts(omega, velocity, gravity, posture, torques, list(art.I), TaskBasis(),
                      blocks=tuple(len(task) for task in options.tasks))
    jacobian = ca.vertcat(*[piece["J"] for piece in pieces])
    pose_outputs = {"tau": torques(symbols["f"]),
                    "pos": ca.vertcat(*[piece["pos"] for piece in pieces]),
                    "rot": ca.vertcat(*[ca.reshape(piece["rot"], 9, 1) for piece in pieces]),
                    "J": ca.reshape(jacobian, m * chain.nv, 1),
                    "a": ca.vertcat(*[piece["a"] for piece in pieces])}
    traced = _results(chain, kin, parts, pose_outputs, symbols, one, tau0, m)
    if options.contacts:
        results = traced.results["none"]
        results.update(whole_body(results["osc_tau"], jacobian, options.contact_rows, symbols, one))
        traced.results["tasks"] = _task_damped(parts, jacobian, options, symbols, one, tau0)
    return traced


def _task_damped(parts: "TaskParts", jacobian: ca.SX, options: GenerationOptions, symbols: dict[str, ca.SX], one,
                 tau0: ca.SX | None) -> dict[str, ca.SX]:
    """The whole-body law with ``Ω + damping·P``, P the identity on the task rows and zero on
    the contacts': a damped contact row would let a stance foot accelerate. The contact rows'
    pivots stay Ω's (checked against the threshold); the task rows' are at least the damping."""
    m, m_c, damping = options.task_dim, options.contact_dim, symbols["damping"]
    P = ca.diag(ca.vertcat(ca.DM.zeros(m_c), ca.DM.ones(m - m_c)))
    factor = linalg.cholesky(parts.omega + damping * P, min_pivot=damping, one=one, floor_from=m_c,
                             blocks=parts.blocks)
    law = control_law(parts, factor, symbols["a_des"], tau0)
    return {"pivots": factor.pivots, "omega_diag": ca.diag(parts.omega),
            **whole_body(law, jacobian, options.contact_rows, symbols, one)}


def whole_body(law: ca.SX, J: ca.SX, contact_rows: list[tuple[int, int]], symbols: dict[str, ca.SX],
               one) -> dict[str, ca.SX]:
    """The whole-body law (docs/conventions.md, "Contacts and the whole-body law"): the osc law
    on the stacked rows, ``Γ = Jᵀ(Λ a + μ + p) + (1 − Jᵀ J̄ᵀ) Sᵀ τ₀``, realised by the actuated
    joints and the stance contacts' forces, ``Γ = Sᵀ τ + J_cᵀ f``. The base rows say
    ``J_c,bᵀ f = Γ_b``. With ``W = diag(w)``, each contact's rows weighted by its ``stance``
    entry (0 in swing, 1 in stance), ``f = W J_c,b (J_c,bᵀ W J_c,b)⁻¹ Γ_b`` is the solution of
    least ``Σ |f_k|² / w_k`` (the least-norm one among the stance contacts where w is 0 or 1;
    a swing contact's force is 0): one 6 × 6 factor, no comparison in the code. Then
    ``τ = Γ_a − J_c,aᵀ f``. ``J`` is the stacked Jacobian, the contacts' rows first."""
    base = ca.vertcat(ca.SX.zeros(BASE_DOFS), symbols["tau0_actuated"])
    gamma = ca.substitute(law, symbols["tau0"], base)  # τ₀ = Sᵀ τ₀,a: nothing on the base
    stance = symbols["stance"]
    weights = [stance[k] for k, (start, end) in enumerate(contact_rows) for _ in range(start, end)]
    m_c = contact_rows[-1][1]
    J_cb = J[0:m_c, 0:BASE_DOFS]
    gram = linalg.gram(J_cb, weights)
    factor = linalg.cholesky(gram, one=one)
    y = linalg.solve(factor, gamma[0:BASE_DOFS])
    force = ca.vertcat(*[weights[r] * ca.dot(J_cb[r, :].T, y) for r in range(m_c)])
    tau = gamma[BASE_DOFS:] - ca.mtimes(J[0:m_c, BASE_DOFS:].T, force)
    return {"wbc_tau": tau, "wbc_force": force, "stance_pivots": factor.pivots, "stance_diag": ca.diag(gram)}
