"""Bake: interpolate the keyframes, upsample every frame, write ``<name>_wrinkles``.

Three steps, so that a cancel or an error leaves the scene exactly as it was:

1. :func:`gather` (main thread, :mod:`cwf_addon.bake.spec`) reads everything from Blender
   into a frozen :class:`~cwf_addon.bake.spec.WrinkleSpec`
   (the wrinkle mesh: the base after its topology-changing modifiers; keyframes with the
   topology check; the evaluated positions of the whole stack per frame when the base
   deforms; the current frame is restored afterwards).
2. :func:`compute` (any thread; numpy only, no ``bpy``) is the job: the space-time
   interpolation of the segments the baked frames overlap, through the object's segment
   cache (:mod:`cwf_addon.bake.segments`, core.interpolation), then per frame the CWF upsampling
   (core.subdivision.Upsampler, cached) and the displacement ``x + s·Re(z')·n`` along the
   normals of the (deformed) fine surface. Returns a :class:`BakeResult` of float32 arrays.
3. :func:`write` (main thread) checks the result (finite, float32 range), creates the
   result object (shape keys with CONSTANT F-curves, or a PC2 file + Mesh Cache modifier)
   and only then removes the previous result — only one carrying the base's mark
   (:mod:`cwf_addon.bake.result`). On failure everything it created is removed again and the
   PC2 temporary file deleted.

:func:`bake_object` runs the three in a row (headless); the modal operator runs step 2 in a
worker thread (:mod:`cwf_addon.bake.jobs`).
"""
from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ... import core
from ...core.displace import displace, layer_heights, shaped
from ..data import profile
from ..mesh import bridge
from . import cache, cache_files, checks, pc2, safety, segments, shapekeys
from . import result as result_mark
from .result import RESULT_SUFFIX, result_name  # noqa: F401  (re-exports)
from .spec import LayerSpec, WrinkleSpec, frames_to_bake, gather  # noqa: F401  (re-exports)

AMP_ATTR, PHASE_ATTR = "cwf_amplitude", "cwf_phase"


# ------------------------------------------------------------------------ data
@dataclass
class BakeResult:
    """Output of :func:`compute`.

    Vf : (nf, 3) float32 rest fine positions (Loop surface), Ff : (mf, 3) int32
    positions : (k, nf, 3) float32 wrinkled positions, one row per frame
    amp, phase : (k, nf) float32 |z'| and arg z' per frame
    """
    frames: np.ndarray
    Vf: np.ndarray
    Ff: np.ndarray
    positions: np.ndarray
    amp: np.ndarray
    phase: np.ndarray
    core_seconds: float = 0.0
    timings: dict = field(default_factory=dict)
    profile_warning: str | None = None
    notes: list = field(default_factory=list)   # one-line remarks of write() for the user
    heights: np.ndarray | None = None   # (k, nf) float64 s·a·P(φ) of one layer (layered bake)
    ratios: np.ndarray | None = None    # (k,) largest s·a/λ per frame (one layer)
    segments: tuple = (0, 0)            # (solved, cached) segments of the interpolation
    report: object = None               # cwf_addon.bake.safety.BakeReport of the bake


# ---------------------------------------------------------------- plain logic
def interpolate_sequence(mesh, keyframes, frames, progress, should_cancel, options=None,
                         stats_out=None):
    """Per-frame CWFs for ``frames`` from ``keyframes`` [(frame, CWF)] under ``options``
    (:class:`cwf_addon.bake.interp_options.InterpOptions`; one space-time solve).

    Frames before the first keyframe hold the first keyframe, frames after the last hold the
    last; with a single keyframe every frame is that keyframe."""
    if not keyframes:
        raise core.CWFError("keyframes: the object has no wrinkle keyframes (add one first)")
    kf_frames = np.array([f for f, _ in keyframes], dtype=np.int64)
    if np.any(np.diff(kf_frames) <= 0):
        dup = kf_frames[np.flatnonzero(np.diff(kf_frames) <= 0)[0]]
        raise core.CWFError(f"keyframes: two keyframes at frame {dup}")
    frames = np.asarray(frames, dtype=np.int64)
    if len(keyframes) == 1:
        progress(1.0, "one keyframe: constant")
        return [keyframes[0][1]] * frames.size
    # Segment by segment, only those ``frames`` overlap, through the object's cache
    # (cwf_addon.bake.segments: per-segment regions, Solve Every N Frames).
    return segments.interpolate_range(mesh, keyframes, frames, progress, should_cancel,
                                      options, stats_out=stats_out)


