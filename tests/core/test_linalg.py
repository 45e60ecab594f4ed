"""core.linalg: factorisation with PD test, the block-tridiagonal preconditioner (exact in the
cases it should be), time chains, PCG and Steihaug CG."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from core.errors import Cancelled, SolverError
from core.linalg import (BlockTridiagonalPreconditioner, ChainPreconditioner, factorize, pcg,
                         steihaug_cg)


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


def test_block_preconditioner_with_spatial_coupling_accelerates_cg():
    rng = np.random.default_rng(1)
    k = 12
    L = sp.diags([-np.ones(2 * k - 2), 2 * np.ones(2 * k), -np.ones(2 * k - 2)], [-2, 0, 2])
    H, blocks, d2, c, n = _chain_system(rng, P=9, k=k, spatial=L)
    d2 = d2 + 2 * np.eye(2)       # the diagonal 2×2 blocks include the spatial diagonal
    M = BlockTridiagonalPreconditioner(blocks, d2, c)
    b = rng.standard_normal(H.shape[0])
    plain = pcg(H.dot, b, lambda r: r, rtol=1e-10, maxiter=1000)
    prec = pcg(H.dot, b, M.solve, rtol=1e-10, maxiter=1000)
    assert prec.converged and plain.converged
    assert prec.iterations < plain.iterations / 2
    assert np.allclose(prec.x, spla.spsolve(H.tocsc(), b), rtol=1e-8, atol=1e-9)


def test_pcg_reports_negative_curvature_and_cancels():
    A = sp.diags([1.0, 2.0, -3.0])
    res = pcg(A.dot, np.array([0.0, 0.0, 1.0]), lambda r: r)
    assert res.negative_curvature and res.x is None
    with pytest.raises(Cancelled):
        pcg(sp.identity(3).dot, np.ones(3), lambda r: r, should_cancel=lambda: True)


def test_steihaug_inside_and_on_the_boundary():
    rng = np.random.default_rng(2)
    A = rng.standard_normal((20, 20))
    H = A @ A.T + np.eye(20)
    g = rng.standard_normal(20)
    newton = -np.linalg.solve(H, g)
    p, dec, its, hit = steihaug_cg(lambda x: H @ x, g, lambda r: r, 1e6, rtol=1e-12)
    assert not hit and np.allclose(p, newton, rtol=1e-8)
    assert dec == pytest.approx(-(g @ p + 0.5 * p @ H @ p))
    p, dec, its, hit = steihaug_cg(lambda x: H @ x, g, lambda r: r, 0.01)
    assert hit and np.linalg.norm(p) == pytest.approx(0.01, rel=1e-10)
    # indefinite: goes to the boundary along negative curvature, still decreases the model
    Hn = H - 30 * np.eye(20)
    p, dec, its, hit = steihaug_cg(lambda x: Hn @ x, g, lambda r: r, 2.0)
    assert hit and np.linalg.norm(p) == pytest.approx(2.0, rel=1e-10) and dec > 0
    # preconditioned: the radius is measured in the M-norm
    Md = np.diag(rng.random(20) + 0.5)
    p, dec, its, hit = steihaug_cg(lambda x: H @ x, g, lambda r: r / np.diag(Md), 0.05)
    assert hit and np.sqrt(p @ Md @ p) == pytest.approx(0.05, rel=1e-8)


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
