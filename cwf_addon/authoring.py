"""Authoring: keyframes ↔ timeline markers, regions from vertex groups, designed and edited
keyframes from the stored sources and regions, and the wrinkle keyframes a bake uses.

Decisions that need no Blender type are plain functions on small dataclasses, tested without
Blender (STYLE.md 2.8): :func:`plan_marker_sync`, :func:`plan_wrinkle_keyframes`,
:func:`region_edit_args`. The rest reads Blender data first, computes with the core, then
writes, so an error leaves the scene untouched.

Keyframe semantics
------------------
* A ``DESIGNED`` or ``IMPORTED`` keyframe is a *base*: its stored arrays are used as they are.
* An ``EDIT`` keyframe is the §6.2 edit of the nearest preceding base keyframe, with every
  region's parameters (rotate angle, frequency scale, amplitude scale) taken **at the
  keyframe's frame**. Parameters are therefore absolute with respect to the base, which is what
  an artist expects from an F-curve (keys 0° → 90° → 180° give 0°, 90°, 180°, not 270°).
* Every F-curve key on a region's edit parameter (``I`` over the property) at a frame after
  the first base keyframe is a wrinkle keyframe too: an ``EDIT`` keyframe at that frame.
  :func:`collect_wrinkle_keyframes` returns all of them, sorted by frame; the bake calls it.
* The arrows (sources) belong to the object. Editing them re-designs the *active* keyframe
  if it is a designed one (:func:`follow_arrows`); other keyframes keep their arrays.

Markers
-------
Every keyframe has one timeline marker named ``cwf:<object>:<uid>``. The keyframe remembers
the frame of the last sync (ID property ``_marker_frame``), so :func:`plan_marker_sync` can
tell which side moved: a moved marker moves its keyframe, a changed keyframe frame moves its
marker, and a marker dropped (or a keyframe frame typed) onto a frame that another keyframe of
the object already uses is put back. The keyframe list is kept sorted by frame. Missing
markers are re-created and markers of deleted keyframes removed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import _core

MARKER_PREFIX = "cwf:"
EDIT_PARAMS = ("rotate_angle", "frequency_scale", "amplitude_scale")


# ---------------------------------------------------------------- markers (pure)
@dataclass(frozen=True)
class KeyState:
    """A keyframe as the marker sync sees it: stable ``uid``, ``frame``, frame of the last
    sync (None if never synced)."""
    uid: int
    frame: int
    synced: int | None = None


@dataclass(frozen=True)
class MarkerState:
    name: str
    frame: int


@dataclass
class SyncPlan:
    """What :func:`plan_marker_sync` decided.

    key_frames : {uid: frame}     keyframes whose frame follows a moved marker
    marker_frames : {name: frame} existing markers to move
    create : [(name, frame)]      markers to add
    remove : [name]               markers to delete (their keyframe is gone)
    synced : {uid: frame}         the frame to remember as synced for every keyframe
    """
    key_frames: dict = field(default_factory=dict)
    marker_frames: dict = field(default_factory=dict)
    create: list = field(default_factory=list)
    remove: list = field(default_factory=list)
    synced: dict = field(default_factory=dict)

    @property
    def changes_anything(self):
        return bool(self.key_frames or self.marker_frames or self.create or self.remove)


def marker_name(obj_name, uid):
    return f"{MARKER_PREFIX}{obj_name}:{uid}"


def plan_marker_sync(obj_name, keys, markers):
    """Decide how keyframes and their timeline markers are brought back in sync.

    Parameters
    ----------
    obj_name : str               the object's name (markers are ``cwf:<obj_name>:<uid>``)
    keys : list of KeyState      the object's keyframes
    markers : list of MarkerState   all scene markers (others are ignored)

    Returns
    -------
    SyncPlan
    """
    plan = SyncPlan()
    prefix = f"{MARKER_PREFIX}{obj_name}:"
    by_name = {}
    for m in markers:
        if m.name.startswith(prefix):
            by_name.setdefault(m.name, m)
    # a keyframe whose frame was changed onto another keyframe's frame goes back
    counts = {}
    for k in keys:
        counts[k.frame] = counts.get(k.frame, 0) + 1
    fixed = []
    for k in keys:
        if counts[k.frame] > 1 and k.synced is not None and k.frame != k.synced \
                and counts.get(k.synced, 0) == 0:
            plan.key_frames[k.uid] = k.synced
            counts[k.frame] -= 1
            counts[k.synced] = 1
            k = KeyState(k.uid, k.synced, k.synced)
        fixed.append(k)
    keys = fixed
    wanted = {marker_name(obj_name, k.uid): k for k in keys}
    taken = {k.frame for k in keys}
    for name, k in wanted.items():
        m = by_name.get(name)
        final = k.frame
        if m is None:
            plan.create.append((name, k.frame))
        elif m.frame != k.frame:
            marker_moved = k.synced is not None and k.frame == k.synced
            if marker_moved and m.frame not in taken:
                plan.key_frames[k.uid] = m.frame
                taken.discard(k.frame)
                taken.add(m.frame)
                final = m.frame
            else:
                plan.marker_frames[name] = k.frame
        plan.synced[k.uid] = final
    dupes = [m.name for m in markers if m.name.startswith(prefix)]
    seen = set()
    for name in dupes:
        if name not in wanted or name in seen:
            plan.remove.append(name)
        seen.add(name)
    return plan


# ---------------------------------------------------------------- wrinkle keyframes (pure)
@dataclass(frozen=True)
class PlannedKeyframe:
    """One wrinkle keyframe of a bake: ``frame``; ``base`` = frame of the base keyframe it
    edits (None for a base keyframe itself)."""
    frame: int
    base: int | None


def plan_wrinkle_keyframes(keyframes, param_key_frames):
    """Which frames are wrinkle keyframes and what each is built from.

    Parameters
    ----------
    keyframes : list of (frame, kind)   stored keyframes, kind 'DESIGNED' | 'IMPORTED' | 'EDIT'
    param_key_frames : iterable of int  frames with an F-curve key on a region edit parameter

    Returns
    -------
    list of PlannedKeyframe, sorted by frame. Parameter keys before the first base keyframe
    or on a base keyframe's frame are ignored (a base keeps its stored arrays).

    Raises CWFError if an EDIT keyframe has no base keyframe before it.
    """
    kinds = {}
    for frame, kind in keyframes:
        frame = int(frame)
        if frame in kinds:
            raise _core.CWFError(f"keyframes: two keyframes at frame {frame}")
        kinds[frame] = kind
    bases = sorted(f for f, k in kinds.items() if k != 'EDIT')
    edits = {f for f, k in kinds.items() if k == 'EDIT'}
    for f in sorted(edits):
        if not bases or bases[0] > f:
            raise _core.CWFError(f"keyframe at frame {f}: an edit keyframe needs a designed or "
                                 "imported keyframe before it")
    if bases:
        edits |= {int(f) for f in param_key_frames if int(f) > bases[0] and int(f) not in kinds}
    out = [PlannedKeyframe(f, None) for f in bases]
    for f in edits:
        base = max(b for b in bases if b < f)
        out.append(PlannedKeyframe(f, base))
    return sorted(out, key=lambda p: p.frame)


def region_edit_args(operation, rotate_angle, frequency_scale, amplitude_scale, coupled):
    """Keyword arguments of ``core.edit.RegionEdit`` for one region's operation.

    ``operation`` 'ROTATE' uses the angle (radians, CCW about the normal), 'ENLARGE' the
    frequency scale, 'NONE' neither; the amplitude scale always applies."""
    if operation not in ("ROTATE", "ENLARGE", "NONE"):
        raise _core.CWFError(f"operation: expected 'ROTATE', 'ENLARGE' or 'NONE', "
                             f"got {operation!r}")
    return dict(rotate_deg=math.degrees(rotate_angle) if operation == "ROTATE" else 0.0,
                freq_scale=float(frequency_scale) if operation == "ENLARGE" else 1.0,
                amp_scale=float(amplitude_scale), coupled=bool(coupled))


# ================================================================ Blender side
def _settings(obj):
    if obj is None or getattr(obj, "type", None) != 'MESH':
        raise _core.CWFError(f"object: expected a mesh object, got "
                             f"{'None' if obj is None else obj.type}")
    return obj.cwf


# ---------------------------------------------------------------- markers
def sync_markers(obj, scene):
    """Bring ``obj``'s keyframes and ``scene``'s timeline markers in sync (see module doc).

    Returns the :class:`SyncPlan` that was applied."""
    from . import storage
    s = _settings(obj)
    keys = [KeyState(k.uid, k.frame, k.get("_marker_frame")) for k in s.keyframes]
    markers = [MarkerState(m.name, m.frame) for m in scene.timeline_markers]
    plan = plan_marker_sync(obj.name, keys, markers)
    frames = [k.frame for k in keys]
    if not plan.changes_anything and all(k.synced == k.frame for k in keys) \
            and frames == sorted(frames):
        return plan
    for name in plan.remove:
        m = scene.timeline_markers.get(name)
        if m is not None:
            scene.timeline_markers.remove(m)
    for name, frame in plan.marker_frames.items():
        scene.timeline_markers[name].frame = frame
    for name, frame in plan.create:
        scene.timeline_markers.new(name, frame=frame)
    by_uid = {k.uid: k for k in s.keyframes}
    for uid, frame in plan.key_frames.items():
        by_uid[uid].frame = frame
    for uid, frame in plan.synced.items():
        by_uid[uid]["_marker_frame"] = frame
    frames = [k.frame for k in s.keyframes]
    if frames != sorted(frames):
        storage.sort_keyframes(obj)
    return plan


def sync_all(scene):
    """:func:`sync_markers` for every mesh object of ``scene`` that has keyframes or markers,
    and removal of ``cwf:`` markers whose object is gone (deleted or renamed: the renamed
    object gets new markers). Returns True if anything changed."""
    owners = {m.name[len(MARKER_PREFIX):].rsplit(":", 1)[0]
              for m in scene.timeline_markers if m.name.startswith(MARKER_PREFIX)}
    changed = False
    synced = set()
    for obj in scene.objects:
        if obj.type == 'MESH' and hasattr(obj, "cwf") \
                and (len(obj.cwf.keyframes) or obj.name in owners):
            synced.add(obj.name)
            changed |= sync_markers(obj, scene).changes_anything
    for m in list(scene.timeline_markers):
        if m.name.startswith(MARKER_PREFIX) \
                and m.name[len(MARKER_PREFIX):].rsplit(":", 1)[0] not in synced:
            scene.timeline_markers.remove(m)
            changed = True
    return changed


# ---------------------------------------------------------------- keyframe list
def add_keyframe(obj, frame, kind='DESIGNED', scene=None, mesh=None):
    """Add (or replace) the keyframe at ``frame`` and sync the markers.

    kind 'DESIGNED': designed from ``obj.cwf.sources`` (§6.1); 'EDIT': the edit of the
    previous base keyframe by the regions at that frame (§6.2). Returns its index."""
    import bpy
    from . import bridge, storage
    scene = bpy.context.scene if scene is None else scene
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    if kind == 'DESIGNED':
        cwf = design_keyframe(obj, mesh)
    elif kind == 'EDIT':
        base = _base_before(obj, frame, mesh)
        cwf = edit_keyframe(obj, mesh, base, frame)
    else:
        raise _core.CWFError(f"kind: expected 'DESIGNED' or 'EDIT', got {kind!r}")
    i = storage.add_keyframe(obj, frame, cwf, kind=kind, mesh=mesh)
    sync_markers(obj, scene)
    return i


def remove_keyframe(obj, index, scene=None):
    """Remove keyframe ``index`` and its marker."""
    import bpy
    from . import storage
    storage.remove_keyframe(obj, index)
    sync_markers(obj, bpy.context.scene if scene is None else scene)


def duplicate_keyframe(obj, index, frame=None, scene=None):
    """Copy keyframe ``index`` to ``frame`` (default: the first free frame after it)."""
    import bpy
    from . import storage
    s = _settings(obj)
    if not 0 <= index < len(s.keyframes):
        raise _core.CWFError(f"index: keyframe {index} out of range for "
                             f"{len(s.keyframes)} keyframes")
    used = {k.frame for k in s.keyframes}
    if frame is None:
        frame = s.keyframes[index].frame + 1
        while frame in used:
            frame += 1
    elif int(frame) in used:
        raise _core.CWFError(f"frame: object '{obj.name}' already has a keyframe at frame {frame}")
    i = storage.duplicate_keyframe(obj, index, int(frame))
    sync_markers(obj, bpy.context.scene if scene is None else scene)
    return i


def set_keyframe_frame(obj, index, frame, scene=None):
    """Move keyframe ``index`` to ``frame`` (refused if another keyframe is there)."""
    import bpy
    from . import storage
    s = _settings(obj)
    if not 0 <= index < len(s.keyframes):
        raise _core.CWFError(f"index: keyframe {index} out of range for "
                             f"{len(s.keyframes)} keyframes")
    if any(k.frame == int(frame) for j, k in enumerate(s.keyframes) if j != index):
        raise _core.CWFError(f"frame: object '{obj.name}' already has a keyframe at frame {frame}")
    uid = s.keyframes[index].uid
    s.keyframes[index].frame = int(frame)
    s.active_keyframe = index
    storage.sort_keyframes(obj)
    sync_markers(obj, bpy.context.scene if scene is None else scene)
    return next(j for j, k in enumerate(s.keyframes) if k.uid == uid)


# ---------------------------------------------------------------- regions
def region_of(obj, region, mesh):
    """The ``core.regions.Region`` of one region item: its vertex group's weights,
    ``threshold`` and ``interface_width``."""
    from . import bridge
    regions = _core.submodule("regions")
    if not region.vertex_group:
        raise _core.CWFError(f"region '{region.name}': no vertex group chosen")
    w = np.clip(bridge.vertex_group_weights(obj, region.vertex_group), 0.0, 1.0)
    try:
        return regions.region_from_weights(mesh, w, region.threshold, region.interface_width)
    except _core.CWFError as err:
        raise _core.CWFError(f"region '{region.vertex_group}': {err}") from None


def create_region_group(obj, name, faces=None, seed_face=-1, seed_rings=7, mesh=None):
    """Create (or replace) vertex group ``name`` with weight 1 on the vertices of

    * ``faces``: polygon indices (the selection), or
    * the reference's rule: polygon ``seed_face`` grown ``seed_rings`` face rings (A §3.1).

    Returns the vertex group."""
    from . import bridge
    regions = _core.submodule("regions")
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    tri_poly = bridge.triangle_polygons(obj)
    n_poly = len(obj.data.polygons)
    if faces is not None:
        faces = np.asarray(list(faces), dtype=np.int64)
        bad = faces[(faces < 0) | (faces >= n_poly)]
        if bad.size:
            raise _core.CWFError(f"faces: polygon {bad[0]} out of range for {n_poly} polygons")
        if faces.size == 0:
            raise _core.CWFError("faces: no face selected")
        sel = np.isin(tri_poly, faces)
    else:
        if not 0 <= seed_face < n_poly:
            raise _core.CWFError(f"seed_face: polygon {seed_face} out of range for "
                                 f"{n_poly} polygons")
        start = np.isin(tri_poly, [seed_face])
        sel = regions.grow_faces(mesh, start, seed_rings)
    w = np.zeros(mesh.n_vertices)
    w[mesh.F[sel].ravel()] = 1.0
    return bridge.set_vertex_group(obj, name, w)


def add_region(obj, vertex_group, operation='ROTATE', rotate_angle=math.pi / 2,
               frequency_scale=1.0, amplitude_scale=1.0, interface_width=3, threshold=0.5):
    """Append a region for an existing vertex group; returns its index."""
    s = _settings(obj)
    if obj.vertex_groups.get(vertex_group) is None:
        raise _core.CWFError(f"vertex_group: object '{obj.name}' has no vertex group "
                             f"'{vertex_group}'")
    region_edit_args(operation, rotate_angle, frequency_scale, amplitude_scale, False)
    r = s.regions.add()
    r.name = vertex_group
    r.vertex_group = vertex_group
    r.operation = operation
    r.rotate_angle = rotate_angle
    r.frequency_scale = frequency_scale
    r.amplitude_scale = amplitude_scale
    r.interface_width = interface_width
    r.threshold = threshold
    s.active_region = len(s.regions) - 1
    return s.active_region


def remove_region(obj, index):
    """Remove region ``index`` (its vertex group stays) and keep the F-curves of the edit
    parameters pointing at the right regions: the removed region's curves are deleted, the
    later regions' curves are renumbered."""
    s = _settings(obj)
    if not 0 <= index < len(s.regions):
        raise _core.CWFError(f"index: region {index} out of range for {len(s.regions)} regions")
    for curves, fc in list(_fcurve_owners(obj)):
        key = _region_index(fc.data_path)
        if key is None:
            continue
        j, prop = key
        if j == index:
            curves.remove(fc)
        elif j > index:
            fc.data_path = f"cwf.regions[{j - 1}].{prop}"
    s.regions.remove(index)
    s.active_region = min(s.active_region, max(len(s.regions) - 1, 0))