def cache_folder(spec: WrinkleSpec):
    """The segment cache folder of the object's interpolations (shared by its layers)."""
    return spec.layers[0].interp_options.cache if spec.layers else None


def compute(inp: WrinkleSpec, progress, should_cancel):
    """The bake job (numpy only). See the module docstring. A failed or cancelled job leaves
    the segment cache as it found it (:func:`cwf_addon.bake.cache_files.rollback`)."""
    if not inp.layers:
        raise core.CWFError(f"object '{inp.name}': no wrinkle layer to bake")
    t0 = time.perf_counter()
    with cache_files.rollback(cache_folder(inp)):
        if len(inp.layers) > 1:
            res = _compute_layers(inp, progress, should_cancel)
        else:
            res = _compute(inp, inp.layers[0], progress, should_cancel)
    res.report = safety.BakeReport(res.segments[0], res.segments[1],
                                   time.perf_counter() - t0, int(res.frames.size),
                                   res.report)
    return res


def _guard(inp, Ff, nf):
    """The FrameGuard of a bake (fold-over limit when ``inp.foldover``, collider)."""
    col = inp.collider
    return safety.FrameGuard(Ff, nf, foldover=inp.foldover,
                             collider=None if col is None else col.__getitem__,
                             margin=inp.collider_margin,
                             bounded=[b for lay in inp.layers for b in lay.bounded])


def _compute_layers(inp: WrinkleSpec, progress, should_cancel):
    """Several layers: each one's interpolation and upsampling (:func:`_compute`, heights
    only), then the sum ``X + Σ_l s_l·a_l·P_l(φ_l)·N`` on the shared fine mesh (rest or
    deformed per frame). ``amp`` is the sum of the layers' amplitudes, ``phase`` the first
    layer's. The segment cache keeps every layer's segments."""
    t0 = time.perf_counter()
    n = len(inp.layers)
    parts = []
    for j, layer in enumerate(inp.layers):
        sub_layer = replace(layer, interp_options=replace(layer.interp_options, prune=False))
        a, b = j / n, (j + 1) / n

        def sub(f, msg="", a=a, b=b, name=layer.name):
            progress(a + (b - a) * f, f"layer '{name}': {msg}")
        try:
            parts.append(_compute(inp, sub_layer, sub, should_cancel, heights=True))
        except core.Cancelled:
            raise
        except core.CWFError as err:
            raise type(err)(f"layer '{layer.name}': {err}") from None
    segments.prune_layers(core.TriMesh(inp.V, inp.F),
                          [(x.keyframes, x.interp_options) for x in inp.layers])
    first = parts[0]
    H = first.heights
    for j in range(1, n):                       # Σ_l s_l·a_l·P_l(φ_l), in layer order
        h = parts[j].heights
        if inp.layers[j].follow_below:          # × a_{j−1} / max a_{j−1} (over the bake)
            h = h * safety.relative(parts[j - 1].amp)
        H = H + h
    mesh = core.TriMesh(inp.V, inp.F)
    up = cache.upsampler(mesh, inp.levels)
    k = first.frames.size
    positions = np.empty((k,) + np.asarray(up.V).shape, dtype=np.float32)
    guard = _guard(inp, up.F, np.asarray(up.V).shape[0])
    ratios = np.max([p.ratios for p in parts], axis=0)
    for i in range(k):
        if should_cancel():
            raise core.Cancelled()
        X, N = fine_surface(up, inp.deformed, i)
        positions[i] = displace(X, N, guard.heights(i, first.frames[i], X, N, H[i], ratios[i]))
    amp = np.sum([p.amp for p in parts], axis=0, dtype=np.float32)
    timings = {key: sum(p.timings.get(key, 0.0) for p in parts) for key in first.timings}
    warning = next((p.profile_warning for p in parts if p.profile_warning), None)
    counts = tuple(int(sum(p.segments[j] for p in parts)) for j in (0, 1))
    return BakeResult(frames=first.frames, Vf=first.Vf, Ff=first.Ff, positions=positions,
                      amp=amp, phase=first.phase, core_seconds=time.perf_counter() - t0,
                      timings=timings, profile_warning=warning, segments=counts,
                      report=guard.report())


