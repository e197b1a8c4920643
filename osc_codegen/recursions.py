"""Stage 2: the recursions of Kreutz-Delgado, Jain and Rodriguez (IJRR 1992).

Bodies are numbered from the base (1..n) as in Featherstone; the paper numbers
them from the tip; docs/design.md, "Conventions and notation", maps one onto the other.
Every function takes the :class:`~osc_codegen.model.Chain` and CasADi symbols
and returns expressions; nothing else happens here. The poses, velocities and Jacobians
the sweeps read are kinematics.py's; the dense factors and solves, linalg.py's.

Inside the sweeps spatial vectors are ``[angular; linear]`` in each body's
internal frame (joint axis on ``z``, so ``S_i = [e_z; 0]`` and ``S_iᵀ x`` picks
one entry). The task-space results are reordered to ``[linear; angular]``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from .compact import column_kernel, kernel
from .kinematics import (
    Kinematics,
    base_velocity,
    constant_transform,
    frame_poses,
    link_velocities,
    motion_subspace,
    subspace_index,
)
from .linalg import Cholesky, cholesky, forward_substitution, gram, inverse, solve
from .model import Chain, Link
from .operations import expression_operations
from .spatial import (
    AnyTransform,
    Composite,
    Sym6,
    Transform,
    Vec6,
    compliance_congruence,
    constant_values,
    inertia_congruence,
    rigid_body_inertia,
    rotate_sym6,
    sym6,
    symmetric,
    transform_force,
    transform_force_back,
    transform_motion,
    transform_point_back,
    unit_z_angular,
    unit_z_linear,
    vec6,
    zero6,
)

# --- generalised forces: the floating base's wrench and the joints' torques -----------


def base_force(tau: ca.SX | None) -> Vec6:
    """The wrench ``[n; f]`` on the floating base from ``τ = [f n ...]``."""
    return zero6() if tau is None else Vec6(tau[3:6], tau[0:3])


def add_to_parent(chain: Chain, items: list, base, i: int, value):
    """``value`` (an inertia or a force, already in the parent's coordinates) added to body
    i's parent in ``items`` or, where i hangs from the root, to ``base`` (None for a fixed
    root, which takes nothing); returns ``base``."""
    parent = chain.parent(i)
    if parent >= 0:
        items[parent] = items[parent] + value
        return base
    return None if base is None else base + value


def generalized_forces(chain: Chain, joint_torques, base: Vec6 | None) -> ca.SX:
    """``τ`` in the API's order: the base's ``[f; n]`` (floating base only), then the joints'."""
    tau = ca.vertcat(*joint_torques)
    if chain.base is None:
        return tau
    assert base is not None
    return ca.vertcat(base.lin, base.ang, tau)


# --- articulated inertias, eq. 37 (tip → base) ----------------------------------------


@dataclass(frozen=True)
class ArticulatedBody:
    """Per body: ``I^A_i``, ``U_i = I^A_i S_i``, ``D_i = S_iᵀ U_i``, ``1/D_i``,
    ``I^a_i = I^A_i − U_i D_i⁻¹ U_iᵀ`` (the paper's P(k), G(k) D(k), D(k), τ̄ P) and
    ``g_i``, the row of ``τ̄_i = 1 − S_i u_iᵀ`` along the joint axis (tau_bar_row)."""

    IA: tuple[Sym6, ...]
    U: tuple[Vec6, ...]
    D: tuple[ca.SX, ...]
    D_inv: tuple[ca.SX, ...]
    Ia: tuple[Sym6, ...]
    I: tuple[Sym6, ...]  # the rigid bodies' own inertias ``I_i``
    g: tuple[Vec6, ...]
    base: "FloatingBody | None" = None


def tau_bar_row(k: int, U: Vec6, D_inv, armature, rigid: bool) -> Vec6:
    """Row ``k`` of ``τ̄ = 1 − S uᵀ`` (``S = e_k``, ``u = U / D``, the paper's Kalman gain G):
    ``g = e_k − u``, the only row of τ̄ that is not a unit row. Without armature (``rigid``)
    ``D = U_k``, so ``g_k = 0`` exactly and is written so; with armature ``a``,
    ``g_k = 1 − U_k / (U_k + a) = a / D``. Eq. 58's projection, eq. 58 in columns and the
    accelerations of eq. 69–72 all use this row, ``(τ̄ x)_k = g·x``; off the axis,
    ``g = −U / D`` also gives eq. 37's ``I^a = I^A + g Uᵀ`` and the bias forces'
    ``U D⁻¹ = e_k − g``."""
    scale, Uv = -D_inv, U.stacked()
    g = [Uv[j] * scale for j in range(6)]
    g[k] = ca.SX(0) if rigid else armature * D_inv
    return vec6(ca.vertcat(*g))


