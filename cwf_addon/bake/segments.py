"""Segments in the add-on: the bake's interpolation one segment at a time, cached.

Between two consecutive wrinkle keyframes the space-time problem is one independent
segment (core.interpolation.segments). :func:`interpolate_range` (numpy only, any thread)
solves only the segments a frame range overlaps, each with its own edit region (the
object's regions where its two keyframes differ, ``changed_region_labels``) and its own
guide-frame count (Solve Every N Frames), through the object's on-disk
:class:`core.interpolation.SegmentCache`
(:mod:`cwf_addon.bake.cache_files`: where it lives and how it follows the file):

* a saved file keeps its cache beside it in ``//cwf_cache/<file name>/<object>/``; an
  unsaved file uses a temporary folder of this session, and the first save **moves** its
  entries beside the file (a later "Save As" elsewhere copies them): nothing is re-solved;
* after each interpolation the folder keeps every entry up to a size budget, least
  recently used first, never the current segments' (:func:`cwf_addon.bake.cache_rules.keep`):
  other layers' and a changed keyframe's old entries stay, so undo re-bakes from the cache;
* reopening the file and re-baking unchanged keyframes reads every segment from the cache.

The interpolated frames of the last solve are also kept in memory per object
(:func:`remember` / :func:`scrub_data`) for the timeline scrub (:mod:`cwf_addon.viewport.scrub`).
The options are :class:`cwf_addon.bake.interp_options.InterpOptions`, the farm's segment solves
:class:`cwf_addon.bake.interp_options.SegmentTask`.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from ... import core
from ...core.temporal_filter import AMPLITUDE_RATE, rate_limit_amplitude
from ..data import layers
from . import cache_rules
from .cache_files import cache_folder
from .interp_options import InterpOptions, SegmentTask

PARALLEL = "auto"
"""Default segment concurrency (core.interpolation.solve_segments mode): measured in
bench/sleeve.py and docs/solver_notes.md; 'auto' uses worker processes."""

SOLVER_OPTIONS = {"decrement_tol": 1e-3, "exact_block": False}
"""The add-on's "artist" Newton preset (core.interpolation.NewtonOptions fields over its
defaults), chosen here only: stop once two full Newton steps in a row predict the
remaining decrease well and below 1e-3·|E| (the ``decrement_tol`` stop), and precondition
the exact phase by per-vertex time chains always (``exact_block=False``). On the benchmark
sleeve the stop ends each segment 4–5 iterations earlier with the objective within 3e-5 of
the exact stop's (docs/solver_notes.md, "The artist stop"); the chains then bring the
sleeve's three segments from 0.82 to 0.63 of the exact solve's CPU time and three
11-frame segments of a 3,888-vertex arm from 1.06 to 0.45, each within 0.5 % of the exact
energy and 1 % of its largest per-frame step ("Artist schedules against the exact solve").
The reference CLI and ``bake-data`` keep the exact stops (``solver_options=None``). Part of
every segment key (core.interpolation.segment_key hashes every NewtonOptions field)."""

_LOCK = threading.Lock()
_SCRUB: dict = {}
_STATS: dict = {}


# ------------------------------------------------------------------ the plan of a range
def guide_count(span, every):
    """Guide frames of a segment of ``span`` + 1 frames solved every ``every`` frames:
    None (exact) for every = 1 or when it would not save a frame, else ⌈span/every⌉ + 1."""
    every = int(every)
    if every < 1:
        raise core.CWFError(f"solve_every: expected an integer >= 1, got {every}")
    if every == 1:
        return None
    g = int(math.ceil(span / every)) + 1
    return None if g >= span + 1 else max(g, 2)


def overlapping(kf_frames, first, last):
    """Indices s of the segments [f_s, f_s+1] that share more than a frame with
    [first, last] (frames outside the keyframes clamp to the end keyframes)."""
    a = max(int(first), int(kf_frames[0]))
    b = min(int(last), int(kf_frames[-1]))
    return [s for s in range(len(kf_frames) - 1)
            if kf_frames[s] < b and kf_frames[s + 1] > a]


def segment_regions(mesh, kfs, edit_regions):
    """One RegionLabels (or None: a global edit) per segment: the ``edit_regions`` (list of
    core.regions.Region) where the segment's two keyframes differ."""
    if not edit_regions:
        return [None] * (len(kfs) - 1)
    return [core.interpolation.changed_region_labels(mesh, kfs[s], kfs[s + 1], edit_regions)
            for s in range(len(kfs) - 1)]


