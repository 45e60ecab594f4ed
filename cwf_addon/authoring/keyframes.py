"""Wrinkle keyframes: add, remove, duplicate and move them (always marker-synced), build
designed (§6.1) and edited (§6.2) keyframes, and collect the wrinkle keyframes a bake uses.

The arrays are stored by :mod:`cwf_addon.data.storage`; what a keyframe is made of follows
:mod:`cwf_addon.authoring.planners` (a ``DESIGNED``/``IMPORTED`` keyframe is a base, an ``EDIT``
keyframe the edit of the base before it with the regions' parameters at its frame). The
sources belong to the object: editing them re-designs the *active* keyframe if it is a
designed one (:func:`follow_sources`).

An ``EDIT`` keyframe keeps what the artist set: when it is added, each region's edit values
in force (rotate angle, frequency scale, amplitude scale) are recorded on the keyframe
(``item.edit_values``), so moving a region slider later changes only keyframes added later.
The recorded values are used unless the parameter is keyed (animated): a keyed parameter
takes the F-curve's value at the keyframe's frame (docs/authoring.md). Edit the
active keyframe's values in the Keyframes panel, or re-record the current sliders with
:func:`record_edit_values`. A keyframe without recorded values (saved before they were
recorded) uses the regions' current values. Every function reads and computes first and writes
after success, so an error leaves the scene untouched.
"""
from __future__ import annotations

import numpy as np

from ... import core
from . import regions, sources, strokes
from .fold_bound import bound_made, set_bound
from ..mesh import bridge
from ..data import storage
from ..data.layers import check_index
from .markers import scene_or_context, sync_markers
from .planners import EDIT_PARAMS, plan_wrinkle_keyframes


# ---------------------------------------------------------------- the keyframe list
def add_keyframe(obj, frame, cwf=None, kind=None, scene=None, mesh=None, replace=True,
                 layer=None, *, omega=None, amp=None, z=None):
    """Add (or replace) the keyframe at ``frame`` and sync the markers: the add-on's one
    ``add_keyframe`` (``cwf_addon.api.add_keyframe`` is this function; the arrays are stored
    by :func:`cwf_addon.data.storage.store_keyframe`).

    Parameters
    ----------
    cwf : core.cwf.CWF or None   the arrays to store (or give ``omega`` (e,) per edge in
        ``TriMesh.E`` order, ``amp`` (n,), ``z`` (n,) unit phase); kind defaults to
        'IMPORTED'. None computes them: kind 'DESIGNED' (the default) from the layer's
        sources (§6.1), 'EDIT' the edit of the previous base keyframe by the regions at
        ``frame`` (§6.2)
    kind : 'DESIGNED' | 'EDIT' | 'IMPORTED' or None
    scene : the scene whose markers are synced (default: the context's)
    mesh : core.TriMesh or None  the rest mesh (read from ``obj`` if None)
    replace : bool               False refuses a frame that already has a keyframe
    layer : CWFLayer or None     the layer that gets the keyframe (None: the active one)

    Returns
    -------
    int   the keyframe's index (the list stays sorted by frame)
    """
    given = [x is not None for x in (omega, amp, z)]
    if any(given):
        if cwf is not None or not all(given):
            raise core.CWFError("add_keyframe: give a CWF or all of omega, amp, z")
        cwf = storage.make_cwf(omega, amp, z)
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    layer = storage.layer_of(obj, layer)
    values, drawn, note = None, [], ""
    if cwf is None:
        kind = 'DESIGNED' if kind is None else kind
        if kind == 'DESIGNED':
            drawn = strokes.layer_strokes(obj, mesh, frame, scene, layer)   # linked: at frame
            if drawn:
                cwf, note = strokes.design(obj, mesh, [st for _, st in drawn], layer,
                                           with_note=True, frame=frame)
                cwf, bound = bound_made(mesh, cwf, layer)
            else:
                cwf, bound = design_keyframe(obj, mesh, layer, with_bound=True)
        elif kind == 'EDIT':
            values = regions.region_values_at(obj, frame, layer=layer)
            cwf, bound = edit_keyframe(obj, mesh, base_before(obj, frame, mesh, layer), frame,
                                       values=values, layer=layer, with_bound=True)
        else:
            raise core.CWFError(f"kind: expected 'DESIGNED' or 'EDIT' without arrays, "
                                 f"got {kind!r}")
    else:
        bound = (0, 0)
    kind = 'IMPORTED' if kind is None else kind
    i = storage.store_keyframe(obj, frame, cwf, kind=kind, mesh=mesh, replace=replace,
                               layer=layer)
    set_bound(layer.keyframes[i], *bound)
    _store_edit_values(layer, layer.keyframes[i],
                       values if kind == 'EDIT' and values is not None else None)
    strokes.remember(layer.keyframes[i], drawn, mesh)
    layer.keyframes[i].design_note = note
    sync_markers(obj, scene)
    return i


