"""Bake: interpolate the keyframes, upsample every frame, write ``<name>_wrinkles``.

Three steps, so that a cancel or an error leaves the scene exactly as it was:

1. :func:`gather` (main thread) reads everything from Blender into a :class:`BakeInput`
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
import os
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ... import core
from ..mesh import bridge, modifiers
from . import cache, cost, pc2, segments, shapekeys
from ..data import layers, profile
from ..authoring import regions
from ..viewport import scrub
from . import result as result_mark
from ..authoring.keyframes import collect_wrinkle_keyframes

RESULT_SUFFIX = "_wrinkles"
AMP_ATTR, PHASE_ATTR = "cwf_amplitude", "cwf_phase"


# ------------------------------------------------------------------------ data
@dataclass
class LayerInput:
    """One baked wrinkle layer (issue 14), as plain data: what :class:`BakeInput` holds per
    layer. keyframes : list of (frame, core.cwf.CWF); profiles : k Profiles or None (Sine)."""
    name: str
    keyframes: list
    scale: float = 1.0
    interp_options: dict = field(default_factory=dict)
    profiles: list | None = None
    sequence: list | None = None


@dataclass
class BakeInput:
    """Everything the job needs, as plain arrays (no bpy).

    V : (n, 3) float64 rest positions, F : (m, 3) int64 triangles of the wrinkle mesh
    (:func:`cwf_addon.mesh.bridge.wrinkle_mesh`: the base after its topology modifiers)
    keyframes : list of (frame, core.cwf.CWF), sorted by frame
    frames : (k,) int64 scene frames to bake, increasing
    deformed : (k, n, 3) float64 evaluated base positions per frame, or None (rest)
    sequence : optional list of k CWFs that replaces the interpolation (precomputed)
    layers : list of LayerInput, every baked layer (issue 14); the per-layer fields here
        (keyframes, scale, interp_options, profiles, sequence) are those of layers[0], and
        with one layer (or none listed) the bake is exactly the one-layer bake
    """
    name: str
    V: np.ndarray
    F: np.ndarray
    keyframes: list
    frames: np.ndarray
    levels: int
    scale: float = 1.0
    deformed: np.ndarray | None = None
    sequence: list | None = None
    pc2_path: str | None = None
    frame_attributes: bool = False
    attr_frame: int | None = None
    interp_options: dict = field(default_factory=dict)
    precision: str = "double"
    profiles: list | None = None     # k core.profiles.Profile (per frame), None = Sine
    layers: list = field(default_factory=list)

    def layer_input(self, layer):
        """This input with ``layer``'s (a LayerInput) keyframes, options, scale, profiles."""
        return replace(self, keyframes=layer.keyframes, scale=layer.scale,
                       interp_options=layer.interp_options, profiles=layer.profiles,
                       sequence=layer.sequence, layers=[layer])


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


# ---------------------------------------------------------------- plain logic
def parse_frames(text):
    """'A:B' (inclusive) or 'A' -> (A, B); CWFError otherwise."""
    try:
        parts = [int(p) for p in str(text).split(":")]
    except ValueError:
        raise core.CWFError(f"--frames: expected A:B (integers), got {text!r}") from None
    if len(parts) == 1:
        parts = parts * 2
    if len(parts) != 2 or parts[1] < parts[0]:
        raise core.CWFError(f"--frames: expected A:B with A <= B, got {text!r}")
    return parts[0], parts[1]


def frames_to_bake(scene_range, settings_range=None, override=None):
    """(k,) int64 frames: ``override`` (A, B) wins, then the object's custom range, then
    the scene range; all inclusive."""
    a, b = override or settings_range or scene_range
    if b < a:
        raise core.CWFError(f"frames: end {b} is before start {a}")
    return np.arange(int(a), int(b) + 1, dtype=np.int64)


