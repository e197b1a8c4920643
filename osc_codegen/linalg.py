"""The dense factors and solves of the generated code: a square-root-free Cholesky factor
``L D Lᵀ`` of a symmetric positive definite matrix (the paper's 6×6 of eqs. 12 and 65, the
floating base's articulated inertia, the stacked Ω of several frames), its triangular
solves and inverse, and Gram products that keep the structural zeros of their factors.
Straight-line CasADi expressions; the order of every sum is fixed, so the bytes are too.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .compact import column_kernel, kernel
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
    blocks: tuple[int, ...] = ()  # the rows of each block it was factored by (blocked_cholesky); () dense


def branch_free_max(a, b):
    """``max(a, b) = (a + b + |a − b|) / 2`` with ``|x| = sqrt(x²)``, exact in IEEE
    arithmetic short of under- or overflow: no branch, and no libm call but ``sqrt``."""
    return 0.5 * (a + b + ca.sqrt((a - b) * (a - b)))


def cholesky(W: ca.SX, min_pivot=None, one=1.0, floor_from: int = 0, blocks: tuple[int, ...] = ()) -> Cholesky:
    """``L D Lᵀ`` factor of a symmetric positive definite matrix; one reciprocal per pivot.

    ``min_pivot`` (for ``Ω + d·1`` with ``d > 0``): every pivot of that matrix is at
    least ``d`` in exact arithmetic, so raising a pivot that rounding left below ``d``
    back to ``d`` changes nothing but keeps the factor finite at singular poses. With
    ``floor_from`` = k only the pivots from row k on are raised: those of ``Ω + d·P``, ``P``
    the identity on rows k.. and zero before, are the pivots of the Schur complement of the
    first k rows plus ``d·1``, so they too are at least ``d``.

    ``blocks`` (the rows of several task frames): the same numbers by blocks
    (:func:`blocked_cholesky`), and so the factor's inverse and forward solves."""
    if len(blocks) > 1:
        return blocked_cholesky(W, blocks, min_pivot, one, floor_from)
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
    if len(f.blocks) > 1:
        return blocked_forward_substitution(f, b)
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
    if len(f.blocks) > 1:
        return blocked_inverse(f)
    return gram(triangular_inverse(f), f.inv_diag)


# --- the same factor, inverse and solves by blocks (the compact form's kernels) -------
#
# Each function below computes exactly what its dense counterpart above computes, every
# sum term by term in the same order (a block's partial sum carried into the next), so the
# numbers are bitwise the same; traced inline they are the same expressions. Marked as
# kernels (compact.py), the blocks of several task frames' Ω (one per frame) become a few
# small functions called again and again instead of tens of thousands of statements.


def _bounds(sizes: tuple[int, ...]) -> list[tuple[int, int]]:
    starts = [sum(sizes[:k]) for k in range(len(sizes) + 1)]
    return list(zip(starts, starts[1:]))


def blocked_cholesky(W: ca.SX, sizes: tuple[int, ...], min_pivot=None, one=1.0, floor_from: int = 0) -> Cholesky:
    """:func:`cholesky` by blocks of ``sizes`` rows: for each block column, the sums over the
    earlier block columns added block by block, then the diagonal block factored and the
    blocks below it solved row by row. The blocks below the diagonal are kept transposed
    (``Lt[I, J] = L_IJᵀ``, as solve_rows leaves them), which is how their readers take them."""
    bounds = _bounds(sizes)
    m = W.shape[0]
    L, LD = ca.SX.eye(m), ca.SX.zeros(m, m)
    Lt, LDt = {}, {}
    pivots, inv_diag = [], []
    for J, (j0, j1) in enumerate(bounds):
        sums = {}
        for I in range(J, len(bounds)):
            i0, i1 = bounds[I]
            total = ca.SX.zeros(i1 - i0, j1 - j0)
            for K in range(J):
                if I == J:
                    total = add_products_lower(total, Lt[J, K], LDt[J, K])
                else:
                    total = add_row_products(total.T, Lt[I, K], LDt[J, K]).T
            sums[I] = total
        floors = tuple(min_pivot is not None and j >= floor_from for j in range(j0, j1))
        L_JJ, LD_JJ, d, inv = factor_block(W[j0:j1, j0:j1], sums[J], floors, min_pivot, one)
        L[j0:j1, j0:j1], LD[j0:j1, j0:j1] = L_JJ, LD_JJ
        pivots.append(d)
        inv_diag += [inv[k] for k in range(j1 - j0)]
        for I in range(J + 1, len(bounds)):
            i0, i1 = bounds[I]
            Lt[I, J], LDt[I, J] = solve_rows(W[i0:i1, j0:j1].T, sums[I].T, LD_JJ, inv)
            L[i0:i1, j0:j1], LD[i0:i1, j0:j1] = Lt[I, J].T, LDt[I, J].T
    return Cholesky(L, tuple(inv_diag), ca.vertcat(*pivots), tuple(sizes))


