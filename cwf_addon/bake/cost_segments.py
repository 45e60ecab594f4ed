"""The segments a bake will solve, read cheaply from the object for the time estimate
(:mod:`cwf_addon.bake.cost_model`): per segment its solved frames, the mean phase change
between its two stored keyframes, whether both keyframes are zero (nothing to solve) and
whether the object's segment cache already holds it (nothing to solve either).

Nothing is solved: an EDIT keyframe counts with its base keyframe's stored arrays (its edit
is a stripe solve), and the cache is looked up only when every keyframe of the layer is
stored (the segment keys hash the keyframes' arrays); otherwise segments count as unsolved.
Results are remembered per layer until its keyframes, its Solve Every N Frames or the
cache folder change (the Bake panel asks on every redraw).
"""
from __future__ import annotations

import os

import numpy as np

from ... import core
from .cost_model import Segment, phase_change

_MEMO: dict = {}
_MEMO_SIZE = 64


def _signature(obj, layer, folder):
    """What the remembered segments depend on (cheap to read)."""
    items = tuple((int(k.frame), k.kind, _head(k)) for k in layer.keyframes)
    try:
        stamp = os.stat(folder).st_mtime_ns if folder else None
    except OSError:
        stamp = None
    return (obj.name, layer.name, items, int(getattr(layer, "solve_every", 1)), folder, stamp)


def _head(item):
    """A few stored z values of a keyframe (arrays replaced in place change them)."""
    try:
        z = item["_z"]
        return tuple(float(x) for x in z[:8]) + (len(z),)
    except (KeyError, TypeError, ValueError):   # missing or damaged: reading them says so
        return ()


def layer_segments(obj, layer, frames):
    """[:class:`Segment`] of the bake of ``frames`` of ``layer``, remembered; [] when the
    layer has fewer than two keyframes or its arrays cannot be read."""
    from .cache_files import cache_folder
    folder = cache_folder(obj)
    folder = str(folder) if folder is not None else None
    key = _signature(obj, layer, folder) + (int(min(frames)), int(max(frames)))
    if key not in _MEMO:
        if len(_MEMO) >= _MEMO_SIZE:
            _MEMO.clear()
        _MEMO[key] = _read(obj, layer, frames, folder)
    return _MEMO[key]


def _read(obj, layer, frames, folder):
    from ..authoring import regions
    from ..authoring.planners import plan_wrinkle_keyframes
    from ..data import storage
    from . import segments
    try:
        stored = storage.get_keyframes(obj, check=False, layer=layer)
        plan = plan_wrinkle_keyframes([(f, k) for f, k, _ in stored],
                                      regions.param_key_frames(obj, layer))
    except core.CWFError:
        return []
    if len(plan) < 2:
        return []
    by_frame = {int(f): c for f, _, c in stored}
    cwfs = [by_frame[int(p.frame if p.base is None else p.base)] for p in plan]
    kf = np.array([int(p.frame) for p in plan])
    every = int(getattr(layer, "solve_every", 1))
    cached = _cached(obj, layer, plan, cwfs, folder)
    zero = [not np.any(np.asarray(c.amp)) for c in cwfs]
    out = []
    for s in segments.overlapping(kf, int(min(frames)), int(max(frames))):
        span = int(kf[s + 1] - kf[s])
        g = segments.guide_count(span, every)
        out.append(Segment(frames=span + 1 if g is None else int(g),
                           change=phase_change(cwfs[s], cwfs[s + 1]),
                           zero=zero[s] or zero[s + 1], cached=bool(cached[s]),
                           edit=plan[s].base is not None or plan[s + 1].base is not None))
    return out


def _cached(obj, layer, plan, cwfs, folder):
    """Per segment: the object's cache folder holds its entry (keys as the bake's)."""
    n = len(plan) - 1
    if folder is None or not os.path.isdir(folder) or any(p.base is not None for p in plan):
        return [False] * n
    from ..mesh import bridge
    from . import segments
    try:
        mesh = bridge.wrinkle_mesh(obj).mesh
        opts = segments.bake_options(obj, mesh, {"workers": 1}, layer)
        planned = segments.segment_plan(
            mesh, [(int(p.frame), c) for p, c in zip(plan, cwfs)], opts)
        store = core.interpolation.SegmentCache(folder)
        return [store.path(key).is_file()
                for key in segments.segment_keys(mesh, *planned, opts)]
    except (core.CWFError, ValueError, OSError):
        return [False] * n
