"""Polygon meshes → triangles, with the map back to the artist's polygons.

Blender meshes are polygons (``corner_verts`` with ``loop_start`` / ``loop_total`` per
polygon). The core works on triangles; this module triangulates them and keeps the
triangle → polygon map, so that errors can name the polygons the artist sees
(:func:`core.mesh.validate_mesh` with ``face_polygons``), and offers the loose / duplicate
vertex clean-up the add-on proposes before it refuses a mesh.

* Triangles are copied, quads are split along the 0–2 diagonal unless that makes a triangle
  of no area (concave quad, or a corner on the opposite side: a T-junction), then along 1–3
  (both vectorised, as Blender's loop triangles).
* n-gons (5 corners and more) are ear-clipped in their best-fit plane (Newell normal). An ear
  is a corner with a strictly convex angle whose triangle holds no other corner, so a
  collinear corner (T-junction) is never an ear and no triangle of zero area is made out of
  a valid polygon; among the ears the best-shaped one (largest area / Σ edge²) is cut first.
  One Python step per cut (vectorised over the polygon's corners): n-gons are few in
  artist meshes, triangles and quads take no Python loop.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .errors import MeshError

__all__ = ["polygons_from_lists", "triangulate", "clean_vertices", "CleanResult", "AREA_TOL"]

AREA_TOL = 1e-12
"""A triangle has no area when 2·area <= AREA_TOL · (longest edge)², as in validate_mesh."""


def polygons_from_lists(polygons):
    """(corner_verts (c,) int64, loop_start (p,) int64, loop_total (p,) int64) of a list of
    vertex-index sequences (Blender's layout)."""
    polys = [np.asarray(p, dtype=np.int64).reshape(-1) for p in polygons]
    total = np.array([p.size for p in polys], dtype=np.int64)
    start = np.r_[0, np.cumsum(total)[:-1]].astype(np.int64)
    corners = np.concatenate(polys) if polys else np.zeros(0, dtype=np.int64)
    return corners, start, total


def _check(V, corner_verts, loop_start, loop_total):
    V = np.asarray(V, dtype=np.float64)
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshError(f"vertices: expected shape (n, 3), got {V.shape}")
    cv = np.asarray(corner_verts)
    if cv.ndim != 1 or (cv.size and cv.dtype.kind not in "iu"):
        raise MeshError(f"corner_verts: expected a 1-d array of vertex indices, got shape "
                        f"{cv.shape} and dtype {cv.dtype}")
    cv = cv.astype(np.int64)
    ls = np.asarray(loop_start, dtype=np.int64).reshape(-1)
    lt = np.asarray(loop_total, dtype=np.int64).reshape(-1)
    if ls.shape != lt.shape:
        raise MeshError(f"loop_total: expected shape {ls.shape} (one per polygon), got "
                        f"{lt.shape}")
    if ls.size == 0:
        raise MeshError("polygons: the mesh has no faces")
    bad = np.flatnonzero(lt < 3)
    if bad.size:
        raise MeshError(f"polygon {bad[0]} has {lt[bad[0]]} corners, expected at least 3",
                        kind="polygon", indices=bad)
    bad = np.flatnonzero((ls < 0) | (ls + lt > cv.size))
    if bad.size:
        raise MeshError(f"loop_start: polygon {bad[0]} runs past the {cv.size} corners",
                        kind="polygon", indices=bad[:1])
    n = V.shape[0]
    bad = np.flatnonzero((cv < 0) | (cv >= n))
    if bad.size:
        poly = int(np.searchsorted(ls, bad[0], side="right") - 1)
        raise MeshError(f"polygon {poly}: vertex index {cv[bad[0]]} out of range for {n} "
                        f"vertices", kind="polygon", indices=[poly])
    return V, cv, ls, lt


def _ring(cv, ls, k):
    """(p, k) corner vertices of the polygons with k corners."""
    return cv[ls[:, None] + np.arange(k)[None, :]]


def _tri_ok(V, a, b, c, normal):
    """(t,) bool: triangle (a, b, c) has area and the orientation of ``normal``."""
    e1, e2 = V[b] - V[a], V[c] - V[a]
    dbl = np.einsum("ij,ij->i", np.cross(e1, e2), normal)
    e3 = e2 - e1
    longest = np.maximum(np.maximum(np.einsum("ij,ij->i", e1, e1), np.einsum("ij,ij->i", e2, e2)),
                         np.einsum("ij,ij->i", e3, e3))
    return dbl > AREA_TOL * longest


def _newell(P):
    """(p, 3) unit normals of polygons given as (p, k, 3) corner positions (k fixed)."""
    N = np.cross(P, np.roll(P, -1, axis=1)).sum(axis=1)
    nn = np.linalg.norm(N, axis=1, keepdims=True)
    return N / np.where(nn > 0, nn, 1.0), nn[:, 0]


def _ear_clip(P2, polys):
    """Ear clipping of p simple polygons of k corners at once, in their planes.

    Parameters
    ----------
    P2 : (p, k, 2) float64   corners, counter-clockwise
    polys : (p,) int         polygon indices (for messages)

    Returns
    -------
    (p, k − 2, 3) int64 local corner indices of the triangles, counter-clockwise.

    Every polygon loses one ear per step (vectorised over the polygons; one step costs
    O(p k²)): the best-shaped strictly convex corner whose closed triangle holds no other
    remaining corner (corners at the ear's own positions aside).
    """
    p, k, _ = P2.shape
    rows = np.arange(p)[:, None]
    nxt = np.tile((np.arange(k) + 1) % k, (p, 1))
    prv = np.tile((np.arange(k) - 1) % k, (p, 1))
    alive = np.ones((p, k), dtype=bool)
    scale2 = np.max(np.sum((P2 - P2.mean(1, keepdims=True)) ** 2, axis=2), axis=1)
    scale2 = np.where(scale2 > 0, scale2, 1.0)[:, None, None]
    out = np.empty((p, k - 2, 3), dtype=np.int64)

    def degenerate(bad):
        q = polys[np.flatnonzero(bad)]
        return MeshError(f"polygon {q[0]} is degenerate (zero area) or folds onto itself",
                         kind="polygon", indices=q)

    for step in range(k - 2):
        A, B, C = P2[rows, prv], P2, P2[rows, nxt]                  # (p, k, 2)
        u, w = B - A, C - B
        cross = u[..., 0] * w[..., 1] - u[..., 1] * w[..., 0]
        l2 = np.stack([np.sum(u * u, -1), np.sum(w * w, -1), np.sum((C - A) ** 2, -1)])
        convex = alive & (cross > AREA_TOL * l2.max(axis=0))
        if step < k - 3:
            X = P2[:, None, :, :]                                    # (p, 1, k, 2) points

            def side(O, D):
                Y = X - O[:, :, None, :]
                return D[..., None, 0] * Y[..., 1] - D[..., None, 1] * Y[..., 0]

            tol = -AREA_TOL * scale2
            inside = (side(B, C - B) >= tol) & (side(C, A - C) >= tol) & (side(A, B - A) >= tol)
            same = np.zeros_like(inside)
            for O in (A, B, C):
                same |= np.sum((X - O[:, :, None, :]) ** 2, axis=-1) <= 1e-24 * scale2
            blocked = np.any(inside & ~same & alive[:, None, :], axis=2)
            ear = convex & ~blocked
            none = ~ear.any(axis=1)
            ear[none] = convex[none]                # self-touching input: still no zero area
        else:
            ear = convex                            # the last triangle
        if not ear.any(axis=1).all():
            raise degenerate(~ear.any(axis=1))
        quality = np.where(ear, cross / l2.sum(axis=0), -np.inf)
        j = np.argmax(quality, axis=1)
        r = np.arange(p)
        pj, nj = prv[r, j], nxt[r, j]
        out[:, step] = np.stack([pj, j, nj], axis=1)
        alive[r, j] = False
        nxt[r, pj] = nj
        prv[r, nj] = pj
    return out


def triangulate(V, corner_verts, loop_start, loop_total):
    """Triangulate a polygon mesh and map each triangle to its polygon.

    Parameters
    ----------
    V : (n, 3) float64            vertex positions, scene units
    corner_verts : (c,) int       vertex of each polygon corner (Blender's ``corner_verts``
                                  / ``loops.vertex_index``), counter-clockwise per polygon
    loop_start, loop_total : (p,) int   first corner and corner count of each polygon

    Returns
    -------
    F : (t,) × 3 int64       triangles, t = Σ (loop_total − 2), oriented as their polygons
    tri_poly : (t,) int64    polygon of each triangle (ascending)

    Raises
    ------
    MeshError (``kind="polygon"``, ``indices`` = the polygon) for polygons with fewer than 3
    corners, out-of-range vertices, or an n-gon without area. A triangle or quad without
    area is triangulated anyway and left to :func:`core.mesh.validate_mesh`, which names
    the polygon given ``face_polygons=tri_poly``.
    """
    V, cv, ls, lt = _check(V, corner_verts, loop_start, loop_total)
    tris, owner = [], []
    for k in np.unique(lt):
        sel = np.flatnonzero(lt == k)
        R = _ring(cv, ls[sel], int(k))                    # (p, k)
        if k == 3:
            tris.append(R)
            owner.append(sel)
        elif k == 4:
            N, _ = _newell(V[R])
            a, b, c, d = R.T
            first = _tri_ok(V, a, b, c, N) & _tri_ok(V, a, c, d, N)
            use13 = ~first
            f = np.flatnonzero(use13)                   # only the few quads that need it
            use13[f] = _tri_ok(V, b[f], c[f], d[f], N[f]) & _tri_ok(V, b[f], d[f], a[f], N[f])
            T1 = np.where(use13[:, None], np.stack([b, c, d], 1), np.stack([a, b, c], 1))
            T2 = np.where(use13[:, None], np.stack([b, d, a], 1), np.stack([a, c, d], 1))
            tris.append(np.stack([T1, T2], 1).reshape(-1, 3))
            owner.append(np.repeat(sel, 2))
        else:
            P = V[R]
            N, nn = _newell(P)
            flat = np.flatnonzero(nn == 0)
            if flat.size:
                raise MeshError(f"polygon {sel[flat[0]]} is degenerate (zero area)",
                                kind="polygon", indices=sel[flat])
            # in-plane basis (u, w) with u × w = N: counter-clockwise stays counter-clockwise
            t = np.eye(3)[np.argmin(np.abs(N), axis=1)]
            u = np.cross(N, t)
            u /= np.linalg.norm(u, axis=1, keepdims=True)
            w = np.cross(N, u)
            Q = P - P.mean(axis=1, keepdims=True)
            P2 = np.stack([np.einsum("pkj,pj->pk", Q, u), np.einsum("pkj,pj->pk", Q, w)], -1)
            loc = _ear_clip(P2, sel)                                     # (p, k − 2, 3)
            tris.append(np.take_along_axis(R[:, None, :], loc, axis=2).reshape(-1, 3))
            owner.append(np.repeat(sel, int(k) - 2))
    F = np.concatenate(tris).astype(np.int64)
    tri_poly = np.concatenate(owner).astype(np.int64)
    if tri_poly.size > 1 and np.any(tri_poly[1:] < tri_poly[:-1]):
        order = np.argsort(tri_poly, kind="stable")
        F, tri_poly = F[order], tri_poly[order]
    return F, tri_poly


class CleanResult(NamedTuple):
    """Output of :func:`clean_vertices`.

    V : (n', 3) float64                  kept vertex positions
    corner_verts, loop_start, loop_total : the polygons on the kept vertices
    vertex_map : (n,) int64              new index of each old vertex (−1: loose, removed)
    loose : (k,) int64                   old indices of the vertices in no polygon
    duplicates : (d, 2) int64            (old vertex, old vertex it was merged into)
    dropped_polygons : (q,) int64        old polygons left with < 3 corners by the merge
    """
    V: np.ndarray
    corner_verts: np.ndarray
    loop_start: np.ndarray
    loop_total: np.ndarray
    vertex_map: np.ndarray
    loose: np.ndarray
    duplicates: np.ndarray
    dropped_polygons: np.ndarray


def clean_vertices(V, corner_verts, loop_start, loop_total, merge_distance=0.0,
                   remove_loose=True):
    """Report and remove loose vertices and merge duplicate ones (the add-on's "clean" offer).

    Parameters
    ----------
    V : (n, 3) float64; corner_verts, loop_start, loop_total : polygons as in :func:`triangulate`
    merge_distance : float >= 0   vertices closer than this (scene units) are merged into the
        lowest index of their cluster; 0 merges exactly coincident positions only
    remove_loose : bool   drop the vertices no polygon uses

    Returns
    -------
    CleanResult; within each polygon, consecutive corners that became the same vertex are
    collapsed, and polygons left with fewer than 3 corners are dropped (reported).
    Nothing is modified in place.
    """
    V, cv, ls, lt = _check(V, corner_verts, loop_start, loop_total)
    if not np.isfinite(merge_distance) or merge_distance < 0:
        raise MeshError(f"merge_distance: expected a number >= 0, got {merge_distance}")
    n = V.shape[0]
    if merge_distance > 0:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components
        from scipy.spatial import cKDTree
        pairs = cKDTree(V).query_pairs(float(merge_distance), output_type="ndarray")
        G = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        _, lab = connected_components(G.tocsr(), directed=False)
        rep = np.full(lab.max() + 1, n, dtype=np.int64)
        np.minimum.at(rep, lab, np.arange(n))
        target = rep[lab]
    else:
        _, first, inv = np.unique(V, axis=0, return_index=True, return_inverse=True)
        target = first[inv.reshape(-1)].astype(np.int64)
    dup = np.flatnonzero(target != np.arange(n))
    duplicates = np.stack([dup, target[dup]], 1).astype(np.int64)
    p = ls.size
    cstart = np.r_[0, np.cumsum(lt)[:-1]]
    order = np.repeat(ls, lt) + np.arange(int(lt.sum())) - np.repeat(cstart, lt)
    poly_of = np.repeat(np.arange(p), lt)
    c = target[cv[order]]                                 # corners in polygon order
    nxt = np.arange(c.size) + 1
    nxt[cstart + lt - 1] = cstart                         # cyclic successor in the polygon
    keep_c = c != c[nxt]
    new_total = np.bincount(poly_of[keep_c], minlength=p)
    good = new_total >= 3
    kept_corners = c[keep_c & good[poly_of]]
    used = np.zeros(n, dtype=bool)
    used[kept_corners] = True
    alive = (target == np.arange(n)) & (used | (not remove_loose))
    loose = np.flatnonzero(~np.isin(np.arange(n), cv))    # no polygon at all, before merging
    vmap = np.full(n, -1, dtype=np.int64)
    vmap[alive] = np.arange(int(alive.sum()))
    vertex_map = vmap[target]
    total = new_total[good]
    return CleanResult(V[alive], vmap[kept_corners],
                       np.r_[0, np.cumsum(total)[:-1]].astype(np.int64), total.astype(np.int64),
                       vertex_map, loose.astype(np.int64), duplicates,
                       np.flatnonzero(~good).astype(np.int64))
