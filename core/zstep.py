"""The per-level z rule of CWF Loop subdivision (ALGORITHMS.md B.4), as precomputed plans.

For each fine vertex the rule is a fixed sum of terms ``W_t · z[v_t] · exp(i ψ_t)`` whose
phases are linear in ω (see :mod:`core.subdivision`). :class:`ZPlan` holds the index/weight
arrays of one level (topology only), :class:`ZGeometry` the geometric factors (``u, u',
P − p_s``) for one set of positions; :func:`zstep` applies one level to (ω, z) in double
precision, :func:`zstep_single` in single precision.
"""
from __future__ import annotations

from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .loop_stencils import LevelTopology, loop_alpha

__all__ = ["ZPlan", "ZGeometry", "zstep", "zstep_single", "index_dtype"]


def index_dtype(n):
    """np.int32 if an index or pointer count n (int) fits (else scipy converts), else np.int64."""
    return np.int32 if n < 2**31 - 1 else np.int64


def _csr_rows(rows, cols, vals, shape):
    """CSR from triplets whose rows are already non-decreasing (no sort, duplicates kept)."""
    idx = index_dtype(max(cols.size, shape[1]))
    indptr = np.zeros(shape[0] + 1, dtype=idx)
    np.cumsum(np.bincount(rows, minlength=shape[0]), out=indptr[1:])
    return sp.csr_matrix((vals, cols.astype(idx, copy=False), indptr), shape=shape)