# ---------------------------------------------------------------- recorded edit values
def _store_edit_values(layer, item, values):
    """Record ``values`` ([{param: float}] per region of ``layer``,
    :func:`regions.region_values_at`) on ``item``; None clears them."""
    item.edit_values.clear()
    item.has_edit_values = values is not None
    for r, vals in zip(layer.regions, values or ()):
        e = item.edit_values.add()
        e.name = r.name
        for p in EDIT_PARAMS:
            setattr(e, p, vals[p])


def record_edit_values(obj, index, frame=None, layer=None):
    """Record the regions' current values (keyed ones at the keyframe's frame) on the EDIT
    keyframe ``index``: what the artist sees on the sliders becomes this keyframe's edit."""
    s = storage.layer_of(obj, layer)
    check_index(s.keyframes, index, "keyframe")
    item = s.keyframes[index]
    if item.kind != 'EDIT':
        raise core.CWFError(f"keyframe at frame {item.frame}: only an Edit keyframe has edit "
                             f"values (this one is {item.kind.title()})")
    mesh = bridge.mesh_to_trimesh(obj)
    values = regions.region_values_at(obj, item.frame, layer=s)
    cwf, bound = edit_keyframe(obj, mesh, base_before(obj, item.frame, mesh, s), item.frame,
                               values=values, layer=s, with_bound=True)
    storage.set_keyframe_arrays(obj, item, cwf, mesh=mesh)
    set_bound(item, *bound)
    _store_edit_values(s, item, values)


def keyframe_edit_values(obj, item, curves=None, layer=None):
    """[{param: float}] per region for the EDIT keyframe ``item`` of ``layer``: keyed
    parameters at its frame, else the value recorded on the keyframe (matched by region name,
    in order), else the region's current value (keyframes without recorded values)."""
    layer = storage.layer_of(obj, layer)
    curves = regions.edit_param_fcurves(obj, layer) if curves is None else curves
    values = regions.region_values_at(obj, item.frame, curves, layer)
    if not item.has_edit_values:
        return values
    recorded = {}
    for e in item.edit_values:
        recorded.setdefault(e.name, []).append(e)
    seen = {}
    for i, (r, vals) in enumerate(zip(layer.regions, values)):
        j = seen.get(r.name, 0)
        seen[r.name] = j + 1
        entries = recorded.get(r.name, ())
        if j >= len(entries):
            continue
        for p in EDIT_PARAMS:
            if (i, p) not in curves:
                vals[p] = float(getattr(entries[j], p))
    return values


def remove_keyframe(obj, index, scene=None, layer=None):
    """Remove keyframe ``index`` (or item) and its marker."""
    storage.remove_keyframe(obj, index, layer)
    sync_markers(obj, scene)


