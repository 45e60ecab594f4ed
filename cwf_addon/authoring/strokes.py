"""Strokes on an object: drawn crest and flow lines as design input of Designed keyframes.

A layer's strokes (``obj.cwf.layers[i].strokes``; :class:`~cwf_addon.data.
stroke_props.CWFStroke`) are the strokes the *next* Designed keyframe uses, as the region
sliders are for Edit keyframes: :func:`add_keyframe_strokes` copies them onto the keyframe
(``item.strokes``) when it is designed, so each Designed keyframe keeps the layout it was
drawn with and the bake's space-time solve moves the wrinkles from one layout to the next.
A stroke linked to a Curve or Grease Pencil object is re-read from it as evaluated at the
keyframe's frame (an animated curve gives a moving stroke); :func:`refresh` re-reads them all
and re-designs the keyframes that use them.

Points are bound to the wrinkle mesh's triangles (face + barycentric arrays on the item,
projected onto the surface at the frame they are read at, so a stroke drawn on a posed base
follows it), and designed with :mod:`core.stroke_design`. Every function reads and computes
first and writes after success.
"""
from __future__ import annotations

import numpy as np

from ... import core
from ...core import stroke_design, strokes as core_strokes
from ..data import storage
from ..data.layers import check_index
from ..mesh import bridge
from ..viewport import picking
from . import sources, stroke_input
from .fold_bound import bound_made, set_bound

__all__ = ["add_stroke", "add_strokes_from_object", "add_strokes_from_annotations",
           "remove_stroke", "layer_strokes", "keyframe_strokes", "design", "refresh",
           "stroke_lines", "read_stroke"]

_COPIED = ("name", "role", "wavelength", "amplitude", "width", "closed", "source_object",
           "spline", "fingerprint")


# ---------------------------------------------------------------- storage
def _write(item, stroke, mesh):
    for key in ("_face", "_bary"):
        if key in item.keys():
            del item[key]          # a new length over an old array: delete first (storage.py)
    item["_face"] = np.asarray(stroke.face, dtype=np.int32)
    item["_bary"] = np.asarray(stroke.bary, dtype=np.float64).reshape(-1)
    item.fingerprint = mesh.fingerprint


def read_stroke(obj, item, mesh):
    """The ``core.strokes.Stroke`` stored on ``item``, validated against ``mesh``."""
    where = f"object '{obj.name}': stroke '{item.name}'"
    if item.fingerprint != mesh.fingerprint:
        raise core.TopologyMismatchError(f"{where} was drawn on a different mesh topology; "
                                         "draw it again or restore the mesh")
    for key, codes in (("_face", ("i",)), ("_bary", ("d", "f"))):
        if key not in item.keys() or getattr(item[key], "typecode", None) not in codes:
            raise core.CWFError(f"{where}: its points are missing or damaged (array {key}); "
                                "draw it again")
    face = np.array(item["_face"], dtype=np.int64)
    bary = np.array(item["_bary"], dtype=np.float64)
    if bary.size != 3 * face.size:
        raise core.CWFError(f"{where}: its points are damaged ({face.size} faces, "
                            f"{bary.size} barycentric values); draw it again")
    s = core_strokes.Stroke(face, bary.reshape(-1, 3), item.wavelength, item.amplitude,
                            item.width, item.role, bool(item.closed), item.name)
    core_strokes.check_stroke(mesh, s, f"{where}: ")
    return s


def _copy(dst, src):
    for name in _COPIED:
        setattr(dst, name, getattr(src, name))
    for key in ("_face", "_bary"):
        if key in dst.keys():
            del dst[key]
        if key in src.keys():
            dst[key] = src[key]


# ---------------------------------------------------------------- binding points
def _surface(obj, mesh, depsgraph):
    """The mesh with its positions at the depsgraph's frame (a posed base), else at rest."""
    if depsgraph is None:
        return mesh
    try:
        V = bridge.evaluated_positions(obj, depsgraph,
                                       bridge.wrinkle_info(obj, mesh).corner_vertex)
    except core.CWFError:
        return mesh
    return mesh if np.array_equal(V, mesh.V) else mesh.with_positions(V)