@dataclass(frozen=True)
class FloatingBody:
    """The floating base's rigid inertia, its articulated inertia ``I^A_0`` (its six
    joint coordinates free, so ``D_0 = I^A_0`` is a 6×6) and the Cholesky factor of it."""

    I: Sym6
    IA: Sym6
    factor: "Cholesky"

    def acceleration(self, force: Vec6) -> Vec6:
        """``(I^A_0)⁻¹ f`` with the factor."""
        return vec6(solve(self.factor, force.stacked()))

    def compliance(self) -> Sym6:
        """``Ω_0 = (I^A_0)⁻¹``: the base's compliance (eq. 58 with ``S_0 = 1``)."""
        return sym6(inverse(self.factor))


def body_inertias(chain: Chain, kin: Kinematics, payload: ca.SX | None = None) -> list[Sym6]:
    """Each body's spatial inertia ``I_i`` at its origin; with ``payload`` (see
    catalog.PAYLOAD_LAYOUT, in the tip frame) added to the last body through ``X_tipᵀ I X_tip``;
    with several task frames, ten numbers per tip, each on its own body and tip frame."""
    inertias = [rigid_body_inertia(link.mass, link.com, link.inertia_com) for link in chain.links]
    if payload is None:
        return inertias
    tips = [(tip.path[-1], constant_transform(tip.placement)) for tip in chain.tips] if chain.tips \
        else [(chain.path[-1], kin.X_tip)]
    for k, (body, X_tip) in enumerate(tips):
        m, c, I = payload[10 * k], payload[10 * k + 1:10 * k + 4], payload[10 * k + 4:10 * k + 10]
        inertia_com = ca.vertcat(ca.horzcat(I[0], I[1], I[2]), ca.horzcat(I[1], I[3], I[4]),
                                 ca.horzcat(I[2], I[4], I[5]))
        inertias[body] = inertias[body] + inertia_congruence(X_tip, rigid_body_inertia(m, c, inertia_com))
    return inertias


def base_inertia(chain: Chain) -> Sym6 | None:
    """The floating base's rigid inertia, where there is one."""
    base = chain.base
    return None if base is None else rigid_body_inertia(base.mass, base.com, base.inertia_com)


def articulated_inertias(chain: Chain, kin: Kinematics, one=1.0, payload: ca.SX | None = None) -> ArticulatedBody:
    """Eq. 37: ``I^A_{λ(i)} += X_iᵀ (I^A_i − U_i D_i⁻¹ U_iᵀ) X_i``, from the leaves to the
    root (``λ(i)`` the parent; the floating base, where there is one, collects the rest).

    ``one`` is the numerator of the reciprocals: 1, or the generated code's input ``one``
    (see ``functions.build_functions``); ``payload`` a runtime inertia on the tip (see body_inertias)."""
    n = chain.n
    I = body_inertias(chain, kin, payload)
    IA: list[Sym6] = list(I)
    U: list[Vec6] = [zero6()] * n
    D: list[ca.SX] = [ca.SX(0)] * n
    D_inv: list[ca.SX] = [ca.SX(0)] * n
    g: list[Vec6] = [zero6()] * n
    Ia: list[Sym6] = [IA[0]] * n
    I_base = base_inertia(chain)
    IA_base = I_base
    for i in reversed(range(n)):
        link = chain.links[i]
        U[i], D[i], D_inv[i], g[i], Ia[i] = articulated_step(IA[i], subspace_index(link), link.prismatic,
                                                            ca.SX(link.armature), link.armature == 0, one)
        IA_base = add_to_parent(chain, IA, IA_base, i, seen_from_parent(kin.X[i], Ia[i]))
    base = None if IA_base is None else FloatingBody(I_base, IA_base, cholesky(IA_base.dense(), one=one))
    return ArticulatedBody(tuple(IA), tuple(U), tuple(D), tuple(D_inv), tuple(Ia), tuple(I), tuple(g), base)


@kernel
def articulated_step(IA: Sym6, k: int, prismatic: bool, armature: ca.SX, rigid: bool,
                     one) -> tuple[Vec6, ca.SX, ca.SX, Vec6, Sym6]:
    """Eq. 37 at one body, joint axis ``k`` (``rigid``: no armature): ``U``, ``D``, ``1/D``,
    ``g`` (tau_bar_row) and ``I^a``."""
    S = unit_z_linear() if prismatic else unit_z_angular()
    U = IA.apply(S)
    D = S.dot(U) + armature
    D_inv = one / D
    g = tau_bar_row(k, U, D_inv, armature, rigid)
    if rigid:
        # I^a_i = I^A_i + g_i U_iᵀ off the axis (g_i = −U_i / D_i there, shared with eq. 58);
        # I^a_i S_i = U_i (1 − S_iᵀ U_i / D_i) is zero exactly: the axis row and column.
        Ia = IA.plus_outer(g, U, k)
    else:
        Ia = IA.plus_outer(U.scaled(-D_inv), U)
    return U, D, D_inv, g, Ia