def _fcurve_owners(obj):
    """(collection, F-curve) pairs of ``obj``'s action, for removing curves (legacy
    ``Action.fcurves`` or the layered channelbags of the object's slot)."""
    ad = obj.animation_data
    if ad is None or ad.action is None:
        return []
    act = ad.action
    if hasattr(act, "layers") and len(act.layers):
        slot = getattr(ad, "action_slot", None)
        return [(bag.fcurves, fc) for layer in act.layers for strip in layer.strips
                for bag in strip.channelbags if slot is None or bag.slot == slot
                for fc in bag.fcurves]
    return [(act.fcurves, fc) for fc in getattr(act, "fcurves", ())]


# ---------------------------------------------------------------- animated edit parameters
def _region_index(data_path):
    """Region index and parameter of an F-curve path ``cwf.regions[i].<param>``, or None."""
    head = "cwf.regions["
    if not data_path.startswith(head):
        return None
    rest = data_path[len(head):]
    idx, _, prop = rest.partition("].")
    if not idx.isdigit() or prop not in EDIT_PARAMS:
        return None
    return int(idx), prop


def edit_param_fcurves(obj):
    """{(region index, parameter): F-curve} of the animated region edit parameters."""
    from .shapekeys import action_fcurves
    ad = obj.animation_data
    if ad is None or ad.action is None:
        return {}
    out = {}
    n = len(obj.cwf.regions)
    for fc in action_fcurves(ad.action, obj):
        key = _region_index(fc.data_path)
        if key is not None and key[0] < n:        # curves of removed regions are ignored
            out[key] = fc
    return out


