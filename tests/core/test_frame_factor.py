"""Frame-block factorisations of the block preconditioner: SuperLU (the default) and the
opt-in CHOLMOD (cholespy) apply the same operator; CHOLMOD is never given an indefinite
block; without cholespy the SuperLU path runs."""
import numpy as np
import pytest
import scipy.sparse as sp

from core.errors import SolverError
from core.interpolation import frame_factor
from core.interpolation.preconditioners import BlockTridiagonalPreconditioner


def _problem(P=4, q=30, shift=4.0, seed=0):
    """P sparse symmetric (2q, 2q) frame blocks (+ diag(shift), shift a number or (2q,)),
    their 2×2 diagonal blocks and a time coupling."""
    rng = np.random.default_rng(seed)
    blocks, diag2 = [], np.empty((P, q, 2, 2))
    for p in range(P):
        A = sp.random(2 * q, 2 * q, density=0.08, random_state=seed + p)
        B = (A + A.T + sp.diags(np.broadcast_to(shift, (2 * q,)))).tocsc()
        blocks.append(B)
        d = B.toarray()
        for j in range(q):
            diag2[p, j] = d[2 * j:2 * j + 2, 2 * j:2 * j + 2]
    return blocks, diag2, 0.3 * rng.random((P, q))


@pytest.fixture
def restore_backend():
    yield
    frame_factor.backend("superlu")


def test_backend_names_are_checked(restore_backend, monkeypatch):
    assert frame_factor.backend() == "superlu"                  # the default
    with pytest.raises(SolverError, match="expected one of superlu, cholmod"):
        frame_factor.backend("umfpack")
    monkeypatch.setattr(frame_factor, "_cholespy", None)
    assert frame_factor.backend() == "superlu" and not frame_factor.available()
    with pytest.raises(SolverError, match="needs the cholespy package"):
        frame_factor.backend("cholmod")


def test_both_backends_apply_the_same_operator(restore_backend):
    if not frame_factor.available():
        pytest.skip("cholespy is not installed (the SuperLU path is the only one)")
    blocks, diag2, c = _problem()
    r = np.random.default_rng(1).standard_normal(diag2.shape[0] * diag2.shape[1] * 2)
    out = {}
    for name in ("superlu", "cholmod"):
        assert frame_factor.backend(name) == name
        prec = BlockTridiagonalPreconditioner(blocks, diag2, c)
        assert prec.positive_definite
        out[name] = prec.solve(r)
    assert not np.array_equal(out["superlu"], out["cholmod"])       # CHOLMOD did run
    assert np.linalg.norm(out["cholmod"] - out["superlu"]) \
        <= 1e-12 * np.linalg.norm(out["superlu"])


@pytest.mark.parametrize("probe", [False, True])
def test_an_indefinite_block_never_reaches_cholmod(restore_backend, monkeypatch, probe):
    signs = np.tile([4.0, -4.0], 30)
    blocks, diag2, c = _problem(shift=signs, seed=5)       # indefinite frame blocks
    calls = []
    monkeypatch.setattr(frame_factor, "cholmod", lambda S: calls.append(S) or None)
    monkeypatch.setattr(frame_factor, "backend", lambda name=None: "cholmod")
    prec = BlockTridiagonalPreconditioner(blocks, diag2, c, probe=probe)
    assert not prec.positive_definite and calls == []
    good = BlockTridiagonalPreconditioner(*_problem(), probe=probe)
    assert good.positive_definite and len(calls) == 4      # each positive definite frame