class ZPlan:
    """Topology-only part of the B.4 rule for one level.

    Samples are laid out in fine-vertex order without sorting: first the even
    vertices (interior ones one sample per incident face at its ring position,
    boundary ones two samples for their two boundary edges), then the odd ones
    (interior edges: one sample in each face). Every sample gives three terms
    ``3s + j`` (barycentric slot j = corner ``(k+j) % 3`` of the sample's face);
    the unblended boundary rules (odd boundary edges, fixBnd even boundary) are
    extra "direct" terms after them.

    Per frame (see :func:`_zstep`) with ``wf`` the CCW value of each half-edge:
    ``Ḡ = B @ g(wf)``, ``θ = D @ Ḡ``, ``ψ = M @ [wf; θ]``, ``z' = R @ (z[t_v] e^{iψ})``.
    """

    def __init__(self, T: LevelTopology):
        F, nv, ne, m = T.F, T.nv, T.ne, T.nf
        ring = T.ring
        nfaces, pos, rc, rptr = ring["nfaces"], ring["pos"], ring["corner"], ring["ptr"]
        bv = T.boundary_vertex
        be = T.boundary_edge
        fix = T.fix_boundary
        cv = F.ravel()
        # ---- sample counts and offsets in fine-vertex order
        cnt = np.zeros(nv + ne, dtype=np.int64)
        cnt[:nv] = np.where(bv, 0 if fix else 2, nfaces)
        cnt[nv:] = np.where(be, 0, 2)
        off = np.concatenate([[0], np.cumsum(cnt)])
        ns = int(off[-1])
        s_c = np.empty(ns, dtype=np.int64)        # base corner 3f+k of the sample
        s_b = np.empty((ns, 3))                   # barycentrics at corners k, k+1, k+2
        s_w = np.empty(ns)
        # even interior: b = (1-2γ, γ, γ), γ = nα/2, w = 1/n
        ci = np.flatnonzero(~bv[cv])
        n_c = nfaces[cv[ci]]
        gam = n_c * loop_alpha(n_c) / 2.0
        at = off[cv[ci]] + pos[ci]
        s_c[at] = ci
        s_b[at, 0], s_b[at, 1], s_b[at, 2] = 1.0 - 2.0 * gam, gam, gam
        s_w[at] = 1.0 / n_c
        bvs = np.flatnonzero(bv)
        if not fix and bvs.size:
            # even boundary: the first ring face holds edge (v, a_0), the last (a_F, v)
            first, last = rc[rptr[bvs]], rc[rptr[bvs + 1] - 1]
            at = off[bvs]
            s_c[at], s_c[at + 1] = first, last
            s_b[at] = (0.75, 0.25, 0.0)
            s_b[at + 1] = (0.75, 0.0, 0.25)
            s_w[at], s_w[at + 1] = 0.5, 0.5
        # odd interior edge (a, b): b = (3/8, 3/8, 1/4) in each face, w = 1/2
        ei = np.flatnonzero(~be)
        h1 = T.edge_half[ei]
        at = off[nv + ei]
        s_c[at], s_c[at + 1] = h1, T.twin[h1]
        s_b[at] = (0.375, 0.375, 0.25)
        s_b[at + 1] = (0.375, 0.375, 0.25)
        s_w[at], s_w[at + 1] = 0.5, 0.5
        self.n_fine, self.n_samples = nv + ne, ns
        s_P = np.repeat(np.arange(nv + ne), cnt)
        # corner j of the sample's face from its base corner k: 3f + (k+j)%3 − (3f+k)
        step = np.array([[0, 1, 2], [0, 1, -1], [0, -2, -1]])
        slot = step[s_c % 3]
        slot += s_c[:, None]                                                  # (ns, 3)
        wb = s_w[:, None] * s_b
        self.s_P = s_P
        # Ḡ_P = Σ_s w_s Σ_j b_j g[slot_j]; also P = Σ_s w_s p_s with the same weights
        self.B = _csr_rows(np.repeat(s_P, 3), slot.ravel(), wb.ravel(), (nv + ne, 3 * m))
        # θ_s = Ḡ_{P_s} · d_s with d_s = P − p_s: D's pattern (values from the geometry)
        # and the barycentric map p_s = Bary @ x
        idx = index_dtype(3 * max(3 * ns + 3 * m, 3 * (nv + ne)))
        self.idx = idx
        self.D_cols = (3 * s_P[:, None] + np.arange(3)[None, :]).astype(idx).ravel()
        self.D_ptr = np.arange(0, 3 * ns + 1, 3, dtype=idx)
        self.Bary = sp.csr_matrix((s_b.ravel(), cv[slot].astype(idx).ravel(), self.D_ptr),
                                  shape=(ns, nv))
        # ---- terms
        bh = T.edge_half[np.flatnonzero(be)]                 # boundary half-edges, edge order
        e_b = T.FE.ravel()[bh]
        a_b, b_b = cv[bh], F[bh // 3, (bh % 3 + 1) % 3]
        nst = 3 * ns
        if fix:
            dP = np.concatenate([bvs, np.repeat(nv + e_b, 2)])
            dv = np.concatenate([bvs, np.stack([a_b, b_b], 1).ravel()])
            dW = np.concatenate([np.ones(bvs.size), np.full(2 * bh.size, 0.5)])
            dh = np.concatenate([np.zeros(bvs.size, np.int64), np.repeat(bh, 2)])
            dc = np.concatenate([np.zeros(bvs.size), np.tile([0.5, -0.5], bh.size)])
        else:
            dP = np.repeat(nv + e_b, 2)
            dv = np.stack([a_b, b_b], 1).ravel()
            dW = np.full(2 * bh.size, 0.5)
            dh = np.repeat(bh, 2)
            dc = np.tile([0.5, -0.5], bh.size)     # ω(a->b)/2 = wf[h]/2 for z_a, -wf[h]/2 for z_b
        nd = dP.size
        self.n_terms = nst + nd
        self.t_v = np.concatenate([cv[slot].ravel(), dv])
        # ψ = M @ [wf; θ]: sample term 3s+j -> b_{j+1} wf[slot_j] - b_{j+2} wf[slot_{j+2}] + θ_s
        nnz = 3 * nst + nd
        ind = np.empty(nnz, dtype=idx)
        val = np.empty(nnz)
        mc = ind[:3 * nst].reshape(ns, 3, 3)
        mv = val[:3 * nst].reshape(ns, 3, 3)
        mc[:, :, 0] = slot
        mc[:, :, 1] = slot[:, [2, 0, 1]]
        mc[:, :, 2] = (3 * m + np.arange(ns))[:, None]
        mv[:, :, 0] = s_b[:, [1, 2, 0]]
        np.negative(s_b[:, [2, 0, 1]], out=mv[:, :, 1])
        mv[:, :, 2] = 1.0
        ind[3 * nst:], val[3 * nst:] = dh, dc
        indptr = np.empty(self.n_terms + 1, dtype=idx)
        indptr[:nst + 1] = np.arange(0, 3 * nst + 1, 3)
        indptr[nst + 1:] = 3 * nst + 1 + np.arange(nd)
        self.M = sp.csr_matrix((val, ind, indptr), shape=(self.n_terms, 3 * m + ns))
        # z' = R @ terms (CSC: one entry per term, in fine-vertex order within each block);
        # real weights, applied to the complex terms viewed as (n_terms, 2) reals
        t_P = np.concatenate([np.repeat(s_P, 3), dP]).astype(idx)
        t_W = np.concatenate([wb.ravel(), dW])
        self.R = sp.csc_matrix((t_W, t_P, np.arange(self.n_terms + 1, dtype=idx)),
                               shape=(nv + ne, self.n_terms))
        # ω -> wf (CCW value of each half-edge): wf[3f+k] = σ_{f,k} ω[FE[f,k]]
        a, b = F.ravel(), np.roll(F, -1, axis=1).ravel()
        self.sigma = np.where(a < b, 1.0, -1.0)
        self.he_e = T.FE.ravel().astype(idx)
        self.next2 = (3 * (np.arange(3 * m) // 3) + (np.arange(3 * m) + 2) % 3).astype(idx)
        self.t_v = self.t_v.astype(idx)

    # float32 copies for precision="single", made on first use (topology-only, shared
    # by with_positions copies); R as CSR (row sums, faster than the CSC scatter)
    @cached_property
    def R32(self):
        return self.R.astype(np.float32).tocsr()

    @cached_property
    def B32(self):
        return self.B.astype(np.float32)

    @cached_property
    def M32(self):
        return self.M.astype(np.float32)

    @cached_property
    def sigma32(self):
        return self.sigma.astype(np.float32)


class ZGeometry:
    """Geometry-dependent part of B.4 for one level: corner gradient solves and P − p_s."""

    def __init__(self, plan: ZPlan, T: LevelTopology, X, Xf):
        x = X[T.F]                                      # (m, 3, 3) corners
        e1 = np.roll(x, -1, axis=1) - x                 # x_{k+1} - x_k
        e2 = np.roll(x, -2, axis=1) - x                 # x_{k+2} - x_k
        g11 = np.einsum("fkc,fkc->fk", e1, e1)
        g12 = np.einsum("fkc,fkc->fk", e1, e2)
        g22 = np.einsum("fkc,fkc->fk", e2, e2)
        det = g11 * g22 - g12 * g12
        # g·e1 = a, g·e2 = c  =>  g = [e1 e2] G^{-1} (a, c);  a = w_k, c = -w_{k+2}
        self.u = ((g22 / det)[..., None] * e1 - (g12 / det)[..., None] * e2).reshape(-1, 3)
        self.up = ((g12 / det)[..., None] * e1 - (g11 / det)[..., None] * e2).reshape(-1, 3)
        # d_s = P − p_s with P the Loop position (= Σ_s w_s p_s, B.4) and p_s = Σ_j b_j x_j
        d = Xf[plan.s_P] - plan.Bary @ X
        self.D = sp.csr_matrix((d.ravel(), plan.D_cols, plan.D_ptr),
                               shape=(plan.n_samples, 3 * plan.n_fine))

    @cached_property
    def single(self):
        """float32 copies (u, u', D) for precision="single", made on first use."""
        f = np.float32
        return self.u.astype(f), self.up.astype(f), self.D.astype(f)


def zstep(plan, geo, omega, z, single=False):
    """One level of the B.4 rule: fine z (n_fine,) from the level's ω (SEC) and z.

    ``single=False``: complex128, the reference arithmetic (bitwise the same as the
    plain ``sigma*omega[he_e]``, ``u*wf + up*wf[next2]``, ``M @ concatenate(...)``
    formulation; the buffers just avoid temporaries). ``single=True``: see
    :func:`zstep_single` (returns complex64).
    """
    if single:
        return zstep_single(plan, geo, omega, z)
    m3 = plan.he_e.size
    x = np.empty(m3 + plan.n_samples)                   # [wf; θ], the operand of M
    wf = x[:m3]
    np.take(omega, plan.he_e, out=wf)
    wf *= plan.sigma                                    # (3m,) ω(F[f,k] -> F[f,k+1])
    g = geo.u * wf[:, None]                             # (3m, 3) corner gradients
    g += geo.up * wf[plan.next2][:, None]
    Gbar = plan.B @ g                                   # (n_fine, 3)
    x[m3:] = geo.D @ Gbar.ravel()                       # θ (ns,)
    psi = plan.M @ x                                    # (n_terms,)
    e = np.multiply(psi, 1j)
    np.exp(e, out=e)
    e *= z[plan.t_v]
    return (plan.R @ e.view(np.float64).reshape(-1, 2)).view(np.complex128).ravel()


def zstep_single(plan, geo, omega, z):
    """float32 form of :func:`_zstep`: (n_fine,) complex64.

    ω (float64, the S1 chain stays float64) is rounded to float32 per half-edge;
    g, Ḡ, θ, ψ use float32 copies of u, u', B, D, M; cos/sin of ψ are numpy's SIMD
    float32 kernels (accurate range reduction, so no explicit mod 2π is needed);
    ``Re/Im(z[t_v] e^{iψ})`` are formed from contiguous float32 gathers of Re z, Im z
    and summed by a float32 CSR copy of R. Every step has relative rounding
    ≤ 2⁻²⁴ ≈ 6e-8 of its operands, so ψ is off by ≲ 1e-7·(Σ|terms| of ψ), i.e.
    ≲ 1e-6 rad for |ω| ≲ π per edge, and |Δz'| ≲ 1e-7..1e-6 · max|z| per level
    (measured 1–4e-7 · max|z'| after 3 levels, tests/core/test_subdivision.py).
    """
    f32 = np.float32
    m3 = plan.he_e.size
    u, up, D = geo.single
    x = np.empty(m3 + plan.n_samples, f32)              # [wf; θ]
    wf = x[:m3]
    wf[:] = omega[plan.he_e]
    wf *= plan.sigma32
    g = u * wf[:, None]
    g += up * wf[plan.next2][:, None]
    Gbar = plan.B32 @ g
    x[m3:] = D @ Gbar.ravel()
    p = plan.M32 @ x                                    # ψ (n_terms,) float32
    c = np.cos(p)
    s = np.sin(p, out=p)
    zr = z.real.astype(f32)[plan.t_v]
    zi = z.imag.astype(f32)[plan.t_v]
    re = zr * c
    re -= zi * s                                        # Re(z[t_v] e^{iψ})
    zr *= s
    zi *= c
    zr += zi                                            # Im(z[t_v] e^{iψ})
    out = np.empty(plan.n_fine, np.complex64)
    out.real = plan.R32 @ re
    out.imag = plan.R32 @ zr
    return out