# Keyword arguments of interpolate_keyframes that do not change a segment's result.
def interpolate_sequence(mesh, keyframes, frames, progress, should_cancel, **options):
    """Per-frame CWFs for ``frames`` from ``keyframes`` [(frame, CWF)] (one space-time solve).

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
                                      **options)


def compute(inp: BakeInput, progress, should_cancel):
    """The bake job (numpy only). See the module docstring. A failed or cancelled job leaves
    the segment cache as it found it (:func:`cwf_addon.bake.segments.rollback`)."""
    with segments.rollback(inp.interp_options.get("cache")):
        if len(inp.layers) > 1:
            return _compute_layers(inp, progress, should_cancel)
        return _compute(inp, progress, should_cancel)


def _compute_layers(inp: BakeInput, progress, should_cancel):
    """Several layers: each one's interpolation and upsampling (:func:`_compute`, heights
    only), then the sum ``X + Σ_l s_l·a_l·P_l(φ_l)·N`` on the shared fine mesh (rest or
    deformed per frame). ``amp`` is the sum of the layers' amplitudes, ``phase`` the first
    layer's. The segment cache keeps every layer's segments."""
    t0 = time.perf_counter()
    n = len(inp.layers)
    parts = []
    for j, layer in enumerate(inp.layers):
        sub_inp = inp.layer_input(layer)
        sub_inp.interp_options = dict(layer.interp_options, prune=False)
        a, b = j / n, (j + 1) / n

        def sub(f, msg="", a=a, b=b, name=layer.name):
            progress(a + (b - a) * f, f"layer '{name}': {msg}")
        try:
            parts.append(_compute(sub_inp, sub, should_cancel, heights=True))
        except core.Cancelled:
            raise
        except core.CWFError as err:
            raise type(err)(f"layer '{layer.name}': {err}") from None
    segments.prune_layers(core.TriMesh(inp.V, inp.F),
                          [(x.keyframes, x.interp_options) for x in inp.layers])
    first = parts[0]
    H = first.heights
    for p in parts[1:]:
        H = H + p.heights
    mesh = core.TriMesh(inp.V, inp.F)
    up = cache.upsampler(mesh, inp.levels)
    k = first.frames.size
    positions = np.empty((k,) + np.asarray(up.V).shape, dtype=np.float32)
    for i in range(k):
        if should_cancel():
            raise core.Cancelled()
        if inp.deformed is not None:
            X = up.fine_positions(inp.deformed[i])
            positions[i] = X + H[i][:, None] * up.fine_normals(X)
        else:
            positions[i] = np.asarray(up.V) + H[i][:, None] * np.asarray(up.N)
    amp = np.sum([p.amp for p in parts], axis=0, dtype=np.float32)
    timings = {key: sum(p.timings.get(key, 0.0) for p in parts) for key in first.timings}
    warning = next((p.profile_warning for p in parts if p.profile_warning), None)
    return BakeResult(frames=first.frames, Vf=first.Vf, Ff=first.Ff, positions=positions,
                      amp=amp, phase=first.phase, core_seconds=time.perf_counter() - t0,
                      timings=timings, profile_warning=warning)


def _compute(inp: BakeInput, progress, should_cancel, heights=False):
    """One layer's bake (:func:`compute`); ``heights`` True returns the per-frame fine
    heights ``s·a·P(φ)`` (k, nf) float64 in ``BakeResult.heights`` instead of positions."""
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

    if inp.sequence is not None:
        seq = list(inp.sequence)
        if len(seq) != k:
            raise core.CWFError(f"sequence: expected {k} frames, got {len(seq)}")
    else:
        seq = interpolate_sequence(mesh, inp.keyframes, frames, sub(0.0, 0.6),
                                   should_cancel, **inp.interp_options)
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
    s = float(inp.scale)
    profiles = inp.profiles if inp.profiles is not None else [None] * k
    if len(profiles) != k:
        raise core.CWFError(f"profiles: expected {k} frames, got {len(profiles)}")
    warning = None
    t2 = time.perf_counter()
    prev = prev_profile = None
    for i in range(k):
        if should_cancel():
            raise core.Cancelled()
        c, prof = seq[i], profiles[i]
        same = prev is not None and c is prev
        if same:
            amp[i], phase[i] = amp[i - 1], phase[i - 1]
        else:
            # Full z = a·z̃ with amp=None: z̃ of interpolated frames is not unit (the CWF
            # model), and the reference upsamples exactly a·z̃ (ALGORITHMS.md B.1).
            r = up(c.omega, None, np.asarray(c.amp) * np.asarray(c.z), precision=inp.precision)
            amp[i] = r.amp
            phase[i] = np.angle(r.z)
        if heights:
            H[i] = s * (r.z.real if prof is None or prof.is_sine else prof.height(r.z))
        elif inp.deformed is not None:
            X = up.fine_positions(inp.deformed[i])
            h = r.z.real if prof is None else prof.height(r.z)   # a·P(φ); Sine: Re z'
            positions[i] = X + (s * h)[:, None] * up.fine_normals(X)
        elif same and prof is prev_profile:
            positions[i] = positions[i - 1]
        else:
            positions[i] = r.wrinkled(s, prof)   # V + s·a·P(φ)·N (Sine: bit for bit)
        if warning is None and prof is not None and not prof.is_sine:
            warning = profile.resolution_message(prof, r) or ""
        prev, prev_profile = c, prof
        progress(0.6 + 0.4 * (i + 1) / k, f"frame {frames[i]} ({i + 1}/{k})")
    timings["upsample"] = time.perf_counter() - t2
    return BakeResult(frames=frames, Vf=Vf.astype(np.float32), Ff=Ff.astype(np.int32),
                      positions=positions, amp=amp, phase=phase,
                      core_seconds=time.perf_counter() - t0, timings=timings,
                      profile_warning=warning or None, heights=H)


# ---------------------------------------------------------------- Blender side
def result_name(obj):
    return f"{obj.name}{RESULT_SUFFIX}"


def gather(obj, scene=None, frames=None, levels=None, pc2_path=None, use_pc2=None,
           sequence=None, deform=None, interp_options=None, precision=None, max_memory=None,
           layer_names=None):
    """Read a :class:`BakeInput` from ``obj`` (main thread; the scene is left unchanged).

    Parameters
    ----------
    frames : (A, B) inclusive, or None for the object's custom range / the scene range
    levels : int or None (object setting)
    pc2_path : path or None; ``use_pc2`` None means the object's setting
    sequence : optional list of per-frame CWFs replacing the interpolation
    deform : 'AUTO' | 'ON' | 'OFF' or None (object setting)
    interp_options : dict of keyword arguments for core.interpolation.interpolate_keyframes
        (``ratios``, ``solver``, ``resolution``, ``region`` for one region on every
        segment, …) and of :func:`cwf_addon.bake.segments.interpolate_range` (``every``,
        ``cache``, ``regions``); the object's defaults from
        :func:`cwf_addon.bake.segments.bake_options` (per-segment regions, its cache folder)
    precision : 'double' | 'single' or None (object setting ``use_single_precision``):
        arithmetic of the per-frame upsampling (core.subdivision.Upsampler)
    max_memory : bytes or None (the add-on preference): the bake is refused before any
        heavy work if its estimate (:mod:`cwf_addon.bake.cost`) is larger
    layer_names : list of layer names or None: bake only these layers (mute and solo
        ignored); None bakes every layer that is not muted (only the soloed ones while any
        is soloed, :func:`cwf_addon.data.layers.baked_layers`)
    """
    import bpy
    scene = bpy.context.scene if scene is None else scene
    if obj is None or obj.type != 'MESH':
        raise core.CWFError("object: expected a mesh object")
    s = obj.cwf
    settings_range = (s.frame_start, s.frame_end) if s.use_frame_range else None
    fr = frames_to_bake((scene.frame_start, scene.frame_end), settings_range, frames)
    # cost control first: nothing heavy (edit solves, frame evaluation) before the budget check
    levels = cost.check_levels(s.levels if levels is None else int(levels))
    cost.check(cost.estimate_object(obj, fr, levels, deform),
               cost.max_memory() if max_memory is None else max_memory, f"object '{obj.name}'")
    wm = bridge.wrinkle_mesh(obj)       # the mesh the artist sees (topology modifiers applied)
    mesh = wm.mesh
    order = layers.baked_layers(obj, layer_names)
    if sequence is not None and len(order) > 1:
        raise core.CWFError(f"sequence: object '{obj.name}' bakes {len(order)} layers; a "
                             "precomputed sequence replaces one layer (give layers=[name])")
    baked = []
    for li in order:
        with layers.active(obj, li):      # the per-layer readers act on the active layer
            baked.append(_gather_layer(obj, mesh, fr, sequence, interp_options,
                                       len(obj.cwf.layers) > 1))
    use_pc2 = s.use_pc2 if use_pc2 is None else bool(use_pc2)
    if pc2_path is not None:
        use_pc2 = True
    if not use_pc2:
        cost.check_shape_keys(len(fr), f"object '{obj.name}'")
    path = None
    if use_pc2:
        path = bpy.path.abspath(pc2_path if pc2_path is not None else s.pc2_path)
        if not path or path.endswith(os.sep):
            raise core.CWFError("pc2_path: expected a file path")
        parent = Path(path).parent
        if not parent.is_dir():
            raise core.CWFError(f"pc2_path: folder {parent} does not exist")
    if precision is None:
        precision = "single" if s.use_single_precision else "double"
    if precision not in ("double", "single"):
        raise core.CWFError(f"precision: expected 'double' or 'single', got {precision!r}")
    deform = s.deform if deform is None else deform
    deformed = None
    if deform == 'ON' or (deform == 'AUTO' and modifiers.is_deforming(obj)):
        deformed = _evaluated_frames(obj, scene, fr, wm)
    first = baked[0]
    return BakeInput(name=obj.name, V=np.array(mesh.V), F=np.array(mesh.F),
                     keyframes=first.keyframes, frames=fr, levels=levels,
                     scale=first.scale, deformed=deformed, sequence=first.sequence,
                     pc2_path=path, frame_attributes=bool(s.store_frame_attributes),
                     attr_frame=int(scene.frame_current), interp_options=first.interp_options,
                     precision=precision, profiles=first.profiles, layers=baked)


def _gather_layer(obj, mesh, frames, sequence, interp_options, named):
    """The :class:`LayerInput` of the active layer of ``obj`` (main thread); ``named``: the
    object has several layers, so a missing keyframe names the layer."""
    layer = obj.cwf.layer
    keyframes = wrinkle_keyframes(obj, mesh) if sequence is None else []
    if sequence is None and not keyframes:
        where = f"object '{obj.name}': layer '{layer.name}'" if named else f"object '{obj.name}'"
        raise core.CWFError(f"{where}: has no wrinkle keyframes (add one first"
                             f"{', or mute the layer' if named else ''})")
    options = dict(interp_options or {})
    if sequence is None and len(keyframes) > 1:
        options = segments.bake_options(obj, mesh, options)
    return LayerInput(name=layer.name, keyframes=keyframes, scale=float(layer.displacement_scale),
                      interp_options=options, profiles=profile.profiles_at(obj, frames),
                      sequence=sequence)


def region_labels(obj, mesh):
    """The edit regions' labels (core.regions.RegionLabels) for the interpolation's active
    set and kinetic weight, or None without regions."""
    return regions.edit_region_labels(obj, mesh)


def wrinkle_keyframes(obj, mesh):
    """[(frame, CWF)] the bake interpolates: the stored keyframes plus the region edits
    (:func:`cwf_addon.authoring.keyframes.collect_wrinkle_keyframes`)."""
    return collect_wrinkle_keyframes(obj, mesh=mesh)


def _evaluated_frames(obj, scene, frames, wm):
    """(k, n, 3) evaluated positions of the wrinkle mesh ``wm`` at each frame, or None when
    nothing moves (:func:`cwf_addon.mesh.bridge.deformed_frames`; the current frame is restored;
    the timeline scrub is suspended meanwhile)."""
    with scrub.suspended():
        return bridge.deformed_frames(obj, scene, frames, wm)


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


def write(obj, inp: BakeInput, result: BakeResult, scene=None):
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
    result.timings["write"] = time.perf_counter() - t0
    return ob


def bake_object(obj, frames=None, levels=None, pc2_path=None, use_pc2=None, sequence=None,
                progress=None, should_cancel=None, scene=None, deform=None,
                interp_options=None, precision=None, max_memory=None, layers=None):
    """Gather, compute and write in this thread; returns (result object, BakeResult).

    ``layers``: names of the layers to bake (None: the unmuted/soloed ones, :func:`gather`).

    ``progress(fraction, message)`` and ``should_cancel()`` as in :mod:`cwf_addon.bake.jobs`."""
    progress = (lambda f, m="": None) if progress is None else progress
    should_cancel = (lambda: False) if should_cancel is None else should_cancel
    inp = gather(obj, scene=scene, frames=frames, levels=levels, pc2_path=pc2_path,
                 use_pc2=use_pc2, sequence=sequence, deform=deform,
                 interp_options=interp_options, precision=precision, max_memory=max_memory,
                 layer_names=layers)
    with segments.rollback(inp.interp_options.get("cache")):     # a failed write too
        result = compute(inp, progress, should_cancel)
        ob = write(obj, inp, result, scene=scene)
    return ob, result
