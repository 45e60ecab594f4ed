"""Sparse linear algebra helpers: one factorisation entry point, a space-time preconditioner, PCG.

Only numpy/scipy (runs inside Blender on every platform): SuperLU is scipy's only sparse
direct solver, so large space-time systems are solved by preconditioned CG with
:class:`BlockTridiagonalPreconditioner`, an incomplete block factorisation in time.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .errors import Cancelled, SolverError

__all__ = ["factorize", "Factor", "FramePattern", "BlockTridiagonalPreconditioner",
           "ChainPreconditioner", "pcg", "PCGResult"]


class Factor:
    """A sparse LU factorisation (SuperLU, symmetric mode) with ``solve`` and a PD test.

    ``positive_definite`` is True when no pivoting happened and every pivot is positive,
    which for a symmetric matrix is exactly the LLᵀ (Cholesky) success test.
    """

    def __init__(self, A):
        A = sp.csc_matrix(A)
        try:
            self._lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                 options={"SymmetricMode": True})
        except RuntimeError as err:   # exactly singular
            raise SolverError(f"factorize: matrix of size {A.shape[0]} is singular ({err})") \
                from None
        self.shape = A.shape

    @property
    def positive_definite(self):
        lu = self._lu
        if not np.array_equal(lu.perm_r, lu.perm_c):
            return False
        d = lu.U.diagonal()
        return bool(np.all(d > 0) and np.all(np.isfinite(d)))

    def solve(self, b):
        return self._lu.solve(np.asarray(b, dtype=np.float64))


def factorize(A, spd=True):
    """Factorise a sparse (symmetric) matrix once; ``.solve(rhs)`` reuses it (STYLE.md 2.4).

    Parameters
    ----------
    A : (N, N) sparse matrix
    spd : bool   if True, raise :class:`SolverError` when A is not positive definite

    Returns
    -------
    Factor
    """
    f = Factor(A)
    if spd and not f.positive_definite:
        raise SolverError(f"factorize: matrix of size {A.shape[0]} is not positive definite")
    return f


class FramePattern:
    """Diagonal blocks sharing one symmetric sparsity pattern (fast path of the preconditioner).

    data : (P, nnz) float64; indices, indptr : the CSR (= CSC) pattern of one (n, n) block;
    diag_pos : (n/2, 2, 2) int   positions in ``data[p]`` of the 2×2 diagonal blocks
    """

    def __init__(self, data, indices, indptr, diag_pos, ordering=None):
        self.data = np.ascontiguousarray(data, dtype=np.float64)
        self.indices = np.ascontiguousarray(indices, dtype=np.int32)
        self.indptr = np.ascontiguousarray(indptr, dtype=np.int32)
        self.diag_pos = diag_pos
        self.ordering = ordering

    def compute_ordering(self):
        """Fill-reducing symmetric ordering of the pattern, computed once and reused.

        Returns (perm, src, indices, indptr) and sets ``fill`` (the nonzeros of L + U of
        frame 0, the memory estimate of every frame's factors); the permuted block is
        ``csc((data[src], indices, indptr))`` = B[perm][:, perm], factorised with the
        natural ordering — so SuperLU's ordering step runs once, not once per frame per
        Newton iteration (scipy cannot reuse a symbolic factorisation otherwise)."""
        n = self.indptr.size - 1
        B = sp.csc_matrix((self.data[0], self.indices, self.indptr), shape=(n, n))
        lu = spla.splu(B, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options={"SymmetricMode": True})
        self.fill = int(lu.L.nnz + lu.U.nnz)          # nonzeros of one frame's factors
        perm = np.argsort(lu.perm_c)        # SuperLU: column j goes to position perm_c[j]
        T = sp.csc_matrix((np.arange(1, self.data.shape[1] + 1, dtype=np.float64),
                           self.indices, self.indptr), shape=(n, n))[perm][:, perm].tocsc()
        T.sort_indices()
        self.ordering = (perm, T.data.astype(np.int64) - 1, T.indices, T.indptr)
        return self.ordering


class BlockTridiagonalPreconditioner:
    """Incomplete block LDLᵀ of a block-tridiagonal SPD matrix with diagonal off-blocks.

    The matrix has diagonal blocks D_p (sparse, n×n, p = 0..P−1) and off-diagonal blocks
    −diag(c_p) between p−1 and p (the kinetic coupling in time). The exact block
    factorisation needs the Schur complements S_p = D_p − C_p S_{p−1}⁻¹ C_p, which are
    dense; here S_{p−1}⁻¹ is replaced by the inverse of the 2×2 diagonal blocks of
    S̃_{p−1} (Concus–Golub–Meurant style), so every S̃_p keeps D_p's sparsity and is
    factorised by SuperLU. Cost and memory are linear in P·n.

    Parameters
    ----------
    blocks : list of P sparse (n, n) matrices D_p (n even: 2×2 blocks per vertex), or a
             :class:`FramePattern` (all blocks with one symmetric pattern)
    diag2 : (P, n/2, 2, 2) float64   the 2×2 diagonal blocks of each D_p
    coupling : (P, n/2) float64      c_p ≥ 0 per vertex (row 0 unused)

    Notes
    -----
    Explicit dense inverses of small blocks (batched LAPACK, matvecs in the sweeps) were
    measured slower than SuperLU's sparse solves on a busy 2-core machine: multi-threaded
    BLAS on small operands stalls when the cores are shared.
    """

    def __init__(self, blocks, diag2, coupling):
        P = diag2.shape[0]
        q = diag2.shape[1]
        self.P, self.n = P, 2 * q
        self.c = np.repeat(coupling, 2, axis=1)                        # (P, n)
        self.perm = None
        Bt = diag2.copy()
        corr = np.zeros_like(Bt)
        for p in range(1, P):
            inv = _inv2(Bt[p - 1])
            corr[p] = (coupling[p] ** 2)[:, None, None] * inv
            Bt[p] = diag2[p] - corr[p]
        self._lus = []
        if isinstance(blocks, FramePattern):
            # all frames share one symmetric pattern: CSR arrays are CSC arrays; subtract the
            # 2×2 corrections from all frames at once
            data = blocks.data.copy()
            dp = blocks.diag_pos
            for a in (0, 1):
                for b in (0, 1):
                    data[1:, dp[:, a, b]] -= corr[1:, :, a, b]
            if blocks.ordering is None:
                blocks.compute_ordering()
            perm, src, pind, pptr = blocks.ordering
            self.perm = perm
            data = np.ascontiguousarray(data[:, src])     # fancy indexing may return F order
            mats = [sp.csc_matrix((data[p], pind, pptr), shape=(self.n, self.n))
                    for p in range(P)]
            self.c = self.c[:, perm]
        else:
            idx = 2 * np.arange(q)
            mats = []
            for p in range(P):
                S = sp.csc_matrix(blocks[p], copy=True)
                if p > 0 and np.any(corr[p]):
                    S = S - sp.csc_matrix(_blockdiag(corr[p], idx, self.n))
                mats.append(S)
        spec = "MMD_AT_PLUS_A" if self.perm is None else "NATURAL"
        for p, S in enumerate(mats):
            try:
                self._lus.append(spla.splu(S, permc_spec=spec, diag_pivot_thresh=0.0,
                                           options={"SymmetricMode": True}))
            except RuntimeError as err:
                raise SolverError(f"preconditioner: frame block {p} is singular ({err})") from None
        self._solvers = [lu.solve for lu in self._lus]
        self.positive_definite = all(
            np.array_equal(lu.perm_r, lu.perm_c) and bool(np.all(lu.U.diagonal() > 0))
            for lu in self._lus) and bool(np.all(np.linalg.det(Bt) > 0) and np.all(Bt[..., 0, 0] > 0))

    def solve(self, r):
        """Apply M⁻¹ to r (P·n,) (forward sweep in time, then backward)."""
        P, n = self.P, self.n
        r = np.asarray(r, dtype=np.float64).reshape(P, n)
        sol, c = self._solvers, self.c
        if self.perm is not None:
            r = r[:, self.perm]
        y = np.empty_like(r)
        y[0] = sol[0](r[0])
        for p in range(1, P):
            y[p] = sol[p](r[p] + c[p] * y[p - 1])
        for p in range(P - 2, -1, -1):
            y[p] += sol[p](c[p + 1] * y[p + 1])
        if self.perm is not None:
            out = np.empty_like(y)
            out[:, self.perm] = y
            y = out
        return y.reshape(-1)


def _inv2(B):
    """Inverse of (k, 2, 2) blocks."""
    a, b, c, d = B[:, 0, 0], B[:, 0, 1], B[:, 1, 0], B[:, 1, 1]
    det = a * d - b * c
    out = np.empty_like(B)
    out[:, 0, 0], out[:, 0, 1] = d / det, -b / det
    out[:, 1, 0], out[:, 1, 1] = -c / det, a / det
    return out


def _blockdiag(B, idx, n):
    rows = np.concatenate([idx, idx, idx + 1, idx + 1])
    cols = np.concatenate([idx, idx + 1, idx, idx + 1])
    vals = np.concatenate([B[:, 0, 0], B[:, 0, 1], B[:, 1, 0], B[:, 1, 1]])
    return sp.coo_matrix((vals, (rows, cols)), shape=(n, n))


class PCGResult:
    """x, iterations, converged, negative_curvature (pᵀAp ≤ 0 met), residual (relative)."""

    def __init__(self, x, iterations, converged, negative_curvature, residual):
        self.x, self.iterations = x, iterations
        self.converged, self.negative_curvature = converged, negative_curvature
        self.residual = residual


def _dot(a, b):
    """Inner product without BLAS (multi-threaded BLAS level-1 calls are slow on busy machines)."""
    return float(np.einsum("i,i->", a, b))


def _norm(a):
    return float(np.sqrt(np.einsum("i,i->", a, a)))


def pcg(matvec, b, precond, *, rtol=1e-8, maxiter=500, x0=None, should_cancel=None):
    """Preconditioned conjugate gradients for A x = b, A symmetric.

    Stops at ‖r‖ ≤ rtol·‖b‖, after ``maxiter`` iterations, or when a direction of
    non-positive curvature appears (A not PD; x is then the last iterate, or None if
    it happens at the first step).

    Parameters
    ----------
    matvec, precond : callables (N,) -> (N,)
    b : (N,) float64
    """
    x = np.zeros_like(b) if x0 is None else x0.copy()
    r = b - matvec(x) if x0 is not None else b.copy()
    nb = _norm(b)
    if nb == 0:
        return PCGResult(x, 0, True, False, 0.0)
    zv = precond(r)
    p = zv.copy()
    rz = _dot(r, zv)
    for k in range(1, maxiter + 1):
        if should_cancel is not None and should_cancel():
            raise Cancelled("interpolation cancelled")
        Ap = matvec(p)
        pAp = _dot(p, Ap)
        if not pAp > 0:
            return PCGResult(x if k > 1 else None, k, False, True, _norm(r) / nb)
        a = rz / pAp
        x += a * p
        r -= a * Ap
        res = _norm(r) / nb
        if res <= rtol:
            return PCGResult(x, k, True, False, res)
        zv = precond(r)
        rz_new = _dot(r, zv)
        p = zv + (rz_new / rz) * p
        rz = rz_new
    return PCGResult(x, maxiter, False, False, _norm(r) / nb)


class ChainPreconditioner:
    """Exact solve of independent per-vertex chains in time (batched block Thomas).

    Each of k chains is block tridiagonal over P frames with 2×2 diagonal blocks
    B[p, j] and off-diagonal −c[p, j]·I between frames p−1 and p (the kinetic term of a
    vertex whose spatial coupling is negligible next to its time coupling).

    The 2×2 inverses act on complex numbers x0 + i·x1 as x ↦ A·x + B·x̄ (A, B complex), so
    a sweep step is a few whole-array complex operations (half the numpy calls of the
    component form; the sweeps are bound by per-call overhead).

    Parameters
    ----------
    diag2 : (P, k, 2, 2) float64
    coupling : (P, k) float64 (row 0 unused)
    """

    def __init__(self, diag2, coupling):
        P = diag2.shape[0]
        self.c = np.ascontiguousarray(coupling, dtype=np.float64)
        inv = np.empty_like(diag2)
        S = diag2[0]
        inv[0] = _inv2(S)
        pd = bool(np.all(S[:, 0, 0] > 0) and np.all(S[:, 0, 0] * S[:, 1, 1] - S[:, 0, 1] * S[:, 1, 0] > 0))
        for p in range(1, P):
            S = diag2[p] - (coupling[p] ** 2)[:, None, None] * inv[p - 1]
            pd = pd and bool(np.all(S[:, 0, 0] > 0)
                             and np.all(S[:, 0, 0] * S[:, 1, 1] - S[:, 0, 1] * S[:, 1, 0] > 0))
            inv[p] = _inv2(S)
        m00, m01, m10, m11 = inv[..., 0, 0], inv[..., 0, 1], inv[..., 1, 0], inv[..., 1, 1]
        self.Ac = 0.5 * ((m00 + m11) + 1j * (m10 - m01))          # (P, k) complex
        self.Bc = 0.5 * ((m00 - m11) + 1j * (m10 + m01))
        self.positive_definite = pd

    def solve(self, r):
        """r : (P, k, 2) -> (P, k, 2)."""
        P = r.shape[0]
        rc = np.ascontiguousarray(r, dtype=np.float64).view(np.complex128)[..., 0]   # (P, k)
        A, B, c = self.Ac, self.Bc, self.c
        y = np.empty_like(rc)
        y[0] = A[0] * rc[0] + B[0] * rc[0].conj()
        for p in range(1, P):
            t = rc[p] + c[p] * y[p - 1]
            y[p] = A[p] * t + B[p] * t.conj()
        for p in range(P - 2, -1, -1):
            t = c[p + 1] * y[p + 1]
            y[p] += A[p] * t + B[p] * t.conj()
        return y.view(np.float64).reshape(r.shape)