def segment_plan(mesh, keyframes, options):
    """How the bake splits ``keyframes`` [(frame, CWF)] into segment solves under
    ``options`` (:class:`InterpOptions`; one place, so the bake, the scrub and the farm's
    tasks agree on every segment key).

    Returns (kfs, labels, guides): the core.cwf.Keyframe list, each segment's region labels
    (its own edit's from ``options.edit_regions``, or ``options.region_labels`` for every
    segment when given, e.g. the reference data) and each segment's guide-frame count
    (Solve Every N Frames).
    """
    kfs = [core.cwf.Keyframe(int(f), c) for f, c in keyframes]
    if len(kfs) < 2:
        return kfs, [], []
    labels = ([options.region_labels] * (len(kfs) - 1) if options.region_labels is not None
              else segment_regions(mesh, kfs, options.edit_regions))
    guides = [guide_count(int(kfs[s + 1].frame - kfs[s].frame), options.every)
              for s in range(len(kfs) - 1)]
    return kfs, labels, guides


def segment_keys(mesh, kfs, labels, guides, options):
    """The segment-cache keys (``core.interpolation.segment_key``) of a :func:`segment_plan`
    under ``options`` (:class:`InterpOptions`), one per segment."""
    return [core.interpolation.segment_key(mesh, kfs[s], kfs[s + 1], region=labels[s],
                                           guide_frames=guides[s], **options.key_kwargs())
            for s in range(len(kfs) - 1)]


def interpolate_range(mesh, keyframes, frames, progress, should_cancel, options=None, *,
                      stats_out=None):
    """Per-frame CWFs of ``frames`` from ``keyframes`` [(frame, CWF)], solving only the
    segments the frames overlap (cached).

    Parameters
    ----------
    mesh : TriMesh;  keyframes : list of (int, core.cwf.CWF) sorted, distinct frames
    frames : (k,) int frames to return (outside the keyframes: the end keyframes)
    options : :class:`InterpOptions` (a mapping is read by ``InterpOptions.from_mapping``;
        None: the defaults). Its fields used here:
        edit_regions / region_labels : each segment's edit region (:func:`segment_plan`)
        every : Solve Every N Frames (core ``guide_frames``, one count per segment)
        cache, prune : the cache folder, trimmed to its budget afterwards when ``prune``
            (least recently used first, never the current segments')
        name : the result is remembered under it for the scrub and the stats (None: not)
        rate : limit the interpolated frames' a·z̃ to change by at most ``rate`` × the
            keyframes' largest amplitude per frame, the keyframes held
            (:func:`core.temporal_filter.rate_limit_amplitude`; layers of generated keyframes)
        the solve and run options : :meth:`InterpOptions.key_kwargs`,
            :meth:`InterpOptions.run_kwargs`
    stats_out : dict or None   filled with ``segments`` (one stats dict per solved or cached
        segment) and ``solved`` (count): this call's statistics

    Returns
    -------
    list of k core.cwf.CWF
    """
    options = InterpOptions.of(options)
    interp = core.interpolation
    kf_frames = np.array([f for f, _ in keyframes], dtype=np.int64)
    frames = np.asarray(frames, dtype=np.int64)
    first, last = int(kf_frames[0]), int(kf_frames[-1])
    by_frame = {int(f): c for f, c in keyframes}
    stats = {"segments": [], "solved": 0, "cached": 0, "cache": None}
    name = options.name
    kfs, labels, guides = segment_plan(mesh, keyframes, options)
    if len(kfs) > 1:
        need = overlapping(kf_frames, frames.min(), frames.max())
        if need:
            i0, i1 = need[0], need[-1] + 1
            seq = interp.interpolate_keyframes(
                mesh, kfs[i0:i1 + 1], region=labels[i0:i1], guide_frames=guides[i0:i1],
                progress=progress, should_cancel=should_cancel, **options.key_kwargs(),
                **options.run_kwargs(PARALLEL))
            if options.rate:
                _limit_rate(seq, keyframes, options.rate)
            CWF = core.cwf.CWF
            for i, f in enumerate(seq.frames):
                if int(f) not in by_frame:      # keyframes: their own arrays, exactly
                    by_frame[int(f)] = CWF(seq.omega[i], seq.amp[i], seq.z[i])
            stats["segments"] = seq.stats["segments"]
            stats["solved"] = sum(not s.get("cached", False) for s in seq.stats["segments"])
            stats["cached"] = len(stats["segments"]) - stats["solved"]
            stats["cache"] = seq.stats.get("cache")
            if name is not None:
                remember(name, mesh, seq)
        if options.cache is not None and options.prune:
            cache_rules.keep(options.cache, set(segment_keys(mesh, kfs, labels, guides,
                                                             options)))
    if progress is not None:
        progress(1.0, f"{stats['solved']} segment(s) solved")
    if name is not None:
        with _LOCK:
            _STATS[name] = stats
    if stats_out is not None:
        stats_out.update(stats)
    return [by_frame[min(max(int(f), first), last)] for f in frames]