def duplicate_keyframe(obj, index, frame=None, scene=None, layer=None):
    """Copy keyframe ``index`` to ``frame`` (default: the first free frame after it);
    returns the new keyframe's index."""
    s = storage.layer_of(obj, layer)
    check_index(s.keyframes, index, "keyframe")
    used = {k.frame for k in s.keyframes}
    if frame is None:
        frame = s.keyframes[index].frame + 1
        while frame in used:
            frame += 1
    elif int(frame) in used:
        raise core.CWFError(f"frame: object '{obj.name}' already has a keyframe at frame {frame}")
    src = s.keyframes[index]
    values = ([{p: float(getattr(e, p)) for p in EDIT_PARAMS} for e in src.edit_values]
              if src.has_edit_values else None)
    names = [e.name for e in src.edit_values]
    src_uid = src.uid
    i = storage.duplicate_keyframe(obj, index, int(frame), s)
    new = s.keyframes[i]
    new.has_edit_values = values is not None
    strokes.copy_strokes(new, next(k for k in s.keyframes if k.uid == src_uid))
    for name, vals in zip(names, values or ()):
        e = new.edit_values.add()
        e.name = name
        for p, v in vals.items():
            setattr(e, p, v)
    sync_markers(obj, scene)
    return i


def move_keyframe(obj, index, frame, scene=None, layer=None):
    """Move keyframe ``index`` to ``frame`` (refused if another keyframe is there); returns
    its new index."""
    s = storage.layer_of(obj, layer)
    check_index(s.keyframes, index, "keyframe")
    if any(k.frame == int(frame) for j, k in enumerate(s.keyframes) if j != index):
        raise core.CWFError(f"frame: object '{obj.name}' already has a keyframe at frame {frame}")
    uid = s.keyframes[index].uid
    s.keyframes[index].frame = int(frame)
    s.active_keyframe = index
    storage.sort_keyframes(obj, s)
    sync_markers(obj, scene)
    return next(j for j, k in enumerate(s.keyframes) if k.uid == uid)


def jump_to_keyframe(obj, index, scene=None, layer=None):
    """Make keyframe ``index`` active and set the scene's current frame to it."""
    s = storage.layer_of(obj, layer)
    check_index(s.keyframes, index, "keyframe")
    s.active_keyframe = index
    scene_or_context(scene).frame_set(s.keyframes[index].frame)


def sort_and_sync(obj, scene=None):
    """Sort the keyframe list by frame and sync the markers (the ``keyframe_sync`` button)."""
    storage.sort_keyframes(obj)
    return sync_markers(obj, scene)


# ---------------------------------------------------------------- designed and edited
def design_keyframe(obj, mesh, layer=None, drawn=(), with_bound=False, frame=None):
    """``core.cwf.CWF`` designed from the sources of ``layer`` (paper §6.1) and the strokes
    ``drawn`` ([core.strokes.Stroke], :mod:`cwf_addon.authoring.strokes`; oriented as
    the keyframe nearest ``frame``, :func:`cwf_addon.authoring.strokes.design`), its amplitude
    bounded by the layer's Max Fold Height (:func:`bound_made`); ``with_bound``: returns
    ``(cwf, (regions, vertices))`` where the bound took effect."""
    layer = storage.layer_of(obj, layer)
    if drawn:
        cwf = strokes.design(obj, mesh, list(drawn), layer, frame=frame)
    else:
        srcs = sources.core_sources(obj, mesh, layer)
        if not srcs:
            raise core.CWFError(f"object '{obj.name}': a designed keyframe needs at least one "
                                "source or stroke (place a source or draw a stroke first)")
        cwf = sources.design_from_sources(core.design, mesh, srcs)
    out = bound_made(mesh, cwf, layer)
    return out if with_bound else out[0]


def edit_keyframe(obj, mesh, base, frame, curves=None, solver=None, values=None, layer=None,
                  with_bound=False):
    """``core.cwf.CWF``: the §6.2 edit of ``base`` (a CWF) by the regions of ``layer`` at
    ``frame`` (``values``: [{param: float}] per region, default their values at ``frame``),
    its amplitude bounded by the layer's Max Fold Height (:func:`bound_made`; ``with_bound``
    as in :func:`design_keyframe`)."""
    layer = storage.layer_of(obj, layer)
    k = core.edit.edit_keyframe(mesh, base.omega, base.amp, base.z,
                                 regions.region_edits(obj, mesh, frame, curves, values, layer),
                                 solver=solver)
    out = bound_made(mesh, core.cwf.CWF(np.asarray(k.omega), np.asarray(k.amp),
                                        np.asarray(k.z)), layer)
    return out if with_bound else out[0]


