"""Sparse linear algebra: one factorisation entry point and preconditioned CG.

Only numpy/scipy (runs inside Blender on every platform): SuperLU is scipy's only sparse
direct solver. The space-time preconditioners built on it live in
:mod:`core.interpolation.preconditioners`.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .errors import Cancelled, SolverError

__all__ = ["factorize", "Factor", "pcg", "PCGResult", "dot", "norm"]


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


class PCGResult:
    """x, iterations, converged, negative_curvature (pᵀAp ≤ 0 met), residual (relative)."""

    def __init__(self, x, iterations, converged, negative_curvature, residual):
        self.x, self.iterations = x, iterations
        self.converged, self.negative_curvature = converged, negative_curvature
        self.residual = residual


def dot(a, b):
    """a·b of two (k,) float64 vectors, a float, without BLAS (slow level 1 on busy machines)."""
    return float(np.einsum("i,i->", a, b))


def norm(a):
    """Euclidean norm of a (k,) float64 vector, a float, without BLAS (as :func:`dot`)."""
    return float(np.sqrt(np.einsum("i,i->", a, a)))


def pcg(A, b, x0=None, *, rtol=1e-5, maxiter=None, M=None, should_cancel=None):
    """Preconditioned conjugate gradients for A x = b, A symmetric (scipy.sparse.linalg.cg's
    arguments), stopping early on non-positive curvature.

    Stops at ‖r‖ ≤ rtol·‖b‖, after ``maxiter`` iterations, or when a direction of
    non-positive curvature appears (A not PD; x is then the last iterate, or None if
    it happens at the first step).

    Parameters
    ----------
    A : (N, N) sparse matrix or LinearOperator (anything with ``A @ x``)
    b : (N,) float64
    x0 : (N,) float64 or None   starting guess (zero if None)
    rtol : float                relative residual tolerance
    maxiter : int or None       iteration limit (None: 10·N, as scipy)
    M : (N, N) sparse matrix or LinearOperator or None   applies the preconditioner's
        inverse, M @ r ≈ A⁻¹ r (None: identity)
    should_cancel : callable() -> bool or None   polled per iteration; True raises
        :class:`core.errors.Cancelled`

    Returns
    -------
    PCGResult
    """
    b = np.asarray(b, dtype=np.float64)
    maxiter = 10 * b.size if maxiter is None else int(maxiter)

    def precond(r):
        return r.copy() if M is None else M @ r

    x = np.zeros_like(b) if x0 is None else np.array(x0, dtype=np.float64)
    r = b - A @ x if x0 is not None else b.copy()
    nb = norm(b)
    if nb == 0:
        return PCGResult(x, 0, True, False, 0.0)
    zv = precond(r)
    p = zv.copy()
    rz = dot(r, zv)
    for k in range(1, maxiter + 1):
        if should_cancel is not None and should_cancel():
            raise Cancelled("interpolation cancelled")
        Ap = A @ p
        pAp = dot(p, Ap)
        if not pAp > 0:
            return PCGResult(x if k > 1 else None, k, False, True, norm(r) / nb)
        a = rz / pAp
        x += a * p
        r -= a * Ap
        res = norm(r) / nb
        if res <= rtol:
            return PCGResult(x, k, True, False, res)
        zv = precond(r)
        rz_new = dot(r, zv)
        p = zv + (rz_new / rz) * p
        rz = rz_new
    return PCGResult(x, maxiter, False, False, norm(r) / nb)
