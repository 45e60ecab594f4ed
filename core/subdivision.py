"""CWF Loop subdivision (paper §5; ALGORITHMS.md B.1–B.6) and the wrinkled surface.

One level (B.1): positions ``x' = S0 x`` (Loop, Warren weights), ``z' = Z(M, ω, z)``
(the blended-sample rule B.4 that the reference runs, not the paper's Eq. 21–22
unfolding — they agree on flat meshes), ``ω' = S1 ω`` (B.3), and the fine mesh
in the reference numbering (B.5), so our fine meshes compare vertex by vertex
with the authors' outputs.

The z rule is not linear in z, but for each fine vertex it is a fixed sum of
terms ``W_t · z[v_t] · exp(i ψ_t)`` whose phases are linear in ω:
``ψ_t = θ_s + φ_{s,k}`` with ``φ`` (Eq. 19) a fixed sparse functional of ω and
``θ_s = Ḡ_P · (P − p_s)`` where ``Ḡ_P = Σ_s w_s Σ_k b_k g_{f,k}`` blends the
per-face corner gradients ``g_{f,k} = u_{f,k} w_{f,k} + u'_{f,k} w_{f,k+2}``
(``w_{f,k} = ω(F[f,k] → F[f,k+1])``). :class:`Upsampler` precomputes the
index/weight arrays (topology only) and ``u, u', P − p_s`` (geometry), so a
frame costs sparse mat-vecs, one gather of z and one complex exponential per
term (θ and φ fused into a single phase ψ by one sparse product). ``P`` is taken
as the Loop position ``S0 x``, which B.4 notes equals ``Σ_s w_s p_s`` (to rounding).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .cwf import unit_phase
from .errors import CWFError
from .loop_stencils import LevelTopology, loop_alpha, sec_edges
from .mesh import TriMesh
from .profiles import as_profile

__all__ = ["Upsampler", "UpsampleResult", "upsample", "vertex_normals", "vertex_face_incidence"]


def vertex_normals(V, F, incidence=None):
    """(n, 3) unit area-weighted vertex normals ``normalize(Σ_f 2A_f n̂_f)`` (B.6; igl AREA).

    ``incidence`` (optional, from :func:`vertex_face_incidence`) makes repeated calls on
    the same faces one sparse product.
    """
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    b -= a
    c -= a
    cr = np.empty_like(a)                      # (b - a) × (c - a), 2A_f n̂_f
    cr[:, 0] = b[:, 1] * c[:, 2] - b[:, 2] * c[:, 1]
    cr[:, 1] = b[:, 2] * c[:, 0] - b[:, 0] * c[:, 2]
    cr[:, 2] = b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0]
    if incidence is None:
        incidence = vertex_face_incidence(F, V.shape[0])
    acc = incidence @ cr
    return acc / np.linalg.norm(acc, axis=1, keepdims=True)


def vertex_face_incidence(F, n):
    """(n, m) CSC 0/1 matrix: vertex v is a corner of face f (built without sorting)."""
    m = F.shape[0]
    idx = _index_dtype(3 * m + 1)
    return sp.csc_matrix((np.ones(3 * m), F.ravel().astype(idx),
                          np.arange(0, 3 * m + 1, 3, dtype=idx)), shape=(n, m))


def _index_dtype(n):
    """int32 when every index and pointer fits (scipy would convert otherwise), else int64."""
    return np.int32 if n < 2**31 - 1 else np.int64


def _csr_rows(rows, cols, vals, shape):
    """CSR from triplets whose rows are already non-decreasing (no sort, duplicates kept)."""
    idx = _index_dtype(max(cols.size, shape[1]))
    indptr = np.zeros(shape[0] + 1, dtype=idx)
    np.cumsum(np.bincount(rows, minlength=shape[0]), out=indptr[1:])
    return sp.csr_matrix((vals, cols.astype(idx, copy=False), indptr), shape=shape)


class _ZPlan:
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
        idx = _index_dtype(3 * max(3 * ns + 3 * m, 3 * (nv + ne)))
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


class _ZGeometry:
    """Geometry-dependent part of B.4 for one level: corner gradient solves and P − p_s."""

    def __init__(self, plan: _ZPlan, T: LevelTopology, X, Xf):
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


def _zstep(plan, geo, omega, z, single=False):
    """One level of the B.4 rule: fine z (n_fine,) from the level's ω (SEC) and z.

    ``single=False``: complex128, the reference arithmetic (bitwise the same as the
    plain ``sigma*omega[he_e]``, ``u*wf + up*wf[next2]``, ``M @ concatenate(...)``
    formulation; the buffers just avoid temporaries). ``single=True``: see
    :func:`_zstep_single` (returns complex64).
    """
    if single:
        return _zstep_single(plan, geo, omega, z)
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


def _zstep_single(plan, geo, omega, z):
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


@dataclass
class UpsampleResult:
    """The finest level of a CWF upsampling (B.6).

    V : (n, 3) float64     fine base positions (Loop surface, before displacement)
    F : (m, 3) int64       fine faces in the reference order (B.5)
    E : (e, 2) int64       fine edges in the reference order (B.5); ``omega`` follows it
    omega : (e,) float64   fine one-form (ω(E[e,0] → E[e,1])); computed on first access
                           (the last level's ``S1 @ ω``, ≈ 7 % of a frame, is skipped when
                           only z is used, e.g. by a bake)
    z : (n,) complex128    fine z' including the amplitude
    amp : (n,) float64     |z'|, the amplitude the reference outputs (B.6)
    N : (n, 3) float64     unit area-weighted vertex normals of (V, F)
    """
    V: np.ndarray
    F: np.ndarray
    E: np.ndarray
    z: np.ndarray
    amp: np.ndarray
    N: np.ndarray
    _omega_prev: np.ndarray = field(default=None, repr=False)
    _S1_last: object = field(default=None, repr=False)
    _amp_in: np.ndarray = field(default=None, repr=False)
    _S0: tuple = field(default=(), repr=False)

    @cached_property
    def omega(self):
        """(e,) fine ω: ``S1_L @ ω_{L-1}`` (or the input ω at 0 levels), made on first access."""
        w = self._omega_prev
        return w if self._S1_last is None else self._S1_last @ w

    @property
    def phase(self):
        """(n,) arg z' in (−π, π] (the reference's upPhase files)."""
        return np.angle(self.z)

    @cached_property
    def amp_loop(self):
        """(n,) S0^L applied to the input amplitude (computed by the reference, never output)."""
        a = self._amp_in
        for S in self._S0:
            a = S @ a
        return a

    def wrinkled(self, scale=1.0, profile=None):
        """(n, 3) wrinkled surface ``V + scale · Re(z') · N`` (B.6, no tangent correction).

        ``profile`` (a :class:`~core.profiles.Profile`, a preset name or None = SINE)
        generalises it to ``V + scale · a · P(φ) · N`` with ``a = |z'|``, ``φ = arg z'``
        (issue 14); the sine (also any preset at sharpness 0) takes this same expression,
        bit for bit.
        """
        if profile is not None:
            profile = as_profile(profile)
            if not profile.is_sine:
                return self.V + (float(scale) * profile.height(self.z))[:, None] * self.N
        return self.V + (float(scale) * self.z.real)[:, None] * self.N


class Upsampler:
    """CWF Loop-subdivision operators for one mesh and level count (paper §5, B.1–B.6).

    Build once per (topology, levels); each call costs sparse mat-vecs plus elementwise work.

    Parameters
    ----------
    mesh : TriMesh
    levels : int >= 0     number of Loop levels (the reference's ``upsampled_times``)
    fix_boundary : bool   the reference's ``fixBnd``: boundary vertices stay put (B.2–B.4)

    Attributes
    ----------
    V, F, E, N : finest-level positions, faces (B.5), edges (B.5), unit normals
    level_V, level_F, level_E : lists (levels+1) of per-level positions, faces and
        SEC edge lists; level 0 is the input (its SEC edges differ from ``mesh.E``)
    S0, S1 : lists (levels) of CSR operators in SEC numbering
    mc_of_sec : (e0,) ω in SEC order is ``omega[mc_of_sec]`` (pure permutation, B.0)

    Notes
    -----
    Cost model (bench/upsample.py --repeat 5, bunny Loop-subdivided twice, 16k faces ->
    1M fine faces at 3 levels, this shared 2-core machine): build ≈ 2.3–2.6 s (≈ 6x
    ``igl.loop`` of the same levels, much of it first-touch of the ≈ 1 GB of operators);
    a frame ≈ 0.29 s, about 25x one ``S0`` chain on positions: per fine vertex ≈ 9
    complex exponentials (one per sample corner term, B.4; ≈ 1/3 of the frame, bounded
    below by complex128 ``exp``) plus the sparse products B, D, M, R; ``result.omega``
    (one more ``S1`` product, ≈ 0.02 s) is made on first access. ``precision="single"``
    ≈ 0.17 s (≈ 15x), |Δz'| ≈ 4e-7 · max|z'|. :meth:`with_positions` ≈ 0.3 s, about one
    frame. A single precomposed ``ψ = A ω`` was not taken: each term's θ depends on
    the ~12 (even) / ~5 (odd) edges around its fine vertex, so by a stencil count A has
    ≈ 1.7x the entries of B, D and M together (not measured; it would also be rebuilt
    per geometry and change the rounding); an elementwise ψ instead of the CSR M
    (bitwise equal) measured slower (0.38 vs 0.31 s).
    """

    def __init__(self, mesh: TriMesh, levels: int, fix_boundary=False, *, _topo=None):
        if not isinstance(mesh, TriMesh):
            raise CWFError(f"mesh: expected a TriMesh, got {type(mesh).__name__}")
        if isinstance(levels, bool) or not isinstance(levels, (int, np.integer)) or levels < 0:
            raise CWFError(f"levels: expected an integer >= 0, got {levels!r}")
        self.mesh, self.levels, self.fix_boundary = mesh, int(levels), bool(fix_boundary)
        if _topo is None:
            E0, FE0, mc = sec_edges(mesh.F, mesh.n_vertices)
            topo = [LevelTopology(mesh.F, E0, FE0, mesh.n_vertices, fix_boundary)]
            for _ in range(self.levels):
                topo.append(topo[-1].fine())
            plans = [_ZPlan(T) for T in topo[:-1]]
            S0 = [T.S0 for T in topo[:-1]]
            S1 = [T.S1 for T in topo[:-1]]
            VF = vertex_face_incidence(topo[-1].F, topo[-1].nv)
            _topo = (topo, plans, S0, S1, mc, VF)
        self._topo = _topo
        topo, self._plans, self.S0, self.S1, self.mc_of_sec, VF = _topo
        self._T = topo
        X = [mesh.V]
        for S in self.S0:
            X.append(S @ X[-1])
        self._geo = [_ZGeometry(p, T, x, xf) for p, T, x, xf in zip(self._plans, topo, X, X[1:])]
        self.level_V = X
        self.level_F = [T.F for T in topo]
        self.level_E = [T.E for T in topo]
        self.V, self.F = X[-1], topo[-1].F
        self.E = topo[-1].E if self.levels else mesh.E
        self._VF = VF
        self.N = vertex_normals(self.V, self.F, VF)
        for a in (*X, *self.level_F, *self.level_E, self.E, self.N):
            a.flags.writeable = False          # shared by every result and copy

    def with_positions(self, V):
        """Same topology and levels, new base positions (n, 3) (e.g. a deformed frame).

        Reuses every topology-dependent array (rings, S0, S1, the sample/term index
        and weight arrays, the fine vertex-face incidence); recomputes only the Loop
        positions (L sparse mat-vecs), the per-face corner-gradient solves (2x2 Gram
        inverses, elementwise), the sample offsets P − p_s (one sparse product) and
        the fine normals (one sparse product). Costs about one frame (see Notes).
        Checks shape and finiteness only (a face that degenerates gives non-finite
        gradients there, as in the reference).
        """
        V = np.asarray(V, dtype=np.float64)
        if V.shape == self.mesh.V.shape and not np.all(np.isfinite(V)):
            bad = np.flatnonzero(~np.all(np.isfinite(V), axis=1))[0]
            raise CWFError(f"vertices: non-finite position at vertex {bad}: {V[bad].tolist()}")
        return Upsampler(self.mesh.with_positions(V), self.levels, self.fix_boundary,
                         _topo=self._topo)

    def fine_positions(self, V):
        """(n_fine, 3) Loop positions ``S0_L ⋯ S0_1 @ V`` of base positions V (n, 3)."""
        X = np.asarray(V, dtype=np.float64)
        if X.shape != self.mesh.V.shape:
            raise CWFError(f"vertices: expected shape {self.mesh.V.shape}, got {X.shape}")
        for S in self.S0:
            X = S @ X
        return X

    def fine_normals(self, Vf):
        """(n_fine, 3) unit area-weighted normals of fine positions Vf on the fine faces."""
        return vertex_normals(np.asarray(Vf, dtype=np.float64), self.F, self._VF)

    def edge_permutation(self, level=None):
        """(e,) int64 ``idx`` with ``TriMesh(level_V, level_F).E == level_E[idx]``.

        ``omega_sorted = omega_level[idx]`` maps ω of that level to TriMesh order (no sign change).
        """
        level = self.levels if level is None else level
        E = self.level_E[level]
        n = np.int64(self.level_V[level].shape[0])
        return np.argsort(E[:, 0] * n + E[:, 1], kind="stable")

    def _validate(self, omega, amp, z):
        mesh = self.mesh
        from .cwf import validate_cwf
        return validate_cwf(mesh, omega, amp, z)

    def __call__(self, omega, amp, z, *, precision="double"):
        """Upsample one frame.

        Parameters
        ----------
        omega : (e,) float64     ω in ``mesh.E`` order, radians per edge
        amp : (n,) float64 or None
            None: ``z`` already carries the amplitude (the reference's zvals files, B.1).
            Otherwise ``z`` is renormalised to unit modulus (0 stays 0) and multiplied by
            ``amp``: z_full = amp · z/|z|.
        z : (n,) complex128
        precision : {"double", "single"}
            "double" (default): the reference arithmetic (complex128 throughout).
            "single": the phase pipeline (g, Ḡ, θ, ψ), cos/sin and the blended sums
            run in float32 (SIMD trig, half the memory traffic; ≈ 1.6x faster frames,
            bench/upsample.py). ψ is off by ≲ 1e-7 of the magnitudes of its terms
            (≲ 1e-6 rad for |ω| ≲ π per edge) and |Δz'| ≲ 1e-6 · max|z'| (measured
            1–4e-7 after 3 levels on the bunny and on random O(1)-ω frames; tested
            ≤ 1e-6). ω' is the unchanged float64 S1 chain (bitwise equal to "double");
            ``z`` is returned as complex128 (upcast), ``amp = |z|``. For display and
            float32 vertex buffers, not for comparing with the reference to 1e-15.

        Returns
        -------
        UpsampleResult
        """
        if precision not in ("double", "single"):
            raise CWFError(f"precision: expected 'double' or 'single', got {precision!r}")
        single = precision == "single"
        omega, amp, z = self._validate(omega, amp, z)
        if z is None or omega is None:
            raise CWFError("omega and z are required")
        if amp is not None:
            z = amp * unit_phase(z)
        amp_in = np.abs(z)
        w = omega[self.mc_of_sec] if self.levels else omega
        S1_last = None                      # the finest S1 @ ω is left to the result
        for plan, geo, S1 in zip(self._plans, self._geo, self.S1):
            if S1_last is not None:
                w = S1_last @ w
            z = _zstep(plan, geo, w, z, single)
            S1_last = S1
        if single:
            z = z.astype(np.complex128)
        return UpsampleResult(V=self.V, F=self.F, E=self.E, z=z, amp=np.abs(z), N=self.N,
                              _omega_prev=w, _S1_last=S1_last, _amp_in=amp_in,
                              _S0=tuple(self.S0))


def upsample(mesh, omega, amp, z, levels, fix_boundary=False):
    """One-off form: ``Upsampler(mesh, levels, fix_boundary)(omega, amp, z)`` (see there)."""
    return Upsampler(mesh, levels, fix_boundary)(omega, amp, z)
