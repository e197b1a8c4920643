"""The naive route, for comparison only: what a controller computes today.

The task Jacobian by forward kinematics (kinematics.task_jacobian), the joint-space mass matrix by the
composite-rigid-body algorithm (O(n²)), its square-root-free Cholesky factor
``M = L D Lᵀ``, ``Ω = J M⁻¹ Jᵀ = Yᵀ D⁻¹ Y`` with ``Y = L⁻¹ Jᵀ`` (one triangular solve
per task row; O(n³) in all), the bias torques by recursive Newton–Euler. It is as
strong as it can be made (the same spatial algebra, the same frame search), so that
the comparison means something. Traced in CasADi like the recursions, so the two routes are
generated, counted and timed the same way. ``osc-codegen --algorithm naive``
emits it; the default is always the paper's recursions.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from . import kinematics, linalg
from . import recursions as rec
from .model import Chain
from .spatial import Sym6, Vec6, inertia_congruence, transform_force_back, transform_motion


def mass_matrix(chain: Chain, kin: kinematics.Kinematics, inertias: list[Sym6]) -> ca.SX:
    """M(q) by the composite-rigid-body algorithm (Featherstone, Table 6.2), on a tree:
    ``λ(i)`` is body i's parent; each joint's armature on the diagonal (Pinocchio's)."""
    n = chain.n
    composite = list(inertias)
    for i in reversed(range(n)):
        rec.add_to_parent(chain, composite, None, i, inertia_congruence(kin.X[i], composite[i]))
    M = ca.SX.zeros(n, n)
    for i in range(n):
        F = composite[i].apply(kinematics.motion_subspace(chain.links[i]))
        M[i, i] = kinematics.motion_subspace(chain.links[i]).dot(F) + chain.links[i].armature  # rotor inertia
        j = i
        while chain.parent(j) >= 0:
            F = transform_force_back(kin.X[j], F)
            j = chain.parent(j)
            M[i, j] = M[j, i] = kinematics.motion_subspace(chain.links[j]).dot(F)
    return M


def velocity_torques(chain: Chain, kin: kinematics.Kinematics, inertias: list[Sym6], qd: ca.SX) -> ca.SX:
    """``C(q, q̇) q̇`` by recursive Newton–Euler at ``q̈ = 0`` without gravity."""
    v, c = kinematics.link_velocities(chain, kin, qd)
    a: list[Vec6] = []
    forces = []
    for i in range(chain.n):
        parent = chain.parent(i)
        a.append(transform_motion(kin.X[i], a[parent] if parent >= 0 else Vec6(ca.SX.zeros(3), ca.SX.zeros(3))) + c[i])
        forces.append(inertias[i].apply(a[i]) + inertias[i].bias_force(v[i]))
    return rec.torques_of_body_forces(chain, kin, forces)


@dataclass(frozen=True)
class JointSpace:
    """``M``'s Cholesky factor and the joint-space quantities the task formulas need."""

    factor: linalg.Cholesky
    J: ca.SX  # task rows × n
    c: ca.SX  # C q̇
    g: ca.SX  # gravity torques

    def solve(self, b: ca.SX) -> ca.SX:
        """``M⁻¹ b`` for a vector or, column by column, a matrix."""
        return ca.horzcat(*[linalg.solve(self.factor, b[:, k]) for k in range(b.shape[1])])

    def compliance(self) -> ca.SX:
        """``Ω = J M⁻¹ Jᵀ = Yᵀ D⁻¹ Y`` with ``Y = L⁻¹ Jᵀ`` (one triangular solve per row of J)."""
        Y = ca.horzcat(*[linalg.forward_substitution(self.factor, self.J[i, :].T) for i in range(self.J.shape[0])])
        return linalg.gram(Y, self.factor.inv_diag)

    def tip_acceleration(self, tau: ca.SX, bias: ca.SX) -> ca.SX:
        """``J M⁻¹ τ + J̇ q̇``."""
        return ca.mtimes(self.J, self.solve(tau)) + bias


def joint_space(chain: Chain, kin: kinematics.Kinematics, inertias: list[Sym6], J: ca.SX, qd: ca.SX, one=1.0) -> JointSpace:
    M = mass_matrix(chain, kin, inertias)
    return JointSpace(linalg.cholesky(M, one=one), J, velocity_torques(chain, kin, inertias, qd),
                      rec.joint_gravity_torques(chain, kin, inertias))
