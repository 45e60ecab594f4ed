"""Mesh problems the artist can act on: select the elements a
:class:`core.errors.MeshError` names, and remove loose / merge duplicate vertices.

:func:`cwf_addon.mesh.bridge.wrinkle_mesh` remembers the last refused mesh of an object
(:func:`cwf_addon.mesh.bridge.last_problem`): its kind ('vertex', 'edge' as vertex pairs,
'polygon') and Blender's indices. :func:`select_problem` selects them like *Select
Non-Manifold* does; :func:`clean_mesh` is the offer made for loose and duplicate vertices.
Both work on the base mesh (what Edit Mode shows) in Object Mode; the operators
(:mod:`operators.mesh`) switch modes around them.
"""
from __future__ import annotations

import numpy as np

from ... import core
from . import bridge

SELECT_MODES = {"vertex": (True, False, False), "edge": (False, True, False),
                "polygon": (False, False, True)}


def _edge_index(me, pairs):
    """Blender edge indices of (k, 2) vertex pairs (pairs that are no edge are skipped)."""
    ne, n = len(me.edges), len(me.vertices)
    ev = np.empty(2 * ne, dtype=np.int32)
    me.edges.foreach_get("vertices", ev)
    ev = np.sort(ev.reshape(ne, 2).astype(np.int64), axis=1)
    p = np.sort(np.asarray(pairs, dtype=np.int64).reshape(-1, 2), axis=1)
    return np.flatnonzero(np.isin(ev[:, 0] * n + ev[:, 1], p[:, 0] * n + p[:, 1]))


def problem_selection(me, kind, indices):
    """(vertex, edge, polygon) boolean masks that select the problem elements of ``kind``
    (with the vertices of the chosen edges / polygons, as Edit Mode selects them)."""
    nv, ne, npoly = len(me.vertices), len(me.edges), len(me.polygons)
    vs, es, ps = np.zeros(nv, bool), np.zeros(ne, bool), np.zeros(npoly, bool)
    idx = np.asarray(indices, dtype=np.int64)
    if kind == "vertex":
        idx = idx[(idx >= 0) & (idx < nv)]
        vs[idx] = True
    elif kind == "edge":
        e = _edge_index(me, idx)
        es[e] = True
        ev = np.empty(2 * ne, dtype=np.int32)
        me.edges.foreach_get("vertices", ev)
        vs[ev.reshape(ne, 2)[e].ravel()] = True
    elif kind == "polygon":
        idx = idx[(idx >= 0) & (idx < npoly)]
        ps[idx] = True
        start, total, cv = bridge.mesh_corners(me)
        mine = np.repeat(ps, total)
        vs[cv[mine]] = True
        ce = np.empty(len(me.loops), dtype=np.int32)
        me.loops.foreach_get("edge_index", ce)
        es[ce[mine]] = True
    else:
        raise core.CWFError(f"kind: expected 'vertex', 'edge' or 'polygon', got {kind!r}")
    return vs, es, ps


def select_problem(obj):
    """Select (Object Mode data) the elements of the object's last mesh problem; returns
    (kind, count). Refused when there is none or it is in the mesh the modifiers make."""
    p = bridge.last_problem(obj)
    if p is None:
        try:
            bridge.wrinkle_mesh(obj)
        except core.CWFError:
            p = bridge.last_problem(obj)
        if p is None:
            raise core.CWFError(f"object '{obj.name}': no problem elements to select (the "
                                 "mesh is accepted)")
    if not p.on_base:
        raise core.CWFError(f"object '{obj.name}': the problem is in the mesh its modifiers "
                             "make, not in the base mesh; apply the modifiers to see it")
    me = obj.data
    vs, es, ps = problem_selection(me, p.kind, p.indices)
    me.vertices.foreach_set("select", vs)
    me.edges.foreach_set("select", es)
    me.polygons.foreach_set("select", ps)
    me.update()
    count = int({"vertex": vs, "edge": es, "polygon": ps}[p.kind].sum())
    return p.kind, count


def clean_mesh(obj, merge_distance=1e-6, remove_loose=True):
    """Remove the base mesh's loose vertices (in no face) and merge vertices closer than
    ``merge_distance`` (scene units); UVs and attributes stay (bmesh). Returns
    (n loose removed, n merged)."""
    import bmesh
    if not np.isfinite(merge_distance) or merge_distance < 0:
        raise core.CWFError(f"merge_distance: expected a distance >= 0, got {merge_distance}")
    me = obj.data
    n0 = len(me.vertices)
    _, _, cv = bridge.mesh_corners(me)
    loose = np.flatnonzero(np.bincount(cv, minlength=n0) == 0) if remove_loose else []
    bm = bmesh.new()
    try:
        bm.from_mesh(me)
        bm.verts.ensure_lookup_table()
        if len(loose):
            bmesh.ops.delete(bm, geom=[bm.verts[int(i)] for i in loose], context='VERTS')
        n1 = len(bm.verts)
        bmesh.ops.remove_doubles(bm, verts=list(bm.verts), dist=float(merge_distance))
        merged = n1 - len(bm.verts)
        bm.to_mesh(me)
    finally:
        bm.free()
    me.update()
    return len(loose), merged