def param_key_frames(obj):
    """Sorted frames (int, rounded) of every key on a region edit parameter."""
    frames = set()
    for fc in edit_param_fcurves(obj).values():
        frames.update(int(round(k.co[0])) for k in fc.keyframe_points)
    return sorted(frames)


def region_values_at(obj, frame, fcurves=None):
    """[{param: value}] per region: F-curve value at ``frame`` if animated, else the property."""
    fcurves = edit_param_fcurves(obj) if fcurves is None else fcurves
    out = []
    for i, r in enumerate(_settings(obj).regions):
        vals = {}
        for p in EDIT_PARAMS:
            fc = fcurves.get((i, p))
            vals[p] = float(fc.evaluate(frame)) if fc is not None else float(getattr(r, p))
        out.append(vals)
    return out


def region_edits(obj, mesh, frame, fcurves=None):
    """``core.edit.RegionEdit`` list of all regions with their parameters at ``frame``."""
    edit = _core.submodule("edit")
    s = _settings(obj)
    if not len(s.regions):
        raise _core.CWFError(f"object '{obj.name}': an edit keyframe needs at least one region")
    values = region_values_at(obj, frame, fcurves)
    out = []
    for r, vals in zip(s.regions, values):
        args = region_edit_args(r.operation, vals["rotate_angle"], vals["frequency_scale"],
                                vals["amplitude_scale"], r.amp_omega_coupling)
        out.append(edit.RegionEdit(region=region_of(obj, r, mesh), **args))
    return out


