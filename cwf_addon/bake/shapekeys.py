"""One shape key per frame, switched by CONSTANT F-curves (DESIGN.md "Blender facts").

Key ``i`` (name ``frame_0001`` …) holds the absolute positions of frame ``frames[i]``. Its
F-curve on ``key_blocks[name].value`` has the points (frames[i-1], 0), (frames[i], 1),
(frames[i+1], 0) (the first and last key omit the missing neighbour), all CONSTANT, with
constant extrapolation. So at every time t, including subframes and times outside the baked
range, exactly one key has value 1 (the last one whose frame is <= t, or the first key
before the range) and all others 0: no blending between wrinkle states, which would cancel
amplitude (the reason for CWF interpolation in the first place).

F-curves are made through layered Actions (Blender 4.4+: slot, layer, keyframe strip,
channelbag; 5.x has no ``Action.fcurves``) or, on 4.2/4.3, through ``Action.fcurves``.
They are read back with :mod:`cwf_addon.bake.fcurves`.
"""
from __future__ import annotations

import numpy as np

from ... import core


def key_name(frame):
    return f"frame_{int(frame):04d}"


def has_layered_actions():
    import bpy
    props = bpy.types.Action.bl_rna.properties
    return hasattr(bpy.types, "ActionKeyframeStrip") and "slots" in props and "layers" in props


def new_action_fcurves(id_data, name, layered=None):
    """A new Action assigned to ``id_data``; returns (action, fcurve collection with .new()).

    ``layered=None`` picks the layered API when Blender has it; ``False`` forces the
    legacy ``Action.fcurves`` (only possible where it exists, i.e. up to 4.5)."""
    import bpy
    layered = has_layered_actions() if layered is None else layered
    action = bpy.data.actions.new(name)
    ad = id_data.animation_data_create()
    if layered:
        slot = action.slots.new(id_type=id_data.id_type, name=id_data.name)
        layer = action.layers.new("Layer")
        strip = layer.strips.new(type='KEYFRAME')
        bag = strip.channelbags.new(slot)
        ad.action = action
        ad.action_slot = slot
        return action, bag.fcurves
    ad.action = action
    return action, action.fcurves


def step_keyframes(frames):
    """The (co (p, 2) float32) keyframe points of every key's switching F-curve.

    Returns a list, one (p, 2) array per frame: (frame, value) pairs."""
    frames = np.asarray(frames, dtype=np.float64)
    out = []
    for i, f in enumerate(frames):
        pts = []
        if i > 0:
            pts.append((frames[i - 1], 0.0))
        pts.append((f, 1.0))
        if i + 1 < frames.size:
            pts.append((frames[i + 1], 0.0))
        out.append(np.asarray(pts, dtype=np.float32))
    return out


def active_key_index(frames, t):
    """Index of the key active at time ``t`` (float): the rule the F-curves implement."""
    frames = np.asarray(frames, dtype=np.float64)
    return int(max(np.searchsorted(frames, t, side="right") - 1, 0))


def write_shape_keys(obj, frames, positions, basis=None, layered=None):
    """Add a Basis and one absolute shape key per frame, keyed so exactly one is active.

    Parameters
    ----------
    obj : bpy.types.Object      mesh object without shape keys
    frames : (k,) int           strictly increasing scene frames
    positions : (k, n, 3)       positions per frame, object space (stored float32)
    basis : (n, 3) or None      Basis positions (default: the mesh's current positions)
    Returns the Action.
    """
    frames = np.asarray(frames, dtype=np.int64)
    if frames.size and np.any(np.diff(frames) <= 0):
        bad = int(np.flatnonzero(np.diff(frames) <= 0)[0]) + 1
        raise core.CWFError(f"frames: expected strictly increasing frames, got frame "
                             f"{frames[bad]} after {frames[bad - 1]} at index {bad}")
    me = obj.data
    n = len(me.vertices)
    if basis is not None:
        me.vertices.foreach_set("co", np.ascontiguousarray(basis, dtype=np.float32).ravel())
    obj.shape_key_add(name="Basis", from_mix=False)
    key = me.shape_keys
    key.use_relative = True
    blocks = []
    for i, f in enumerate(frames):
        kb = obj.shape_key_add(name=key_name(f), from_mix=False)
        pos = np.ascontiguousarray(positions[i], dtype=np.float32).reshape(n * 3)
        kb.data.foreach_set("co", pos)
        kb.slider_min, kb.slider_max = 0.0, 1.0
        blocks.append(kb)
    action, fcurves = new_action_fcurves(key, f"{obj.name}_frames", layered=layered)
    for kb, pts in zip(blocks, step_keyframes(frames)):
        fc = fcurves.new(f'key_blocks["{kb.name}"].value')
        fc.keyframe_points.add(len(pts))
        fc.keyframe_points.foreach_set("co", pts.ravel())
        for kp in fc.keyframe_points:
            kp.interpolation = 'CONSTANT'
        fc.extrapolation = 'CONSTANT'
        fc.update()
    return action
