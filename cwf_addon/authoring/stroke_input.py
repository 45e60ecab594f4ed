"""Polylines for strokes from Blender data: Curve objects, Grease Pencil objects (the v2 API
of Blender 4.2, the v3 API of 4.3 and later) and the annotation tool's strokes.

Every reader returns a list of ``(points (k, 3) float64 world space, closed bool)``, one per
spline or stroke, as evaluated at the scene's current frame; :func:`read_at_frame` moves the
scene to a frame and back. Converting to the base object's space and binding to its surface
is :mod:`cwf_addon.authoring.strokes`' job.
"""
from __future__ import annotations

import numpy as np

from ... import core

__all__ = ["curve_polylines", "grease_pencil_polylines", "annotation_polylines",
           "object_polylines", "read_at_frame", "annotation_data"]


def _world(ob, P):
    M = np.array(ob.matrix_world, dtype=np.float64)
    P = np.asarray(P, dtype=np.float64).reshape(-1, 3)
    return P @ M[:3, :3].T + M[:3, 3]


def _bezier(spline):
    """Points of a Bezier spline: each segment sampled at resolution_u + 1 points."""
    from mathutils.geometry import interpolate_bezier
    bp = list(spline.bezier_points)
    res = max(int(spline.resolution_u), 1) + 1
    segs = list(zip(bp[:-1], bp[1:]))
    if spline.use_cyclic_u and len(bp) > 1:
        segs.append((bp[-1], bp[0]))
    out = []
    for a, b in segs:
        pts = interpolate_bezier(a.co, a.handle_right, b.handle_left, b.co, res)
        out.extend(tuple(p) for p in pts[:-1])
    if not spline.use_cyclic_u and bp:
        out.append(tuple(bp[-1].co))
    return np.asarray(out, dtype=np.float64).reshape(-1, 3)


def curve_polylines(ob, depsgraph=None):
    """Splines of a Curve object (evaluated if ``depsgraph`` is given), world space."""
    src = ob.evaluated_get(depsgraph) if depsgraph is not None else ob
    data = src.data if hasattr(getattr(src, "data", None), "splines") else ob.data
    out = []
    for sp in data.splines:
        if sp.type == 'BEZIER':
            P = _bezier(sp)
        else:
            P = np.array([tuple(p.co)[:3] for p in sp.points], dtype=np.float64).reshape(-1, 3)
        out.append((_world(src, P), bool(sp.use_cyclic_u)))
    return out


def _frame_at(layer, frame):
    """A legacy (v2 / annotation) layer's frame shown at ``frame``: the last one at or
    before it."""
    best = None
    for f in layer.frames:
        if f.frame_number <= frame and (best is None or f.frame_number > best.frame_number):
            best = f
    return best


def grease_pencil_polylines(ob, frame):
    """Strokes of a Grease Pencil object at ``frame`` (every visible layer), world space."""
    out = []
    for layer in ob.data.layers:
        if getattr(layer, "hide", False):
            continue
        if hasattr(layer, "get_frame_at"):                   # Grease Pencil v3 (4.3+)
            fr = layer.get_frame_at(int(frame))
            drawing = None if fr is None else fr.drawing
            for s in ([] if drawing is None else drawing.strokes):
                P = np.array([tuple(p.position) for p in s.points], dtype=np.float64)
                out.append((_world(ob, P), bool(s.cyclic)))
        else:                                                # Grease Pencil v2 (4.2)
            fr = _frame_at(layer, int(frame))
            for s in ([] if fr is None else fr.strokes):
                P = np.array([tuple(p.co) for p in s.points], dtype=np.float64)
                out.append((_world(ob, P), bool(getattr(s, "use_cyclic", False))))
    return out


def annotation_data(scene):
    """The scene's annotation data block (``scene.annotation`` in 5.x, ``scene.grease_pencil``
    in 4.x), or None."""
    for name in ("annotation", "grease_pencil"):
        if hasattr(scene, name):
            return getattr(scene, name)
    return None


def annotation_polylines(scene, frame=None):
    """Annotation strokes of ``scene`` shown at ``frame`` (default the current one), world
    space (annotations are drawn in world space)."""
    data = annotation_data(scene)
    if data is None:
        return []
    frame = scene.frame_current if frame is None else int(frame)
    out = []
    for layer in data.layers:
        if getattr(layer, "annotation_hide", False):
            continue
        fr = _frame_at(layer, frame)
        for s in ([] if fr is None else fr.strokes):
            P = np.array([tuple(p.co) for p in s.points], dtype=np.float64).reshape(-1, 3)
            out.append((P, False))
    return out


def object_polylines(ob, frame, depsgraph=None):
    """Polylines of a Curve or Grease Pencil object."""
    if ob.type == 'CURVE':
        return curve_polylines(ob, depsgraph)
    if ob.type in ('GPENCIL', 'GREASEPENCIL'):
        return grease_pencil_polylines(ob, frame)
    raise core.CWFError(f"object '{ob.name}': strokes come from a Curve or Grease Pencil "
                        f"object, got a {ob.type.title()} object")


def read_at_frame(scene, frame, read):
    """``read(depsgraph)`` with the scene at ``frame`` (restored afterwards, also on error)."""
    import bpy
    cur, sub = scene.frame_current, scene.frame_subframe
    try:
        if int(frame) != cur or sub:
            scene.frame_set(int(frame))
        return read(bpy.context.evaluated_depsgraph_get())
    finally:
        if scene.frame_current != cur or scene.frame_subframe != sub:
            scene.frame_set(cur, subframe=sub)