@kernel
def seen_from_parent(X: AnyTransform, Ia: Sym6) -> Sym6:
    """``X_iᵀ I^a_i X_i``: body i's articulated inertia in its parent's coordinates (eq. 37)."""
    return inertia_congruence(X, Ia)


# --- operational-space compliance, eqs. 57–58, 60–61 (base → tip) ---------------------


def project_compliance(W: Sym6, g: Vec6, D_inv, k: int) -> Sym6:
    """Eq. 58's step at one body: ``τ̄ W τ̄ᵀ + S D⁻¹ Sᵀ`` with ``τ̄ = 1 − S uᵀ``.

    With ``S = e_k`` only row ``k`` of τ̄ is not a unit row (``gᵀ``, tau_bar_row), so only
    row and column ``k`` change: ``N_kj = (W g)_j`` for ``j ≠ k`` and
    ``N_kk = gᵀ W g + D⁻¹``."""
    M = W.dense()
    gv = g.stacked()
    z = ca.mtimes(M, gv)
    s = ca.dot(gv, z)

    def entry(i: int, j: int):
        if i == k and j == k:
            return s + D_inv
        if i == k:
            return z[j]
        if j == k:
            return z[i]
        return M[i, j]

    N = symmetric(entry, 6)
    return Sym6(N[0:3, 0:3], N[0:3, 3:6], N[3:6, 3:6])


@dataclass(frozen=True)
class Columns:
    """Eq. 58 unrolled while Ω's rank is low: ``Ω_i = Σ_{k ≤ i} y_k D_k⁻¹ y_kᵀ``, each body's
    column ``y_k = S_k`` at body k, then ``y_k ← τ̄_i X_i y_k`` (``τ̄_i = 1 − S_i u_iᵀ``, whose
    one non-unit row is ``g_i``, tau_bar_row) at each body i after it: the step of eq. 58 is a
    congruence, so it moves each rank-one term, and adds body i's. Moving a few columns costs
    less than moving the dense 6×6 (docs/operation-counts.md has the measured savings)."""

    y: tuple[Vec6, ...] = ()
    d: tuple[ca.SX, ...] = ()

    def step(self, X: AnyTransform, link: Link, g: Vec6, D_inv) -> "Columns":
        """Through ``X_i``, projected by body i's joint (``(τ̄ y)_k = g·y``), with body i's
        column added."""
        k, gv = subspace_index(link), g.stacked()
        moved = []
        for y in self.y:
            y = transform_motion(X, y).stacked()
            y[k] = ca.dot(gv, y)
            moved.append(vec6(y))
        return Columns((*moved, motion_subspace(link)), (*self.d, D_inv))

    def moved(self, X: AnyTransform) -> "Columns":
        """Through ``X`` alone (the tip transform)."""
        return Columns(tuple(transform_motion(X, y) for y in self.y), self.d)

    def matrix(self) -> Sym6:
        """``Σ y_k D_k⁻¹ y_kᵀ = Yᵀ diag(D⁻¹) Y`` with the columns as the rows of ``Y``."""
        return sym6(gram(ca.horzcat(*[y.stacked() for y in self.y]).T, self.d))


#: The most bodies carried as Columns: past six columns the dense form is cheaper on every
#: robot tried but chains of dense URDF rotations (random chains: 7 or 8, a few percent).
MAX_COLUMNS = 8


def compliance_sweep(chain: Chain, kin: Kinematics, art: ArticulatedBody, columns: int = 0) -> Sym6:
    """Eq. 58 from ``Ω_0 = 0`` (a fixed root) or ``Ω_0 = (I^A_0)⁻¹`` (a floating base),
    along the path to the tip: ``Ω_i = ψ_i* (X_i Ω_{i−1} X_iᵀ) ψ_i + S_i D_i⁻¹ S_iᵀ``;
    returns the compliance at the tip frame in tip coordinates (eq. 60–61). The first
    ``columns`` bodies of the path are carried as Columns (a fixed root only; see
    cheapest_columns), the rest dense. Free branches enter only through the articulated
    inertias of the path."""
    if columns and art.base is not None:
        raise ValueError("a floating base's compliance is dense from the start: no columns")
    return _compliance(chain, kin, art, list(chain.path), columns, kin.X_tip)


def _compliance(chain: Chain, kin: Kinematics, art: ArticulatedBody, bodies: list[int], columns: int,
                X_end: AnyTransform | None) -> Sym6:
    """Eq. 58 over ``bodies`` (a head of the path), the first ``columns`` as Columns, then
    through ``X_end`` where given (a fixed root where ``columns`` > 0)."""
    if art.base is not None:
        W = art.base.compliance()
    elif columns:
        head = Columns()
        for i in bodies[:columns]:
            head = head.step(kin.X[i], chain.links[i], art.g[i], art.D_inv[i])
        if columns == len(bodies):
            return (head.moved(X_end) if X_end is not None else head).matrix()
        W = head.matrix()
    else:
        zero = ca.SX.zeros(3, 3)
        W = Sym6(zero, zero, zero)
    for i in bodies[columns:]:
        W = project_compliance(compliance_congruence(kin.X[i], W), art.g[i], art.D_inv[i],
                               subspace_index(chain.links[i]))
    return compliance_congruence(X_end, W) if X_end is not None else W


