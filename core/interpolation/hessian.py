"""Sparse Hessian of the space-time objective on (free frames × variable vertices) (A §2.6, §2.8).

Real layout (time-major): unknown (p, j, c) = real/imag part c of the j-th variable vertex
in the p-th free frame has index (p·q + j)·2 + c. The kinetic and Knöppel parts are constant
and assembled once; each :meth:`HessianStructure.matrix` call adds the 2×2 unit blocks at Z.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import CWFError
from ..mesh import readonly_array

__all__ = ["HessianStructure", "unit_block_hessian"]


def unit_block_hessian(z, alpha, project):
    """2×2 Hessian blocks of α(|z|²−1)² at each z (real (x, y) layout), optionally SPD-projected.

    H = 2α[4 z zᵀ + 2(|z|²−1) I]; eigenvalues 2α(6|z|²−2) along z and 4α(|z|²−1) across.
    Projection clamps negative eigenvalues to 0 (A §2.6).

    z : (k,) complex, alpha : (k,) -> (k, 2, 2) float64
    """
    x, y = z.real, z.imag
    r2 = x * x + y * y
    if not project:
        H = np.empty(z.shape + (2, 2))
        H[..., 0, 0] = 2 * alpha * (4 * x * x + 2 * (r2 - 1))
        H[..., 1, 1] = 2 * alpha * (4 * y * y + 2 * (r2 - 1))
        H[..., 0, 1] = H[..., 1, 0] = 8 * alpha * x * y
        return H
    lam1 = np.maximum(2 * alpha * (6 * r2 - 2), 0.0)
    lam2 = np.maximum(4 * alpha * (r2 - 1), 0.0)
    safe = np.where(r2 > 0, r2, 1.0)
    nx = np.where(r2 > 0, x * x / safe, 1.0)      # ẑẑᵀ, any unit vector when z = 0
    ny = np.where(r2 > 0, y * y / safe, 0.0)
    nxy = np.where(r2 > 0, x * y / safe, 0.0)
    H = np.empty(z.shape + (2, 2))
    H[..., 0, 0] = lam1 * nx + lam2 * (1 - nx)
    H[..., 1, 1] = lam1 * ny + lam2 * (1 - ny)
    H[..., 0, 1] = H[..., 1, 0] = (lam1 - lam2) * nxy
    return H


class HessianStructure:
    """Constant part of the Hessian on (free frames × variable vertices), plus unit blocks.

    Attributes
    ----------
    var : (q,) int64     variable vertices (sorted)
    frames : (P,) int64  free frames
    const : csr (N, N)   kinetic + Knöppel part (pattern includes every 2×2 diagonal block),
                         N = 2·P·q
    diag_kin : (P, q)    kinetic diagonal κ_{i−1} + κ_i per variable
    diag_const : (P, q)  kinetic + Knöppel diagonal

    Immutable after construction (its arrays are read-only); the frame-block view used by
    the preconditioners is :class:`core.interpolation.preconditioners.FrameLayout`.
    """

    def __init__(self, obj, var_vertices=None):
        mesh = obj.mesh
        n = mesh.n_vertices
        var = np.arange(n) if var_vertices is None else np.asarray(var_vertices, dtype=np.int64)
        pos = np.full(n, -1, dtype=np.int64)
        pos[var] = np.arange(var.size)
        self.obj, self.var, self.pos = obj, var, pos
        q = var.size
        fr = obj.free_frames
        P = fr.size
        self.frames, self.q, self.P = fr, q, P
        N = 2 * P * q
        self.N = N
        E = mesh.E
        a, b = pos[E[:, 0]], pos[E[:, 1]]
        # Knöppel diagonal (β summed over the edges at each variable vertex)
        beta = obj.beta[fr]                                              # (P, e)
        kd = np.zeros((P, q))
        for end in (a, b):
            m = end >= 0
            np.add.at(kd, (slice(None), end[m]), beta[:, m])
        kap = obj.kappa
        kin = kap[fr - 1][:, var] + kap[fr][:, var]                     # (P, q)
        self.diag_kin = kin
        self.diag_const = kd + kin                                      # × I2
        # off-diagonal Knöppel blocks for edges with both ends variable
        both = np.flatnonzero((a >= 0) & (b >= 0))
        ea, eb = a[both], b[both]
        ph = obj.phase[fr][:, both]
        bb = beta[:, both]
        c, s = (bb * ph.real), (bb * ph.imag)                           # β cos, β sin
        base = (np.arange(P) * q)[:, None]
        ia, ib = 2 * (base + ea), 2 * (base + eb)                       # (P, k)
        # block (a, b) = −β Rᵀ = −β [[c, s], [−s, c]]; block (b, a) = −β R
        rows = np.concatenate([ia, ia, ia + 1, ia + 1, ib, ib, ib + 1, ib + 1], axis=1)
        cols = np.concatenate([ib, ib + 1, ib, ib + 1, ia, ia + 1, ia, ia + 1], axis=1)
        vals = np.concatenate([-c, -s, s, -c, -c, s, -s, -c], axis=1)
        # kinetic coupling between consecutive free frames
        cons = np.flatnonzero(np.diff(fr) == 1)                         # p and p+1 both free
        kr = []
        if cons.size:
            kc = kap[fr[cons]][:, var]                                   # (c, q)
            i0 = 2 * ((cons[:, None]) * q + np.arange(q))
            i1 = i0 + 2 * q
            for comp in (0, 1):
                kr.append((i0 + comp, i1 + comp, -kc))
                kr.append((i1 + comp, i0 + comp, -kc))
        idt = np.int32 if N < 2 ** 31 - 1 else np.int64
        R = [rows.astype(idt).ravel()] + [r.astype(idt).ravel() for r, _, _ in kr]
        C = [cols.astype(idt).ravel()] + [c_.astype(idt).ravel() for _, c_, _ in kr]
        Vv = [vals.ravel()] + [v.ravel() for _, _, v in kr]
        del rows, cols, vals, ia, ib, c, s, ph, kr
        # diagonal 2x2 block pattern (values added per call)
        d0 = 2 * np.arange(P * q, dtype=idt)
        dr = np.concatenate([d0, d0, d0 + 1, d0 + 1])
        dc = np.concatenate([d0, d0 + 1, d0, d0 + 1])
        R.append(dr)
        C.append(dc)
        Vv.append(np.zeros(dr.size))
        R, C, Vv = np.concatenate(R), np.concatenate(C), np.concatenate(Vv)
        M = sp.coo_matrix((Vv, (R, C)), shape=(N, N))
        del R, C, Vv
        M = M.tocsr()
        M.sum_duplicates()
        M.sort_indices()
        self.const = M
        # position of each diagonal-block entry inside M.data (entries 00, 01, 10, 11)
        self._dpos = readonly_array(_csr_positions(M, dr, dc))
        del dr, dc
        self.kin_coupling = None if not cons.size else (cons, kap[fr[cons]][:, var])
        self._const_diag_vals = np.concatenate([self.diag_const.ravel(), np.zeros(P * q),
                                                np.zeros(P * q), self.diag_const.ravel()])
        # M.data becomes the constant part (kinetic + Knöppel, diagonal included)
        M.data[self._dpos] += self._const_diag_vals
        self._base_data = M.data
        for name in ("var", "pos", "frames", "diag_kin", "diag_const", "_const_diag_vals"):
            object.__setattr__(self, name, readonly_array(getattr(self, name)))
        self._sealed = True

    @property
    def diag_positions(self):
        """(4·P·q,) int64: indices into ``const.data`` of the 2×2 diagonal-block entries
        00, 01, 10, 11 (each block of P·q in time-major order)."""
        return self._dpos

    def __setattr__(self, name, value):
        if getattr(self, "_sealed", False):
            raise AttributeError(f"HessianStructure is immutable: cannot set {name!r}")
        object.__setattr__(self, name, value)

    def coupling(self):
        """(P, q): kinetic coupling c_p between free frames p−1 and p (0 if not adjacent)."""
        c = np.zeros((self.P, self.q))
        if self.kin_coupling is not None:
            cons, kc = self.kin_coupling
            c[cons + 1] = kc
        return c

    def unit_blocks(self, Z, project):
        """(P, q, 2, 2) unit-term Hessian blocks at the variables of a full Z (K, n)."""
        zz = Z[self.frames][:, self.var]
        return unit_block_hessian(zz, self.obj.alpha[self.frames][:, self.var], project)

    def diagonal_blocks(self, Z, project):
        """(P, q, 2, 2): full 2×2 diagonal blocks (unit + kinetic + Knöppel diagonal)."""
        H = self.unit_blocks(Z, project)
        H[..., 0, 0] += self.diag_const
        H[..., 1, 1] += self.diag_const
        return H

    def matrix(self, Z, project, shift=0.0):
        """(N, N) CSR Hessian at Z (full (K, n) complex), unit term projected if asked."""
        Hu = self.unit_blocks(Z, project).reshape(-1, 2, 2)
        data = self._base_data.copy()
        vals = np.concatenate([Hu[:, 0, 0] + shift, Hu[:, 0, 1], Hu[:, 1, 0], Hu[:, 1, 1] + shift])
        data[self._dpos] += vals
        M = self.const
        return sp.csr_matrix((data, M.indices, M.indptr), shape=M.shape)

    def shift_diagonal(self, H, delta):
        """Add delta·I to a matrix returned by :meth:`matrix`, in place (no re-assembly)."""
        k = self._dpos.size // 4
        H.data[self._dpos[:k]] += delta
        H.data[self._dpos[3 * k:]] += delta
        return H

    def to_vector(self, G):
        """Real time-major vector (N,) of a full complex (K, n) array's variables."""
        g = G[self.frames][:, self.var]
        return np.stack([g.real, g.imag], axis=-1).ravel()

    def from_vector(self, x):
        """(P, q) complex from a real time-major vector (N,)."""
        x = x.reshape(self.P, self.q, 2)
        return x[..., 0] + 1j * x[..., 1]

    def add_step(self, Z, dx, alpha=1.0):
        """Full (K, n) array Z with α·dx added at the variables."""
        Zn = Z.copy()
        d = self.from_vector(dx)
        Zn[np.ix_(self.frames, self.var)] += alpha * d
        return Zn


def _csr_positions(M, rows, cols):
    """Indices into M.data of entries (rows[k], cols[k]) (all must be in the pattern)."""
    # column indices are sorted per row, rows in order: one global binary search
    key = np.repeat(np.arange(M.shape[0], dtype=np.int64), np.diff(M.indptr))
    key *= M.shape[1]
    key += M.indices
    want = rows.astype(np.int64) * M.shape[1] + cols
    p = np.searchsorted(key, want)
    if np.any(key[np.minimum(p, key.size - 1)] != want):
        raise CWFError("internal: Hessian pattern misses a diagonal entry")
    return p
