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
frame costs sparse mat-vecs, gathers and one cos/sin per term.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .errors import CWFError
from .loop_stencils import LevelTopology, loop_alpha, sec_edges
from .mesh import TriMesh

__all__ = ["Upsampler", "UpsampleResult", "upsample", "vertex_normals"]


def vertex_normals(V, F):
    """(n, 3) unit area-weighted vertex normals ``normalize(Σ_f 2A_f n̂_f)`` (B.6; igl AREA)."""
    c = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n = V.shape[0]
    acc = np.empty((n, 3))
    fl = F.ravel()
    for d in range(3):
        acc[:, d] = np.bincount(fl, np.repeat(c[:, d], 3), minlength=n)
    return acc / np.linalg.norm(acc, axis=1, keepdims=True)


def _csr(rows, cols, vals, shape):
    """CSR from triplets whose rows are already non-decreasing (no sort, duplicates kept)."""
    indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=shape[0]))])
    return sp.csr_matrix((vals, cols.astype(np.int32 if cols.size < 2**31 else np.int64),
                          indptr), shape=shape)


class _ZPlan:
    """Topology-only part of the B.4 rule for one level: samples, terms, sparse maps."""

    def __init__(self, T: LevelTopology):
        F, nv, ne, m = T.F, T.nv, T.ne, T.nf
        ring = T.ring
        nfaces = ring["nfaces"]
        bv = T.boundary_vertex
        corners = np.arange(3 * m)
        cv = F.ravel()
        s_P, s_c, s_b, s_w = [], [], [], []          # fine vertex, corner 3f+k, b (k,k+1,k+2), w
        # even interior: one sample per incident face, b = 1-2γ at v, γ at the others
        inner = ~bv[cv]
        n_c = nfaces[cv[inner]]
        gam = n_c * loop_alpha(n_c) / 2.0
        s_P.append(cv[inner]), s_c.append(corners[inner])
        s_b.append(np.stack([1 - 2 * gam, gam, gam], 1)), s_w.append(1.0 / n_c)
        # even boundary: one sample per boundary edge (v,u), b = 3/4 at v, 1/4 at u
        d_P, d_v, d_h, d_c, d_w = [], [], [], [], []  # direct terms (no blend): P, vertex, half-edge, coef
        bvs = np.flatnonzero(bv)
        if T.fix_boundary:
            d_P.append(bvs), d_v.append(bvs), d_h.append(np.zeros(bvs.size, np.int64))
            d_c.append(np.zeros(bvs.size)), d_w.append(np.ones(bvs.size))
        else:
            first = ring["corner"][ring["ptr"][bvs]]
            last = ring["corner"][ring["ptr"][bvs + 1] - 1]
            one = np.ones(bvs.size)
            s_P += [bvs, bvs]
            s_c += [first, last]
            s_b += [np.stack([0.75 * one, 0.25 * one, 0 * one], 1),
                    np.stack([0.75 * one, 0 * one, 0.25 * one], 1)]
            s_w += [0.5 * one, 0.5 * one]
        # odd: interior edge -> a sample in each face (3/8, 3/8, 1/4); boundary -> Eq. 18 at 1/2
        he_e = T.FE.ravel()
        bnd_h = T.twin < 0
        h_in = corners[~bnd_h]
        s_P.append(nv + he_e[h_in]), s_c.append(h_in)
        s_b.append(np.tile([0.375, 0.375, 0.25], (h_in.size, 1))), s_w.append(np.full(h_in.size, 0.5))
        h_b = corners[bnd_h]
        e_b = he_e[h_b]
        a_b, b_b = cv[h_b], F[h_b // 3, (h_b % 3 + 1) % 3]
        d_P += [nv + e_b, nv + e_b]
        d_v += [a_b, b_b]
        d_h += [h_b, h_b]
        d_c += [np.full(h_b.size, 0.5), np.full(h_b.size, -0.5)]
        d_w += [np.full(h_b.size, 0.5), np.full(h_b.size, 0.5)]

        s_P = np.concatenate(s_P)
        order = np.argsort(s_P, kind="stable")
        self.s_P = s_P[order]
        self.s_c = np.concatenate(s_c)[order]
        self.s_b = np.concatenate(s_b)[order]
        self.s_w = np.concatenate(s_w)[order]
        ns = self.s_P.size
        nfine = nv + ne
        self.n_fine, self.n_samples = nfine, ns
        f_s, k_s = self.s_c // 3, self.s_c % 3
        self.s_f = f_s
        # corner index of each barycentric slot: (3f + (k+j)%3)
        slot = 3 * f_s[:, None] + (k_s[:, None] + np.arange(3)[None, :]) % 3   # (ns, 3)
        self.s_slot = slot
        # blend map: Ḡ_P = Σ_s w_s Σ_j b_j g[slot_j]  -> (nfine, 3m)
        wb = self.s_w[:, None] * self.s_b
        self.B = _csr(np.repeat(self.s_P, 3), slot.ravel(), wb.ravel(), (nfine, 3 * m))
        # blend of positions P = Σ w_s p_s uses the same weights on vertex positions
        self.Bx = _csr(np.repeat(self.s_P, 3), cv[slot].ravel(), wb.ravel(), (nfine, nv))
        # terms: (sample, slot j) with b_j > 0; φ = b_{j+1} wf[slot j] - b_{j+2} wf[slot j+2]
        sj = np.repeat(np.arange(ns), 3)
        jj = np.tile(np.arange(3), ns)
        keep = self.s_b.ravel() > 0
        sj, jj = sj[keep], jj[keep]
        t_P = self.s_P[sj]
        t_v = cv[slot[sj, jj]]
        t_W = wb[sj, jj]
        phi_r = np.repeat(np.arange(sj.size), 2)
        phi_c = np.stack([slot[sj, jj], slot[sj, (jj + 2) % 3]], 1).ravel()
        phi_v = np.stack([self.s_b[sj, (jj + 1) % 3], -self.s_b[sj, (jj + 2) % 3]], 1).ravel()
        t_s = sj
        # direct terms appended, then everything sorted by fine vertex
        if d_P:
            dP = np.concatenate(d_P)
            nd = dP.size
            t_P = np.concatenate([t_P, dP])
            t_v = np.concatenate([t_v, np.concatenate(d_v)])
            t_W = np.concatenate([t_W, np.concatenate(d_w)])
            t_s = np.concatenate([t_s, np.full(nd, ns)])        # θ = 0 (extra slot)
            dc = np.concatenate(d_c)
            dh = np.concatenate(d_h)
            # wf[h] = ω(a -> b) along the boundary half-edge h itself
            phi_r = np.concatenate([phi_r, sj.size + np.arange(nd)])
            phi_c = np.concatenate([phi_c, dh])
            phi_v = np.concatenate([phi_v, dc])
        nt = t_P.size
        perm = np.argsort(t_P, kind="stable")
        inv = np.empty(nt, dtype=np.int64)
        inv[perm] = np.arange(nt)
        self.t_P, self.t_v, self.t_W, self.t_s = t_P[perm], t_v[perm], t_W[perm], t_s[perm]
        pr = inv[phi_r]
        o2 = np.argsort(pr, kind="stable")
        self.Phi = _csr(pr[o2], phi_c[o2], phi_v[o2], (nt, 3 * m))
        self.R = _csr(self.t_P, np.arange(nt), self.t_W, (nfine, nt))
        # ω -> wf (oriented CCW value per half-edge): wf[3f+k] = σ_{f,k} ω[FE[f,k]]
        a, b = F.ravel(), np.roll(F, -1, axis=1).ravel()
        self.sigma = np.where(a < b, 1.0, -1.0)
        self.he_e = he_e


class _ZGeometry:
    """Geometry-dependent part of B.4 for one level: corner gradient solves, P − p_s."""

    def __init__(self, plan: _ZPlan, T: LevelTopology, X):
        F = T.F
        x = X[F]                                        # (m, 3, 3) corners
        e1 = np.roll(x, -1, axis=1) - x                 # x_{k+1} - x_k
        e2 = np.roll(x, -2, axis=1) - x                 # x_{k+2} - x_k
        g11 = np.einsum("fkc,fkc->fk", e1, e1)
        g12 = np.einsum("fkc,fkc->fk", e1, e2)
        g22 = np.einsum("fkc,fkc->fk", e2, e2)
        det = g11 * g22 - g12 * g12
        # g·e1 = a, g·e2 = c, g = [e1 e2] G^{-1} (a, c); a = w_k, c = -w_{k+2}
        self.u = ((g22 / det)[..., None] * e1 - (g12 / det)[..., None] * e2).reshape(-1, 3)
        self.up = -((-g12 / det)[..., None] * e1 + (g11 / det)[..., None] * e2).reshape(-1, 3)
        # samples: p_s = Σ_j b_j x[slot_j], P = Σ w_s p_s, d_s = P - p_s
        xs = X[F.ravel()]
        p_s = np.einsum("sj,sjc->sc", plan.s_b, xs[plan.s_slot])
        P = plan.Bx @ X
        d = P[plan.s_P] - p_s
        self.d = np.ascontiguousarray(d)
        self.P = P


def _zstep(plan, geo, omega, z):
    """One level of the B.4 rule: fine z (n_fine,) complex from level values."""
    wf = plan.sigma * omega[plan.he_e]                  # (3m,)
    w3 = wf.reshape(-1, 3)
    wnext = w3[:, [2, 0, 1]].ravel()                    # w_{k+2} at corner k
    g = geo.u * wf[:, None] + geo.up * wnext[:, None]   # (3m, 3) corner gradients
    Gbar = plan.B @ g                                   # (n_fine, 3)
    theta = np.einsum("sc,sc->s", Gbar[plan.s_P], geo.d)
    theta = np.append(theta, 0.0)
    psi = theta[plan.t_s] + plan.Phi @ wf
    zt = z[plan.t_v]
    c, s = np.cos(psi), np.sin(psi)
    zr, zi = zt.real, zt.imag
    re = plan.R @ (zr * c - zi * s)
    im = plan.R @ (zr * s + zi * c)
    return re + 1j * im


@dataclass
class UpsampleResult:
    """The finest level of a CWF upsampling (B.6).

    V : (n, 3) float64     fine base positions (Loop surface, before displacement)
    F : (m, 3) int64       fine faces in the reference order (B.5)
    E : (e, 2) int64       fine edges in the reference order (B.5); ``omega`` follows it
    omega : (e,) float64   fine one-form (ω(E[e,0] → E[e,1]))
    z : (n,) complex128    fine z' including the amplitude
    amp : (n,) float64     |z'|, the amplitude the reference outputs (B.6)
    N : (n, 3) float64     unit area-weighted vertex normals of (V, F)
    """
    V: np.ndarray
    F: np.ndarray
    E: np.ndarray
    omega: np.ndarray
    z: np.ndarray
    amp: np.ndarray
    N: np.ndarray
    _amp_in: np.ndarray = field(default=None, repr=False)
    _S0: tuple = field(default=(), repr=False)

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

    def wrinkled(self, scale=1.0):
        """(n, 3) wrinkled surface ``V + scale · Re(z') · N`` (B.6, no tangent correction)."""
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
            _topo = (topo, plans, S0, S1, mc)
        self._topo = _topo
        topo, self._plans, self.S0, self.S1, self.mc_of_sec = _topo
        self._T = topo
        X = [mesh.V]
        for S in self.S0:
            X.append(S @ X[-1])
        self._geo = [_ZGeometry(p, T, x) for p, T, x in zip(self._plans, topo, X)]
        self.level_V = X
        self.level_F = [T.F for T in topo]
        self.level_E = [T.E for T in topo]
        self.V, self.F = X[-1], topo[-1].F
        self.E = topo[-1].E if self.levels else mesh.E
        self.N = vertex_normals(self.V, self.F)
        for a in (self.V, self.N):
            a.flags.writeable = False

    def with_positions(self, V):
        """Same topology and levels, new base positions (n, 3).

        Reuses every topology-dependent array (rings, S0, S1, sample/term index
        arrays); recomputes the Loop positions (L sparse mat-vecs), the per-face
        corner-gradient solves, the sample offsets P − p_s and the fine normals.
        """
        return Upsampler(self.mesh.with_positions(V), self.levels, self.fix_boundary,
                         _topo=self._topo)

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

    def __call__(self, omega, amp, z):
        """Upsample one frame.

        Parameters
        ----------
        omega : (e,) float64     ω in ``mesh.E`` order, radians per edge
        amp : (n,) float64 or None
            None: ``z`` already carries the amplitude (the reference's zvals files, B.1).
            Otherwise ``z`` is renormalised to unit modulus (0 stays 0) and multiplied by
            ``amp``: z_full = amp · z/|z|.
        z : (n,) complex128

        Returns
        -------
        UpsampleResult
        """
        omega, amp, z = self._validate(omega, amp, z)
        if z is None or omega is None:
            raise CWFError("omega and z are required")
        if amp is not None:
            mod = np.abs(z)
            z = amp * np.where(mod > 0, z / np.where(mod > 0, mod, 1.0), 0.0)
        amp_in = np.abs(z)
        w = omega[self.mc_of_sec] if self.levels else omega
        for plan, geo, S1 in zip(self._plans, self._geo, self.S1):
            z = _zstep(plan, geo, w, z)
            w = S1 @ w
        return UpsampleResult(V=self.V, F=self.F, E=self.E, omega=w, z=z, amp=np.abs(z),
                              N=self.N, _amp_in=amp_in, _S0=tuple(self.S0))


def upsample(mesh, omega, amp, z, levels, fix_boundary=False):
    """One-off form of :class:`Upsampler`: ``Upsampler(mesh, levels, fix_boundary)(omega, amp, z)``."""
    return Upsampler(mesh, levels, fix_boundary)(omega, amp, z)
