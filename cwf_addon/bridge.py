"""Blender mesh data <-> numpy arrays (STYLE.md 2.8). The only module that reads geometry.

Conversions use ``foreach_get``/``foreach_set`` on preallocated arrays: float32 for
Blender's buffers, float64/int64 for the core. Polygons are triangulated by a fan from
their first corner (deterministic from the topology alone, so the fingerprint does not
change when the mesh deforms); polygon p's triangles are consecutive and ``tri_poly[t] = p``.
"""
from __future__ import annotations

import contextlib

import numpy as np

from . import _core


def _mesh_of(obj_or_mesh):
    import bpy
    if isinstance(obj_or_mesh, bpy.types.Object):
        if obj_or_mesh.type != 'MESH':
            raise _core.CWFError(f"object '{obj_or_mesh.name}': expected a mesh object, "
                                 f"got {obj_or_mesh.type}")
        return obj_or_mesh.data
    return obj_or_mesh


def mesh_positions(mesh):
    """(n, 3) float64 vertex positions of a ``bpy.types.Mesh``."""
    n = len(mesh.vertices)
    buf = np.empty(n * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", buf)
    return buf.reshape(n, 3).astype(np.float64)


def mesh_corners(mesh):
    """(loop_start (p,), loop_total (p,), corner_vertex (L,)) int64 arrays."""
    p, nl = len(mesh.polygons), len(mesh.loops)
    start = np.empty(p, dtype=np.int32)
    total = np.empty(p, dtype=np.int32)
    cv = np.empty(nl, dtype=np.int32)
    mesh.polygons.foreach_get("loop_start", start)
    mesh.polygons.foreach_get("loop_total", total)
    mesh.loops.foreach_get("vertex_index", cv)
    return start.astype(np.int64), total.astype(np.int64), cv.astype(np.int64)


def fan_triangles(start, total, cv):
    """Fan triangulation of polygons: (F (m, 3) int64, tri_poly (m,) int64)."""
    ntri = np.maximum(total - 2, 0)
    tri_poly = np.repeat(np.arange(start.size, dtype=np.int64), ntri)
    first = np.repeat(np.cumsum(ntri) - ntri, ntri)
    k = np.arange(tri_poly.size, dtype=np.int64) - first
    s = start[tri_poly]
    F = np.stack([cv[s], cv[s + k + 1], cv[s + k + 2]], axis=1)
    return F, tri_poly


def mesh_to_arrays(obj_or_mesh):
    """Rest geometry of a mesh object (or a ``bpy.types.Mesh``).

    Returns
    -------
    V : (n, 3) float64   vertex positions, object space
    F : (m, 3) int64     fan-triangulated faces
    """
    mesh = _mesh_of(obj_or_mesh)
    F, _ = fan_triangles(*mesh_corners(mesh))
    return mesh_positions(mesh), F


def triangle_polygons(obj_or_mesh):
    """(m,) int64: the polygon of each fan triangle of :func:`mesh_to_arrays`."""
    return fan_triangles(*mesh_corners(_mesh_of(obj_or_mesh)))[1]


def mesh_to_trimesh(obj_or_mesh):
    """A validated ``core.TriMesh`` of the rest mesh; the error names the object."""
    mesh = _mesh_of(obj_or_mesh)
    V, F = mesh_to_arrays(mesh)
    if F.shape[0] == 0:
        raise _core.CWFError(f"mesh '{mesh.name}': has no faces")
    try:
        return _core.TriMesh(V, F)
    except _core.CWFError as err:
        raise type(err)(f"mesh '{mesh.name}': {err}") from None


def evaluated_positions(obj, depsgraph, corner_vertex=None):
    """(n, 3) float64 positions of the evaluated (deformed) mesh at the depsgraph's frame.

    Raises TopologyMismatchError when modifiers change the vertex count or the corners
    (compared with ``corner_vertex`` of the rest mesh when given)."""
    ob_eval = obj.evaluated_get(depsgraph)
    me = ob_eval.to_mesh()
    try:
        n_rest = len(obj.data.vertices)
        if len(me.vertices) != n_rest:
            raise _core.TopologyMismatchError(
                f"object '{obj.name}': its modifiers change the vertex count "
                f"({n_rest} -> {len(me.vertices)}); only deforming modifiers "
                "(armature, shape keys, ...) can be baked on")
        if corner_vertex is not None:
            cv = np.empty(len(me.loops), dtype=np.int32)
            me.loops.foreach_get("vertex_index", cv)
            if cv.size != corner_vertex.size or not np.array_equal(cv, corner_vertex):
                raise _core.TopologyMismatchError(
                    f"object '{obj.name}': its modifiers change the faces; only deforming "
                    "modifiers can be baked on")
        return mesh_positions(me)
    finally:
        ob_eval.to_mesh_clear()


# Modifiers that only move vertices (keep the topology).
DEFORM_MODIFIERS = frozenset((
    'ARMATURE', 'CAST', 'CLOTH', 'CORRECTIVE_SMOOTH', 'CURVE', 'DISPLACE', 'HOOK',
    'LAPLACIANDEFORM', 'LAPLACIANSMOOTH', 'LATTICE', 'MESH_CACHE', 'MESH_DEFORM',
    'MESH_SEQUENCE_CACHE', 'SHRINKWRAP', 'SIMPLE_DEFORM', 'SMOOTH', 'SOFT_BODY',
    'SURFACE_DEFORM', 'WARP', 'WAVE', 'VOLUME_DISPLACE', 'GREASE_PENCIL_NOISE'))


def is_deforming(obj):
    """True when the evaluated mesh may move away from the rest mesh: shape keys, or an
    enabled modifier that only deforms (armature, lattice, …)."""
    if obj.data.shape_keys is not None and len(obj.data.shape_keys.key_blocks) > 1:
        return True
    return any(m.show_viewport and m.type in DEFORM_MODIFIERS for m in obj.modifiers)


@contextlib.contextmanager
def deform_only(obj):
    """Temporarily disable (viewport) the modifiers that change the topology (subdivision,
    …), so the evaluated mesh is the deformed base mesh; restored on exit."""
    off = [m for m in obj.modifiers if m.show_viewport and m.type not in DEFORM_MODIFIERS]
    for m in off:
        m.show_viewport = False
    try:
        yield off
    finally:
        for m in off:
            m.show_viewport = True


def vertex_group_weights(obj, name):
    """(n,) float64 weights of vertex group ``name`` (0 for unassigned vertices)."""
    vg = obj.vertex_groups.get(name)
    if vg is None:
        raise _core.CWFError(f"object '{obj.name}': no vertex group named '{name}'")
    n = len(obj.data.vertices)
    w = np.zeros(n, dtype=np.float64)
    idx = vg.index
    # Vertex groups have no foreach API; one pass over the deform layer via vertices.groups.
    for v in obj.data.vertices:
        for g in v.groups:
            if g.group == idx:
                w[v.index] = g.weight
                break
    return w


def set_vertex_group(obj, name, weights):
    """Create (or replace) vertex group ``name`` with (n,) weights; zero weights unassigned."""
    w = np.asarray(weights, dtype=np.float64)
    vg = obj.vertex_groups.get(name)
    if vg is not None:
        obj.vertex_groups.remove(vg)
    vg = obj.vertex_groups.new(name=name)
    for value in np.unique(w[w > 0]):
        vg.add(np.flatnonzero(w == value).tolist(), float(value), 'REPLACE')
    return vg


def new_mesh(name, V, F):
    """A new ``bpy.types.Mesh`` from (n, 3) positions and (m, 3) triangles."""
    import bpy
    V = np.ascontiguousarray(V, dtype=np.float32).reshape(-1, 3)
    F = np.ascontiguousarray(F, dtype=np.int32).reshape(-1, 3)
    me = bpy.data.meshes.new(name)
    me.vertices.add(V.shape[0])
    me.vertices.foreach_set("co", V.ravel())
    me.loops.add(F.size)
    me.loops.foreach_set("vertex_index", F.ravel())
    me.polygons.add(F.shape[0])
    me.polygons.foreach_set("loop_start", np.arange(0, F.size, 3, dtype=np.int32))
    me.update(calc_edges=True)
    me.validate(verbose=False)
    return me


def set_point_attribute(mesh, name, values):
    """Create (or replace) a FLOAT point attribute from (n,) values (stored float32)."""
    values = np.ascontiguousarray(values, dtype=np.float32).ravel()
    old = mesh.attributes.get(name)
    if old is not None:
        mesh.attributes.remove(old)
    attr = mesh.attributes.new(name=name, type='FLOAT', domain='POINT')
    attr.data.foreach_set("value", values)
    return attr


def get_point_attribute(mesh, name):
    """(n,) float64 values of a FLOAT point attribute."""
    attr = mesh.attributes.get(name)
    if attr is None:
        raise _core.CWFError(f"mesh '{mesh.name}': no attribute '{name}'")
    buf = np.empty(len(attr.data), dtype=np.float32)
    attr.data.foreach_get("value", buf)
    return buf.astype(np.float64)
