"""The space-time objective of CWF interpolation (paper Eq. 12–16, ALGORITHMS.md A §2.6).

Variables are the unit fields z̃_{i,v} of the free (non-key) frames. With frames
i = 0..K−1 spanning the keyframes, segment s between keyframes f_s < f_{s+1} having
the time step dt_s = 1/(f_{s+1} − f_s):

E(z̃) = Σ_{intervals i→i+1} Σ_v ½ κ_{i,v} |z̃_{i+1,v} − z̃_{i,v}|²
      + Σ_{free i} Σ_v α_{i,v} (|z̃_{i,v}|² − 1)²
      + Σ_{free i} Σ_e ½ β_{i,e} |z̃_{i,a} exp(iω_com,e(t_i)) − z̃_{i,b}|²

κ_{i,v} = (g_bd,s,v / g_ave,s) · w_v · A_v / dt_s, α = R_amp A_v dt_s, β = R_kn A_e dt_s.

Generalisation to more than two keyframes (documented choice): every quantity that
the reference defines from "the two keyframes" is defined per segment from the
segment's two end keyframes — g_bd,s = ((f^s)² + (f^{s+1})²)/2, and g_ave,s averages
over the segment's K_s = f_{s+1} − f_s + 1 frames (keyframes included) on the active
set. The objective is then the sum of the per-segment reference objectives, so with
two keyframes it equals the reference exactly, and each segment's weights do not
depend on how many other keyframes there are.

Reference quirks reproduced (A §2.6): without a selection the g_ave area is doubled;
f = a|ω|² is that of the consistency-adjusted keyframes blended linearly in time.

Real layout of the Hessian (time-major): unknown (p, j, c) = real/imag part c of the
j-th variable vertex in the p-th free frame has index (p·q + j)·2 + c.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .cwf import vertex_a_omega2
from .errors import CWFError

__all__ = ["SpaceTimeObjective", "unit_block_hessian"]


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


class SpaceTimeObjective:
    """Energy, gradient and Hessian of the interpolation objective (module docstring).

    Parameters
    ----------
    mesh : TriMesh
    track : KeyframeTrack         keyframes, ω_com(t), a(t), frame layout
    labels : RegionLabels or None  edit selection: defines the g_ave active set
    vertex_weight : (n,) float or None   kinetic weight w_v (A §2.7); None = 1
    ratios : (R_amp, R_kn)
    knoppel_omega : (K, e) float or None   ω_com(t) (computed from ``track`` if None)

    Attributes
    ----------
    kappa : (K−1, n)   kinetic coefficient per interval
    alpha : (K, n)     unit coefficient (0 on keyframes)
    beta : (K, e)      Knöppel coefficient (0 on keyframes)
    free : (K,) bool   free frames; z_fixed (K, n) complex holds the keyframe rows
    """

    def __init__(self, mesh, track, *, labels=None, vertex_weight=None, ratios=(1000.0, 1000.0),
                 knoppel_omega=None):
        self.mesh = mesh
        self.track = track
        K, n, e = track.n_frames, mesh.n_vertices, mesh.n_edges
        r_amp, r_kn = (float(r) for r in ratios)
        if not (r_amp > 0 and r_kn > 0):
            raise CWFError(f"ratios: expected two positive numbers, got {ratios!r}")
        w = np.ones(n) if vertex_weight is None else np.asarray(vertex_weight, dtype=np.float64)
        if w.shape != (n,):
            raise CWFError(f"vertex_weight: expected shape ({n},), got {w.shape}")
        om = track.knoppel_omega() if knoppel_omega is None else np.asarray(knoppel_omega)
        if om.shape != (K, e):
            raise CWFError(f"knoppel_omega: expected shape ({K}, {e}), got {om.shape}")
        self.knoppel_omega = om
        self.phase = np.exp(1j * om)                               # (K, e)
        Av, Ae = mesh.vertex_areas, mesh.edge_areas
        kf = track.key_frames
        dt_seg = 1.0 / np.diff(kf).astype(np.float64)              # (S,)
        seg = track.segment                                        # (K,)
        self.free = ~track.is_key
        # a|ω|² of the adjusted keyframes, blended linearly (A §2.6)
        fk = np.stack([vertex_a_omega2(mesh, track.amp[s], track.omega_com[s])
                       for s in range(kf.size)])
        t = track.local_t[:, None]
        f = (1 - t) * fk[seg] + t * fk[seg + 1]                    # (K, n)
        if labels is not None and labels.has_selection:
            act = np.asarray(labels.free_vertices)
            area = Av[act].sum()
        else:
            act = np.ones(n, dtype=bool)
            area = 2.0 * Av.sum()                                  # reference quirk
        self.active = act
        S = kf.size - 1
        g_ave = np.empty(S)
        g_bd = np.empty((S, n))
        for s in range(S):
            rows = slice(kf[s] - kf[0], kf[s + 1] - kf[0] + 1)
            fs = f[rows]
            g_ave[s] = np.sum(fs[:, act] ** 2 * Av[act]) / (fs.shape[0] * area)
            g_bd[s] = 0.5 * (fk[s] ** 2 + fk[s + 1] ** 2)
        if np.any(g_ave <= 0):
            s = int(np.flatnonzero(g_ave <= 0)[0])
            raise CWFError(f"keyframes: segment {s} has zero a|ω|² on the active region "
                           f"(no wrinkles to interpolate)")
        self.g_ave, self.g_bd = g_ave, g_bd
        iseg = seg[:-1]                                            # interval i→i+1 in segment
        self.kappa = g_bd[iseg] / g_ave[iseg, None] * w * Av / dt_seg[iseg, None]
        dtf = np.where(self.free, dt_seg[seg], 0.0)[:, None]
        self.alpha = r_amp * Av * dtf
        self.beta = r_kn * Ae * dtf
        self.z_fixed = np.where(track.is_key[:, None], track.linear_z(), 0.0)
        self.free_frames = np.flatnonzero(self.free)

    @property
    def shape(self):
        return self.z_fixed.shape

    def full(self, Zfree):
        """(K, n) complex: the free rows from ``Zfree`` (P, n), keyframe rows fixed."""
        Z = self.z_fixed.copy()
        Z[self.free_frames] = Zfree
        return Z

    # ------------------------------------------------------------------ value
    def terms(self, Z):
        """dict kinetic / unit / knoppel / total for a full (K, n) complex array."""
        D = Z[1:] - Z[:-1]
        kin = 0.5 * np.sum(self.kappa * (D.real ** 2 + D.imag ** 2))
        r2 = Z.real ** 2 + Z.imag ** 2
        unit = np.sum(self.alpha * (r2 - 1.0) ** 2)
        E = self.mesh.E
        R = Z[:, E[:, 0]] * self.phase - Z[:, E[:, 1]]
        kn = 0.5 * np.sum(self.beta * (R.real ** 2 + R.imag ** 2))
        return {"kinetic": float(kin), "unit": float(unit), "knoppel": float(kn),
                "total": float(kin + unit + kn)}

    def energy(self, Z):
        """Objective value of a full (K, n) complex array."""
        D = Z[1:] - Z[:-1]
        r2 = Z.real ** 2 + Z.imag ** 2
        E = self.mesh.E
        R = Z[:, E[:, 0]] * self.phase - Z[:, E[:, 1]]
        return float(0.5 * np.sum(self.kappa * (D.real ** 2 + D.imag ** 2))
                     + np.sum(self.alpha * (r2 - 1.0) ** 2)
                     + 0.5 * np.sum(self.beta * (R.real ** 2 + R.imag ** 2)))

    def gradient(self, Z):
        """(K, n) complex g = ∂E/∂Re + i ∂E/∂Im (keyframe rows set to 0)."""
        n = self.mesh.n_vertices
        D = self.kappa * (Z[1:] - Z[:-1])
        G = np.zeros_like(Z)
        G[1:] += D
        G[:-1] -= D
        r2 = Z.real ** 2 + Z.imag ** 2
        G += 4.0 * self.alpha * (r2 - 1.0) * Z
        E = self.mesh.E
        R = self.beta * (Z[:, E[:, 0]] * self.phase - Z[:, E[:, 1]])
        K = Z.shape[0]
        off = (np.arange(K) * n)[:, None]
        G += (np.bincount((off + E[:, 0]).ravel(), (R * self.phase.conj()).real.ravel(), K * n)
              + 1j * np.bincount((off + E[:, 0]).ravel(), (R * self.phase.conj()).imag.ravel(),
                                 K * n)).reshape(K, n)
        G -= (np.bincount((off + E[:, 1]).ravel(), R.real.ravel(), K * n)
              + 1j * np.bincount((off + E[:, 1]).ravel(), R.imag.ravel(), K * n)).reshape(K, n)
        G[~self.free] = 0.0
        return G

    # ---------------------------------------------------------------- Hessian
    def hessian_structure(self, var_vertices=None):
        """Precompute the constant (kinetic + Knöppel) part for a variable vertex set.

        Returns a :class:`HessianStructure` whose ``matrix(Z, project)`` assembles the
        Hessian restricted to (free frames) × ``var_vertices`` in the time-major layout."""
        return HessianStructure(self, var_vertices)


class HessianStructure:
    """Constant part of the Hessian on (free frames × variable vertices), plus unit blocks.

    Attributes
    ----------
    var : (q,) int64     variable vertices (sorted)
    frames : (P,) int64  free frames
    const : csr (N, N)   kinetic + Knöppel part (pattern includes every 2×2 diagonal block),
                         N = 2·P·q
    diag_kin : (P, q)    kinetic diagonal κ_{i−1} + κ_i per variable
    knoppel_blocks : per free frame, the (2q, 2q) CSR Knöppel block (same for the
                     time-major diagonal blocks used by the block solvers)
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
        # position of each diagonal-block entry inside M.data
        self._dpos = _csr_positions(M, dr, dc)
        del dr, dc
        self.kin_coupling = None if not cons.size else (cons, kap[fr[cons]][:, var])
        self._const_diag_vals = np.concatenate([self.diag_const.ravel(), np.zeros(P * q),
                                                np.zeros(P * q), self.diag_const.ravel()])
        # M.data becomes the constant part (kinetic + Knöppel, diagonal included)
        M.data[self._dpos] += self._const_diag_vals
        self._base_data = M.data

    def _frame_maps(self):
        M, n2 = self.const, 2 * self.q
        rows = np.repeat(np.arange(M.shape[0]), np.diff(M.indptr))
        cols = M.indices
        sel = np.flatnonzero(rows // n2 == cols // n2)
        r, c = rows[sel], cols[sel]
        bounds = np.searchsorted(r, np.arange(self.P + 1) * n2)
        counts = np.bincount(r, minlength=M.shape[0]).reshape(self.P, n2)
        indptr = np.zeros((self.P, n2 + 1), dtype=np.int64)
        indptr[:, 1:] = np.cumsum(counts, axis=1)
        self._fmaps = (sel, (c % n2).astype(M.indices.dtype), bounds, indptr)

    def frame_pattern(self, H):
        """The diagonal blocks of H as a :class:`core.linalg.FramePattern` (shared pattern)."""
        from .linalg import FramePattern
        if not hasattr(self, "_fmaps"):
            self._frame_maps()
        sel, loc, bounds, indptr = self._fmaps
        if not hasattr(self, "_fpat"):
            nnz = bounds[1] - bounds[0]
            if not (np.all(np.diff(bounds) == nnz) and np.all(indptr == indptr[0])):
                raise CWFError("internal: frame blocks do not share one pattern")
            # local positions of the 2×2 diagonal entries (same in every frame)
            q = self.q
            glob = np.full(self.const.nnz, -1, dtype=np.int64)
            glob[sel[:nnz]] = np.arange(nnz)
            d = self._dpos.reshape(4, self.P, q)[:, 0, :]             # frame 0, entries 00,01,10,11
            pos = glob[d].T.reshape(q, 2, 2)
            self._fpat = [loc[:nnz].copy(), indptr[0].copy(), pos, None]
        idx, ptr, pos, order = self._fpat
        fp = FramePattern(H.data[sel].reshape(self.P, -1), idx, ptr, pos, order)
        if order is None:
            self._fpat[3] = fp.compute_ordering()
            self.frame_fill = fp.fill
        return fp

    def frame_blocks(self, H):
        """The P diagonal (2q, 2q) CSR blocks of a Hessian returned by :meth:`matrix`."""
        if not hasattr(self, "_fmaps"):
            self._frame_maps()
        sel, loc, bounds, indptr = self._fmaps
        n2 = 2 * self.q
        d = H.data[sel]
        return [sp.csr_matrix((d[bounds[p]:bounds[p + 1]], loc[bounds[p]:bounds[p + 1]],
                               indptr[p]), shape=(n2, n2)) for p in range(self.P)]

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