@column_kernel(2)
def add_row_products(total: ca.SX, a: ca.SX, Bt: ca.SX) -> ca.SX:
    """A row of the sums and of a block of ``L`` → ``total_j + Σ_k a_k Bt[k, j]`` for each
    column j of ``Bt`` (``LD``'s block, or ``L⁻¹``'s, or a solved vector, transposed), k in order."""
    return ca.vertcat(*[_add_terms(total[j], [(a[k], Bt[k, j]) for k in range(Bt.shape[0])])
                        for j in range(Bt.shape[1])])


@kernel
def add_products_lower(total: ca.SX, At: ca.SX, Bt: ca.SX) -> ca.SX:
    """``total[i, j] + Σ_k At[k, i] Bt[k, j]`` on and below the diagonal (a diagonal block's sums)."""
    out = ca.SX.zeros(*total.shape)
    for i in range(total.shape[0]):
        for j in range(i + 1):
            out[i, j] = _add_terms(total[i, j], [(At[k, i], Bt[k, j]) for k in range(At.shape[0])])
    return out


@kernel
def factor_block(W: ca.SX, sums: ca.SX, floors: tuple[bool, ...], min_pivot, one) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    """The diagonal block of :func:`cholesky`, the earlier columns' ``sums`` given: its
    ``L``, ``L D``, pivots and their reciprocals."""
    r = W.shape[0]
    L, LD = ca.SX.eye(r), ca.SX.zeros(r, r)
    pivots, inv_diag = [], []
    for j in range(r):
        d = W[j, j] - _add_terms(sums[j, j], [(L[j, k], LD[j, k]) for k in range(j)])
        if floors[j]:
            d = branch_free_max(d, min_pivot)
        pivots.append(d)
        inv = one / d
        inv_diag.append(inv)
        for i in range(j + 1, r):
            LD[i, j] = W[i, j] - _add_terms(sums[i, j], [(L[i, k], LD[j, k]) for k in range(j)])
            L[i, j] = LD[i, j] * inv
    return L, LD, ca.vertcat(*pivots), ca.vertcat(*inv_diag)


@column_kernel(2)
def solve_rows(w: ca.SX, total: ca.SX, LD: ca.SX, inv: ca.SX) -> tuple[ca.SX, ca.SX]:
    """A row of a block below the diagonal and of its sums → that row of ``L`` and of ``L D``."""
    L, LDrow = [], []
    for j in range(LD.shape[0]):
        value = w[j] - _add_terms(total[j], [(L[k], LD[j, k]) for k in range(j)])
        LDrow.append(value)
        L.append(value * inv[j])
    return ca.vertcat(*L), ca.vertcat(*LDrow)


def _add_terms(start, terms):
    """``start + a_1 b_1 + a_2 b_2 + …``, left to right (as ``sum(…, start)``)."""
    total = start
    for a, b in terms:
        total = total + a * b
    return total


def blocked_forward_substitution(f: Cholesky, b: ca.SX) -> ca.SX:
    """:func:`forward_substitution` by the factor's blocks: each block's sums over the
    earlier blocks (:func:`add_row_products`), then its own rows."""
    bounds = _bounds(f.blocks)
    y = []
    for I, (i0, i1) in enumerate(bounds):
        total = ca.SX.zeros(i1 - i0, 1)
        for K, (k0, k1) in enumerate(bounds[:I]):
            total = add_row_products(total.T, f.L[i0:i1, k0:k1].T, y[K]).T
        y.append(forward_block(b[i0:i1], total, f.L[i0:i1, i0:i1]))
    return ca.vertcat(*y)


@kernel
def forward_block(b: ca.SX, total: ca.SX, L: ca.SX) -> ca.SX:
    """One block of :func:`forward_substitution`, the earlier blocks' sums given."""
    y = []
    for i in range(b.shape[0]):
        y.append(b[i] - _add_terms(total[i], [(L[i, k], y[k]) for k in range(i)]))
    return ca.vertcat(*y)


