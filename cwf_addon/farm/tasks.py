"""The task entry points of a render-farm job (:mod:`cwf_addon.farm.bundle` writes the bundle).

Each function is one OpenJD task, run on a worker as ``<worker command> farm-solve …`` /
``farm-bake …`` / ``farm-render …`` (:mod:`cwf_addon.cli`):

* :func:`solve_task` — one segment of one object: the object's segment tasks are listed by
  :func:`cwf_addon.bake.segments.segment_tasks_of` (the bake's own list, so keys agree); a valid
  cache entry means nothing to do (not even a rewrite: bytes and mtime stay); otherwise the
  segment is solved and stored atomically (``SegmentCache.store`` → ``core.atomic``).
* :func:`bake_task` — one object: every segment must already be in the cache (a missing
  one is an error, never solved here, and nothing is created); the bake then runs with the
  cache and writes ``OUT/<object>.blend`` (shape keys), or ``OUT/<object>_wrinkles.pc2`` plus
  that .blend whose Mesh Cache modifier reads it through the relative path
  ``//<object>_wrinkles.pc2``. ``OUT`` is made by the first Bake task and carries the marker
  of :mod:`core.atomic` (command ``farm-bake``); a folder with other files and no such
  marker (the shot's own folder) is refused, and no output ever replaces the shot.
* :func:`render_task` — a frame chunk of one baked file, rendered with the file's own
  render settings into ``OUT/render/``.

A task reads the shot .blend and writes only its own outputs, so a failing task (a missing
object, a changed topology) leaves the cache and every other task's output as they were.
"""
from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

from ... import core
from ...core import atomic
from ...core.cli import _common
from ..blendfile import open_blend, save_blend
from ..data.names import file_stem as safe_name  # the object-name -> file-name rule


def output_paths(out, name, pc2=False):
    """(blend, pc2 or None) that the Bake task of object ``name`` writes under ``out``."""
    out = Path(out)
    stem = safe_name(name)
    return out / f"{stem}.blend", (out / f"{stem}_wrinkles.pc2") if pc2 else None


BAKE_COMMAND = "farm-bake"


def check_camera(what):
    """CWFError when the open file's scene has no camera (a render would fail)."""
    import bpy
    scene = bpy.context.scene
    if scene.camera is None:
        raise core.CWFError(f"{what}: the scene '{scene.name}' has no camera; add one "
                             f"(or leave out the render)")


def check_outputs(blend, out, names, pc2=False):
    """CWFError when an output of the Bake tasks of ``names`` under ``out`` would replace the
    shot ``blend`` or another task's output."""
    files = []
    for name in names:
        b, p = output_paths(out, name, pc2)
        files += [(f"--output (object '{name}')", b), (f"--output (object '{name}' PC2)", p)]
    _common.check_paths([blend], files=files)


def _make_output_folder(out, blend):
    """Create ``out`` (ours: the marker file) or accept it when a Bake task made it."""
    atomic.check_output_folder(out, "--out", command=BAKE_COMMAND)
    out.mkdir(parents=True, exist_ok=True)
    if atomic.marker_command(out) != BAKE_COMMAND:
        with atomic.atomic_write(out / atomic.MARKER) as fh:
            fh.write(json.dumps({"command": BAKE_COMMAND, "blend": str(blend)}) + "\n")


def find_object(name, option="--object"):
    """The mesh object ``name`` of the open file, or CWFError listing the mesh objects."""
    import bpy
    obj = bpy.data.objects.get(name)
    if obj is None or obj.type != 'MESH':
        names = ", ".join(o.name for o in bpy.data.objects if o.type == 'MESH') or "none"
        raise core.CWFError(f"{option}: no mesh object named '{name}' (mesh objects: {names})")
    return obj


def object_segments(obj, frames=None):
    """(WrinkleSpec, mesh, tasks, keys) of ``obj`` as its bake sees them (levels irrelevant;
    tasks: :class:`cwf_addon.bake.interp_options.SegmentTask`)."""
    from ..bake import bake, segments
    inp = bake.gather(obj, frames=frames, deform='OFF', use_pc2=False)
    mesh, tasks, keys = segments.segment_tasks_of(inp)
    return inp, mesh, tasks, keys


