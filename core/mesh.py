"""Triangle mesh topology and geometry in the conventions of ALGORITHMS.md A §1.

Edges are the unique vertex pairs ``(i, j)`` with ``i < j``, sorted
lexicographically, oriented from the smaller to the larger index (DESIGN.md).
All arrays exposed by :class:`TriMesh` are read-only and computed once.
"""
from __future__ import annotations

import hashlib
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .errors import MeshError
from .mesh_validation import validate_mesh

__all__ = ["TriMesh", "validate_mesh", "readonly_array"]


def readonly_array(a):
    """A C-contiguous, read-only ndarray of ``a`` (any shape and dtype; a view when possible)."""
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


class TriMesh:
    """A validated, consistently oriented manifold triangle mesh with cached operators.

    Parameters
    ----------
    V : (n, 3) float   vertex positions, scene units
    F : (m, 3) int     triangles (0-based, counter-clockwise about the outward normal)

    Attributes (all read-only, lazily computed)
    ------------------------------------------
    E : (e, 2) int64            edges, E[:,0] < E[:,1], sorted lexicographically
    face_edges : (m, 3) int64   ``face_edges[f, j]`` = edge opposite corner j (A §1.1)
    face_edge_signs : (m, 3)    +1 if face f traverses that edge from E[e,0] to E[e,1]
    face_edges_ccw : (m, 3)     edge (F[f,k], F[f,k+1]) (the subdivision convention, B.0)
    edge_faces : (e, 2) int64   face traversing the edge forwards / backwards, -1 if none
    """

    def __init__(self, V, F, *, validate=True, face_polygons=None):
        if validate:
            V, F = validate_mesh(V, F, face_polygons)
        else:
            V = np.asarray(V, dtype=np.float64)
            F = np.asarray(F, dtype=np.int64)
        self.V = readonly_array(V)
        self.F = readonly_array(F)

    # ------------------------------------------------------------------ sizes
    @property
    def n_vertices(self):
        return self.V.shape[0]

    @property
    def n_faces(self):
        return self.F.shape[0]

    @property
    def n_edges(self):
        return self.E.shape[0]

    def with_positions(self, V):
        """Same topology, new positions (n, 3); topology caches are shared."""
        V = np.asarray(V, dtype=np.float64)
        if V.shape != self.V.shape:
            raise MeshError(f"vertices: expected shape {self.V.shape}, got {V.shape}")
        other = TriMesh.__new__(TriMesh)
        other.V = readonly_array(V)
        other.F = self.F
        for name in ("_topology", "fingerprint", "components"):
            if name in self.__dict__:
                other.__dict__[name] = self.__dict__[name]
        return other

    # --------------------------------------------------------------- topology
    @cached_property
    def _topology(self):
        F, n = self.F, self.n_vertices
        # Edge opposite corner j joins F[:, j+1] and F[:, j+2].
        a = np.stack([F[:, 1], F[:, 2], F[:, 0]], axis=1).ravel()
        b = np.stack([F[:, 2], F[:, 0], F[:, 1]], axis=1).ravel()
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        key = lo * np.int64(n) + hi
        ukey, inv = np.unique(key, return_inverse=True)
        inv = inv.reshape(-1)
        E = np.stack([ukey // n, ukey % n], axis=1)
        FE = inv.reshape(-1, 3)
        sign = np.where(a < b, 1, -1).reshape(-1, 3).astype(np.int8)
        EF = np.full((E.shape[0], 2), -1, dtype=np.int64)
        faces = np.repeat(np.arange(F.shape[0]), 3)
        fwd = sign.ravel() > 0
        EF[inv[fwd], 0] = faces[fwd]
        EF[inv[~fwd], 1] = faces[~fwd]
        return readonly_array(E), readonly_array(FE), readonly_array(sign), readonly_array(EF)

    @property
    def E(self):
        return self._topology[0]

    @property
    def face_edges(self):
        """(m, 3) int64: edge opposite corner j (ALGORITHMS.md A §1.1 ``FE[f,j]``)."""
        return self._topology[1]

    @property
    def face_edge_signs(self):
        """(m, 3) int8: +1 if face f runs along ``face_edges[f,j]`` from E[e,0] to E[e,1]."""
        return self._topology[2]

    @property
    def edge_faces(self):
        """(e, 2) int64: [face traversing E[e,0]→E[e,1], face traversing back], -1 if absent."""
        return self._topology[3]

    @cached_property
    def face_edges_ccw(self):
        """(m, 3) int64: edge (F[f,k], F[f,k+1]) — the subdivision convention (B.0)."""
        return readonly_array(self.face_edges[:, [2, 0, 1]])

    @cached_property
    def boundary_edges(self):
        """(e,) bool: edge lies in exactly one face."""
        return readonly_array(np.any(self.edge_faces < 0, axis=1))

    @cached_property
    def boundary_vertices(self):
        """(n,) bool: vertex touches a boundary edge."""
        b = np.zeros(self.n_vertices, dtype=bool)
        b[self.E[self.boundary_edges].ravel()] = True
        return readonly_array(b)

    @cached_property
    def components(self):
        """(n,) int64: connected component (island) of each vertex, numbered 0, 1, … in
        the order of their lowest vertex index."""
        from scipy.sparse.csgraph import connected_components
        n = self.n_vertices
        E = self.E
        G = sp.coo_matrix((np.ones(E.shape[0]), (E[:, 0], E[:, 1])), shape=(n, n)).tocsr()
        _, lab = connected_components(G, directed=False)
        # renumber by first vertex (connected_components already does; made explicit)
        first = np.full(lab.max() + 1, n, dtype=np.int64)
        np.minimum.at(first, lab, np.arange(n))
        rank = np.empty_like(first)
        rank[np.argsort(first)] = np.arange(first.size)
        return readonly_array(rank[lab].astype(np.int64))

    @property
    def n_components(self):
        return int(self.components.max()) + 1

    @cached_property
    def fingerprint(self):
        """Hex digest of (vertex count, faces): equal iff the topology is identical."""
        h = hashlib.sha1()
        h.update(np.int64(self.n_vertices).tobytes())
        h.update(np.ascontiguousarray(self.F, dtype=np.int64).tobytes())
        return h.hexdigest()

    @cached_property
    def d0(self):
        """(e, n) CSR: (d0 f)_e = f[E[e,1]] - f[E[e,0]] (exterior derivative on 0-forms)."""
        e = self.n_edges
        rows = np.repeat(np.arange(e), 2)
        vals = np.tile([-1.0, 1.0], e)
        return sp.csr_matrix((vals, (rows, self.E.ravel())), shape=(e, self.n_vertices))

    @cached_property
    def d1(self):
        """(m, e) CSR: (d1 ω)_f = Σ_j sign_{f,j} ω[face_edges[f,j]] (discrete curl, A §1.1)."""
        m = self.n_faces
        return sp.csr_matrix((self.face_edge_signs.ravel().astype(np.float64),
                              (np.repeat(np.arange(m), 3), self.face_edges.ravel())),
                             shape=(m, self.n_edges))

    @cached_property
    def vertex_faces(self):
        """(n, m) CSR incidence: 1 where vertex v is a corner of face f."""
        m = self.n_faces
        return sp.csr_matrix((np.ones(3 * m), (self.F.ravel(), np.repeat(np.arange(m), 3))),
                             shape=(self.n_vertices, m))

    @cached_property
    def face_adjacency(self):
        """(m, 3) int64: face across ``face_edges[f,j]``, -1 on the boundary."""
        EF = self.edge_faces
        FE = self.face_edges
        f = np.arange(self.n_faces)[:, None]
        other = np.where(EF[FE, 0] == f, EF[FE, 1], EF[FE, 0])
        return readonly_array(other)

    # --------------------------------------------------------------- geometry
    @cached_property
    def _face_cross(self):
        V, F = self.V, self.F
        return np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])

    @cached_property
    def face_areas(self):
        """(m,) float64: triangle areas A_f."""
        return readonly_array(0.5 * np.linalg.norm(self._face_cross, axis=1))

    @cached_property
    def face_normals(self):
        """(m, 3) float64: unit normals of (p1-p0)×(p2-p0)."""
        c = self._face_cross
        return readonly_array(c / np.linalg.norm(c, axis=1, keepdims=True))

    @cached_property
    def vertex_areas(self):
        """(n,) float64: barycentric areas A_v = Σ_{f∋v} A_f / 3."""
        return readonly_array(np.bincount(self.F.ravel(), np.repeat(self.face_areas / 3.0, 3),
                                     minlength=self.n_vertices))

    @cached_property
    def edge_areas(self):
        """(e,) float64: A_e = ½ Σ_{f∋e} A_f (ALGORITHMS.md A §1.4; not a third)."""
        return readonly_array(0.5 * np.bincount(self.face_edges.ravel(),
                                           np.repeat(self.face_areas, 3),
                                           minlength=self.n_edges))

    @cached_property
    def vertex_normals(self):
        """(n, 3) float64: unit area-weighted vertex normals (igl.per_vertex_normals AREA)."""
        acc = np.zeros((self.n_vertices, 3))
        c = self._face_cross
        for k in range(3):
            np.add.at(acc, self.F[:, k], c)
        return readonly_array(acc / np.linalg.norm(acc, axis=1, keepdims=True))

    @cached_property
    def edge_lengths(self):
        """(e,) float64."""
        d = self.V[self.E[:, 1]] - self.V[self.E[:, 0]]
        return readonly_array(np.linalg.norm(d, axis=1))

    @cached_property
    def mean_edge_length(self):
        return float(self.edge_lengths.mean())

    @cached_property
    def corner_cotangents(self):
        """(m, 3) float64: cot of the angle at corner j of face f."""
        V, F = self.V, self.F
        out = np.empty(F.shape)
        for j in range(3):
            u = V[F[:, (j + 1) % 3]] - V[F[:, j]]
            w = V[F[:, (j + 2) % 3]] - V[F[:, j]]
            out[:, j] = np.sum(u * w, 1) / np.linalg.norm(np.cross(u, w), axis=1)
        return readonly_array(out)

    @cached_property
    def cot_weights(self):
        """(e,) float64: c_e = Σ_{f∋e} ½ cot(angle opposite e in f) (A §1.4)."""
        return readonly_array(np.bincount(self.face_edges.ravel(),
                                          0.5 * self.corner_cotangents.ravel(),
                                          minlength=self.n_edges))

    @cached_property
    def cotan_laplacian(self):
        """(n, n) CSR: negative semi-definite cot Laplacian, L_ij = c_e, L_ii = -Σ_j L_ij.

        Equal to ``igl.cotmatrix(V, F)`` (tested)."""
        E, c, n = self.E, self.cot_weights, self.n_vertices
        W = sp.coo_matrix((np.r_[c, c], (np.r_[E[:, 0], E[:, 1]], np.r_[E[:, 1], E[:, 0]])),
                          shape=(n, n)).tocsr()
        return (W - sp.diags(np.asarray(W.sum(axis=1)).ravel())).tocsr()

    @cached_property
    def voronoi_mass(self):
        """(n,) float64: libigl's default (mixed Voronoi) lumped mass, as igl.massmatrix."""
        import igl
        M = igl.massmatrix(np.ascontiguousarray(self.V), np.ascontiguousarray(self.F),
                           igl.MASSMATRIX_TYPE_VORONOI)
        return readonly_array(np.asarray(M.diagonal()))

    def corner_frames(self):
        """Per-corner edge data of ALGORITHMS.md A §1.5, all arrays (m, 3[, 3]).

        For face f and corner c (v = F[f,c]): e0 joins v and F[f,c+2], r0 = p_{F[f,c+2]} - p_v;
        e1 joins v and F[f,c+1], r1 = p_{F[f,c+1]} - p_v; s0, s1 = +1 if the edge starts at v.
        Returns (e0, e1, r0, r1, s0, s1).
        """
        return self._corner_frames

    @cached_property
    def _corner_frames(self):
        V, F, FE, E = self.V, self.F, self.face_edges, self.E
        e0 = FE[:, [1, 2, 0]]
        e1 = FE[:, [2, 0, 1]]
        r0 = V[F[:, [2, 0, 1]]] - V[F]
        r1 = V[F[:, [1, 2, 0]]] - V[F]
        s0 = np.where(E[e0, 0] == F, 1.0, -1.0)
        s1 = np.where(E[e1, 0] == F, 1.0, -1.0)
        return tuple(readonly_array(x) for x in (e0, e1, r0, r1, s0, s1))

    def __repr__(self):
        return (f"TriMesh({self.n_vertices} vertices, {self.n_faces} faces, "
                f"{self.n_edges} edges)")