def _compute(inp: WrinkleSpec, layer: LayerSpec, progress, should_cancel, heights=False):
    """The bake of ``layer`` of ``inp`` (:func:`compute`); ``heights`` True returns the
    per-frame fine heights ``s·a·P(φ)`` (k, nf) float64 in ``BakeResult.heights`` instead of
    positions."""
    t0 = time.perf_counter()
    timings = {}
    mesh = core.TriMesh(inp.V, inp.F)
    frames = np.asarray(inp.frames, dtype=np.int64)
    k = frames.size
    if inp.deformed is not None and inp.deformed.shape != (k,) + mesh.V.shape:
        raise core.CWFError(f"deformed: expected shape {(k,) + mesh.V.shape}, "
                             f"got {inp.deformed.shape}")

    def sub(a, b):
        return lambda f, msg="": progress(a + (b - a) * f, msg)

    seg_stats = {}
    if layer.sequence is not None:
        seq = list(layer.sequence)
        if len(seq) != k:
            raise core.CWFError(f"sequence: expected {k} frames, got {len(seq)}")
    else:
        seq = interpolate_sequence(mesh, list(layer.keyframes), frames, sub(0.0, 0.6),
                                   should_cancel, layer.interp_options, stats_out=seg_stats)
    timings["interpolate"] = time.perf_counter() - t0
    if should_cancel():
        raise core.Cancelled()
    t1 = time.perf_counter()
    up = cache.upsampler(mesh, inp.levels)
    timings["operators"] = time.perf_counter() - t1
    Vf = np.asarray(up.V)
    Ff = np.asarray(up.F)
    nf = Vf.shape[0]
    positions = None if heights else np.empty((k, nf, 3), dtype=np.float32)
    H = np.empty((k, nf), dtype=np.float64) if heights else None
    amp = np.empty((k, nf), dtype=np.float32)
    phase = np.empty((k, nf), dtype=np.float32)
    scales = np.broadcast_to(np.asarray(layer.scale, dtype=np.float64), (k,))
    profiles = layer.profiles if layer.profiles is not None else [None] * k
    if len(profiles) != k:
        raise core.CWFError(f"profiles: expected {k} frames, got {len(profiles)}")
    warning = None
    t2 = time.perf_counter()
    prev = prev_profile = None
    guard = None if heights else _guard(inp, Ff, nf)
    ratios = np.zeros(k)
    for i in range(k):
        if should_cancel():
            raise core.Cancelled()
        c, prof = seq[i], profiles[i]
        s = float(scales[i])                  # the layer's strength (animated or driven)
        same = prev is not None and c is prev
        if same:
            amp[i], phase[i] = amp[i - 1], phase[i - 1]
        else:
            # Full z = a·z̃ with amp=None: z̃ of interpolated frames is not unit (the CWF
            # model), and the reference upsamples exactly a·z̃ (ALGORITHMS.md B.1).
            r = up(c.omega, None, np.asarray(c.amp) * np.asarray(c.z), precision=inp.precision)
            amp[i] = r.amp
            phase[i] = np.angle(r.z)
        ratios[i] = safety.amplitude_wavelength(mesh, c, s)
        if heights:
            H[i] = layer_heights(r.z, prof, s)
        elif (same and prof is prev_profile and inp.deformed is None
              and s == scales[i - 1]):
            positions[i] = positions[i - 1]
            guard.repeat(frames[i], ratios[i])
        else:
            X, N = fine_surface(up, inp.deformed, i)
            h = layer_heights(r.z, prof, s)                   # Sine: s·Re z'
            positions[i] = displace(X, N, guard.heights(i, frames[i], X, N, h, ratios[i]))
        if warning is None and shaped(prof):
            warning = profile.resolution_message(prof, r) or ""
        prev, prev_profile = c, prof
        progress(0.6 + 0.4 * (i + 1) / k, f"frame {frames[i]} ({i + 1}/{k})")
    timings["upsample"] = time.perf_counter() - t2
    return BakeResult(frames=frames, Vf=Vf.astype(np.float32), Ff=Ff.astype(np.int32),
                      positions=positions, amp=amp, phase=phase,
                      core_seconds=time.perf_counter() - t0, timings=timings,
                      profile_warning=warning or None, heights=H, ratios=ratios,
                      segments=safety.segment_counts(seg_stats.get("segments")),
                      report=None if guard is None else guard.report())