def solve_task(blend, cache, name, segment, frames=None, log=print):
    """Solve segment ``segment`` of object ``name`` into the cache folder; returns
    'cached' (valid entry present: nothing written) or 'solved'."""
    open_blend(blend)
    obj = find_object(name)
    _, mesh, tasks, keys = object_segments(obj, frames)
    if not 0 <= int(segment) < len(tasks):
        raise core.CWFError(f"--segment: object '{name}' has {len(tasks)} segments "
                             f"(0 .. {len(tasks) - 1}), got {segment}; re-make the job "
                             f"bundle after changing keyframes")
    s = int(segment)
    store = core.interpolation.SegmentCache(cache)
    fr = tasks[s].frames
    label = f"object '{name}' segment {s} (frames {fr[0]}..{fr[-1]}, key {keys[s][:12]})"
    if store.load(keys[s], fr, mesh.n_vertices) is not None:
        log(f"{label}: already in the cache, nothing to do", flush=True)
        return "cached"
    t0 = time.perf_counter()
    sol = core.interpolation.solve_segment(mesh, **tasks[s].kwargs())
    sol.stats["cached"] = False
    if not store.store(keys[s], sol.frames, sol.z, sol.stats):
        raise core.CWFError(f"--cache: {store.errors[-1]}")
    log(f"{label}: solved in {time.perf_counter() - t0:.2f} s, "
        f"{sol.stats.get('iterations', 0)} Newton iterations", flush=True)
    return "solved"


def require_cached(name, mesh, tasks, keys, cache):
    """CWFError naming the first segment of ``name`` that the cache lacks (or holds invalid)."""
    store = core.interpolation.SegmentCache(cache)
    for s, (t, k) in enumerate(zip(tasks, keys)):
        if store.load(k, t.frames, mesh.n_vertices) is None:
            fr = t.frames
            raise core.CWFError(f"--cache: segment {s} of object '{name}' (frames {fr[0]}.."
                                 f"{fr[-1]}, key {k[:12]}) is not in {cache}; run its Solve "
                                 f"task first")


def bake_task(blend, cache, out, name, frames=None, levels=None, pc2=False, log=print,
              progress=None):
    """Bake object ``name`` from the cache (no solve) into ``out``; returns the .blend path."""
    import bpy
    from ..bake import bake, segments
    from ..bake import pc2 as pc2_files
    blend = Path(blend).absolute()
    out = Path(out).absolute()
    if out.exists() and not out.is_dir():
        raise core.CWFError(f"--out: {out} exists and is not a folder")
    atomic.check_output_folder(out, "--out", command=BAKE_COMMAND)
    blend_out, pc2_path = output_paths(out, name, pc2)
    check_outputs(blend, out, [name], pc2)           # never the shot itself
    open_blend(blend)
    obj = find_object(name)
    _, mesh, tasks, keys = object_segments(obj, frames)   # before anything is created
    require_cached(name, mesh, tasks, keys, cache)
    _make_output_folder(out, blend)
    inp = bake.gather(obj, frames=frames, levels=levels,
                      pc2_path=str(pc2_path) if pc2 else None, use_pc2=bool(pc2))
    mesh, tasks, keys = segments.segment_tasks_of(inp)
    if tasks:
        # the farm's cache folder is shared by every object of the job: never prune it
        inp = replace(inp, layers=tuple(
            replace(x, interp_options=replace(x.interp_options, cache=str(cache), prune=False))
            for x in inp.layers))
    t0 = time.perf_counter()
    progress = (lambda f, m="": None) if progress is None else progress
    result = bake.compute(inp, progress, lambda: False)
    ob = bake.write(obj, inp, result)
    if pc2:   # relative to the open shot; the save remaps it to //<object>_wrinkles.pc2
        ob.modifiers[-1].filepath = pc2_files.blend_relative(pc2_path)
    target = save_blend(blend_out)
    log(f"baked {ob.name}: {result.frames.size} frames {result.frames[0]}..{result.frames[-1]}"
        f" from {len(tasks)} cached segments; saved {target} "
        f"({time.perf_counter() - t0:.1f} s)", flush=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    return target


def render_task(baked, stem, frames, log=print):
    """Render frames ``frames`` = (A, B) of the baked file ``baked``/``stem``.blend with its
    own render settings into ``baked``/render/``stem``_NNNN.<ext>."""
    import bpy
    baked = Path(baked)
    open_blend(baked / f"{safe_name(stem)}.blend", "--file")
    check_camera("farm-render")
    scene = bpy.context.scene
    folder = baked / "render"
    folder.mkdir(parents=True, exist_ok=True)
    ext = scene.render.file_extension
    for f in range(int(frames[0]), int(frames[1]) + 1):
        scene.frame_set(f)
        target = folder / f"{safe_name(stem)}_{f:04d}{ext}"
        bpy.ops.render.render()
        # Blender's own image writer, onto a unique temporary name renamed once (atomic)
        with core.atomic.atomic_path(target, suffix=ext) as tmp:
            bpy.data.images["Render Result"].save_render(filepath=str(tmp), scene=scene)
        log(f"rendered frame {f}: {target}", flush=True)
