"""The dense factors and solves of the generated code: a square-root-free Cholesky factor
``L D Lᵀ`` of a symmetric positive definite matrix (the paper's 6×6 of eqs. 12 and 65, the
floating base's articulated inertia, the stacked Ω of several frames), its triangular
solves and inverse, and Gram products that keep the structural zeros of their factors.
Straight-line CasADi expressions; the order of every sum is fixed, so the bytes are too.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .spatial import symmetric


@dataclass(frozen=True)
class Cholesky:
    """The square-root-free Cholesky factor ``Ω = L D Lᵀ`` (``L`` unit lower triangular):
    no square root on the critical path, and no scaling in the triangular solves (faster
    and fewer operations than ``L Lᵀ``: docs/operation-counts.md).
    ``pivots`` are ``D``'s entries, the values ``L Lᵀ`` takes square roots of (for the
    check); ``inv_diag`` their reciprocals."""

    L: ca.SX
    inv_diag: tuple[ca.SX, ...]
    pivots: ca.SX


def branch_free_max(a, b):
    """``max(a, b) = (a + b + |a − b|) / 2`` with ``|x| = sqrt(x²)``, exact in IEEE
    arithmetic short of under- or overflow: no branch, and no libm call but ``sqrt``."""
    return 0.5 * (a + b + ca.sqrt((a - b) * (a - b)))


def cholesky(W: ca.SX, min_pivot=None, one=1.0, floor_from: int = 0) -> Cholesky:
    """``L D Lᵀ`` factor of a symmetric positive definite matrix; one reciprocal per pivot.

    ``min_pivot`` (for ``Ω + d·1`` with ``d > 0``): every pivot of that matrix is at
    least ``d`` in exact arithmetic, so raising a pivot that rounding left below ``d``
    back to ``d`` changes nothing but keeps the factor finite at singular poses. With
    ``floor_from`` = k only the pivots from row k on are raised: those of ``Ω + d·P``, ``P``
    the identity on rows k.. and zero before, are the pivots of the Schur complement of the
    first k rows plus ``d·1``, so they too are at least ``d``."""

    m = W.shape[0]
    L = ca.SX.eye(m)
    LD = ca.SX.zeros(m, m)  # L D below the diagonal, kept as computed (never L·d again)
    inv_diag = []
    pivots = []
    for j in range(m):
        d = W[j, j] - sum((L[j, k] * LD[j, k] for k in range(j)), ca.SX(0))
        if min_pivot is not None and j >= floor_from:
            d = branch_free_max(d, min_pivot)
        pivots.append(d)
        inv = one / d
        inv_diag.append(inv)
        for i in range(j + 1, m):
            LD[i, j] = W[i, j] - sum((L[i, k] * LD[j, k] for k in range(j)), ca.SX(0))
            L[i, j] = LD[i, j] * inv
    return Cholesky(L, tuple(inv_diag), ca.vertcat(*pivots))


def forward_substitution(f: Cholesky, b: ca.SX) -> ca.SX:
    """``y = L⁻¹ b``."""
    m = b.shape[0]
    y = ca.SX.zeros(m)
    for i in range(m):
        y[i] = b[i] - sum((f.L[i, k] * y[k] for k in range(i)), ca.SX(0))
    return y


def back_substitution(f: Cholesky, y: ca.SX) -> ca.SX:
    """``x = L⁻ᵀ y``."""
    m = y.shape[0]
    x = ca.SX.zeros(m)
    for i in reversed(range(m)):
        x[i] = y[i] - sum((f.L[k, i] * x[k] for k in range(i + 1, m)), ca.SX(0))
    return x


def divide_by_pivots(f: Cholesky, y: ca.SX) -> ca.SX:
    """``D⁻¹ y``: one multiplication per entry by the pivots' reciprocals."""
    return ca.vertcat(*[y[i] * f.inv_diag[i] for i in range(y.shape[0])])


def solve(f: Cholesky, b: ca.SX) -> ca.SX:
    """``Ω⁻¹ b = L⁻ᵀ D⁻¹ L⁻¹ b`` with the factor (eq. 65)."""
    return back_substitution(f, divide_by_pivots(f, forward_substitution(f, b)))


def triangular_inverse(f: Cholesky) -> ca.SX:
    """``L⁻¹``, unit lower triangular."""
    m = f.L.shape[0]
    Linv = ca.SX.eye(m)
    for j in range(m):
        for i in range(j + 1, m):
            Linv[i, j] = -sum((f.L[i, k] * Linv[k, j] for k in range(j, i)), ca.SX(0))
    return Linv


def gram(N: ca.SX, weights=None) -> ca.SX:
    """``Nᵀ diag(weights) N`` (``Nᵀ N`` without), symmetric; the structural zeros of ``N``
    cost nothing."""
    WN = N if weights is None else ca.vertcat(*[N[k, :] * weights[k] for k in range(N.shape[0])])
    return symmetric(lambda i, j: ca.dot(N[:, i], WN[:, j]), N.shape[1])


def inverse(f: Cholesky) -> ca.SX:
    """``Λ = Ω⁻¹ = L⁻ᵀ D⁻¹ L⁻¹`` (eq. 12), from the triangular inverse ``L⁻¹``."""
    return gram(triangular_inverse(f), f.inv_diag)