def fine_surface(up, deformed, i):
    """(X, N) fine positions and unit normals frame ``i`` displaces: the rest Loop surface
    of the upsampler ``up``, or the fine surface of the deformed base ``deformed[i]``
    (``X = S·P_i``, ``N = normals(X)``) when ``deformed`` (k, n, 3) is given."""
    if deformed is None:
        return up.V, up.N
    X = up.fine_positions(deformed[i])
    return X, up.fine_normals(X)


# ---------------------------------------------------------------- Blender side
def _collections_of(obj, scene):
    cols = list(obj.users_collection)
    return cols if cols else [scene.collection]


def check_result(name, result: BakeResult):
    """CWFError unless every array about to be written is finite and within float32 range
    (the vertex buffers of Blender and PC2 files); names the result, frame and vertex."""
    fmax = float(np.finfo(np.float32).max)
    for what, arr in (("rest positions", result.Vf), ("positions", result.positions),
                      ("amplitude", result.amp), ("phase", result.phase)):
        a = np.asarray(arr)
        if a.size and -fmax <= a.min() and a.max() <= fmax:
            continue          # min/max propagate NaN (and ±inf fails the bounds): all finite
        with np.errstate(invalid="ignore", over="ignore"):
            bad = ~np.isfinite(a) | (np.abs(a) > fmax)
        if bad.any():
            idx = np.unravel_index(int(np.flatnonzero(bad)[0]), a.shape)
            where = (f"frame {int(result.frames[idx[0]])}, vertex {idx[1]}"
                     if a.ndim >= 2 and what != "rest positions" else f"vertex {idx[0]}")
            raise core.CWFError(f"object '{name}': the bake's {what} are not finite or "
                                 f"exceed the float32 range at {where} (displacement scale "
                                 "or keyframe values too large); nothing was written")


