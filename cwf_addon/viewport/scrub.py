"""See the animation before baking: the interpolated wrinkles on the preview while scrubbing.

After a solve (``cwf.preview_solve``, a draft with Solve Every N Frames and fewer levels, or
a bake) the interpolated frames are kept in memory (:func:`cwf_addon.bake.segments.scrub_data`).
A ``frame_change_post`` handler then writes frame f's wrinkles onto the preview object
``<name>_cwf_preview``: the CWF upsampling of ω(f), a(f)·z̃(f) (cached Upsampler) and the
bake's displacement ``X_f + Σ_l s_l·a_l·P_l(φ_l)·N_f`` summed over the baked layers (each
solved layer's frames are kept under :func:`cwf_addon.data.layers.layer_name`), with each
layer's profile at f, on the rest surface or — when the base deforms — on the fine surface
of the evaluated base at f (:func:`_surface`). Upsampled in single precision, so frame f
equals the bake's shape key f to float32 precision. Never a solve in the handler; objects
without scrub data, or with ``preview_animation`` off, are skipped.

The solve itself is a job (:func:`gather_solve` on the main thread, :func:`solve_job` in
any thread) that the modal operator runs like the bake (progress, Esc).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ... import core
from ...core.displace import displace, layer_heights
from ..bake import safety, segments
from .frame_guard import is_suspended, suspended  # noqa: F401  (scrub.suspended)

PRECISION = "single"
"""Arithmetic of the scrub's upsampling (core.subdivision.Upsampler ``precision``)."""


def show_frame(obj, frame, depsgraph=None):
    """Write ``frame``'s interpolated wrinkles onto the preview of ``obj``; returns the
    preview object, or None when ``obj`` has no scrub data.

    depsgraph : the evaluated depsgraph at ``frame`` (the handler's), or None for the
    context's; read only when the base deforms (:func:`_surface`)."""
    from ..bake import cache, spec
    from ..data import layers
    from . import preview
    parts = []          # (scrub data, displacement scale, profile) of every baked layer solved
    try:
        order = layers.baked(obj)
    except core.CWFError:
        order = []
    for layer in order:
        data = segments.scrub_data(layers.layer_name(obj, layer))
        if data is not None:         # the layer's scale and profile at this frame, as the bake
            ls = spec.read_layer(obj, layer, data.mesh, [frame], keyframes=False)
            parts.append((data, ls.scale, ls.profiles[0], ls.follow_below))
    if not parts:
        return None
    mesh = parts[0][0].mesh
    up = cache.upsampler(mesh, preview.checked_levels(obj, mesh))   # checked, budgeted
    # Single precision always: ~1.7x faster, within 4e-7 of the amplitude of the double
    # bake (below Blender's float32 positions); the preview is a viewport aid.
    # The bake's rule (core.displace): X + Σ_l s_l·a_l·P_l(φ_l)·N over the layers solved.
    H = below = None
    for data, scale, prof, follow in parts:
        if data.mesh.fingerprint != mesh.fingerprint:
            continue                      # solved on another topology: the next solve fixes it
        omega, zfull = data.at(frame)
        r = up(omega, None, zfull, precision=PRECISION)
        h = layer_heights(r.z, prof, scale)
        if follow and below is not None:  # Follow Layer Below (this frame's largest)
            h = h * safety.relative(below)
        H = h if H is None else H + h
        below = r.amp
    if H is None:
        return None
    X, N = _surface(obj, mesh, up, depsgraph)
    H = safety.limited(mesh, up, X, N, H, bool(obj.cwf.limit_foldover))
    X = displace(X, N, H).astype(np.float32)
    ob = preview.ensure_object(obj, up)
    ob.data.vertices.foreach_set("co", X.ravel())
    ob.data.update()
    return ob


def _surface(obj, mesh, up, depsgraph):
    """(X, N) fine positions and unit normals the wrinkles displace: the rest surface, or,
    when the base deforms (the bake's rule: Deforming Base 'ON', or 'AUTO' with shape keys or
    deforming modifiers), the fine surface of the evaluated base at the depsgraph's frame —
    the bake's ``X = S·P_f``, ``N = normals(X)`` (cwf_addon.bake.bake)."""
    from ..mesh import bridge, modifiers
    if not modifiers.base_deforms(obj):
        return np.asarray(up.V), np.asarray(up.N)
    import bpy
    dg = bpy.context.evaluated_depsgraph_get() if depsgraph is None else depsgraph
    try:
        P = bridge.evaluated_positions(obj, dg, bridge.wrinkle_info(obj, mesh).corner_vertex)
    except core.CWFError:
        return np.asarray(up.V), np.asarray(up.N)   # the stack changes the mesh: the bake says
    if P.shape != mesh.V.shape or np.array_equal(P, mesh.V):
        return np.asarray(up.V), np.asarray(up.N)
    X = up.fine_positions(P)
    return X, up.fine_normals(X)


def on_frame_change(scene, *args):
    """frame_change_post(scene, depsgraph): the animated previews follow the current
    frame."""
    import bpy
    from ..data import layers
    if is_suspended():
        return
    for name in dict.fromkeys(layers.object_name(n) for n in segments.scrub_names()):
        ob = bpy.data.objects.get(name)
        s = getattr(ob, "cwf", None) if ob is not None else None
        if s is None or not (s.show_preview and s.preview_animation):
            continue
        try:
            show_frame(ob, scene.frame_current, args[0] if args else None)
        except core.CWFError:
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
    """Read what the preview solve needs (main thread): a list of (mesh, keyframes, frames,
    InterpOptions), one per baked layer with two or more wrinkle keyframes (a layer with one is
    constant: nothing to solve). CWFError when no layer has two.

    every : int or None   Solve Every N Frames for this solve (None: each layer's)."""
    import bpy
    from ..bake import spec
    from ..mesh import bridge
    from ..data import layers
    scene = bpy.context.scene if scene is None else scene
    if obj is None or obj.type != 'MESH':
        raise core.CWFError("object: expected a mesh object")
    mesh = bridge.mesh_to_trimesh(obj)
    frames = spec.object_frames(obj, scene)
    out, counts = [], []
    for layer in layers.baked(obj):
        ls = spec.read_layer(obj, layer, mesh, frames, required=False,
                             interp_options=None if every is None else {"every": int(every)})
        counts.append(len(ls.keyframes))
        if len(ls.keyframes) >= 2:
            out.append((mesh, list(ls.keyframes), frames, ls.interp_options))
    if not out:
        raise core.CWFError(f"object '{obj.name}': needs two wrinkle keyframes to "
                             f"interpolate, has {max(counts, default=0)}")
    return out


def solve_job(gathered):
    """The job ``fn(progress, should_cancel)`` of a preview solve (numpy only): every layer
    of :func:`gather_solve` in turn; returns the stats of the last one solved."""
    def job(progress, should_cancel):
        from ..bake import bake
        stats = None
        n = len(gathered)
        for j, (mesh, keyframes, frames, opts) in enumerate(gathered):
            def sub(f, msg="", a=j / n, b=(j + 1) / n):
                progress(a + (b - a) * f, msg)
            bake.interpolate_sequence(mesh, keyframes, frames, sub, should_cancel,
                                      replace(opts, prune=False) if n > 1 else opts)
            stats = segments.last_stats(opts.name)
        if n > 1:
            segments.prune_layers(gathered[0][0], [(k, o) for _, k, _, o in gathered])
        return stats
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
