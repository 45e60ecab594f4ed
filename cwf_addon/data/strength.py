"""A layer's strength (Displacement Scale) per baked frame: keyframed or driven.

Artists drive wrinkle maps from a bone's angle or a shape key's value; a layer's
``displacement_scale`` takes an F-curve or a driver the same way. The bake reads it once
per frame (main thread): an F-curve is evaluated directly; a driver needs the scene at
that frame, so the scene is stepped through the frames (the current frame is restored)."""
from __future__ import annotations

import numpy as np

from ... import core
from ..bake import fcurves

MAX_SCALE = 1e6        # as cwf_addon.bake.checks.MAX_DISPLACEMENT_SCALE


def _driver(obj, path):
    ad = obj.animation_data
    if ad is None:
        return None
    return next((d for d in ad.drivers if d.data_path == path), None)


def scales_at(obj, layer, frames, scene=None):
    """The strength of ``layer`` (a CWFLayer of ``obj``) at each of ``frames``: a float when
    it is neither keyframed nor driven (the property), else a (k,) float64 array.

    A value that is not finite or outside 0 .. 1e6 is refused naming the frame."""
    path = layer.path_from_id("displacement_scale")      # cwf.layers[i].displacement_scale
    drv = _driver(obj, path)
    fc = None if drv is not None else next(
        (fc for _, fc in fcurves.id_fcurve_owners(obj) if fc.data_path == path), None)
    if drv is None and fc is None:
        return float(layer.displacement_scale)
    frames = np.atleast_1d(np.asarray(frames, dtype=np.int64))
    if fc is not None:
        vals = np.array([fc.evaluate(float(f)) for f in frames], dtype=np.float64)
        vals = np.maximum(vals, 0.0)          # the property's own minimum
    else:
        import bpy
        scene = bpy.context.scene if scene is None else scene
        cur, sub = scene.frame_current, scene.frame_subframe
        vals = np.empty(frames.size)
        try:
            for i, f in enumerate(frames):
                scene.frame_set(int(f))
                vals[i] = layer.displacement_scale
        finally:
            scene.frame_set(cur, subframe=sub)
    bad = np.flatnonzero(~np.isfinite(vals) | (vals < 0) | (vals > MAX_SCALE))
    if bad.size:
        i = int(bad[0])
        raise core.CWFError(f"object '{obj.name}': layer '{layer.name}': displacement scale "
                            f"at frame {int(frames[i])} is {vals[i]!r} (animated or driven): "
                            f"expected 0 .. {MAX_SCALE:g}")
    return float(vals[0]) if np.all(vals == vals[0]) else vals