def write(obj, inp: WrinkleSpec, result: BakeResult, scene=None):
    """Create ``<name>_wrinkles`` from ``result`` and replace the previous one (main thread).

    Only a previous result carrying ``obj``'s mark (:mod:`cwf_addon.bake.result`) is replaced;
    if ``obj.cwf.result`` or the name points at an object the bake did not make, that
    object is left alone, the new result is made beside it and ``result.notes`` says so.
    The PC2 cache is written atomically (core.atomic.atomic_write) and installed last;
    on any failure everything created here is removed and no file is changed."""
    import bpy
    scene = bpy.context.scene if scene is None else scene
    check_result(obj.name, result)
    t0 = time.perf_counter()
    name = result_name(obj)
    created = {"obj": None, "mesh": None, "action": None}
    stack = contextlib.ExitStack()
    try:
        with stack:
            me = bridge.new_mesh(name + ".cwf_tmp", result.Vf, result.Ff)
            created["mesh"] = me
            if hasattr(me, "shade_smooth"):   # 4.1+
                me.shade_smooth()
            j = 0
            if inp.attr_frame is not None:
                j = shapekeys.active_key_index(result.frames, inp.attr_frame)
            bridge.set_point_attribute(me, AMP_ATTR, result.amp[j])
            bridge.set_point_attribute(me, PHASE_ATTR, result.phase[j])
            if inp.frame_attributes:
                for i, f in enumerate(result.frames):
                    bridge.set_point_attribute(me, f"{AMP_ATTR}_{int(f):04d}", result.amp[i])
                    bridge.set_point_attribute(me, f"{PHASE_ATTR}_{int(f):04d}",
                                               result.phase[i])
            me["cwf_frames"] = [int(result.frames[0]), int(result.frames[-1])]
            me["cwf_levels"] = int(inp.levels)
            ob = bpy.data.objects.new(name + ".cwf_tmp", me)
            created["obj"] = ob
            if inp.pc2_path:
                final = Path(inp.pc2_path)
                fh = stack.enter_context(core.atomic.atomic_write(final, "wb"))
                pc2.write_pc2_to(fh, result.positions, start_frame=float(result.frames[0]))
                pc2.add_mesh_cache(ob, pc2.blend_relative(final), result.frames[0])
            else:
                created["action"] = shapekeys.write_shape_keys(ob, result.frames,
                                                               result.positions)
                ob.active_shape_key_index = 0
            for col in _collections_of(obj, scene):
                col.objects.link(ob)
            ob.parent = obj
            ob.matrix_parent_inverse.identity()
            ob.matrix_basis.identity()
            old, foreign = result_mark.find_our_result(obj, name)
            result_mark.mark(ob, obj)
            # leaving the stack installs the PC2 file (rename over the old one)
    except BaseException:
        if created["obj"] is not None:
            bpy.data.objects.remove(created["obj"], do_unlink=True)
        if created["mesh"] is not None and created["mesh"].users == 0:
            bpy.data.meshes.remove(created["mesh"])
        if created["action"] is not None:
            bpy.data.actions.remove(created["action"])
        raise
    # Success: nothing below can fail on valid data.
    if old is not None:
        result_mark.remove_result(old)
    ob.name = name
    me.name = name
    if created["action"] is not None:
        created["action"].name = f"{name}_frames"
    obj.cwf.result = ob
    if foreign is not None:
        result.notes.append(f"object '{obj.name}': '{foreign}' was not made by the bake and "
                            f"was left alone; the result is '{ob.name}'")
    result_mark.hide_base(obj)
    profile.remember_warning(obj.name, result.profile_warning)
    safety.remember(obj.name, result.report)
    result.timings["write"] = time.perf_counter() - t0
    return ob


def bake_object(obj, frames=None, levels=None, pc2_path=None, use_pc2=None, sequence=None,
                progress=None, should_cancel=None, scene=None, deform=None,
                interp_options=None, precision=None, max_memory=None, layers=None,
                workers=None):
    """Gather, compute and write in this thread; returns (result object, BakeResult), a
    pair whose ``report`` is the bake's :class:`cwf_addon.bake.safety.BakeReport`.

    ``layers``: names of the layers to bake (None: the unmuted/soloed ones, :func:`gather`).
    ``workers``: worker processes solving segments at once, at most one per segment (1:
    serial; None: the Worker Processes preference, else one per core); the result is the
    same whichever number runs.

    ``progress(fraction, message)`` and ``should_cancel()`` as in :mod:`cwf_addon.bake.jobs`."""
    progress = (lambda f, m="": None) if progress is None else progress
    should_cancel = (lambda: False) if should_cancel is None else should_cancel
    if workers is not None:
        interp_options = {**(interp_options or {}), "workers": checks.check_workers(workers)}
    inp = gather(obj, scene=scene, frames=frames, levels=levels, pc2_path=pc2_path,
                 use_pc2=use_pc2, sequence=sequence, deform=deform,
                 interp_options=interp_options, precision=precision, max_memory=max_memory,
                 layer_names=layers)
    with cache_files.rollback(cache_folder(inp)):     # a failed write too
        result = compute(inp, progress, should_cancel)
        ob = write(obj, inp, result, scene=scene)
    return safety.Baked(ob, result)
