"""core.linalg: factorisation with PD test, the block-tridiagonal preconditioner (exact in the
cases it should be, shared-pattern path = generic path), time chains, PCG."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from core.errors import Cancelled, SolverError
from core.interpolation.preconditioners import (BlockTridiagonalPreconditioner,
                                                ChainPreconditioner, FramePattern)
from core.linalg import factorize, pcg


def _spd_blocks(rng, k):
    A = rng.standard_normal((k, 2, 2))
    return np.einsum("kab,kcb->kac", A, A) + 0.5 * np.eye(2)


def _chain_system(rng, P=7, k=5, spatial=None):
    """Block tridiagonal in time: D_p = blockdiag(2×2) (+ spatial), off-blocks −c_p I."""
    d2 = np.stack([_spd_blocks(rng, k) for _ in range(P)])
    c = rng.random((P, k)) + 0.2
    c[0] = 0
    # make it diagonally dominant enough to be SPD
    d2 += (2.5 * np.max(c)) * np.eye(2)
    n = 2 * k
    blocks = []
    for p in range(P):
        B = sp.block_diag([sp.csr_matrix(b) for b in d2[p]], format="csr")
        if spatial is not None:
            B = B + spatial
        blocks.append(B)
    rows = [[None] * P for _ in range(P)]
    for p in range(P):
        rows[p][p] = blocks[p]
        if p > 0:
            C = sp.diags(-np.repeat(c[p], 2))
            rows[p][p - 1] = C
            rows[p - 1][p] = C
    H = sp.bmat(rows, format="csc")
    return H, blocks, d2, c, n


def test_block_preconditioner_is_exact_without_spatial_coupling():
    rng = np.random.default_rng(0)
    H, blocks, d2, c, n = _chain_system(rng)
    M = BlockTridiagonalPreconditioner(blocks, d2, c)
    b = rng.standard_normal(H.shape[0])
    assert np.allclose(M.solve(b), spla.spsolve(H, b), rtol=1e-11, atol=1e-12)
    ch = ChainPreconditioner(d2, c)
    P, k = d2.shape[:2]
    x = ch.solve(b.reshape(P, k, 2)).ravel()
    assert np.allclose(x, spla.spsolve(H, b), rtol=1e-11, atol=1e-12)


def test_shared_pattern_path_equals_generic_path():
    rng = np.random.default_rng(5)
    k = 10
    L = sp.diags([-np.ones(2 * k - 2), 2.5 * np.ones(2 * k), -np.ones(2 * k - 2)], [-2, 0, 2])
    H, blocks, d2, c, n = _chain_system(rng, P=6, k=k, spatial=L)
    d2 = d2 + 2.5 * np.eye(2)
    B0 = sp.csr_matrix(blocks[0])
    B0.sort_indices()
    data = np.stack([_on_pattern(b, B0) for b in blocks])
    pos = np.empty((k, 2, 2), dtype=np.int64)
    for j in range(k):
        for a in (0, 1):
            for b_ in (0, 1):
                r, col = 2 * j + a, 2 * j + b_
                row = slice(B0.indptr[r], B0.indptr[r + 1])
                pos[j, a, b_] = B0.indptr[r] + np.flatnonzero(B0.indices[row] == col)[0]
    fp = FramePattern(data, B0.indices, B0.indptr, pos)
    Mg = BlockTridiagonalPreconditioner(blocks, d2, c)
    Mp = BlockTridiagonalPreconditioner(fp, d2, c)
    x = rng.standard_normal(H.shape[0])
    assert np.allclose(Mg.solve(x), Mp.solve(x), rtol=1e-12, atol=1e-13)
    assert Mg.positive_definite and Mp.positive_definite


def _on_pattern(B, P0):
    """Values of B on the (sorted) pattern of P0 (B's pattern must be a subset)."""
    out = np.zeros(P0.nnz)
    Bc = sp.csr_matrix(B)
    for r in range(P0.shape[0]):
        row = slice(P0.indptr[r], P0.indptr[r + 1])
        vals = dict(zip(Bc.indices[Bc.indptr[r]:Bc.indptr[r + 1]], Bc.data[Bc.indptr[r]:Bc.indptr[r + 1]]))
        out[row] = [vals.get(ci, 0.0) for ci in P0.indices[row]]
    return out


def test_block_preconditioner_with_spatial_coupling_accelerates_cg():
    rng = np.random.default_rng(1)
    k = 12
    L = sp.diags([-np.ones(2 * k - 2), 2 * np.ones(2 * k), -np.ones(2 * k - 2)], [-2, 0, 2])
    H, blocks, d2, c, n = _chain_system(rng, P=9, k=k, spatial=L)
    d2 = d2 + 2 * np.eye(2)       # the diagonal 2×2 blocks include the spatial diagonal
    M = BlockTridiagonalPreconditioner(blocks, d2, c)
    b = rng.standard_normal(H.shape[0])
    plain = pcg(H, b, rtol=1e-10, maxiter=1000)
    prec = pcg(H, b, rtol=1e-10, maxiter=1000,
               M=spla.LinearOperator(H.shape, matvec=M.solve, dtype=np.float64))
    assert prec.converged and plain.converged
    assert prec.iterations < plain.iterations / 2
    assert np.allclose(prec.x, spla.spsolve(H.tocsc(), b), rtol=1e-8, atol=1e-9)


def test_pcg_reports_negative_curvature_and_cancels():
    A = sp.diags([1.0, 2.0, -3.0])
    res = pcg(A, np.array([0.0, 0.0, 1.0]))
    assert res.negative_curvature and res.x is None
    with pytest.raises(Cancelled):
        pcg(sp.identity(3), np.ones(3), should_cancel=lambda: True)


def test_pcg_arguments_follow_scipy_cg():
    """Same positional order (A, b, x0) and keywords (rtol, maxiter, M) as scipy's cg, and
    the same answer; a starting guess that is the solution needs no iteration."""
    rng = np.random.default_rng(2)
    B = rng.standard_normal((8, 8))
    A = sp.csr_matrix(B @ B.T + 8 * np.eye(8))
    b = rng.standard_normal(8)
    D = sp.diags(1.0 / A.diagonal())
    ours = pcg(A, b, None, rtol=1e-12, maxiter=100, M=D)
    theirs, info = spla.cg(A, b, None, rtol=1e-12, maxiter=100, M=D)
    assert ours.converged and info == 0
    assert np.allclose(ours.x, theirs, rtol=1e-9, atol=1e-12)
    again = pcg(A, b, ours.x, rtol=1e-6, M=D)
    assert again.iterations <= 1 and np.allclose(again.x, ours.x, atol=1e-12)


def test_factorize_pd_test_and_errors():
    A = sp.csc_matrix(np.array([[4.0, 1.0], [1.0, 3.0]]))
    f = factorize(A)
    assert f.positive_definite
    assert np.allclose(A @ f.solve(np.array([1.0, 2.0])), [1.0, 2.0])
    with pytest.raises(SolverError, match="not positive definite"):
        factorize(sp.csc_matrix(np.array([[1.0, 2.0], [2.0, 1.0]])))
    assert not factorize(sp.csc_matrix(np.array([[1.0, 2.0], [2.0, 1.0]])), spd=False) \
        .positive_definite
    with pytest.raises(SolverError, match="singular"):
        factorize(sp.csc_matrix((2, 2)))