def cheapest_columns(chain: Chain, kin: Kinematics, art: ArticulatedBody) -> int:
    """The number of bodies carried as Columns that makes Ω cheapest, 0 … MAX_COLUMNS (0 with
    a floating base, whose ``Ω_0`` is dense). Each count is traced on the first
    ``MAX_COLUMNS + 1`` bodies only: past them every count is dense and costs the same."""
    if art.base is not None:
        return 0
    path = list(chain.path)
    head = path[:MAX_COLUMNS + 1]
    X_end = kin.X_tip if len(head) == len(path) else None
    costs = [expression_operations(_compliance(chain, kin, art, head, k, X_end).dense())
             for k in range(len(head) + 1)]
    return costs.index(min(costs))


def task_compliance(W_tip: Sym6, frame: str, R_tip: ca.SX | None) -> ca.SX:
    """Ω in the task frame as a dense symmetric 6×6, ``[linear; angular]`` order."""
    if frame == "world":
        W_tip = rotate_sym6(R_tip, W_tip)
    swapped = Sym6(W_tip.C, W_tip.B.T, W_tip.A)
    return swapped.dense()


# --- several task frames: the stacked compliance (eqs. 57-61 on a tree) ---------------


def task_map(kin: Kinematics, frame: str, rows: list[int], R_tip: ca.SX | None) -> ca.SX:
    """``E_a``: the body's spatial motion ``[ω; v]`` in its coordinates → the task's rows
    ``[linear; angular]`` in the task frame at the tip (``kin.X_tip``): the tip frame's own
    axes (``local``), or the root's (``world``, ``R_tip`` root ← tip). Built column by column
    from the unit motions; the constant zeros and ones fold away."""
    columns = []
    for i in range(6):
        unit = ca.SX.zeros(6)
        unit[i] = 1
        v = transform_motion(kin.X_tip, vec6(unit))
        lin, ang = (v.lin, v.ang) if frame == "local" else (ca.mtimes(R_tip, v.lin), ca.mtimes(R_tip, v.ang))
        columns.append(ca.vertcat(lin, ang)[rows])
    return ca.horzcat(*columns)


def propagate_task_map(chi: ca.SX, X: AnyTransform, link: Link, g: Vec6) -> ca.SX:
    """``χ_{λ(j)} = χ_j τ̄_j X_j``: a task map from body j's motions to its parent's, row by row."""
    return carry_row(chi.T, X, subspace_index(link), g).T


@column_kernel()
def carry_row(rho: ca.SX, X: AnyTransform, k: int, g: Vec6) -> ca.SX:
    """One row ``ρ`` of :func:`propagate_task_map` (as a column) for joint axis ``k``: a
    covector (a force), so ``ρ τ̄`` replaces entry ``k`` by ``ρ_k g`` (tau_bar_row), then
    ``ρ X = (Xᵀ ρᵀ)ᵀ`` moves it as a force to the parent."""
    gv = g.stacked()
    projected = ca.vertcat(*[(rho[i] if i != k else 0) + rho[k] * gv[i] for i in range(6)])
    return transform_force_back(X, vec6(projected)).stacked()


#: The floating base as the common body of two paths, in the maps of task_maps.
BASE = -1


def task_maps(chain: Chain, kin: Kinematics, art: ArticulatedBody,
              tasks: list[tuple[tuple[int, ...], ca.SX]]) -> list[dict[int, ca.SX]]:
    """Each task's map ``χ_{a,j}`` at every body j of its path, carried up from ``χ_{a,b(a)} =
    E_a`` by propagate_task_map; with a floating base also ``χ_{a,0}`` at BASE."""
    maps = []
    for path, E in tasks:
        chi = {path[-1] if path else BASE: E}  # a frame on the floating base: its map is already the base's
        for index in reversed(range(len(path))):
            j = path[index]
            parent = path[index - 1] if index > 0 else BASE
            if parent == BASE and art.base is None:
                break
            chi[parent] = propagate_task_map(chi[j], kin.X[j], chain.links[j], art.g[j])
        maps.append(chi)
    return maps


def joint_column(chi: ca.SX, link: Link) -> ca.SX:
    """``χ_{a,j} S_j``: the task rows' response to a unit acceleration of joint j alone,
    column ``k`` of the map (``S_j = e_k``)."""
    return chi[:, subspace_index(link)]


def shared_path(path_a: tuple[int, ...], path_b: tuple[int, ...]) -> tuple[int, ...]:
    """The links both paths run through, from the root (a tree's paths part once)."""
    shared = 0
    while shared < min(len(path_a), len(path_b)) and path_a[shared] == path_b[shared]:
        shared += 1
    return path_a[:shared]


