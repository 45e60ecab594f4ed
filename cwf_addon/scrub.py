"""See the animation before baking: the interpolated wrinkles on the preview while scrubbing.

After a solve (``cwf.preview_solve``, a draft with Solve Every N Frames and fewer levels, or
a bake) the interpolated frames are kept in memory (:func:`cwf_addon.segments.scrub_data`).
A ``frame_change_post`` handler then writes frame f's wrinkles onto the preview object
``<name>_cwf_preview``: the CWF upsampling of ω(f), a(f)·z̃(f) (cached Upsampler) and the
displacement ``V_f + s·Re(z_f)·N_f`` on the rest surface — the bake's formula (upsampled in
single precision), so frame f equals the bake's shape key f of a non-deforming base to
float32 precision. Never a solve
in the handler; objects without scrub data, or with ``preview_animation`` off, are skipped.

The solve itself is a job (:func:`gather_solve` on the main thread, :func:`solve_job` in
any thread) that the modal operator runs like the bake (progress, Esc).
"""
from __future__ import annotations

import contextlib
import time

import numpy as np

from . import _core, segments

_last = {"seconds": None, "suspended": 0}
PRECISION = "single"
"""Arithmetic of the scrub's upsampling (core.subdivision.Upsampler ``precision``)."""


def show_frame(obj, frame):
    """Write ``frame``'s interpolated wrinkles onto the preview of ``obj``; returns the
    preview object, or None when ``obj`` has no scrub data."""
    from . import cache, preview
    t0 = time.perf_counter()
    data = segments.scrub_data(obj.name)
    if data is None:
        return None
    s = obj.cwf
    up = cache.upsampler(data.mesh, s.levels)
    omega, zfull = data.at(frame)
    # Single precision always: ~1.7x faster, within 4e-7 of the amplitude of the double
    # bake (below Blender's float32 positions); the preview is a viewport aid.
    r = up(omega, None, zfull, precision=PRECISION)
    X = (np.asarray(up.V) + (float(s.displacement_scale) * r.z.real)[:, None]
         * np.asarray(up.N)).astype(np.float32)
    ob = preview._ensure_object(obj, up)
    ob.data.vertices.foreach_set("co", X.ravel())
    ob.data.update()
    _last["seconds"] = time.perf_counter() - t0
    return ob


def last_seconds():
    """Wall time of the last :func:`show_frame` (s), or None."""
    return _last["seconds"]


@contextlib.contextmanager
def suspended():
    """No scrub updates inside (the bake samples the deforming base frame by frame)."""
    _last["suspended"] += 1
    try:
        yield
    finally:
        _last["suspended"] -= 1


def on_frame_change(scene, *_args):
    """frame_change_post: the animated previews follow the current frame."""
    import bpy
    if _last["suspended"]:
        return
    for name in segments.scrub_names():
        ob = bpy.data.objects.get(name)
        s = getattr(ob, "cwf", None) if ob is not None else None
        if s is None or not (s.show_preview and s.preview_animation):
            continue
        try:
            show_frame(ob, scene.frame_current)
        except _core.CWFError:
            continue        # a handler never raises into Blender; the next solve fixes it


def register():
    import bpy
    fn = bpy.app.handlers.persistent(on_frame_change)
    if fn not in bpy.app.handlers.frame_change_post:
        bpy.app.handlers.frame_change_post.append(fn)


def unregister():
    import bpy
    if on_frame_change in bpy.app.handlers.frame_change_post:
        bpy.app.handlers.frame_change_post.remove(on_frame_change)


# ------------------------------------------------------------------ the preview solve
def gather_solve(obj, scene=None, every=None):
    """Read what the preview solve needs (main thread): (mesh, keyframes, frames, options).

    every : int or None   Solve Every N Frames for this solve (None: the object's)."""
    import bpy
    from . import bake, bridge
    from .keyframes import collect_wrinkle_keyframes
    scene = bpy.context.scene if scene is None else scene
    if obj is None or obj.type != 'MESH':
        raise _core.CWFError("object: expected a mesh object")
    mesh = bridge.mesh_to_trimesh(obj)
    keyframes = collect_wrinkle_keyframes(obj, mesh=mesh)
    if len(keyframes) < 2:
        raise _core.CWFError(f"object '{obj.name}': needs two wrinkle keyframes to "
                             f"interpolate, has {len(keyframes)}")
    s = obj.cwf
    rng = (s.frame_start, s.frame_end) if s.use_frame_range else None
    frames = bake.frames_to_bake((scene.frame_start, scene.frame_end), rng)
    opts = segments.bake_options(obj, mesh, {} if every is None else {"every": int(every)})
    return mesh, keyframes, frames, opts


def solve_job(gathered):
    """The job ``fn(progress, should_cancel)`` of a preview solve (numpy only)."""
    mesh, keyframes, frames, opts = gathered

    def job(progress, should_cancel):
        from . import bake
        bake.interpolate_sequence(mesh, keyframes, frames, progress, should_cancel,
                                  **dict(opts))
        return segments.last_stats(opts["name"])
    return job


def finish_solve(obj, scene=None):
    """After a successful solve (main thread): the preview on, animated, at the current
    frame. Returns the preview object."""
    import bpy
    from . import preview
    scene = bpy.context.scene if scene is None else scene
    obj.cwf.preview_animation = True
    if not obj.cwf.show_preview:
        preview.set_preview(obj, True)
    return show_frame(obj, scene.frame_current)
