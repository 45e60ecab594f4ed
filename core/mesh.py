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

__all__ = ["TriMesh", "validate_mesh"]


def _readonly(a):
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


def validate_mesh(V, F, face_polygons=None):
    """Check and convert a triangle mesh; raise :class:`MeshError` naming the problem.

    Parameters
    ----------
    V : (n, 3) array_like   vertex positions, scene units
    F : (m, 3) array_like   triangles, 0-based vertex indices
    face_polygons : (m,) int or None
        the polygon each triangle comes from (:func:`core.polygons.triangulate`): messages and
        the error's ``indices`` then name the artist's polygons instead of triangles

    Returns
    -------
    V : (n, 3) float64, F : (m, 3) int64

    Refuses (rather than repairs): non-triangles, out-of-range indices, NaN/inf
    positions, repeated corners, zero-area faces, edges in more than two faces,
    inconsistently oriented neighbours, bow-tie (non-manifold) vertices and
    unreferenced vertices. Use :func:`core.polygons.clean_vertices` (or
    :func:`core.io.drop_unreferenced`) to remove the latter explicitly. Every
    :class:`MeshError` carries ``kind`` ("vertex", "edge", "polygon" or "face") and
    ``indices`` (all the offending elements of that first kind of problem, not only the
    first), for selecting them in Blender.
    """
    V = np.asarray(V, dtype=np.float64)
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshError(f"vertices: expected shape (n, 3), got {V.shape}")
    Fa = np.asarray(F)
    if Fa.ndim != 2 or Fa.shape[1] != 3:
        raise MeshError(f"faces: expected triangles, shape (m, 3), got {Fa.shape}")
    if Fa.shape[0] == 0:
        raise MeshError("faces: the mesh has no faces")
    if Fa.dtype.kind == "f":
        if not np.all(np.isfinite(Fa)) or np.any(Fa != np.round(Fa)):
            raise MeshError("faces: indices must be integers")
    elif Fa.dtype.kind not in "iu":
        raise MeshError(f"faces: indices must be integers, got dtype {Fa.dtype}")
    F = Fa.astype(np.int64)
    n = V.shape[0]
    if face_polygons is not None:
        poly = np.asarray(face_polygons)
        if poly.shape != (F.shape[0],) or (poly.size and poly.dtype.kind not in "iu"):
            raise MeshError(f"face_polygons: expected ({F.shape[0]},) integers, got shape "
                            f"{poly.shape} and dtype {poly.dtype}")
        poly = poly.astype(np.int64)

    def faces_err(bad, what):
        """MeshError for faces ``bad`` (ascending), in the user's polygons when known."""
        if face_polygons is None:
            return MeshError(f"faces: face {bad[0]} {what}", kind="face", indices=bad)
        p = np.unique(poly[bad])
        return MeshError(f"polygon {poly[bad[0]]} {what}", kind="polygon", indices=p)

    bad = np.flatnonzero(~np.all(np.isfinite(V), axis=1))
    if bad.size:
        raise MeshError(f"vertices: non-finite position at vertex {bad[0]}: {V[bad[0]].tolist()}",
                        kind="vertex", indices=bad)
    bad = np.flatnonzero(np.any((F < 0) | (F >= n), axis=1))
    if bad.size:
        f = bad[0]
        i = F[f][(F[f] < 0) | (F[f] >= n)][0]
        where = f"face {f}" if face_polygons is None else f"polygon {poly[f]}"
        err = faces_err(bad, "")
        raise MeshError(f"faces: index {i} out of range for {n} vertices ({where})",
                        kind=err.kind, indices=err.indices)
    bad = np.flatnonzero((F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0]))
    if bad.size:
        raise faces_err(bad, f"repeats a vertex: {F[bad[0]].tolist()}")
    used = np.zeros(n, dtype=bool)
    used[F.ravel()] = True
    if not used.all():
        loose = np.flatnonzero(~used)
        raise MeshError(
            f"vertices: {loose.size} vertices are in no face (first: vertex {loose[0]}); "
            f"remove the loose vertices first", kind="vertex", indices=loose)
    e1 = V[F[:, 1]] - V[F[:, 0]]
    e2 = V[F[:, 2]] - V[F[:, 0]]
    dbl = np.linalg.norm(np.cross(e1, e2), axis=1)
    longest = np.max(np.stack([np.sum(e1 * e1, 1), np.sum(e2 * e2, 1),
                               np.sum((e2 - e1) ** 2, 1)]), axis=0)
    bad = np.flatnonzero(dbl <= 1e-12 * longest)
    if bad.size:
        raise faces_err(bad, "is degenerate (zero area)")
    # Directed half-edges (F[f,j] -> F[f,j+1]): each may occur once.
    he = np.stack([F, np.roll(F, -1, axis=1)], axis=2).reshape(-1, 2)
    ukey = np.minimum(he[:, 0], he[:, 1]) * n + np.maximum(he[:, 0], he[:, 1])
    uk, cnt = np.unique(ukey, return_counts=True)
    if np.any(cnt > 2):
        ks = uk[cnt > 2]
        pairs = np.stack([ks // n, ks % n], 1)
        a, b = pairs[0]
        raise MeshError(f"faces: non-manifold edge ({a}, {b}) is in {cnt[cnt > 2][0]} faces",
                        kind="edge", indices=pairs)
    key = he[:, 0] * n + he[:, 1]
    order = np.argsort(key, kind="stable")
    dup = np.flatnonzero(key[order][1:] == key[order][:-1])
    if dup.size:
        h = order[dup + 1]
        pairs = np.unique(np.sort(he[h], axis=1), axis=0)
        a, b = np.sort(he[h[0]])
        f0, f1 = order[dup[0]] // 3, h[0] // 3
        if face_polygons is not None:
            f0, f1 = poly[f0], poly[f1]
        what = "faces" if face_polygons is None else "polygons"
        raise MeshError(f"faces: inconsistent orientation at edge ({a}, {b}) ({what} {f0} and "
                        f"{f1} traverse it the same way): recalculate the normals",
                        kind="edge", indices=pairs)
    _check_vertex_fans(F, n, he)
    return V, F


def _check_vertex_fans(F, n, he):
    """Raise if the faces around some vertex form more than one fan (bow-tie)."""
    m = F.shape[0]
    # Corner c = 3f + j.  Half-edge h = 3f + j goes F[f,j] -> F[f,j+1].  Its twin
    # (the reverse half-edge) lies in the neighbouring face; link corners at both ends.
    n_ = np.int64(n)
    key = he[:, 0] * n_ + he[:, 1]
    rkey = he[:, 1] * n_ + he[:, 0]
    order = np.argsort(key)
    pos = np.searchsorted(key[order], rkey)
    pos = np.minimum(pos, key.size - 1)
    has = key[order][pos] == rkey
    h = np.flatnonzero(has)
    t = order[pos[has]]
    f, j = h // 3, h % 3
    g, k = t // 3, t % 3
    # h: a=F[f,j] -> b=F[f,j+1]; twin t: b -> a, so F[g,k] = b, F[g,k+1] = a.
    ca = 3 * f + j              # corner of a in f
    ca2 = 3 * g + (k + 1) % 3   # corner of a in g
    A = sp.coo_matrix((np.ones(h.size), (ca, ca2)), shape=(3 * m, 3 * m))
    ncomp, lab = sp.csgraph.connected_components(A, directed=False)
    if ncomp == n:
        return
    vert = F.ravel()
    lo = np.full(n, np.iinfo(np.int64).max)
    hi = np.full(n, -1)
    np.minimum.at(lo, vert, lab)
    np.maximum.at(hi, vert, lab)
    bad = np.flatnonzero(lo != hi)
    raise MeshError(f"faces: non-manifold vertex {bad[0]} (its faces form more than one fan)",
                    kind="vertex", indices=bad)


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
        self.V = _readonly(V)
        self.F = _readonly(F)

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
        other.V = _readonly(V)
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
        return _readonly(E), _readonly(FE), _readonly(sign), _readonly(EF)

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
        return _readonly(self.face_edges[:, [2, 0, 1]])

    @cached_property
    def boundary_edges(self):
        """(e,) bool: edge lies in exactly one face."""
        return _readonly(np.any(self.edge_faces < 0, axis=1))

    @cached_property
    def boundary_vertices(self):
        """(n,) bool: vertex touches a boundary edge."""
        b = np.zeros(self.n_vertices, dtype=bool)
        b[self.E[self.boundary_edges].ravel()] = True
        return _readonly(b)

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
        return _readonly(rank[lab].astype(np.int64))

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
        return _readonly(other)

    # --------------------------------------------------------------- geometry
    @cached_property
    def _face_cross(self):
        V, F = self.V, self.F
        return np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])

    @cached_property
    def face_areas(self):
        """(m,) float64: triangle areas A_f."""
        return _readonly(0.5 * np.linalg.norm(self._face_cross, axis=1))

    @cached_property
    def face_normals(self):
        """(m, 3) float64: unit normals of (p1-p0)×(p2-p0)."""
        c = self._face_cross
        return _readonly(c / np.linalg.norm(c, axis=1, keepdims=True))

    @cached_property
    def vertex_areas(self):
        """(n,) float64: barycentric areas A_v = Σ_{f∋v} A_f / 3."""
        return _readonly(np.bincount(self.F.ravel(), np.repeat(self.face_areas / 3.0, 3),
                                     minlength=self.n_vertices))

    @cached_property
    def edge_areas(self):
        """(e,) float64: A_e = ½ Σ_{f∋e} A_f (ALGORITHMS.md A §1.4; not a third)."""
        return _readonly(0.5 * np.bincount(self.face_edges.ravel(),
                                           np.repeat(self.face_areas, 3),
                                           minlength=self.n_edges))

    @cached_property
    def vertex_normals(self):
        """(n, 3) float64: unit area-weighted vertex normals (igl.per_vertex_normals AREA)."""
        acc = np.zeros((self.n_vertices, 3))
        c = self._face_cross
        for k in range(3):
            np.add.at(acc, self.F[:, k], c)
        return _readonly(acc / np.linalg.norm(acc, axis=1, keepdims=True))

    @cached_property
    def edge_lengths(self):
        """(e,) float64."""
        d = self.V[self.E[:, 1]] - self.V[self.E[:, 0]]
        return _readonly(np.linalg.norm(d, axis=1))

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
        return _readonly(out)

    @cached_property
    def cot_weights(self):
        """(e,) float64: c_e = Σ_{f∋e} ½ cot(angle opposite e in f) (A §1.4)."""
        return _readonly(np.bincount(self.face_edges.ravel(), 0.5 * self.corner_cotangents.ravel(),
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
        return _readonly(np.asarray(M.diagonal()))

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
        return tuple(_readonly(x) for x in (e0, e1, r0, r1, s0, s1))

    def __repr__(self):
        return (f"TriMesh({self.n_vertices} vertices, {self.n_faces} faces, "
                f"{self.n_edges} edges)")