def edit_keyframe(obj, mesh, base, frame, fcurves=None, solver=None):
    """``core.cwf.CWF``: the §6.2 edit of ``base`` (a CWF) by the regions at ``frame``."""
    edit = _core.submodule("edit")
    return edit.edit_keyframe(mesh, base.omega, base.amp, base.z,
                              region_edits(obj, mesh, frame, fcurves), solver=solver)


def _base_before(obj, frame, mesh):
    from . import storage
    bases = [(f, c) for f, kind, c in storage.get_keyframes(obj, mesh=mesh)
             if kind != 'EDIT' and f < int(frame)]
    if not bases:
        raise _core.CWFError(f"frame {frame}: an edit keyframe needs a designed or imported "
                             "keyframe before it")
    return bases[-1][1]


# ---------------------------------------------------------------- design (§6.1)
def design_keyframe(obj, mesh):
    """``core.cwf.CWF`` designed from ``obj.cwf.sources`` (paper §6.1)."""
    from . import arrows
    design = _core.submodule("design")
    if design is None:
        raise _core.CWFError("core.design is not available in this build")
    sources = arrows.core_sources(obj, mesh)
    if not sources:
        raise _core.CWFError(f"object '{obj.name}': a designed keyframe needs at least one "
                             "source (place an arrow first)")
    return arrows.design_from_sources(design, mesh, sources)