def _to_object(obj, P, depsgraph=None):
    """World-space points (k, 3) → ``obj``'s space (its evaluated transform)."""
    ob = obj.evaluated_get(depsgraph) if depsgraph is not None else obj
    M = np.linalg.inv(np.array(ob.matrix_world, dtype=np.float64))
    return np.asarray(P, dtype=np.float64) @ M[:3, :3].T + M[:3, 3]


def _values(layer, wavelength, amplitude, width, role):
    s = layer
    lam = s.wavelength if wavelength is None else wavelength
    amp = s.amplitude if amplitude is None else amplitude
    w = 3.0 * lam if width is None else width
    for name, v in (("wavelength", lam), ("amplitude", amp), ("width", w)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) \
                or v <= 0:
            raise core.CWFError(f"{name}: expected a number > 0 (scene units), got {v!r}")
    if role not in core_strokes.ROLES:
        raise core.CWFError(f"role: expected 'CREST' or 'FLOW', got {role!r}")
    return float(lam), float(amp), float(w), role


def _bind(mesh, surface, P, values, closed, name):
    lam, amp, w, role = values
    s = core_strokes.stroke_from_points(surface, P, lam, amp, w, role, closed, name=name)
    core_strokes.check_stroke(mesh, s)
    return s


def _append(layer, mesh, bound, link=None):
    """Write bound strokes [(Stroke, spline)] as new items of ``layer``; returns the first
    new index."""
    s = layer
    first = len(s.strokes)
    for stroke, spline in bound:
        item = s.strokes.add()
        item.name = stroke.name
        item.role, item.wavelength, item.amplitude = stroke.role, stroke.wavelength, \
            stroke.amplitude
        item.width, item.closed = stroke.width, stroke.closed
        item.source_object, item.spline = link, int(spline)
        _write(item, stroke, mesh)
    s.active_stroke = len(s.strokes) - 1
    return first


def add_stroke(obj, points, role='CREST', wavelength=None, amplitude=None, width=None,
               closed=False, name=None, mesh=None, layer=None):
    """Add a stroke through object-space ``points`` (k, 3), k >= 2, projected onto the
    surface; returns its index. Wavelength and amplitude default to the layer's, the width
    to 3 wavelengths. Refused (nothing changes) for fewer than 2 points or points farther
    from the surface than 5 % of the object's size (the message names the distance).
    ``layer``: the layer that gets it (None: the active one)."""
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    layer = storage.layer_of(obj, layer)
    values = _values(layer, wavelength, amplitude, width, role)
    name = name or f"Stroke {len(layer.strokes) + 1}"
    stroke = _bind(mesh, mesh, np.asarray(points, dtype=np.float64), values, closed, name)
    return _append(layer, mesh, [(stroke, 0)])


def _read_linked(obj, mesh, ob, frame, scene):
    """([(points (k, 3) in ``obj``'s space, closed)], the surface to bind them on) of the
    Curve or Grease Pencil object ``ob`` as evaluated at ``frame``."""
    def read(dg):
        lines = stroke_input.object_polylines(ob, frame, dg)
        surf = _surface(obj, mesh, dg)
        return [(_to_object(obj, P, dg), c) for P, c in lines], surf
    return stroke_input.read_at_frame(scene, frame, read)


def add_strokes_from_object(obj, source, role='CREST', wavelength=None, amplitude=None,
                            width=None, scene=None, mesh=None, layer=None):
    """One stroke per spline (Curve) or stroke (Grease Pencil) of ``source`` as evaluated at
    the current frame, linked to it; returns the index of the first."""
    import bpy
    scene = scene or bpy.context.scene
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    layer = storage.layer_of(obj, layer)
    values = _values(layer, wavelength, amplitude, width, role)
    lines, surf = _read_linked(obj, mesh, source, scene.frame_current, scene)
    if not lines:
        raise core.CWFError(f"object '{source.name}': has no spline or stroke at frame "
                            f"{scene.frame_current}")
    bound = []
    for i, (P, closed) in enumerate(lines):
        try:
            bound.append((_bind(mesh, surf, P, values, closed, f"{source.name}.{i}"), i))
        except core.CWFError as err:
            raise core.CWFError(f"object '{source.name}' spline {i}: {err}") from None
    return _append(layer, mesh, bound, link=source)


