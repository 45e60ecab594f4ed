"""Authoring decisions that need no Blender type: plain functions on small dataclasses,
tested without Blender (STYLE.md 2.8). :mod:`cwf_addon.authoring.markers`, :mod:`cwf_addon.authoring.keyframes`
and :mod:`cwf_addon.authoring.regions` read Blender data into these, and apply what they decide.

Markers
-------
Every keyframe has one timeline marker named ``cwf:<object>:<uid>``. The keyframe remembers
the frame of the last sync, so :func:`plan_marker_sync` can tell which side moved: a moved
marker moves its keyframe, a changed keyframe frame moves its marker, and a marker dropped
(or a keyframe frame typed) onto a frame that another keyframe of the object already uses is
put back. Missing markers are re-created and markers of deleted keyframes removed.

Wrinkle keyframes
-----------------
* A ``DESIGNED`` or ``IMPORTED`` keyframe is a *base*: its stored arrays are used as they are.
* An ``EDIT`` keyframe is the §6.2 edit of the nearest preceding base keyframe, with every
  region's parameters taken **at the keyframe's frame** (absolute with respect to the base:
  F-curve keys 0° → 90° → 180° give 0°, 90°, 180°, not 270°).
* Every F-curve key on a region's edit parameter at a frame after the first base keyframe
  is a wrinkle keyframe too: an ``EDIT`` keyframe at that frame (:func:`plan_wrinkle_keyframes`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ... import core
from ..data.layers import layer_path, parse_layer_path

MARKER_PREFIX = "cwf:"
EDIT_PARAMS = ("rotate_angle", "frequency_scale", "amplitude_scale")


# ---------------------------------------------------------------- markers
@dataclass(frozen=True)
class KeyState:
    """A keyframe as the marker sync sees it: stable ``uid``, ``frame``, frame of the last
    sync (None if never synced)."""
    uid: int
    frame: int
    synced: int | None = None


@dataclass(frozen=True)
class MarkerState:
    """A timeline marker: ``name`` and ``frame``."""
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
    """The timeline marker name ``cwf:<obj_name>:<uid>`` of one keyframe."""
    return f"{MARKER_PREFIX}{obj_name}:{uid}"


def marker_owner(name):
    """The object name of a ``cwf:<object>:<uid>`` marker, or None for any other marker."""
    if not name.startswith(MARKER_PREFIX):
        return None
    return name[len(MARKER_PREFIX):].rsplit(":", 1)[0]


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
    seen = set()
    for name in (m.name for m in markers if m.name.startswith(prefix)):
        if name not in wanted or name in seen:
            plan.remove.append(name)
        seen.add(name)
    return plan


# ---------------------------------------------------------------- wrinkle keyframes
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
    or on a stored keyframe's frame are ignored (a base keeps its stored arrays).

    Raises
    ------
    CWFError if two keyframes share a frame or an EDIT keyframe has no base before it.
    """
    kinds = {}
    for frame, kind in keyframes:
        frame = int(frame)
        if frame in kinds:
            raise core.CWFError(f"keyframes: two keyframes at frame {frame}")
        kinds[frame] = kind
    bases = sorted(f for f, k in kinds.items() if k != 'EDIT')
    edits = {f for f, k in kinds.items() if k == 'EDIT'}
    for f in sorted(edits):
        if not bases or bases[0] > f:
            raise core.CWFError(f"keyframe at frame {f}: an edit keyframe needs a designed or "
                                 "imported keyframe before it")
    if bases:
        edits |= {int(f) for f in param_key_frames if int(f) > bases[0] and int(f) not in kinds}
    out = [PlannedKeyframe(f, None) for f in bases]
    for f in edits:
        out.append(PlannedKeyframe(f, max(b for b in bases if b < f)))
    return sorted(out, key=lambda p: p.frame)


# ---------------------------------------------------------------- region edits
def region_edit_args(operation, rotate_angle, frequency_scale, amplitude_scale, coupled):
    """Keyword arguments of ``core.edit.RegionEdit`` for one region's operation: the one
    translation of the add-on's names (:data:`EDIT_PARAMS`, ``coupled`` — stored as
    ``CWFRegion.amp_omega_coupling``) into the core's (``rotate_deg``, ``freq_scale``,
    ``amp_scale``, ``coupled``).

    ``operation`` 'ROTATE' uses ``rotate_angle`` (radians, CCW about the normal; the core
    takes degrees), 'ENLARGE' the frequency scale, 'NONE' neither; the amplitude scale
    always applies."""
    if operation not in ("ROTATE", "ENLARGE", "NONE"):
        raise core.CWFError(f"operation: expected 'ROTATE', 'ENLARGE' or 'NONE', "
                             f"got {operation!r}")
    return dict(rotate_deg=math.degrees(rotate_angle) if operation == "ROTATE" else 0.0,
                freq_scale=float(frequency_scale) if operation == "ENLARGE" else 1.0,
                amp_scale=float(amplitude_scale), coupled=bool(coupled))


def region_param_path(index, param, layer=0):
    """The F-curve data path ``cwf.layers[<layer>].regions[<index>].<param>`` of a region
    edit parameter (:func:`cwf_addon.data.layers.layer_path`; files made before layers used
    ``cwf.regions[…]``: cwf_addon.data.migrate)."""
    return layer_path(layer, f".regions[{int(index)}].{param}")


def parse_region_param_path(data_path, layer=0):
    """(region index, parameter) of an F-curve path ``cwf.layers[<layer>].regions[i].<param>``
    whose parameter is one of :data:`EDIT_PARAMS`, or None for any other path (another
    layer's too)."""
    parsed = parse_layer_path(data_path)
    if parsed is None or parsed[0] != int(layer) or not parsed[1].startswith(".regions["):
        return None
    idx, _, prop = parsed[1][len(".regions["):].partition("].")
    if not idx.isdigit() or prop not in EDIT_PARAMS:
        return None
    return int(idx), prop