def stacked_compliance(chain: Chain, kin: Kinematics, art: ArticulatedBody,
                       tasks: list[tuple[tuple[int, ...], ca.SX]]) -> ca.SX:
    """Ω = J M⁻¹ Jᵀ of several task frames on a tree, block by block (docs/design.md,
    "Several task frames"): ``tasks`` are ``(path, E_a)``, the links from the root to the
    task's body and its task_map.

    Eq. 58 unrolled into its rank-one terms, as Columns does for one frame: the compliance
    at a body is ``Ω_c = χ_0 Ω_0 χ_0ᵀ + Σ_{j ≤ c} y_j D_j⁻¹ y_jᵀ``, and each term seen
    through two tasks' maps is ``χ_{a,j} S_j``. So ``Ω_ab = χ_{a,0} Ω_0 χ_{b,0}ᵀ +
    Σ_{j ∈ shared path} (χ_{a,j} S_j) D_j⁻¹ (χ_{b,j} S_j)ᵀ``: one map step per body of
    each path (task_maps), one product per shared joint and pair of rows, and the
    base's ``Ω_0 = (I^A_0)⁻¹`` through its factor (``(L⁻¹ χ_{a,0}ᵀ)ᵀ D⁻¹ (L⁻¹
    χ_{b,0}ᵀ)``). No 6×6 compliance is swept (the dense eq. 58 step at every body of the
    union costs more on trees: docs/operation-counts.md). On a fixed base, paths that share no
    joint give an exact zero block."""
    maps = task_maps(chain, kin, art, tasks)
    root: list[tuple[ca.SX, ca.SX]] = []  # (L⁻¹ χ_{a,0}ᵀ, D⁻¹ L⁻¹ χ_{a,0}ᵀ), 6 × r_a, with a floating base
    if art.base is not None:
        factor = art.base.factor
        root = [base_row(chi[BASE].T, factor.L, factor.inv_diag) for chi in maps]
    columns = {(a, j): joint_column(maps[a][j], chain.links[j]) for a, (path, _) in enumerate(tasks) for j in path}
    scaled = {key: column * art.D_inv[key[1]] for key, column in columns.items()}  # c_{a,j} D_j⁻¹

    def block(a: int, b: int) -> ca.SX:
        joints = shared_path(tasks[a][0], tasks[b][0])
        rows, cols = tasks[a][1].shape[0], tasks[b][1].shape[0]
        if not joints and art.base is None:
            return ca.SX.zeros(rows, cols)
        # The base's rows and the shared joints', each as its own argument: the first are
        # base_row's results as it leaves them.
        left_base, right_base = (root[a][1], root[b][0]) if root else (ca.SX(0, rows), ca.SX(0, cols))
        left_joints = ca.vertcat(ca.SX(0, rows), *[scaled[a, j].T for j in joints])
        right_joints = ca.vertcat(ca.SX(0, cols), *[columns[b, j].T for j in joints])
        if a == b:
            return diagonal_block(left_base, left_joints, right_base, right_joints)
        return compliance_column(right_base, right_joints, left_base, left_joints)

    blocks = {(a, b): block(a, b) for a in range(len(tasks)) for b in range(a, len(tasks))}
    return ca.vertcat(*[ca.horzcat(*[blocks[a, b] if a <= b else blocks[b, a].T for b in range(len(tasks))])
                        for a in range(len(tasks))])


@column_kernel()
def base_row(row: ca.SX, L: ca.SX, inv_diag: tuple[ca.SX, ...]) -> tuple[ca.SX, ca.SX]:
    """``y = L⁻¹ ρᵀ`` and ``D⁻¹ y``, ``ρ`` a row of a task's map at the floating base and
    ``L D Lᵀ`` the factor of ``I^A_0``: so ``χ_{a,0} Ω_0 χ_{b,0}ᵀ = (D⁻¹ Y_a)ᵀ Y_b``."""
    y = forward_substitution(Cholesky(L, inv_diag, ca.SX(0, 1)), row)
    return y, ca.vertcat(*[y[i] * inv_diag[i] for i in range(6)])


def _compliance_entry(left_base: ca.SX, left_joints: ca.SX, r: int, right_base: ca.SX, right_joints: ca.SX,
                      c: int) -> ca.SX:
    """``Σ_i left[i, r] right[i, c]``, term by term: the base's six rows, then the shared
    joints' in order."""
    total = ca.SX(0)
    for left, right in ((left_base, right_base), (left_joints, right_joints)):
        for i in range(left.shape[0]):
            total = total + left[i, r] * right[i, c]
    return total


@kernel
def diagonal_block(left_base: ca.SX, left_joints: ca.SX, right_base: ca.SX, right_joints: ca.SX) -> ca.SX:
    """``Ω_aa = leftᵀ right`` for a task with itself, the upper triangle mirrored."""
    return symmetric(lambda r, c: _compliance_entry(left_base, left_joints, min(r, c), right_base, right_joints,
                                                    max(r, c)), left_base.shape[1])


