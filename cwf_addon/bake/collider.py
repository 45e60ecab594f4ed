"""The collider of a bake (main thread): the evaluated surface of another mesh object per
baked frame, as points with outward normals in the wrinkled object's space, for
core.foldover.limit_inward (the wrinkles of a garment do not push into the body)."""
from __future__ import annotations

import numpy as np

from ... import core


def _surface_samples(me):
    """(points (p, 3), unit normals (p, 3)) of an evaluated mesh: its vertices with their
    normals and its triangles' centroids with the face normals (local coordinates)."""
    n = len(me.vertices)
    co = np.empty(3 * n, dtype=np.float64)
    me.vertices.foreach_get("co", co)
    co = co.reshape(n, 3)
    me.calc_loop_triangles()
    t = len(me.loop_triangles)
    tri = np.empty(3 * t, dtype=np.int64)
    me.loop_triangles.foreach_get("vertices", tri)
    tri = tri.reshape(t, 3)
    a, b, c = co[tri[:, 0]], co[tri[:, 1]], co[tri[:, 2]]
    fn = np.cross(b - a, c - a)
    vn = np.zeros_like(co)
    for k in range(3):
        np.add.at(vn, tri[:, k], fn)
    P = np.concatenate([co, (a + b + c) / 3.0])
    N = np.concatenate([vn, fn])
    L = np.linalg.norm(N, axis=1)
    keep = L > 0
    return P[keep], N[keep] / L[keep, None]


def collider_frames(obj, collider, scene, frames):
    """List of k (points, normals) of ``collider`` in ``obj``'s local space, one per frame
    of ``frames`` (the current frame is restored); equal frames share their arrays."""
    import bpy
    if collider is None:
        return None
    if collider.type != 'MESH' or collider == obj:
        raise core.CWFError(f"object '{obj.name}': collider '{collider.name}' must be "
                            f"another mesh object")
    cur, sub = scene.frame_current, scene.frame_subframe
    out, prev = [], None
    try:
        for f in frames:
            scene.frame_set(int(f))
            dg = bpy.context.evaluated_depsgraph_get()
            ev = collider.evaluated_get(dg)
            me = ev.to_mesh()
            try:
                P, N = _surface_samples(me)
            finally:
                ev.to_mesh_clear()
            if P.shape[0] == 0:
                raise core.CWFError(f"object '{obj.name}': collider '{collider.name}' has no "
                                    f"faces at frame {int(f)}")
            M = np.array(obj.evaluated_get(dg).matrix_world.inverted()
                         @ ev.matrix_world)
            A, t = M[:3, :3], M[:3, 3]
            P = P @ A.T + t
            N = N @ np.linalg.inv(A)                     # normals: the inverse transpose
            N /= np.linalg.norm(N, axis=1, keepdims=True)
            if prev is not None and np.array_equal(P, prev[0]) and np.array_equal(N, prev[1]):
                out.append(prev)
            else:
                prev = (P, N)
                out.append(prev)
    finally:
        scene.frame_set(cur, subframe=sub)
    return out