def base_before(obj, frame, mesh, layer=None):
    """The CWF of the last base (designed or imported) keyframe of ``layer`` before ``frame``."""
    bases = [(f, c) for f, kind, c in storage.get_keyframes(obj, mesh=mesh, layer=layer)
             if kind != 'EDIT' and f < int(frame)]
    if not bases:
        raise core.CWFError(f"frame {frame}: an edit keyframe needs a designed or imported "
                             "keyframe before it")
    return bases[-1][1]


def follow_sources(obj, mesh=None, layer=None):
    """Re-design the active keyframe of ``layer`` from its sources if it is a DESIGNED one.

    Returns the keyframe's frame, or None if nothing was re-designed (no active designed
    keyframe, or no source left)."""
    s = storage.layer_of(obj, layer)
    if not 0 <= s.active_keyframe < len(s.keyframes):
        return None
    item = s.keyframes[s.active_keyframe]
    if item.kind != 'DESIGNED' or not (len(s.sources) or len(item.strokes)):
        return None
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    drawn = strokes.keyframe_strokes(obj, item, mesh)        # the strokes it was drawn with
    cwf, bound = design_keyframe(obj, mesh, s, drawn, with_bound=True, frame=item.frame)
    storage.set_keyframe_arrays(obj, item, cwf, mesh=mesh)
    set_bound(item, *bound)
    return item.frame


# ---------------------------------------------------------------- what the bake uses
def collect_wrinkle_keyframes(obj, mesh=None, layer=None, bounds=None):
    """All wrinkle keyframes of ``layer`` (default the active one) of ``obj`` for a bake:
    list of (frame, core.cwf.CWF), by frame. ``bounds``: a list that gets
    ``(frame, regions, vertices)`` for each keyframe whose Max Fold Height took effect.

    Base keyframes give their stored arrays; EDIT keyframes give the edit of the preceding
    base keyframe with their recorded values (:func:`keyframe_edit_values`), and every
    F-curve key on a region edit parameter the edit with the parameters at that frame
    (:func:`cwf_addon.authoring.planners.plan_wrinkle_keyframes`). Reads only. Raises
    TopologyMismatchError if a keyframe was made on another topology.
    """
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    layer = storage.layer_of(obj, layer)
    stored = storage.get_keyframes(obj, mesh=mesh, layer=layer)
    curves = regions.edit_param_fcurves(obj, layer)
    plan = plan_wrinkle_keyframes([(f, k) for f, k, _ in stored],
                                  regions.param_key_frames(obj, layer))
    by_frame = {f: c for f, _, c in stored}
    edit_items = {k.frame: k for k in layer.keyframes if k.kind == 'EDIT'}
    solver = None
    out = []
    items = {k.frame: k for k in layer.keyframes}
    bounds = [] if bounds is None else bounds
    for p in plan:
        if p.base is None:
            out.append((p.frame, by_frame[p.frame]))
            item = items.get(p.frame)
            if item is not None and item.bound_vertices:
                bounds.append((p.frame, item.bound_regions, item.bound_vertices))
            continue
        if solver is None:
            solver = core.stripes.StripeSolver(mesh)
        item = edit_items.get(p.frame)
        values = None if item is None else keyframe_edit_values(obj, item, curves, layer)
        cwf, (r, v) = edit_keyframe(obj, mesh, by_frame[p.base], p.frame, curves, solver,
                                    values, layer, with_bound=True)
        out.append((p.frame, cwf))
        if v:
            bounds.append((p.frame, r, v))
    return out