def _limit_rate(seq, keyframes, rate):
    """Lower ``seq.amp`` in place of the keyframes so that a·z̃ changes by at most
    ``rate`` × A per frame (A: the largest amplitude of all ``keyframes``, so a partial bake
    limits each segment as a full one does)."""
    A = max(float(np.max(c.amp, initial=0.0)) for _, c in keyframes)
    fixed = np.isin(np.asarray(seq.frames), [int(f) for f, _ in keyframes])
    seq.amp = rate_limit_amplitude(seq.frames, seq.amp, rate, scale=A, z=seq.z, fixed=fixed)


def layer_keys(mesh, keyframes, options):
    """The segment-cache keys of one layer's interpolation of ``keyframes`` [(frame, CWF)]
    with its ``options`` (:class:`InterpOptions`, as :func:`bake_options` gives them),
    exactly as :func:`interpolate_range` prunes to them."""
    options = InterpOptions.of(options)
    return set(segment_keys(mesh, *segment_plan(mesh, keyframes, options), options))


def prune_layers(mesh, layers):
    """Trim each cache folder of ``layers`` [(keyframes, InterpOptions)] (wrinkle layers of
    one object share its folder) to its budget, never an entry of the layers' current
    segments (:func:`cwf_addon.bake.cache_rules.keep`)."""
    by_folder = {}
    for keyframes, options in layers:
        options = InterpOptions.of(options)
        if options.cache is None or options.prune is False or len(keyframes) < 2:
            continue
        by_folder.setdefault(options.cache, set()).update(layer_keys(mesh, keyframes, options))
    for cache, keep in by_folder.items():
        cache_rules.keep(cache, keep)


def last_stats(name):
    """Stats of the object's last interpolation: ``segments`` (one dict per solved range
    segment, ``cached`` True when read from the cache), the counts ``solved`` and
    ``cached``, and ``cache`` (folder, rejected entries, failed writes; None without one)."""
    with _LOCK:
        return _STATS.get(name)


def layer_stats(obj, names=None):
    """The :func:`last_stats` of each layer the last bake of ``obj`` (of the layers
    ``names``, or the baked ones) interpolated."""
    if not len(obj.cwf.layers):
        return [last_stats(obj.name)]
    return [last_stats(layers.layer_name(obj, obj.cwf.layers[i]))
            for i in layers.baked_layers(obj, names)]


# ------------------------------------------------------------------ the scrub's data
@dataclass
class ScrubData:
    """Interpolated frames of one object for the timeline scrub (coarse mesh).

    frames : (K,) int64;  omega : (K, e) float64;  zfull : (K, n) complex128 (a·z̃)
    mesh : the TriMesh they live on
    """
    frames: np.ndarray
    omega: np.ndarray
    zfull: np.ndarray
    mesh: object

    def at(self, frame):
        """(omega (e,), a·z̃ (n,)) at ``frame`` (clamped to the solved frames)."""
        i = int(np.clip(int(frame) - int(self.frames[0]), 0, self.frames.size - 1))
        return self.omega[i], self.zfull[i]


def remember(name, mesh, seq):
    """Keep ``seq`` (core.interpolation.Sequence) as the scrub data of object ``name``."""
    data = ScrubData(np.asarray(seq.frames, dtype=np.int64), np.asarray(seq.omega),
                     np.asarray(seq.amp) * np.asarray(seq.z), mesh)
    with _LOCK:
        _SCRUB[name] = data


