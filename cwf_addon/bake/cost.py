"""Cost control before the work: memory and time of a bake or preview from its
sizes, checked against the memory budget BEFORE anything is allocated.

bpy-free except :func:`max_memory` (the add-on preference). The memory figures are
``core.budget``'s (measured peaks, see there) plus what a bake keeps: the baked frames
(positions float32 ×3, amplitude and phase float32: 20 bytes per fine vertex and frame), the
same positions again as Blender shape keys (12 bytes), and the deformed base positions when
the base is animated (float64 ×3 per coarse vertex and frame).

Time (shown as "about") is CPU seconds from :mod:`cwf_addon.bake.cost_model`: per segment of
the solve (its frames, vertices and the phase change between its stored keyframes; cached
segments cost nothing, :mod:`cwf_addon.bake.cost_segments`), per baked frame and fine vertex,
calibrated by small probes timed once per process; building the Loop operators ≈ 8 µs per
fine vertex. With several worker processes the wall time is shorter than the CPU time.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import core
from . import cost_model, cost_segments, segments

BYTES_PER_BAKED_VALUE = 20 + 12       # BakeResult arrays + Blender's shape-key copy
BYTES_PER_LAYER_VALUE = 4 + 4 + 8     # each layer's amplitude, phase (float32), height (f64)
SECONDS_PER_FINE_VERTEX_BUILD = 8e-6
SECONDS_PER_FINE_VERTEX_FRAME = 1.1e-6
ADVICE = "fewer Levels, a shorter frame range (Custom Range) or a larger Solve Every N Frames"
BUDGET_ADVICE = "raise Max Memory in the add-on's preferences (--max-memory on the command line)"
CLI_ADVICE = ("fewer --levels, a shorter --frames range or a larger Solve Every N Frames",
              "a larger --max-memory")


@dataclass(frozen=True)
class Estimate:
    """Estimated peak memory (bytes) and time (s) of one job.

    n_vertices, n_fine : coarse and fine (≈ n · 4^levels) vertex counts
    n_frames : baked frames, n_solved : frames of the space-time solve (0: none)
    """
    n_vertices: int
    n_fine: int
    levels: int
    n_frames: int
    n_solved: int
    bytes: float
    seconds: float
    parts: dict | None = None       # CPU seconds per step: solve, operators, frames, write

    def text(self):
        """'about 1.2 GB, 40 s' (the Bake panel's line)."""
        return f"about {core.budget.format_size(self.bytes)}, {format_seconds(self.seconds)}"


def format_seconds(t):
    if t < 1.0:
        return "under 1 s"
    if t < 90:
        return f"{t:.0f} s"
    if t < 5400:
        return f"{t / 60:.0f} min"
    return f"{t / 3600:.1f} h"


def solved_frames(keyframe_frames, solve_every=1):
    """Frames of the space-time solve: between each two consecutive keyframes the frames its
    segment solves under Solve Every N Frames (:func:`cwf_addon.bake.segments.guide_count`,
    the solve's own rule; every frame when exact), a keyframe shared by two segments counted
    once; 0 with fewer than two keyframes."""
    fr = sorted({int(f) for f in keyframe_frames})
    if len(fr) < 2:
        return 0
    every = max(1, int(solve_every))
    total = 1
    for a, b in zip(fr[:-1], fr[1:]):
        g = segments.guide_count(b - a, every)
        total += b - a if g is None else g - 1
    return total


def estimate_bake(n_vertices, levels, n_frames, n_solved, deforming=False, segments=None):
    """:class:`Estimate` of a bake: interpolation, upsampler, the baked frames.

    n_solved : int, or one int per baked wrinkle layer. Layers are interpolated
        one after the other (the peak is the largest layer's), each keeps its amplitudes,
        phases and float64 heights of every baked frame until they are summed
        (:data:`BYTES_PER_LAYER_VALUE`), and the times add up.
    segments : None, or one list of :class:`cwf_addon.bake.cost_model.Segment` per layer:
        the time of each layer's solve from its segments (cached ones cost nothing); None
        times each layer's ``n_solved`` frames as one segment.
    Time is CPU seconds of :mod:`cwf_addon.bake.cost_model` (calibrated by its probes)."""
    b = core.budget
    n, k = int(n_vertices), int(n_frames)
    solved = [int(x) for x in np.atleast_1d(n_solved)] or [0]
    nf = int(n * 4.0 ** int(levels))
    mem = max(b.interpolate_bytes(n, m, levels) if m else b.upsample_bytes(n, levels)
              for m in solved)
    mem += BYTES_PER_BAKED_VALUE * float(nf) * k
    if len(solved) > 1:
        mem += BYTES_PER_LAYER_VALUE * float(nf) * k * len(solved)
    if deforming:
        mem += 24.0 * n * k
    if segments is None:
        segments = [[cost_model.Segment(m)] if m else [] for m in solved]
    parts = {"solve": sum(cost_model.solve_seconds(n, segs) for segs in segments),
             "operators": SECONDS_PER_FINE_VERTEX_BUILD * nf,
             "frames": cost_model.frames_seconds(nf, k * len(solved)),
             "write": cost_model.SECONDS_PER_SHAPE_KEY_VALUE * nf * k}
    return Estimate(n, nf, int(levels), k, sum(solved), mem, sum(parts.values()), parts)


def estimate_preview(n_vertices, levels):
    """:class:`Estimate` of a preview update (one frame, the operators built once)."""
    b = core.budget
    nf = int(int(n_vertices) * 4.0 ** int(levels))
    t = SECONDS_PER_FINE_VERTEX_BUILD * nf + SECONDS_PER_FINE_VERTEX_FRAME * nf
    return Estimate(int(n_vertices), nf, int(levels), 1, 0, b.upsample_bytes(n_vertices, levels)
                    + 12.0 * nf, t)


def estimate_object(obj, frames, levels=None, deform=None):
    """:class:`Estimate` of baking ``frames`` ((k,) ints) of ``obj`` (cheap: the wrinkle
    mesh's vertex count, the keyframe frames and F-curve keys; nothing is solved).

    The vertex count is the wrinkle mesh's (:func:`cwf_addon.mesh.modifiers.wrinkle_counts`: the
    base after its topology modifiers, e.g. Subdivision Surface), the mesh the bake
    upsamples, not ``len(obj.data.vertices)``. The add-on's bake (``bake.gather``), the
    Bake panel, the preview and the command line's preflight all use this one estimate.
    Every baked wrinkle layer counts (:func:`estimate_bake`).
    """
    from ..data import layers
    from ..mesh import modifiers
    s = obj.cwf
    levels = s.levels if levels is None else int(levels)
    try:
        baked = layers.baked(obj)
    except core.CWFError:
        baked = [s.layer]                       # every layer muted: the bake refuses anyway
    solved = [solved_frames(_key_frames(obj, layer), layer.solve_every) for layer in baked]
    segs = [cost_segments.layer_segments(obj, layer, frames) for layer in baked]
    return estimate_bake(modifiers.wrinkle_counts(obj)[0], levels, len(frames), solved,
                         modifiers.base_deforms(obj, deform), segs)


def _key_frames(obj, layer):
    """Frames of ``layer``'s wrinkle keyframes as the bake plans them (Edit keyframes at
    keyed region values included)."""
    from ..authoring import regions
    from ..authoring.planners import plan_wrinkle_keyframes
    try:
        plan = plan_wrinkle_keyframes([(k.frame, k.kind) for k in layer.keyframes],
                                      regions.param_key_frames(obj, layer))
        return [p.frame for p in plan]
    except core.CWFError:
        return [k.frame for k in layer.keyframes]


MAX_SHAPE_KEY_FRAMES = 100_000
"""Most frames a bake writes as shape keys. Blender's ``shape_key_add`` costs time linear in
the keys already there (0.016 ms per key at 1,000 keys, 0.17 ms at 8,000), so a million
frames would take hours in key creation alone; PC2 (a Mesh Cache file) is linear."""


def check_shape_keys(n_frames, what):
    """Refuse a shape-key bake of more than :data:`MAX_SHAPE_KEY_FRAMES` frames."""
    if int(n_frames) > MAX_SHAPE_KEY_FRAMES:
        raise core.budget.BudgetError(
            f"{what}: {int(n_frames)} frames as shape keys is more than "
            f"{MAX_SHAPE_KEY_FRAMES} (Blender slows down with every shape key added): bake a "
            f"shorter frame range, or turn on PC2 Cache")


def check(est, limit, what, advice=(ADVICE, BUDGET_ADVICE)):
    """Raise ``core.budget.BudgetError`` if ``est`` needs more than ``limit`` bytes; the
    one-line message gives the sizes, the estimate and what to lower.

    advice : (what to lower, how to raise the budget); the command line passes
        :data:`CLI_ADVICE` (its flags) instead of the add-on's setting names.
    """
    if est.bytes > limit:
        fs = core.budget.format_size
        raise core.budget.BudgetError(
            f"{what}: {est.n_vertices} vertices × {est.n_frames} frames at {est.levels} levels "
            f"({est.n_fine} wrinkle vertices) needs {est.text()}, more than the memory budget "
            f"{fs(limit)}: use {advice[0]}, or {advice[1]}")
    return est


def announce(est, quiet=False):
    """Print the command line's estimate line (none when ``quiet``); returns ``est``."""
    if not quiet:
        print(f"estimate: {est.text()} of CPU time", flush=True)
    return est


def max_memory():
    """The memory budget in bytes: the add-on preference ``max_memory`` (GB), else
    ``core.budget.default_max_memory()`` (half the physical memory)."""
    from .. import preferences
    return preferences.max_memory_bytes()