def sources_signature(obj):
    """Hashable summary of the object's sources (detects arrow edits made in the panel)."""
    return tuple((tuple(round(x, 7) for x in src.location), tuple(round(x, 7) for x in
                  src.direction), round(src.wavelength, 9), round(src.amplitude, 9),
                  round(src.radius, 9)) for src in _settings(obj).sources)


def follow_arrows(obj, mesh=None):
    """Re-design the active keyframe from the current arrows if it is a DESIGNED one.

    The arrows belong to the object; editing them edits the active designed keyframe (other
    keyframes keep their stored arrays). Returns the keyframe's frame, or None if nothing
    was re-designed (no active designed keyframe, or no source left)."""
    from . import bridge, storage
    s = _settings(obj)
    if not 0 <= s.active_keyframe < len(s.keyframes) or not len(s.sources):
        return None
    item = s.keyframes[s.active_keyframe]
    if item.kind != 'DESIGNED':
        return None
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    storage.set_keyframe_arrays(obj, item, design_keyframe(obj, mesh), mesh=mesh)
    return item.frame


# ---------------------------------------------------------------- what the bake uses
def collect_wrinkle_keyframes(obj, mesh=None):
    """All wrinkle keyframes of ``obj`` for a bake: list of (frame, core.cwf.CWF), by frame.

    Base keyframes (designed/imported) give their stored arrays; EDIT keyframes and every
    F-curve key on a region edit parameter give the edit of the preceding base keyframe with
    the parameters at that frame (see the module docstring). Reads only; the scene is not
    changed. Raises TopologyMismatchError if a keyframe was made on another topology.
    """
    from . import bridge, storage
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    stored = storage.get_keyframes(obj, mesh=mesh)
    fcurves = edit_param_fcurves(obj)
    plan = plan_wrinkle_keyframes([(f, k) for f, k, _ in stored], param_key_frames(obj))
    by_frame = {f: c for f, _, c in stored}
    solver = None
    stripes = _core.submodule("stripes")
    out = []
    for p in plan:
        if p.base is None:
            out.append((p.frame, by_frame[p.frame]))
            continue
        if solver is None:
            solver = stripes.StripeSolver(mesh)
        out.append((p.frame, edit_keyframe(obj, mesh, by_frame[p.base], p.frame, fcurves,
                                           solver)))
    return out


def edit_region_labels(obj, mesh=None):
    """``core.regions.RegionLabels`` of all the object's regions (selected / interface /
    fixed faces), or None without regions: the ``region`` argument of
    ``core.interpolation.interpolate_keyframes`` (active set and kinetic weight, A §2.6–2.7)."""
    from . import bridge
    s = _settings(obj)
    if not len(s.regions):
        return None
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    return _core.submodule("regions").labels_from_regions(
        mesh, [region_of(obj, r, mesh) for r in s.regions])