def add_strokes_from_annotations(obj, role='CREST', wavelength=None, amplitude=None,
                                 width=None, scene=None, mesh=None, layer=None):
    """One stroke per annotation stroke of the current frame; returns the first index."""
    import bpy
    scene = scene or bpy.context.scene
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    layer = storage.layer_of(obj, layer)
    values = _values(layer, wavelength, amplitude, width, role)
    lines = stroke_input.annotation_polylines(scene)
    if not lines:
        raise core.CWFError(f"no annotation stroke at frame {scene.frame_current}: draw one "
                            "with the Annotate tool, or pick a Curve or Grease Pencil object")
    dg = bpy.context.evaluated_depsgraph_get()
    surf = _surface(obj, mesh, dg)
    bound = []
    for i, (P, closed) in enumerate(lines):
        try:
            bound.append((_bind(mesh, surf, _to_object(obj, P, dg), values, closed,
                                f"Annotation {i + 1}"), i))
        except core.CWFError as err:
            raise core.CWFError(f"annotation stroke {i + 1}: {err}") from None
    return _append(layer, mesh, bound)


def remove_stroke(obj, index, layer=None):
    """Remove the layer's stroke ``index`` (the keyframes keep their own copies)."""
    s = storage.layer_of(obj, layer)
    check_index(s.strokes, index, "stroke")
    s.strokes.remove(index)
    s.active_stroke = min(s.active_stroke, max(len(s.strokes) - 1, 0))


# ---------------------------------------------------------------- reading at a frame
def _strokes_at(obj, items, mesh, frame, scene):
    """[(item, Stroke)] of stroke items at ``frame``: linked ones re-read from their object
    (the same spline), the others as stored."""
    out, cache = [], {}
    for item in items:
        ob = item.source_object
        if ob is None:
            out.append((item, read_stroke(obj, item, mesh)))
            continue
        if ob.name not in cache:
            cache[ob.name] = _read_linked(obj, mesh, ob, frame, scene)
        lines, surf = cache[ob.name]
        if item.spline >= len(lines):
            raise core.CWFError(f"stroke '{item.name}': object '{ob.name}' has no spline "
                                f"{item.spline} at frame {frame}")
        P, closed = lines[item.spline]
        try:
            s = _bind(mesh, surf, P, (item.wavelength, item.amplitude, item.width, item.role),
                      closed, item.name)
        except core.CWFError as err:
            raise core.CWFError(f"stroke '{item.name}' at frame {frame}: {err}") from None
        out.append((item, s))
    return out


def layer_strokes(obj, mesh, frame=None, scene=None, layer=None):
    """[(item, Stroke)] of the layer's strokes at ``frame`` (default: as stored)."""
    items = list(storage.layer_of(obj, layer).strokes)
    if frame is None:
        return [(it, read_stroke(obj, it, mesh)) for it in items]
    import bpy
    return _strokes_at(obj, items, mesh, int(frame), scene or bpy.context.scene)


def keyframe_strokes(obj, kf_item, mesh):
    """The strokes a Designed keyframe remembers ([Stroke], as stored on it)."""
    return [read_stroke(obj, it, mesh) for it in kf_item.strokes]


def copy_strokes(dst_kf, src_kf):
    """Copy the strokes a keyframe item remembers onto another keyframe item."""
    dst_kf.strokes.clear()
    for it in src_kf.strokes:
        _copy(dst_kf.strokes.add(), it)


def remember(kf_item, pairs, mesh):
    """Store [(item, Stroke)] on the keyframe item (its values and the points at its frame);
    an empty list clears them."""
    kf_item.strokes.clear()
    for src, stroke in pairs:
        dst = kf_item.strokes.add()
        _copy(dst, src)
        _write(dst, stroke, mesh)


