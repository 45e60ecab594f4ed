"""Keyframes ↔ timeline markers: apply :func:`cwf_addon.authoring.planners.plan_marker_sync`.

Every keyframe has one timeline marker ``cwf:<owner>:<uid>``, where the owner is the object's
name for its first layer (uid 0: also every file made before layers) and
``<object>#<layer uid>`` for the others (:func:`owner_name`), so each layer's keyframes sync
on their own (two layers may key the same frame); the keyframe item remembers
the frame of the last sync in its ID property ``_marker_frame`` (see
:mod:`cwf_addon.authoring.planners` for the rules). :mod:`cwf_addon.authoring.keyframes` syncs after every
change; the UI handlers (:mod:`cwf_addon.data.ui_state`) call :func:`sync_all` when markers are
dragged in the timeline.
"""
from __future__ import annotations

from ..data import storage
from .planners import KeyState, MarkerState, marker_owner, plan_marker_sync


def scene_or_context(scene):
    """``scene``, or the context's scene when None."""
    if scene is None:
        import bpy
        scene = bpy.context.scene
    return scene


def owner_name(obj, layer):
    """The marker owner of one layer's keyframes: ``obj.name`` for layer uid 0, else
    ``<obj.name>#<uid>``."""
    from ..data.layers import layer_name
    return layer_name(obj, layer)


def owner_names(obj):
    """The marker owners of every layer of ``obj``."""
    return [owner_name(obj, x) for x in obj.cwf.layers] or [obj.name]


def sync_markers(obj, scene=None):
    """Bring the keyframes of every layer of ``obj`` and ``scene``'s timeline markers in sync.

    Returns the :class:`~cwf_addon.authoring.planners.SyncPlan` of the active layer (the first one
    that changed anything if another did)."""
    s = storage.settings(obj)
    if not len(s.layers):                   # a drawing context: nothing can be written
        return plan_marker_sync(obj.name, [], [])
    plans = [_sync_layer(obj, item, owner_name(obj, item), scene) for item in s.layers]
    changed = [p for p in plans if p.changes_anything]
    return changed[0] if changed else plans[min(s.active_layer, len(plans) - 1)]


def _sync_layer(obj, s, owner, scene):
    """:func:`sync_markers` for one layer ``s`` whose markers belong to ``owner`` (no write
    to the object's active layer: this runs in the UI's depsgraph handler too)."""
    scene = scene_or_context(scene)
    keys = [KeyState(k.uid, k.frame, k.get("_marker_frame")) for k in s.keyframes]
    markers = [MarkerState(m.name, m.frame) for m in scene.timeline_markers]
    plan = plan_marker_sync(owner, keys, markers)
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
        storage.sort_keyframes(obj, layer=s)
    return plan


def sync_all(scene):
    """:func:`sync_markers` for every mesh object of ``scene`` that has keyframes or markers,
    and removal of ``cwf:`` markers whose object is gone (deleted or renamed: the renamed
    object gets new markers). Returns True if anything changed."""
    owners = {marker_owner(m.name) for m in scene.timeline_markers} - {None}
    changed = False
    synced = set()
    for obj in scene.objects:
        if obj.type != 'MESH' or not hasattr(obj, "cwf"):
            continue
        names = owner_names(obj)
        if any(len(x.keyframes) for x in obj.cwf.layers) or owners.intersection(names):
            synced.update(names)
            changed |= sync_markers(obj, scene).changes_anything
    for m in list(scene.timeline_markers):
        owner = marker_owner(m.name)
        if owner is not None and owner not in synced:
            scene.timeline_markers.remove(m)
            changed = True
    return changed
