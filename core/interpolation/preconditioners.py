"""Preconditioners of the space-time Hessian (ALGORITHMS.md A §2.8, the fast Newton solver).

* :class:`BlockTridiagonalPreconditioner`: incomplete block factorisation in time, spatial
  coupling kept inside each frame block (SuperLU per frame);
* :class:`ChainPreconditioner`: exact per-vertex chains in time (batched block Thomas,
  :mod:`.time_chains`, re-exported here);
* :class:`SpaceTimePreconditioner`: the split of the vertices between the two, rebuilt by
  ``update`` during the Newton iterations.

Measurements behind the choices: docs/solver_notes.md.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError
from . import frame_factor
from .time_chains import ChainPreconditioner, inv2

__all__ = ["FrameOrdering", "frame_ordering", "FramePattern", "FrameLayout",
           "corrected_frames", "BlockTridiagonalPreconditioner", "ChainPreconditioner",
           "SpaceTimePreconditioner"]


class FrameOrdering(NamedTuple):
    """A fill-reducing symmetric ordering of one frame-block pattern, computed once.

    The permuted block is ``csc((data[src], indices, indptr))`` = B[perm][:, perm],
    factorised with the natural ordering, so SuperLU's ordering step runs once, not once per
    frame per Newton iteration (scipy cannot reuse a symbolic factorisation otherwise).
    fill : nonzeros of L + U of frame 0 (the memory estimate of every frame's factors).
    """
    perm: np.ndarray
    src: np.ndarray
    indices: np.ndarray
    indptr: np.ndarray
    fill: int


def frame_ordering(data0, indices, indptr):
    """:class:`FrameOrdering` of the (n, n) CSC block ``(data0, indices, indptr)``."""
    n = indptr.size - 1
    B = sp.csc_matrix((data0, indices, indptr), shape=(n, n))
    try:
        lu = spla.splu(B, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options={"SymmetricMode": True})
    except RuntimeError as err:
        raise SolverError(f"preconditioner: the first frame block is singular ({err})") \
            from None
    fill = int(lu.L.nnz + lu.U.nnz)
    perm = np.argsort(lu.perm_c)            # SuperLU: column j goes to position perm_c[j]
    T = sp.csc_matrix((np.arange(1, data0.size + 1, dtype=np.float64), indices, indptr),
                      shape=(n, n))[perm][:, perm].tocsc()
    T.sort_indices()
    return FrameOrdering(perm, T.data.astype(np.int64) - 1, T.indices, T.indptr, fill)


class FramePattern:
    """Diagonal blocks sharing one symmetric sparsity pattern (fast path of the preconditioner).

    data : (P, nnz) float64; indices, indptr : the CSR (= CSC) pattern of one (n, n) block;
    diag_pos : (n/2, 2, 2) int   positions in ``data[p]`` of the 2×2 diagonal blocks;
    ordering : FrameOrdering or None (computed here from frame 0 when None)
    """

    def __init__(self, data, indices, indptr, diag_pos, ordering=None):
        self.data = np.ascontiguousarray(data, dtype=np.float64)
        self.indices = np.ascontiguousarray(indices, dtype=np.int32)
        self.indptr = np.ascontiguousarray(indptr, dtype=np.int32)
        self.diag_pos = diag_pos
        self.ordering = (frame_ordering(self.data[0], self.indices, self.indptr)
                         if ordering is None else ordering)


class FrameLayout:
    """Where the P diagonal (frame) blocks of a :class:`HessianStructure` matrix sit in its data.

    Built once per Hessian structure; :meth:`pattern` and :meth:`blocks` then slice any
    matrix returned by ``hs.matrix`` without re-deriving the layout.
    """

    def __init__(self, hs):
        M, n2, P, q = hs.const, 2 * hs.q, hs.P, hs.q
        rows = np.repeat(np.arange(M.shape[0]), np.diff(M.indptr))
        cols = M.indices
        sel = np.flatnonzero(rows // n2 == cols // n2)
        r, c = rows[sel], cols[sel]
        bounds = np.searchsorted(r, np.arange(P + 1) * n2)
        counts = np.bincount(r, minlength=M.shape[0]).reshape(P, n2)
        indptr = np.zeros((P, n2 + 1), dtype=np.int64)
        indptr[:, 1:] = np.cumsum(counts, axis=1)
        self.P, self.n2 = P, n2
        self.sel, self.loc = sel, (c % n2).astype(M.indices.dtype)
        self.bounds, self.indptr = bounds, indptr
        self.shared = bool(P == 0 or (np.all(np.diff(bounds) == bounds[1] - bounds[0])
                                      and np.all(indptr == indptr[0])))
        self.diag_pos = None
        if self.shared and P:
            # local positions of the 2×2 diagonal entries (same in every frame)
            nnz = bounds[1] - bounds[0]
            glob = np.full(M.nnz, -1, dtype=np.int64)
            glob[sel[:nnz]] = np.arange(nnz)
            d = hs.diag_positions.reshape(4, P, q)[:, 0, :]     # frame 0, entries 00,01,10,11
            self.diag_pos = glob[d].T.reshape(q, 2, 2)

    def pattern(self, H, ordering=None):
        """The diagonal blocks of H as a :class:`FramePattern` (reusing ``ordering`` if given)."""
        if not self.shared:
            raise SolverError("internal: frame blocks do not share one pattern")
        nnz = self.bounds[1] - self.bounds[0]
        return FramePattern(H.data[self.sel].reshape(self.P, -1), self.loc[:nnz],
                            self.indptr[0], self.diag_pos, ordering)

    def blocks(self, H):
        """The P diagonal (2q, 2q) CSR blocks of a Hessian returned by ``hs.matrix``."""
        b, n2, loc = self.bounds, self.n2, self.loc
        d = H.data[self.sel]
        return [sp.csr_matrix((d[b[p]:b[p + 1]], loc[b[p]:b[p + 1]], self.indptr[p]),
                              shape=(n2, n2)) for p in range(self.P)]


def corrected_frames(blocks, diag2, coupling):
    """The frame matrices the block-tridiagonal preconditioner factorises.

    S̃_p = B_p − c_p²·B̃_{p−1}⁻¹ (the 2×2 pivots B̃_0 = D_0, B̃_p = D_p − c_p²·B̃_{p−1}⁻¹ of the
    per-vertex diagonal blocks D = ``diag2``, (P, q, 2, 2); ``coupling`` (P, q)).
    Returns (mats, perm, pivots): P CSC (2q, 2q) matrices — permuted by ``perm`` (2q,) when
    ``blocks`` is a :class:`FramePattern` (one shared pattern), else perm None — and the
    pivots B̃ (P, q, 2, 2)."""
    P, q = diag2.shape[:2]
    n = 2 * q
    Bt = diag2.copy()
    corr = np.zeros_like(Bt)
    for p in range(1, P):
        inv = inv2(Bt[p - 1])
        corr[p] = (coupling[p] ** 2)[:, None, None] * inv
        Bt[p] = diag2[p] - corr[p]
    if isinstance(blocks, FramePattern):
        # all frames share one symmetric pattern: CSR arrays are CSC arrays; subtract the
        # 2×2 corrections from all frames at once
        data = blocks.data.copy()
        dp = blocks.diag_pos
        for a in (0, 1):
            for b in (0, 1):
                data[1:, dp[:, a, b]] -= corr[1:, :, a, b]
        perm, src, pind, pptr, _ = blocks.ordering
        data = np.ascontiguousarray(data[:, src])     # fancy indexing may return F order
        return [sp.csc_matrix((data[p], pind, pptr), shape=(n, n)) for p in range(P)], perm, Bt
    idx = 2 * np.arange(q)
    mats = []
    for p in range(P):
        S = sp.csc_matrix(blocks[p], copy=True)
        if p > 0 and np.any(corr[p]):
            S = S - sp.csc_matrix(_blockdiag(corr[p], idx, n))
        mats.append(S)
    return mats, None, Bt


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
    probe : bool   the blocks may be indefinite and only a positive definite result is used
        (the exact Hessian + shift): not factorised once the 2×2 pivots show it indefinite.
        Each frame is factorised by SuperLU and, when clearly positive definite and
        ``cholespy`` is installed, by CHOLMOD (:func:`_factor_frames`).

    Attributes
    ----------
    positive_definite : bool   every frame factor and 2×2 pivot positive definite

    Why SuperLU and not explicit dense inverses of the small blocks: docs/solver_notes.md.
    """

    def __init__(self, blocks, diag2, coupling, probe=False):
        P = diag2.shape[0]
        q = diag2.shape[1]
        self.P, self.n = P, 2 * q
        self.c = np.repeat(coupling, 2, axis=1)                        # (P, n)
        mats, self.perm, Bt = corrected_frames(blocks, diag2, coupling)
        if self.perm is not None:
            self.c = self.c[:, self.perm]
        spec = "MMD_AT_PLUS_A" if self.perm is None else "NATURAL"
        pivots_pd = bool(np.all(np.linalg.det(Bt) > 0) and np.all(Bt[..., 0, 0] > 0))
        self._solvers, pd = _factor_frames(mats, spec, probe, pivots_pd)
        self.positive_definite = pd and pivots_pd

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


def _factor_frames(mats, spec, probe, pivots_pd):
    """(per-frame solve functions, all positive definite) of the CSC frame blocks.

    SuperLU first (it factorises any non-singular block and tells whether it is positive
    definite); a block it finds clearly positive definite is refactorised by CHOLMOD when
    that backend runs (:mod:`.frame_factor`: CHOLMOD is never given an indefinite block)."""
    if probe and not pivots_pd:     # not used: the caller rebuilds from the projected blocks
        return [], False
    chol = frame_factor.backend() == "cholmod"
    solvers, pd = [], True
    for S in mats:
        f, ok, margin = frame_factor.superlu(S, spec)
        pd = pd and ok
        if chol and margin:
            f = frame_factor.cholmod(S) or f
        solvers.append(f)
    return solvers, pd


def _blockdiag(B, idx, n):
    rows = np.concatenate([idx, idx, idx + 1, idx + 1])
    cols = np.concatenate([idx, idx + 1, idx, idx + 1])
    vals = np.concatenate([B[:, 0, 0], B[:, 0, 1], B[:, 1, 0], B[:, 1, 1]])
    return sp.coo_matrix((vals, (rows, cols)), shape=(n, n))


class SpaceTimePreconditioner:
    """SPD preconditioner of the (full) space-time Hessian, rebuilt by :meth:`update`.

    ``hs`` spans every vertex or whole islands (:mod:`.live_islands`); ``active`` holds
    positions in ``hs.var``. Vertices in ``active`` get the incomplete block-tridiagonal
    factorisation (:class:`BlockTridiagonalPreconditioner`, spatial coupling kept); the
    others — the vertices whose kinetic weight dwarfs their spatial coupling (w_v up to 1e10 in the
    reference's edits) — get exact per-vertex time chains (:class:`ChainPreconditioner`),
    which cost almost nothing. The coupling between the two sets is left to CG.
    Both parts use the SPD-projected unit term (or the shifted exact one, see update).

    With ``Z`` and ``max_block_bytes`` the block part is estimated first (fill-reducing
    ordering and one frame's factorisation, kept for :meth:`update`) and dropped in favour
    of chains everywhere when P × fill × 12 bytes would exceed the budget.
    """
    name = "spacetime"          # its key in preconditioner_choice.PRECONDITIONERS
    fallback = None             # always available

    @classmethod
    def available(cls):
        """Always True (numpy and scipy only)."""
        return True

    @classmethod
    def for_newton(cls, obj, hs, active, Z, options):
        """:func:`.newton.newton_pcg`'s preconditioner at its first iterate Z (K, n), the block
        part within ``options.block_budget`` bytes (NewtonOptions)."""
        return cls(obj, hs, active, Z=Z, max_block_bytes=options.block_budget)

    @property
    def block_vertices(self):
        """Vertices in the block factorisation (the others get time chains)."""
        return int(self.A.size)

    def exact_chains(self, exact_block):
        """True when the exact phase uses time chains only: ``exact_block``
        (NewtonOptions) False, or None and :meth:`time_dominated`."""
        return exact_block is False or (exact_block is None and self.time_dominated())

    def __init__(self, obj, hs, active=None, *, Z=None, max_block_bytes=None):
        n = hs.q                    # positions in hs.var (every vertex, or the islands solved)
        if active is None:
            act = np.ones(n, dtype=bool)
        elif np.asarray(active).dtype == bool:
            act = np.asarray(active).copy()
        else:
            act = np.zeros(n, dtype=bool)
            act[np.asarray(active, dtype=np.int64)] = True
        A = np.flatnonzero(act)
        hsA = layout = ordering = None
        if A.size:
            hsA = hs if A.size == n else obj.hessian_structure(hs.var[A])
            layout = FrameLayout(hsA)
            if max_block_bytes is not None and Z is not None and hs.P > 0:
                # the factors of every frame cost ≈ P × fill(frame 0) × 12 bytes
                ordering = layout.pattern(hsA.matrix(Z, True)).ordering   # kept for update()
                if ordering.fill * hs.P * 12 > max_block_bytes:
                    A, hsA, layout, ordering = A[:0], None, None, None
        act = np.zeros(n, dtype=bool)
        act[A] = True
        self.A = A
        self.B = np.flatnonzero(~act)
        self.hs = hs
        self.hsA, self.layout, self.ordering = hsA, layout, ordering
        self.coupling = hs.coupling()
        self.P, self.n = hs.P, n
        # flat indices of the A and B unknowns (time-major, (frame, vertex, re/im))
        base = (np.arange(hs.P)[:, None] * n)
        self._ia = (2 * (base + self.A)[..., None] + np.arange(2)).ravel()
        self._ib = (2 * (base + self.B)[..., None] + np.arange(2)).ravel()

    def time_dominated(self, ratio=4.0):
        """True when, over the block vertices, the median of (Knöppel diagonal) / (kinetic
        diagonal) is at most ``ratio``: time chains then capture the dominant coupling."""
        if not self.A.size:
            return True
        hs = self.hs
        kin = hs.diag_kin[:, self.A]
        kd = hs.diag_const[:, self.A] - kin
        return bool(np.median(kd / np.maximum(kin, 1e-300)) <= ratio)

    def update(self, Z, project=True, shift=0.0):
        """Rebuild at Z from the projected Hessian, or from the exact one + shift·I.

        Returns False if the exact variant is not positive definite (then call again with
        ``project=True``; the projected one always is)."""
        hsA = self.hsA
        self.precA = self.chain = None            # free the old factors first (peak memory)
        d2 = self.hs.diagonal_blocks(Z, project)
        if shift:
            d2[..., 0, 0] += shift
            d2[..., 1, 1] += shift
        precA = None
        if self.A.size:
            fp = self.layout.pattern(hsA.matrix(Z, project, shift=shift), self.ordering)
            self.ordering = fp.ordering               # computed once, at the first update
            precA = BlockTridiagonalPreconditioner(fp, d2[:, self.A], self.coupling[:, self.A],
                                                   probe=not project)
            del fp
        chain = (ChainPreconditioner(d2[:, self.B], self.coupling[:, self.B])
                 if self.B.size else None)
        self.precA, self.chain = precA, chain
        return project or all(x.positive_definite for x in (precA, chain) if x is not None)

    def solve(self, r):
        """Apply M⁻¹ to a time-major vector r (N,) -> (N,)."""
        if self.B.size == 0:
            return self.precA.solve(r)
        out = np.empty_like(r)
        if self.A.size:
            out[self._ia] = self.precA.solve(r[self._ia])
        out[self._ib] = self.chain.solve(r[self._ib].reshape(self.P, -1, 2)).ravel()
        return out

    def aslinearoperator(self):
        """This preconditioner as the ``M`` of :func:`core.linalg.pcg` (M @ r = M⁻¹ r)."""
        N = 2 * self.P * self.n
        return spla.LinearOperator((N, N), matvec=self.solve, dtype=np.float64)
