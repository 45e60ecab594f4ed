"""The render-farm sub-commands of :mod:`cwf_addon.cli` (``farm-job`` and the task commands).

``farm-job --blend SHOT.blend [--object NAME]... [--frames A:B] [--levels N] [--pc2 |
--blend-out] --out BUNDLE_DIR [--output DIR] [--cache DIR] [--worker-command CMD]
[--render] [--chunk N]``
    Write an OpenJD job bundle (:mod:`cwf_addon.farm.bundle`).
``farm-solve``, ``farm-bake``, ``farm-render``
    One task each (:mod:`cwf_addon.farm.tasks`); the bundle's steps call them.
"""
from __future__ import annotations

import shlex
import time
from pathlib import Path

from ... import core
from ...core import atomic
from ...core.cli import _common
from ..bake import checks
from ..blendfile import open_blend


def add_commands(sub):
    """Add the farm sub-parsers to ``sub`` (argparse sub-parsers of the cwf CLI)."""
    j = sub.add_parser("farm-job", help="write an Open Job Description job bundle of a bake")
    j.add_argument("--blend", required=True, metavar="SHOT.blend")
    j.add_argument("--object", action="append", metavar="NAME",
                   help="object to bake (repeatable; default: every object with keyframes)")
    j.add_argument("--frames", metavar="A:B")
    j.add_argument("--levels", type=int, metavar="N")
    mode = j.add_mutually_exclusive_group()
    mode.add_argument("--pc2", action="store_true", help="PC2 caches + Mesh Cache modifiers")
    mode.add_argument("--blend-out", action="store_true", help="shape keys (the default)")
    j.add_argument("--out", required=True, metavar="BUNDLE_DIR")
    j.add_argument("--output", metavar="DIR",
                   help="results folder (default: <shot folder>/<shot>_cwf_farm)")
    j.add_argument("--cache", metavar="DIR",
                   help="segment cache folder (default: <shot folder>/cwf_cache)")
    j.add_argument("--worker-command", metavar="CMD", help="default: "
                   "'blender -b --factory-startup -c cwf'")
    j.add_argument("--render", action="store_true", help="add a Render step")
    j.add_argument("--chunk", type=int, default=10, metavar="N", help="frames per Render task")
    s = sub.add_parser("farm-solve", help="farm task: solve one segment into the cache")
    s.add_argument("--blend", required=True)
    s.add_argument("--cache", required=True)
    s.add_argument("--object", required=True)
    s.add_argument("--segment", required=True, type=int)
    s.add_argument("--frames", metavar="A:B")
    b = sub.add_parser("farm-bake", help="farm task: bake one object from the cache")
    b.add_argument("--blend", required=True)
    b.add_argument("--cache", required=True)
    b.add_argument("--out", required=True, metavar="DIR")
    b.add_argument("--object", required=True)
    b.add_argument("--frames", metavar="A:B")
    b.add_argument("--levels", type=int)
    b.add_argument("--pc2", action="store_true")
    b.add_argument("--quiet", action="store_true")
    r = sub.add_parser("farm-render", help="farm task: render frames of a baked file")
    r.add_argument("--baked", required=True, metavar="DIR")
    r.add_argument("--file", required=True, metavar="STEM")
    r.add_argument("--frames", required=True, metavar="A:B")


def _frames(text):
    from ..bake.checks import parse_frames
    return parse_frames(text) if text else None


def run_job(args):
    import bpy

    from . import bundle as farm, tasks as farm_tasks
    if args.chunk < 1:
        raise core.CWFError(f"--chunk: expected an integer >= 1, got {args.chunk}")
    if args.levels is not None:
        checks.check_levels(args.levels, "--levels")
    frames = _frames(args.frames)
    blend = Path(args.blend).resolve()
    bundle = Path(args.out).resolve()
    output = Path(args.output) if args.output else blend.parent / f"{blend.stem}_cwf_farm"
    cache = Path(args.cache) if args.cache else blend.parent / "cwf_cache"
    # ownership before anything: the bundle folder is replaced only when farm-job wrote it,
    # the results folder written into only when a Bake task made it (or it is new/empty)
    atomic.check_output_folder(bundle, "--out", command="farm-job")
    _common.check_paths([blend], folders=[("--out", bundle)])
    atomic.check_output_folder(output, "--output", command=farm_tasks.BAKE_COMMAND)
    open_blend(blend)
    objects = farm.plan_objects(args.object, frames)
    farm_tasks.check_outputs(blend, output, [n for n, _ in objects], args.pc2)
    if args.render:
        farm_tasks.check_camera("--render")
    render = farm.bake_frame_range([n for n, _ in objects], frames) if args.render else None
    worker = args.worker_command or farm.DEFAULT_WORKER
    template, values = farm.job_template(objects, blend, output.resolve(), cache.resolve(),
                                         frames=frames, levels=args.levels,
                                         pc2=args.pc2, worker_command=worker, render=render,
                                         chunk=args.chunk)
    farm.write_bundle(bundle, template, values, note={"command": "farm-job",
                                                      "blend": str(blend)})
    counts = farm.count_tasks(template)
    bpy.ops.wm.read_homefile(use_empty=True)
    print(f"wrote job bundle {bundle}: {len(objects)} objects, "
          + ", ".join(f"{k} {v} tasks" for k, v in counts.items()), flush=True)
    print("run it here: openjd run " + shlex.quote(str(bundle / "template.yaml"))
          + " --step Bake --run-dependencies "
          + " ".join(shlex.quote(a) for a in farm.openjd_run_args(values)), flush=True)
    return 0


def run_solve(args):
    from . import tasks as farm_tasks
    from .bundle import decode_name
    farm_tasks.solve_task(args.blend, args.cache, decode_name(args.object), args.segment,
                          frames=_frames(args.frames))
    return 0


def run_bake(args):
    from . import tasks as farm_tasks
    from ..bake import jobs
    progress = (lambda f, m="": None) if args.quiet else jobs.print_progress()
    from .bundle import decode_name
    farm_tasks.bake_task(args.blend, args.cache, args.out, decode_name(args.object),
                         frames=_frames(args.frames), levels=args.levels, pc2=args.pc2,
                         progress=progress)
    return 0


def run_render(args):
    from . import tasks as farm_tasks
    t0 = time.perf_counter()
    farm_tasks.render_task(args.baked, args.file, _frames(args.frames))
    print(f"rendered {args.file} frames {args.frames} ({time.perf_counter() - t0:.1f} s)")
    return 0


HANDLERS = {"farm-job": run_job, "farm-solve": run_solve, "farm-bake": run_bake,
            "farm-render": run_render}