def blocked_inverse(f: Cholesky) -> ca.SX:
    """:func:`inverse` by the factor's blocks: ``N = L⁻¹`` block by block, then its weighted
    Gram matrix ``Nᵀ W N`` block by block."""
    bounds = _bounds(f.blocks)
    m = f.L.shape[0]
    N = ca.SX.eye(m)
    for J, (j0, j1) in enumerate(bounds):
        for I in range(J, len(bounds)):
            i0, i1 = bounds[I]
            total = ca.SX.zeros(i1 - i0, j1 - j0)
            for k0, k1 in bounds[J:I]:
                total = add_row_products(total.T, f.L[i0:i1, k0:k1].T, N[k0:k1, j0:j1]).T
            N[i0:i1, j0:j1] = inverse_block(f.L[i0:i1, i0:i1], total.T, N[i0:i1, j0:j1])
    weights = ca.vertcat(*f.inv_diag)
    WN = {(K, J): scaled_rows(N[k0:k1, j0:j1], weights[k0:k1])
          for K, (k0, k1) in enumerate(bounds) for J, (j0, j1) in enumerate(bounds) if J <= K}
    Lambda = ca.SX.zeros(m, m)
    for I, (i0, i1) in enumerate(bounds):
        for J in range(I, len(bounds)):
            j0, j1 = bounds[J]
            # Λ[i, j] = Σ_{k ≥ j} N[k, i] WN[k, j] (i ≤ j), block K = J first: its term k = j is
            # N[j, i] w_j, which is WN[j, i] itself (the dense gram's CSE shares that product).
            total = gram_first_block(N[j0:j1, i0:i1], WN[J, J], WN[J, I], I == J)
            for K in range(J + 1, len(bounds)):
                k0, k1 = bounds[K]
                if I < J:
                    total = add_gram_column(total, WN[K, J], N[k0:k1, i0:i1])
                else:
                    total = add_gram_upper(total, N[k0:k1, i0:i1], WN[K, J])
            if I < J:
                Lambda[i0:i1, j0:j1] = total
                Lambda[j0:j1, i0:i1] = total.T
            else:
                Lambda[i0:i1, i0:i1] = symmetric(lambda r, c, t=total: t[r, c], i1 - i0)
    return Lambda


@kernel
def gram_first_block(N: ca.SX, WN: ca.SX, WN_row: ca.SX, diagonal: bool) -> ca.SX:
    """The sums of the weighted Gram matrix ``Nᵀ W N`` over block J's own rows, for the
    entries (i, j) of block (I, J): ``WN_row[j, i] + Σ_{k > j} N[k, i] WN[k, j]`` (only i ≤ j
    on a diagonal block), ``WN_row`` the block (J, I) of ``W N``."""
    rows, cols = N.shape[1], WN.shape[1]
    out = ca.SX.zeros(rows, cols)
    for i in range(rows):
        for j in range(i if diagonal else 0, cols):
            out[i, j] = _add_terms(WN_row[j, i], [(N[k, i], WN[k, j]) for k in range(j + 1, WN.shape[0])])
    return out


@column_kernel(2)
def add_gram_column(total: ca.SX, wn: ca.SX, N: ca.SX) -> ca.SX:
    """A column of the sums and of ``W N``'s block → ``total_i + Σ_k N[k, i] wn_k``."""
    n = N.shape[1]
    return ca.vertcat(*[_add_terms(total[i], [(N[k, i], wn[k]) for k in range(N.shape[0])]) for i in range(n)])


@kernel
def add_gram_upper(total: ca.SX, N: ca.SX, WN: ca.SX) -> ca.SX:
    """``total[i, j] + Σ_k N[k, i] WN[k, j]`` on and above the diagonal (a diagonal block's sums)."""
    out = ca.SX.zeros(*total.shape)
    for i in range(total.shape[0]):
        for j in range(i, total.shape[1]):
            out[i, j] = _add_terms(total[i, j], [(N[k, i], WN[k, j]) for k in range(N.shape[0])])
    return out


@kernel
def inverse_block(L: ca.SX, total_t: ca.SX, start: ca.SX) -> ca.SX:
    """Block (I, J) of ``L⁻¹`` from the sums over the blocks before I (transposed, as
    add_row_products leaves them): ``N[i, j] = −(total[i, j] + Σ_{k < i} L[i, k] N[k, j])``,
    rows in order (``start``: the identity's block, whose upper triangle and diagonal stay
    on a diagonal block)."""
    N = ca.SX(start)
    diagonal = all(start[i, i].is_one() for i in range(min(start.shape)))
    for i in range(L.shape[0]):
        for j in range(total_t.shape[0]):
            if diagonal and j >= i:
                continue
            N[i, j] = -_add_terms(total_t[j, i], [(L[i, k], N[k, j]) for k in range(i)])
    return N


@kernel
def scaled_rows(N: ca.SX, weights: ca.SX) -> ca.SX:
    """``diag(weights) N``."""
    return ca.vertcat(*[N[k, :] * weights[k] for k in range(N.shape[0])])