@column_kernel(2)
def compliance_column(right_base: ca.SX, right_joints: ca.SX, left_base: ca.SX, left_joints: ca.SX) -> ca.SX:
    """Column ``c`` of ``Ω_ab = leftᵀ right`` from column ``c`` of ``right``."""
    return ca.vertcat(*[_compliance_entry(left_base, left_joints, r, right_base, right_joints, 0)
                        for r in range(left_base.shape[1])])


# --- free tip acceleration, eqs. 62–68 and 69–72 --------------------------------------


@dataclass(frozen=True)
class TipMotion:
    """The tip's spatial acceleration with ``τ = 0`` and its spatial velocity, both in
    tip coordinates, with the fictitious base acceleration already removed."""

    acceleration: Vec6
    velocity: Vec6


@dataclass(frozen=True)
class BiasSweep:
    """Eqs. 62–68 over the whole tree (tip → base): each body's velocity ``v`` and velocity
    product ``c``, ``u = τ − S·p^A``, and the floating base's bias force ``p^A_0`` (``p_base``, None on
    a fixed base). It is the same for every task frame of a tree, so several frames share
    one."""

    v: list[Vec6]
    c: list[Vec6]
    u: list[ca.SX]
    p_base: Vec6 | None  # the floating base's p^A_0


def bias_sweep(chain: Chain, kin: Kinematics, art: ArticulatedBody, qd: ca.SX | None,
               tau: ca.SX | None = None) -> BiasSweep:
    """The bias forces, leaves → root (the paper's z(k), eqs. 64–66), at generalized forces
    ``tau`` (zero where None) and velocities ``qd`` (zero where None)."""
    n = chain.n
    v, c = link_velocities(chain, kin, qd)
    pA = [art.I[i].bias_force(v[i]) for i in range(n)]
    v_base = base_velocity(chain, qd)
    pA_base = art.base.I.bias_force(v_base) if art.base is not None else None
    u: list[ca.SX] = [ca.SX(0)] * n
    for i in reversed(range(n)):
        link = chain.links[i]
        tau_i = tau[chain.v_offset + i] if tau is not None else ca.SX(0)
        u[i], carried = bias_step(pA[i], art.Ia[i], c[i], art.g[i], tau_i, kin.X[i], subspace_index(link),
                                  link.armature == 0)
        pA_base = add_to_parent(chain, pA, pA_base, i, carried)
    return BiasSweep(v, c, u, pA_base)


def free_tip_acceleration(
    chain: Chain, kin: Kinematics, art: ArticulatedBody, qd: ca.SX | None, gravity: bool,
    tau: ca.SX | None = None, R_last: ca.SX | None = None,
    ended: tuple[Kinematics, ArticulatedBody] | None = None, sweep: BiasSweep | None = None,
) -> TipMotion:
    """Articulated-body forward dynamics (eqs. 62–68 tip → base for the bias forces,
    eqs. 69–72 base → tip for the accelerations) at generalized forces ``tau`` (zero
    where None). Gravity enters as the base acceleration ``a_0 = −g``; the result is the
    true tip acceleration. A floating base's acceleration is ``(I^A_0)⁻¹ (τ_0 − p^A_0)``
    without gravity, which only adds ``g`` to every body's (it falls with them).

    ``R_last``, where the caller has it (a world-frame task): the last body's axes in root
    coordinates; g in those axes is then ``R_lastᵀ g``, a row of ``R_last`` per non-zero
    entry of g, instead of g turned through every body (fewer operations where g has zero
    entries). ``ended``, where given: the kinematics and articulated data of
    the accelerations' sweep, ending in other axes (before_last_turn; ``R_last`` is then its
    ``R``); the bias forces stay in body axes. ``sweep``: the bias forces at the same
    ``qd`` and ``tau``, where the caller has them (several frames share one)."""
    g = ca.SX(ca.DM(chain.gravity)) if gravity else ca.SX.zeros(3)
    sweep = sweep if sweep is not None else bias_sweep(chain, kin, art, qd, tau)
    v, c, u, pA_base = sweep.v, sweep.c, sweep.u, sweep.p_base
    path_kin, path_art = (kin, art) if ended is None else ended
    # The path's velocities in the sweep's axes (only the last body's differ; read on the path only).
    v_path, c_path = (v, c) if ended is None else link_velocities(chain, path_kin, qd)

    # Accelerations, root → tip along the path, from a_0 = −g; the true one adds X_{i,0} g back.
    if art.base is None:
        a, g_body = Vec6(ca.SX.zeros(3), -g), g
    else:
        a, g_body = art.base.acceleration(base_force(tau) - pA_base), ca.mtimes(kin.base.E, g)
    for i in chain.path:
        a = acceleration_step(a, path_kin.X[i], c_path[i], art.D_inv[i], u[i], path_art.g[i],
                              subspace_index(chain.links[i]))
        if R_last is None:
            g_body = ca.mtimes(path_kin.X[i].E, g_body)
    a_tip = transform_motion(path_kin.X_tip, a)
    g_tip = ca.mtimes(path_kin.X_tip.E, g_body if R_last is None else ca.mtimes(R_last.T, g))
    v_tip = transform_motion(path_kin.X_tip, end_velocity(chain, v_path, qd))
    return TipMotion(Vec6(a_tip.ang, a_tip.lin + g_tip), v_tip)


