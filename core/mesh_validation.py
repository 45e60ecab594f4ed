"""Validation of triangle meshes (used by :class:`core.mesh.TriMesh`), with errors naming the
user's own elements: :class:`~core.errors.MeshError` carries ``kind`` and ``indices``, and a
triangle → polygon map (:func:`core.polygons.triangulate`) turns triangles into polygons."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .errors import MeshError

__all__ = ["validate_mesh"]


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
    ncomp, lab = connected_components(A, directed=False)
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
