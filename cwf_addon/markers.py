"""Keyframes ↔ timeline markers: apply :func:`cwf_addon.planners.plan_marker_sync`.

Every keyframe has one timeline marker ``cwf:<object>:<uid>``; the keyframe item remembers
the frame of the last sync in its ID property ``_marker_frame`` (see
:mod:`cwf_addon.planners` for the rules). :mod:`cwf_addon.keyframes` syncs after every
change; the UI handlers (:mod:`cwf_addon.ui_state`) call :func:`sync_all` when markers are
dragged in the timeline.
"""
from __future__ import annotations

from . import storage
from .planners import KeyState, MarkerState, marker_owner, plan_marker_sync


def scene_or_context(scene):
    """``scene``, or the context's scene when None."""
    if scene is None:
        import bpy
        scene = bpy.context.scene
    return scene


def sync_markers(obj, scene=None):
    """Bring ``obj``'s keyframes and ``scene``'s timeline markers in sync.

    Returns the :class:`~cwf_addon.planners.SyncPlan` that was applied."""
    scene = scene_or_context(scene)
    s = storage.settings(obj)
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
    owners = {marker_owner(m.name) for m in scene.timeline_markers} - {None}
    changed = False
    synced = set()
    for obj in scene.objects:
        if obj.type == 'MESH' and hasattr(obj, "cwf") \
                and (len(obj.cwf.keyframes) or obj.name in owners):
            synced.add(obj.name)
            changed |= sync_markers(obj, scene).changes_anything
    for m in list(scene.timeline_markers):
        owner = marker_owner(m.name)
        if owner is not None and owner not in synced:
            scene.timeline_markers.remove(m)
            changed = True
    return changed