@kernel
def bias_step(pA: Vec6, Ia: Sym6, c: Vec6, g: Vec6, tau, X: AnyTransform, k: int, rigid: bool) -> tuple[ca.SX, Vec6]:
    """Eqs. 64–66 at one body: ``u = τ − S·p^A`` and ``p^a = p^A + I^a c + U D⁻¹ u`` in the
    parent's coordinates. With ``U D⁻¹ = e_k − g`` (tau_bar_row) the axis entry of ``p^a``
    is ``S·p^A + u = τ`` exactly without armature (``rigid``: I^a's axis row is zero)."""
    u = tau - pA.stacked()[k]
    pa = (pA + Ia.apply(c)).stacked() - g.stacked() * u
    pa[k] = tau if rigid else pa[k] + u
    return u, transform_force_back(X, vec6(pa))


@kernel
def acceleration_step(a: Vec6, X: AnyTransform, c: Vec6, D_inv, u, g: Vec6, k: int) -> Vec6:
    """Eqs. 69–72 at one body: ``a_i = a' + S q̈`` with ``a' = X a_{λ(i)} + c`` and ``q̈ = D⁻¹
    (u − U·a')``: only the axis entry changes, to ``D⁻¹ u + g·a'`` (tau_bar_row), without the
    cancellation ``a'_k − a'_k``."""
    a_prime = (transform_motion(X, a) + c).stacked()
    a_prime[k] = D_inv * u + g.dot(vec6(a_prime))
    return vec6(a_prime)


def bias_tip_acceleration(chain: Chain, kin: Kinematics, qd: ca.SX) -> TipMotion:
    """The tip's acceleration at ``q̈ = 0`` (so ``β̇ = J̇ q̇``): ``a_i = X_i a_{i−1} + c_i``
    along the path (a floating base's acceleration is zero too)."""
    v, c = link_velocities(chain, kin, qd)
    a = zero6()
    for i in chain.path:
        a = transform_motion(kin.X[i], a) + c[i]
    return TipMotion(transform_motion(kin.X_tip, a), transform_motion(kin.X_tip, end_velocity(chain, v, qd)))


def end_velocity(chain: Chain, v: list[Vec6], qd: ca.SX | None) -> Vec6:
    """The velocity of the body that carries the tip: the path's last, or the floating base
    where the tip is on it (an empty path)."""
    return v[chain.path[-1]] if chain.path else base_velocity(chain, qd)


@dataclass(frozen=True)
class BeforeLastTurn:
    """The sweeps of a world-frame task ended in the last body's axes before its joint's
    turn ``E`` (before_last_turn): the kinematics with that turn left out, and ``R``: root ←
    those axes."""

    kin: Kinematics
    R: ca.SX
    E: ca.SX
    last: int  # the body whose turn is left out

    def articulated(self, art: ArticulatedBody) -> ArticulatedBody:
        """``art`` with the last body's row ``g`` in these axes, ``g' = Eᵀ g``."""
        g = list(art.g)
        g[self.last] = Vec6(ca.mtimes(self.E.T, g[self.last].ang), ca.mtimes(self.E.T, g[self.last].lin))
        return replace(art, g=tuple(g))


def before_last_turn(chain: Chain, kin: Kinematics) -> BeforeLastTurn | None:
    """The last body's frame without its joint's turn ``E_J`` (a rotation about ``z``), for
    quantities at the tip point that are rotated to the root anyway (``kin`` at_tip_point).

    ``E_J`` keeps ``S = e_z``, so the last projection ``τ̄ = 1 − S uᵀ`` in the new axes has
    the row ``g' = E_Jᵀ g`` (BeforeLastTurn.articulated: a few operations, ``g`` being
    constant without a payload), and eq. 58's last step, the accelerations and the forces of eq. 39
    need no turn; the one rotation to the root, ``R' = R E_J``, takes it instead, and the tip
    point turns with it (``E_Jᵀ p``: no operation where it lies on the axis). None where the
    last body's transform has no separate turn (a prismatic joint, or a turn folded into a
    dense rotation) or ``kin``'s tip frame is rotated."""
    last = chain.path[-1]
    X = kin.X[last]
    if chain.links[last].prismatic or not isinstance(X, Composite) or len(X.factors) != 2 \
            or not (kin.X_tip.E.is_constant() and np.array_equal(constant_values(kin.X_tip.E), np.eye(3))):
        return None
    fixed, joint = X.factors
    # X_J = E_J after the shift along z by the frames' slide (frames.reframe): the shift stays.
    before = (fixed,) if not constant_values(joint.r).any() else (fixed, Transform(ca.SX.eye(3), joint.r))
    transforms = list(kin.X)
    transforms[last] = Composite(before)
    before_kin = replace(kin, X=tuple(transforms), X_tip=Transform(ca.SX.eye(3), ca.mtimes(joint.E.T, kin.X_tip.r)))
    return BeforeLastTurn(before_kin, frame_poses(chain, before_kin)[-2][1], joint.E, last)


