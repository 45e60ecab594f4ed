"""Sparse factorisations of the preconditioner's frame blocks: SuperLU, or CHOLMOD on request.

SuperLU (LU with diagonal pivots) factorises any non-singular block and tells whether it
is positive definite; it is the default and the only backend without ``cholespy``.
``backend('cholmod')`` refactorises each block SuperLU finds clearly positive definite by
CHOLMOD (the optional ``cholespy`` package), for measurements only (bench/factor.py): it
applies a block's inverse 3–8× faster, but cholespy 2.2 aborted the process (heap
corruption in CHOLMOD's allocator) on small blocks, also when used from two threads, and
one solve took another CG path that ended in a zero preconditioned residual
(docs/solver_notes.md, "Per-frame factorisations"). The two give the same M⁻¹r up to
round-off (≈ 5e−16 relative), not bit for bit.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from ..errors import SolverError

__all__ = ["BACKENDS", "backend", "superlu", "cholmod", "available"]

BACKENDS = ("superlu", "cholmod")
try:
    import cholespy as _cholespy
except ImportError:                         # optional: SuperLU only
    _cholespy = None
_state = {"backend": "superlu"}


def available():
    """True when ``cholespy`` (CHOLMOD) can be imported."""
    return _cholespy is not None


def backend(name=None):
    """The frame factorisation in use ('superlu', the default, or 'cholmod'); ``name``
    sets it. Returns the backend that runs."""
    if name is not None:
        if name not in BACKENDS:
            raise SolverError(f"frame factorisation: expected one of {', '.join(BACKENDS)}, "
                              f"got {name!r}")
        if name == "cholmod" and _cholespy is None:
            raise SolverError("frame factorisation 'cholmod' needs the cholespy package")
        _state["backend"] = name
    return _state["backend"] if _cholespy is not None else "superlu"


PIVOT_MARGIN = 1e-10
"""A block goes to CHOLMOD only when SuperLU's pivots are all above this × the largest one:
cholespy 2.2 corrupted the heap (an abort at a later call) after CHOLMOD met an indefinite
block."""


def superlu(S, spec):
    """(solve, positive definite, clearly positive definite) of SuperLU's LU of the CSC
    block S (ordering ``spec``; clearly: every pivot above :data:`PIVOT_MARGIN` × the
    largest)."""
    try:
        lu = spla.splu(S, permc_spec=spec, diag_pivot_thresh=0.0,
                       options={"SymmetricMode": True})
    except RuntimeError as err:
        raise SolverError(f"preconditioner: a frame block is singular ({err})") from None
    d = lu.U.diagonal()
    pd = np.array_equal(lu.perm_r, lu.perm_c) and bool(np.all(d > 0))
    return lu.solve, pd, pd and bool(d.min() > PIVOT_MARGIN * d.max())


def cholmod(S):
    """The solve of CHOLMOD's Cholesky factor of the positive definite CSC block S (None if
    CHOLMOD refuses it; give it only blocks known to be positive definite, see
    :data:`PIVOT_MARGIN`)."""
    try:
        f = _cholespy.CholeskySolverD(S.shape[0], S.indptr.astype(np.int32),
                                      S.indices.astype(np.int32),
                                      np.ascontiguousarray(S.data, dtype=np.float64),
                                      _cholespy.MatrixType.CSC)
    except ValueError:
        return None

    def solve(b):
        x = np.empty(b.shape, dtype=np.float64)
        f.solve(np.ascontiguousarray(b, dtype=np.float64), x)
        return x
    return solve
