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

Markers
-------
Every keyframe has one timeline marker named ``cwf:<object>:<uid>``. The keyframe remembers
the frame of the last sync (ID property ``_marker_frame``), so :func:`plan_marker_sync` can
tell which side moved: a moved marker moves its keyframe, a changed keyframe frame moves its
marker, and a marker dropped onto a frame that another keyframe of the object already uses is
put back. Missing markers are re-created and markers of deleted keyframes removed.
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