def classical_acceleration(motion: TipMotion) -> ca.SX:
    """``[p̈; ω̇]`` of the tip point in tip coordinates, ``[linear; angular]``: the
    classical linear acceleration ``a + ω × v``."""
    a, v = motion.acceleration, motion.velocity
    return ca.vertcat(a.lin + ca.cross(v.ang, v.lin), a.ang)


def task_acceleration(motion: TipMotion, frame: str, R_tip: ca.SX | None) -> ca.SX:
    """``β̇`` in the task frame, ``[linear; angular]``.

    ``local``: the spatial acceleration in tip coordinates (Pinocchio's LOCAL).
    ``world``: the classical acceleration ``[p̈; ω̇]`` in root axes
    (LOCAL_WORLD_ALIGNED): linear part ``a + ω × v`` at the tip point, rotated."""
    a = motion.acceleration
    if frame == "local":
        return ca.vertcat(a.lin, a.ang)
    classical = classical_acceleration(motion)
    return ca.vertcat(ca.mtimes(R_tip, classical[0:3]), ca.mtimes(R_tip, classical[3:6]))


# --- forces to joint torques: eq. 39, and Newton–Euler for gravity --------------------


def joint_torques(chain: Chain, kin: Kinematics, F: ca.SX, frame: str) -> ca.SX:
    """Eq. 39, ``τ_i = S_iᵀ f_i`` with ``f_i`` the tip force ``F`` (``[force; moment]`` in
    the task frame, applied at the tip point) moved to body i; zero off the path, and a
    floating base takes the wrench that reaches it.

    ``local``: ``f_n = X_tipᵀ F`` and ``f_{i−1} = X_iᵀ f_i``, tip → base. ``world``: the
    same forces base → tip, ``f_i = X_i* f_{i−1}`` from the wrench about the root origin
    ``[n + p × f; f]``, so that only the tip point ``p`` is needed (tip → base by
    transform_point_back), never the tip's rotation."""
    force, moment = F[0:3], F[3:6]
    tau = [ca.SX(0)] * chain.n
    if frame == "local":
        f = transform_force_back(kin.X_tip, Vec6(moment, force))
        for i in reversed(chain.path):
            tau[i] = motion_subspace(chain.links[i]).dot(f)
            f = transform_force_back(kin.X[i], f)
        return generalized_forces(chain, tau, f)
    p = ca.SX.zeros(3)
    for X in (kin.X_tip, *(kin.X[i] for i in reversed(chain.path))):
        p = transform_point_back(X, p)
    f = Vec6(moment + ca.cross(p if kin.base is None else transform_point_back(kin.base, p), force), force)
    if kin.base is not None:
        f = transform_force(kin.base, f)
    base = f
    for i in chain.path:
        f = transform_force(kin.X[i], f)
        tau[i] = motion_subspace(chain.links[i]).dot(f)
    return generalized_forces(chain, tau, base)


def joint_gravity_torques(chain: Chain, kin: Kinematics, inertias: list[Sym6]) -> ca.SX:
    """``g(q)``, the generalized forces that hold the robot still against gravity: the
    recursive Newton–Euler sweeps at ``q̇ = q̈ = 0`` with ``a_0 = −g`` (a floating base
    held still too)."""
    g = ca.SX(ca.DM(chain.gravity))
    root = Vec6(ca.SX.zeros(3), -g)
    base = None
    if kin.base is not None:
        root = transform_motion(kin.base, root)
        base = base_inertia(chain).apply(root)
    a: list[Vec6] = []
    forces = []
    for i in range(chain.n):
        parent = chain.parent(i)
        a.append(transform_motion(kin.X[i], a[parent] if parent >= 0 else root))
        forces.append(inertias[i].apply(a[i]))
    return torques_of_body_forces(chain, kin, forces, base)


def torques_of_body_forces(chain: Chain, kin: Kinematics, forces: list[Vec6], base: Vec6 | None = None) -> ca.SX:
    """Newton–Euler's leaves → root sweep: ``τ_i = S_iᵀ f_i`` with ``f_{λ(i)} += X_iᵀ f_i``;
    a floating base's wrench ``base`` collects what reaches the root."""
    forces = list(forces)
    tau = [ca.SX(0)] * chain.n
    for i in reversed(range(chain.n)):
        tau[i] = motion_subspace(chain.links[i]).dot(forces[i])
        base = add_to_parent(chain, forces, base, i, transform_force_back(kin.X[i], forces[i]))
    return generalized_forces(chain, tau, base)
