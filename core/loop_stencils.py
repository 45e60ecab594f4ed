"""Topology and linear operators of one CWF Loop level (ALGORITHMS.md B.0, B.2, B.3, B.5).

Everything here depends on the connectivity only (the Loop weights depend on
valences, never on positions), so a :class:`LevelTopology` is built once per
mesh and level and shared by every deformed copy of the mesh.

Conventions (B.0): the subdivision ("SEC") edge numbering. ``E[e] = (min, max)``
and ``omega[e]`` is the phase increase from ``E[e,0]`` to ``E[e,1]``;
``FE[f, k]`` is the edge ``(F[f,k], F[f,k+1])``. At level 0 the edges are
numbered by first appearance while looping over faces and, inside a face, over
``(v0,v1), (v1,v2), (v2,v0)`` (:func:`sec_edges`); from level 1 on the fine
edge list of B.5 is given explicitly (:meth:`LevelTopology.fine`).
"""
from __future__ import annotations

from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .errors import MeshError

__all__ = ["sec_edges", "LevelTopology", "loop_alpha", "loop_beta", "boundary_coefficients"]


def sec_edges(F, n_vertices):
    """Level-0 subdivision edge numbering by first appearance (B.0).

    Parameters
    ----------
    F : (m, 3) int64   faces
    n_vertices : int

    Returns
    -------
    E : (e, 2) int64    SEC edges, ``E[:,0] < E[:,1]``
    FE : (m, 3) int64   ``FE[f,k]`` = SEC index of edge (F[f,k], F[f,k+1])
    mc_of_sec : (e,) int64  index of each SEC edge in the sorted (TriMesh / "MC") order,
        so ``omega_sec = omega_mc[mc_of_sec]`` (a pure permutation, no sign change)
    """
    F = np.asarray(F, dtype=np.int64)
    a = F.ravel()
    b = np.roll(F, -1, axis=1).ravel()
    n = np.int64(n_vertices)
    key = np.minimum(a, b) * n + np.maximum(a, b)
    ukey, first, inv = np.unique(key, return_index=True, return_inverse=True)
    mc_of_sec = np.argsort(first, kind="stable")
    sec_of_mc = np.empty_like(mc_of_sec)
    sec_of_mc[mc_of_sec] = np.arange(mc_of_sec.size)
    FE = sec_of_mc[inv.reshape(-1)].reshape(-1, 3)
    k = ukey[mc_of_sec]
    E = np.stack([k // n, k % n], axis=1)
    return E, FE, mc_of_sec


def loop_alpha(n):
    """Warren's Loop weight α(n): 3/16 for n = 3, else 3/(8n) (B.2; also igl.loop's)."""
    n = np.asarray(n, dtype=np.float64)
    return np.where(n == 3, 3.0 / 16.0, 3.0 / (8.0 * np.maximum(n, 1)))


def loop_beta(n):
    """The one-form weight β(n) of B.3."""
    n = int(n)
    if n >= 6:
        return 0.25
    if n == 5:
        return 0.25 - np.sin(0.4 * np.pi) ** 2 / 16.0
    if n == 4:
        return 0.125
    return 1.0 / 12.0


def interior_coefficients(n):
    """Even-edge stencil at an interior vertex of valence n (B.3), relative to j.

    Returns c (n,) on o_{j+k}, d (n,) on t_{j+k}. Built additively so that n = 3, 4
    reduce to the special cases listed in B.3.
    """
    al, be = float(loop_alpha(n)), loop_beta(n)
    c = np.full(n, -al)
    d = np.zeros(n)
    c[0] += 3.0 / 8.0 - be / 4.0
    c[1] += 1.0 / 8.0
    c[n - 1] += 1.0 / 8.0
    c[2 % n] += be / 8.0
    c[(n - 2) % n] += be / 8.0
    d[0] -= be / 8.0
    d[1] -= be / 8.0
    d[n - 1] += be / 8.0
    d[n - 2] += be / 8.0
    return c, d


def boundary_coefficients(F, j, fix_boundary=False):
    """Even-edge stencil at a boundary vertex with F faces, edge position j (B.3 cases A–G).

    Returns c (F+1,) on o_0..o_F and d (F,) on t_0..t_{F-1}.
    """
    c = np.zeros(F + 1)
    d = np.zeros(F)
    if j == 0 or j == F:
        if fix_boundary:
            c[j] = 0.5
        else:
            c[j] += 3.0 / 8.0
            c[F - j] -= 1.0 / 8.0
        return c, d
    mirror = False
    if F == 2 and j == 1:                                    # A
        c[:] = [5 / 96, 13 / 48, 5 / 96]
        d[:] = [5 / 96, -5 / 96]
    elif F == 3 and j in (1, 2):                             # B, B'
        mirror = j == 2
        c[:] = [5 / 96, 5 / 16, 3 / 32, -1 / 12]
        d[:] = [5 / 96, -1 / 96, -1 / 24]
    elif F == 4 and j == 2:                                  # C
        c[:] = [-3 / 32, 1 / 8, 5 / 16, 1 / 8, -3 / 32]
        d[:] = [1 / 32, 1 / 32, -1 / 32, -1 / 32]
    elif j == 1 or j == F - 1:                               # D, D'
        mirror = j != 1
        c[:4] = [5 / 96, 5 / 16, 3 / 32, 1 / 24]
        c[F] += -1 / 8
        d[:3] = [5 / 96, -1 / 96, -1 / 24]
    elif j == 2 or j == F - 2:                               # E, E'
        mirror = j != 2
        c[:5] = [-3 / 32, 1 / 8, 5 / 16, 1 / 8, 1 / 32]
        c[F] += -1 / 8
        d[:4] = [1 / 32, 1 / 32, -1 / 32, -1 / 32]
    else:                                                    # G
        c[j - 2:j + 3] = [1 / 32, 1 / 8, 5 / 16, 1 / 8, 1 / 32]
        c[0] -= 1 / 8
        c[F] -= 1 / 8
        d[j - 2:j + 2] = [1 / 32, 1 / 32, -1 / 32, -1 / 32]
    if mirror:   # edge k -> F-k (same value); face k -> F-1-k (negated)
        c = c[::-1].copy()
        d = -d[::-1]
    if fix_boundary:   # drop the -1/8 carried by the two boundary edges k = 0, F
        c[0] += 1 / 8
        c[F] += 1 / 8
    return c, d


class LevelTopology:
    """Connectivity of one level in SEC numbering, its rings, S0, S1 and the fine level.

    Parameters
    ----------
    F : (m, 3) int64    faces
    E : (e, 2) int64    SEC edges (min, max)
    FE : (m, 3) int64   ``FE[f,k]`` = edge (F[f,k], F[f,k+1])
    n_vertices : int
    fix_boundary : bool  the reference's ``fixBnd`` variants (B.2, B.3, B.4)
    """

    def __init__(self, F, E, FE, n_vertices, fix_boundary=False):
        self.F = np.ascontiguousarray(F, dtype=np.int64)
        self.E = np.ascontiguousarray(E, dtype=np.int64)
        self.FE = np.ascontiguousarray(FE, dtype=np.int64)
        self.nv = int(n_vertices)
        self.ne = self.E.shape[0]
        self.nf = self.F.shape[0]
        self.fix_boundary = bool(fix_boundary)

    # ------------------------------------------------------------ incidence
    @cached_property
    def twin(self):
        """(3m,) int64: half-edge 3f+k (F[f,k] -> F[f,k+1]) -> its reverse, -1 on the boundary."""
        fe = self.FE.ravel()
        cnt = np.bincount(fe, minlength=self.ne)
        if np.any(cnt == 0) or np.any(cnt > 2):
            raise MeshError("faces: edge list does not match the faces")
        order = np.argsort(fe, kind="stable")
        ptr = np.concatenate([[0], np.cumsum(cnt)])
        tw = np.full(fe.size, -1, dtype=np.int64)
        inner = np.flatnonzero(cnt == 2)
        h0, h1 = order[ptr[inner]], order[ptr[inner] + 1]
        tw[h0], tw[h1] = h1, h0
        return tw

    @cached_property
    def edge_half(self):
        """(e,) int64: the first half-edge (lowest face) of each edge."""
        fe = self.FE.ravel()
        out = np.empty(self.ne, dtype=np.int64)
        out[fe[::-1]] = np.arange(fe.size - 1, -1, -1)
        return out

    @cached_property
    def boundary_edge(self):
        return self.twin[self.edge_half] < 0

    @cached_property
    def boundary_vertex(self):
        b = np.zeros(self.nv, dtype=bool)
        b[self.E[self.boundary_edge].ravel()] = True
        return b

    @cached_property
    def ring(self):
        """Sorted CCW one-rings (B.0) as corner lists.

        Returns dict with ``corner`` (3m,) corners 3f+k sorted by (vertex, ring position),
        ``ptr`` (nv+1,) offsets, ``nfaces`` (nv,), ``pos`` (3m,) ring position of each corner.
        """
        F, m, nv = self.F, self.nf, self.nv
        corners = np.arange(3 * m)
        f, k = corners // 3, corners % 3
        v = F.ravel()
        nxt = self.twin[3 * f + (k + 2) % 3]       # face across (F[f,k+2], v), corner of v there
        nfaces = np.bincount(v, minlength=nv)
        # start corner: outgoing edge on the boundary, else the lowest face containing v
        start = np.full(nv, np.iinfo(np.int64).max)
        np.minimum.at(start, v, corners)
        bstart = corners[self.twin < 0]
        start[v[bstart]] = bstart
        pos = np.full(3 * m, -1, dtype=np.int64)
        cur = start.copy()
        pos[cur] = 0
        active = np.flatnonzero(nfaces > 1)
        step = 1
        while active.size:
            cur_a = nxt[cur[active]]
            ok = cur_a >= 0
            ok[ok] = pos[cur_a[ok]] < 0
            active, cur_a = active[ok], cur_a[ok]
            cur[active] = cur_a
            pos[cur_a] = step
            step += 1
        if np.any(pos < 0):
            bad = v[np.flatnonzero(pos < 0)[0]]
            raise MeshError(f"faces: non-manifold vertex {bad} (its faces form more than one fan)")
        low = np.flatnonzero((nfaces < 3) & ~self.boundary_vertex)
        if low.size:
            raise MeshError(f"faces: interior vertex {low[0]} is in only {nfaces[low[0]]} faces "
                            f"(Loop subdivision needs at least 3)")
        order = np.lexsort((pos, v))
        ptr = np.concatenate([[0], np.cumsum(nfaces)])
        return {"corner": order, "ptr": ptr, "nfaces": nfaces, "pos": pos}

    def _class_rings(self, verts, nf, boundary):
        """Ring arrays for vertices ``verts`` that all have ``nf`` faces.

        Returns edge (nv, nf[+1]) indices e_k, sign of o_k, edge of t_k, sign of t_k.
        """
        F, FE = self.F, self.FE
        rc = self.ring["corner"]
        ptr = self.ring["ptr"]
        c = rc[ptr[verts][:, None] + np.arange(nf)[None, :]]       # (nv, nf) corners
        f, k = c // 3, c % 3
        v = verts[:, None]
        a = F[f, (k + 1) % 3]
        a1 = F[f, (k + 2) % 3]
        oe = FE[f, k]
        os_ = np.where(v < a, 1.0, -1.0)
        te = FE[f, (k + 1) % 3]
        ts = np.where(a < a1, 1.0, -1.0)
        if boundary:
            oe = np.concatenate([oe, FE[f[:, -1], (k[:, -1] + 2) % 3][:, None]], axis=1)
            os_ = np.concatenate([os_, np.where(verts < a1[:, -1], 1.0, -1.0)[:, None]], axis=1)
        return oe, os_, te, ts

    def _vertex_classes(self):
        nfaces = self.ring["nfaces"]
        bnd = self.boundary_vertex
        for boundary in (False, True):
            sel = bnd if boundary else ~bnd
            for n in np.unique(nfaces[sel]):
                verts = np.flatnonzero(sel & (nfaces == n))
                yield boundary, int(n), verts

    # ------------------------------------------------------------ operators
    @cached_property
    def S0(self):
        """(nv+e, nv) CSR: Loop positions with Warren weights and the boundary rule (B.2)."""
        nv, ne, E, F, FE = self.nv, self.ne, self.E, self.F, self.FE
        rows, cols, vals = [], [], []
        bnd_v, bnd_e = self.boundary_vertex, self.boundary_edge
        nfaces = self.ring["nfaces"]
        # even interior: (1 - n α) x_v + α Σ neighbours (neighbours = edge endpoints)
        al = loop_alpha(nfaces)
        inner = np.flatnonzero(~bnd_v)
        rows.append(inner), cols.append(inner), vals.append(1.0 - nfaces[inner] * al[inner])
        for i in (0, 1):
            v, u = E[:, i], E[:, 1 - i]
            s = ~bnd_v[v]
            rows.append(v[s]), cols.append(u[s]), vals.append(al[v[s]])
        bv = np.flatnonzero(bnd_v)
        if self.fix_boundary:
            rows.append(bv), cols.append(bv), vals.append(np.ones(bv.size))
        else:
            rows.append(bv), cols.append(bv), vals.append(np.full(bv.size, 0.75))
            be = np.flatnonzero(bnd_e)
            for i in (0, 1):
                rows.append(E[be, i]), cols.append(E[be, 1 - i])
                vals.append(np.full(be.size, 0.125))
        # odd: 3/8 (a + b) + 1/8 (c + d) inside, 1/2 (a + b) on the boundary
        w_end = np.where(bnd_e, 0.5, 0.375)
        for i in (0, 1):
            rows.append(nv + np.arange(ne)), cols.append(E[:, i]), vals.append(w_end)
        fe = FE.ravel()
        opp = F[:, [2, 0, 1]].ravel()
        s = ~bnd_e[fe]
        rows.append(nv + fe[s]), cols.append(opp[s])
        vals.append(np.full(np.count_nonzero(s), 0.125))
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(nv + ne, nv))

    @cached_property
    def S1(self):
        """(2e+3m, e) CSR: one-form subdivision (B.3); ``S1 @ d0 == d0_fine @ S0`` exactly.

        Built without a COO sort: the even rows are assembled per vertex class in
        ring-slot order (circulant stencils as sliding windows over the doubled ring)
        and scattered to their fine-edge rows of one preallocated CSR; every odd row
        has 7 slots (unused ones dropped).
        """
        E, FE, F = self.E, self.FE, self.F
        ne, m = self.ne, self.nf
        win = np.lib.stride_tricks.sliding_window_view
        idx = np.int32 if 40 * (ne + m) < 2**31 else np.int64      # index dtype of the CSR
        # ---- even rows 2e+i, per vertex class: (fine rows (r,), cols (r, L), vals (r, L))
        blocks = []
        for boundary, n, verts in self._vertex_classes():
            oe, os_, te, ts = self._class_rings(verts, n, boundary)
            frow = 2 * oe + (E[oe, 1] == verts[:, None])       # (nv, n or n+1)
            if not boundary:
                c, d = interior_coefficients(n)
                nvc = verts.size
                cols = np.empty((nvc, n, 2 * n), dtype=idx)
                vals = np.empty((nvc, n, 2 * n))
                # row j uses o_{j+k}, t_{j+k}: windows of length n over the doubled ring
                cols[:, :, :n] = win(np.concatenate([oe, oe], 1), n, axis=1)[:, :n]
                cols[:, :, n:] = win(np.concatenate([te, te], 1), n, axis=1)[:, :n]
                vals[:, :, :n] = win(np.concatenate([os_, os_], 1), n, axis=1)[:, :n] * c
                vals[:, :, n:] = win(np.concatenate([ts, ts], 1), n, axis=1)[:, :n] * d
                blocks.append((frow.ravel(), cols.reshape(-1, 2 * n), vals.reshape(-1, 2 * n)))
            else:
                for j in range(n + 1):
                    c, d = boundary_coefficients(n, j, self.fix_boundary)
                    kc, kd = np.flatnonzero(c), np.flatnonzero(d)
                    blocks.append((frow[:, j],
                                   np.concatenate([oe[:, kc], te[:, kd]], axis=1).astype(idx),
                                   np.concatenate([os_[:, kc] * c[kc], ts[:, kd] * d[kd]], axis=1)))
        # CSR of [even; odd] written in place: even row lengths in fine-edge order, each
        # block scattered to its rows (order inside a row kept), then 7 slots per odd row
        rowlen = np.empty(2 * ne, dtype=idx)
        for fr, cols, _ in blocks:
            rowlen[fr] = cols.shape[1]
        indptr = np.empty(2 * ne + 3 * m + 1, dtype=idx)
        indptr[0] = 0
        np.cumsum(rowlen, out=indptr[1:2 * ne + 1])
        n_even = int(indptr[2 * ne])
        indptr[2 * ne + 1:] = n_even + 7 * np.arange(1, 3 * m + 1, dtype=idx)
        indices = np.empty(n_even + 21 * m, dtype=idx)
        data = np.empty(n_even + 21 * m)
        for fr, cols, vals in blocks:
            dest = indptr[fr].astype(np.intp)[:, None] + np.arange(cols.shape[1])
            indices[dest] = cols
            data[dest] = vals
        del blocks
        # ---- odd rows 2E + 3f + i (closed formula of B.3): 7 slots per row
        tw, bnd_e = self.twin, self.boundary_edge
        h = np.arange(3 * m)
        f, i = h // 3, h % 3
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        v0, v1, v2 = F[f, i], F[f, i1], F[f, i2]
        p, nn, o = FE[f, i], FE[f, i1], FE[f, i2]
        bp, bn = bnd_e[p], bnd_e[nn]
        w_o = np.select([bp & bn, bp, bn], [0.25, 7 / 32, 7 / 32], 3 / 16)
        w_p = np.select([bp & bn, bp, bn], [0.25, 5 / 32, 3 / 16], 3 / 32)
        w_n = np.select([bp & bn, bp, bn], [0.25, 3 / 16, 5 / 32], 3 / 32)
        sgn = np.where(nn < p, 1.0, -1.0)        # stored orientation: +ω' iff m_n < m_p

        def om(a, b):                             # ω(a -> b) = om(a, b) · ω[{a, b}]
            return np.where(a < b, 1.0, -1.0)

        oc = indices[n_even:].reshape(3 * m, 7)
        ov = data[n_even:].reshape(3 * m, 7)
        oc[:, 0], ov[:, 0] = o, w_o * om(v2, v0)
        oc[:, 1], ov[:, 1] = p, -w_p * om(v0, v1)
        oc[:, 2], ov[:, 2] = nn, -w_n * om(v1, v2)
        # face across p is (v1, v0, q_p); across n is (v2, v1, q_n) (g[kk] first)
        for col, he, sg, va, vb in ((3, 3 * f + i, 1.0, v1, v0), (5, 3 * f + i1, -1.0, v1, v2)):
            t = tw[he]
            ok = t >= 0
            t = np.where(ok, t, 0)
            g, kk = t // 3, t % 3
            q = F[g, (kk + 2) % 3]
            if sg > 0:   # ω(v1->q_p): edge (q_p, v1) = FE[g,kk+2]; ω(v0->q_p): FE[g,kk+1]
                e1, e2 = FE[g, (kk + 2) % 3], FE[g, (kk + 1) % 3]
            else:        # ω(v1->q_n): edge (v1, q_n) = FE[g,kk+1]; ω(v2->q_n): FE[g,kk+2]
                e1, e2 = FE[g, (kk + 1) % 3], FE[g, (kk + 2) % 3]
            oc[:, col], ov[:, col] = e1, np.where(ok, sg * 3 / 32 * om(va, q), 0.0)
            oc[:, col + 1], ov[:, col + 1] = e2, np.where(ok, sg * 1 / 32 * om(vb, q), 0.0)
        ov *= sgn[:, None]
        S = sp.csr_matrix((data, indices, indptr), shape=(2 * ne + 3 * m, ne))
        S.eliminate_zeros()
        return S

    # ------------------------------------------------------------ fine level
    def fine(self):
        """The next level's connectivity in the reference numbering (B.5).

        Returns (F', E', FE') as a new :class:`LevelTopology`.
        """
        nv, ne, m = self.nv, self.ne, self.nf
        F, FE, E = self.F, self.FE, self.E
        mid = nv + FE                                          # (m, 3)
        Ff = np.empty((m, 4, 3), dtype=np.int64)
        for j in range(3):
            Ff[:, j] = np.stack([F[:, j], mid[:, j], mid[:, (j + 2) % 3]], axis=1)
        Ff[:, 3] = mid
        Ef = np.empty((2 * ne + 3 * m, 2), dtype=np.int64)
        Ef[0:2 * ne:2] = np.stack([E[:, 0], nv + np.arange(ne)], axis=1)
        Ef[1:2 * ne:2] = np.stack([E[:, 1], nv + np.arange(ne)], axis=1)
        a, b = mid, np.roll(mid, -1, axis=1)
        Ef[2 * ne:] = np.stack([np.minimum(a, b), np.maximum(a, b)], axis=2).reshape(-1, 2)
        odd = 2 * ne + 3 * np.arange(m)[:, None] + np.arange(3)[None, :]
        FEf = np.empty((m, 4, 3), dtype=np.int64)
        FEf[:, 3] = odd
        for j in range(3):
            ej, ej2 = FE[:, j], FE[:, (j + 2) % 3]
            h1 = 2 * ej + (E[ej, 1] == F[:, j])
            h2 = 2 * ej2 + (E[ej2, 1] == F[:, j])
            FEf[:, j] = np.stack([h1, odd[:, (j + 2) % 3], h2], axis=1)
        return LevelTopology(Ff.reshape(-1, 3), Ef, FEf.reshape(-1, 3), nv + ne,
                             self.fix_boundary)