def scrub_names():
    """Names of the objects that have scrub data."""
    with _LOCK:
        return list(_SCRUB)


def scrub_data(name):
    with _LOCK:
        return _SCRUB.get(name)


def forget(name=None):
    """Drop the scrub data and stats of one object (or of all, after a file load)."""
    with _LOCK:
        if name is None:
            _SCRUB.clear()
            _STATS.clear()
        else:
            _SCRUB.pop(name, None)
            _STATS.pop(name, None)


# ------------------------------------------------------------------ Blender side
def bake_options(obj, mesh, options, layer=None):
    """The add-on's :class:`InterpOptions` for ``layer`` (default the active one) of ``obj``
    (main thread): the layer's regions, Solve Every N Frames, resolution-independent ratios
    (layer setting, unless ``options`` says), the artist solver preset
    (:data:`SOLVER_OPTIONS`), the object's cache folder; ``options`` (a mapping of explicit
    keyword arguments, :meth:`InterpOptions.from_mapping`; a given ``region`` leaves the
    layer's regions unread) win."""
    from ..authoring import regions as _regions
    s = obj.cwf.layer if layer is None else layer
    out = dict(options or {})
    if "region" not in out and "region_labels" not in out and "edit_regions" not in out:
        out.setdefault("regions", [_regions.region_of(obj, r, mesh) for r in s.regions])
    out.setdefault("every", int(getattr(s, "solve_every", 1)))
    out.setdefault("resolution", bool(getattr(s, "use_resolution_ratios", True)))
    out.setdefault("solver_options", dict(SOLVER_OPTIONS))
    out.setdefault("cache", cache_folder(obj))
    out.setdefault("name", layers.layer_name(obj, s))
    if any(k.kind == 'DEFORMATION' for k in s.keyframes):   # generated: no pops between
        out.setdefault("rate", AMPLITUDE_RATE)
    if "workers" not in out:
        from ..preferences import segment_workers
        out["workers"] = segment_workers()
    return InterpOptions.from_mapping(out)


def segment_tasks_of(inp):
    """The segment solves of ``inp``'s interpolation, exactly as :func:`compute` runs them.

    Built on ``core.interpolation.segment_tasks`` with the keyframes and the
    :class:`InterpOptions` that :func:`cwf_addon.bake.bake.interpolate_sequence` hands to
    ``interpolate_keyframes`` (which derives its own tasks the same way), so a farm's
    per-segment solves and the bake agree on every segment key.

    Returns
    -------
    (mesh, tasks, keys) : TriMesh, list of S :class:`SegmentTask`
        (``SegmentTask.kwargs()`` for ``core.interpolation.solve_segment``), list of S hex
        keys (``core.interpolation.segment_key``): every baked layer's segments that the
        bake's frames overlap, layer after layer; a layer with fewer than two keyframes has
        none
    """
    mesh = core.TriMesh(inp.V, inp.F)
    all_tasks, all_keys = [], []
    # every baked layer in turn: the farm's tasks are object × layer × segment
    for layer in inp.layers:
        keyframes, options = list(layer.keyframes), InterpOptions.of(layer.interp_options)
        if layer.sequence is not None or len(keyframes) < 2:
            continue
        kfs, labels, guides = segment_plan(mesh, keyframes, options)
        # only the segments the bake's frames overlap, sliced as interpolate_range does
        kf_frames = np.array([f for f, _ in keyframes], dtype=np.int64)
        need = overlapping(kf_frames, np.min(inp.frames), np.max(inp.frames))
        if not need:
            continue
        i0, i1 = need[0], need[-1] + 1
        kfs, labels, guides = kfs[i0:i1 + 1], labels[i0:i1], guides[i0:i1]
        interp = core.interpolation
        _, tasks = interp.segment_tasks(mesh, kfs, region=labels, guide_frames=guides,
                                        **options.key_kwargs())
        tasks = [SegmentTask.from_core(t) for t in tasks]
        all_tasks += tasks
        all_keys += [interp.segment_key(mesh, **t.key_kwargs()) for t in tasks]
    return mesh, all_tasks, all_keys