# ---------------------------------------------------------------- design
def design(obj, mesh, strokes, layer=None, with_note=False, frame=None):
    """``core.cwf.CWF`` designed from ``strokes`` ([Stroke], at least one) and the sources
    of ``layer`` (``core.stroke_design``; the solvers cached per mesh); with ``with_note``
    the pair (cwf, :func:`report_note` of the design). A drawn line has no orientation:
    with ``frame``, the field is oriented as the layer's nearest other keyframe
    (:func:`neighbour_omega`), so consecutive drawn keyframes turn the short way."""
    from ..bake import cache
    src = [core.Source(wavelength=picking.wavelength_of(d["vector"]),
                       amplitude=d["amplitude"], distance=float(d["radius"]),
                       face=d["triangle"], bary=tuple(float(b) for b in d["bary"]),
                       direction=tuple(float(x) for x in d["vector"]))
           for d in sources.core_sources(obj, mesh, layer)]
    key = (mesh.fingerprint, 0, ("stroke designer", cache.positions_digest(mesh.V)))
    des = cache.get(key, lambda: stroke_design.StrokeDesigner(mesh))
    ref = None if frame is None else neighbour_omega(obj, mesh, layer, frame)
    cwf, report = des.design(strokes, src, reference=ref)[:2]
    return (cwf, report_note(report)) if with_note else cwf


def neighbour_omega(obj, mesh, layer, frame):
    """ω (e,) of the keyframe of ``layer`` nearest before ``frame`` (else after it; the
    keyframe at ``frame`` itself excluded), or None without one (or one on another mesh)."""
    items = [k for k in storage.layer_of(obj, layer).keyframes if k.frame != int(frame)]
    if not items:
        return None
    before = [k for k in items if k.frame < int(frame)]
    item = max(before, key=lambda k: k.frame) if before else min(items, key=lambda k: k.frame)
    try:
        return np.asarray(storage.get_keyframe_arrays(obj, item, mesh=mesh).omega)
    except core.CWFError:
        return None


def report_note(report):
    """One line for an artist from a ``core.stroke_design.StrokeReport``: the strokes, the
    singularities they force (with the first few positions, scene units)."""
    note = report.summary()
    pts = np.asarray(report.singular_points, float).reshape(-1, 3)[:3]
    if len(pts):
        where = "; ".join("(" + ", ".join(f"{x:.2f}" for x in p) + ")" for p in pts)
        note += f" at {where}" + (" …" if len(report.singular_faces) > 3 else "")
    return note


def refresh(obj, scene=None, mesh=None):
    """Re-read every linked stroke of every layer: the layers' at the current frame, each
    Designed keyframe's at the keyframe's frame, and re-design those keyframes. Returns the
    frames re-designed. Computes everything before writing."""
    import bpy
    scene = scene or bpy.context.scene
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    storage.settings(obj)                                  # a mesh object, with a layer
    drawn, todo = [], []
    for s in obj.cwf.layers:
        drawn += _strokes_at(obj, [it for it in s.strokes if it.source_object is not None],
                             mesh, scene.frame_current, scene)
        for kf in s.keyframes:
            if kf.kind != 'DESIGNED' or not any(it.source_object for it in kf.strokes):
                continue
            pairs = _strokes_at(obj, list(kf.strokes), mesh, kf.frame, scene)
            cwf, bound = bound_made(mesh, design(obj, mesh, [p[1] for p in pairs], s,
                                                 frame=kf.frame), s)
            todo.append((kf, pairs, cwf, bound))
    for item, stroke in drawn:
        _write(item, stroke, mesh)
    for kf, pairs, cwf, bound in todo:
        for dst, (_, stroke) in zip(kf.strokes, pairs):
            _write(dst, stroke, mesh)
        storage.set_keyframe_arrays(obj, kf, cwf, mesh=mesh)
        set_bound(kf, *bound)
    return [kf.frame for kf, *_ in todo]


# ---------------------------------------------------------------- drawing
def stroke_lines(obj, mesh=None, layer=None):
    """(2q, 3) float32 world-space segment end points of the layer's strokes (GPU 'LINES'),
    and (q,) int the stroke of each segment; strokes that fail to read are skipped."""
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    M = np.array(obj.matrix_world, dtype=np.float64)
    segs, owner = [], []
    for i, item in enumerate(storage.layer_of(obj, layer).strokes):
        try:
            P = core_strokes.stroke_points(mesh, read_stroke(obj, item, mesh))
        except core.CWFError:
            continue
        if item.closed:
            P = np.vstack([P, P[:1]])
        P = P @ M[:3, :3].T + M[:3, 3]
        segs.append(np.stack([P[:-1], P[1:]], 1).reshape(-1, 3))
        owner.append(np.full(len(P) - 1, i))
    if not segs:
        return np.zeros((0, 3), np.float32), np.zeros(0, np.int64)
    return np.concatenate(segs).astype(np.float32), np.concatenate(owner)
