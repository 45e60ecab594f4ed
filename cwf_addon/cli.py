"""Headless command line: ``blender -b scene.blend -c cwf …`` and ``python -m cwf_addon …``.

One handler, :func:`main` (``argv -> int``), serves both: Blender calls
:func:`cli_command` (registered with ``bpy.utils.register_cli_command("cwf", …)``), and
``python -m cwf_addon`` (the PyPI ``bpy`` module) calls :func:`main` with ``standalone=True``.

Commands
--------
``bake --object NAME [--blend FILE] [--frames A:B] [--levels N] [--pc2 PATH] [--single] [--out OUT.blend]``
``[--cache DIR | --no-cache]``
    Bake the object's wrinkle keyframes. Without ``--out`` the open file is saved in place.
    The segment cache goes beside the file saved (``cwf_cache/<file name>/``), never beside
    an input that is not written; a cache that cannot be written only costs the re-solve.
``bake-data DATA.json --out OUT.blend [--frames A:B] [--levels N] [--pc2 PATH] [--single] [--name NAME]``
    Import a reference-format data set into an empty file (mesh, keyframe 0, data.json's
    edit as the target keyframe; scene frames 1..num_frame = data frames 0..num_frame−1),
    bake it and save.

``farm-job …``, ``farm-solve …``, ``farm-bake …``, ``farm-render …``
    Render-farm job bundles and their tasks (:mod:`cwf_addon.farm.cli`).

``bake`` and ``bake-data`` also take ``--max-memory SIZE`` (bakes estimated above it are refused before
anything is allocated; default half the physical memory) and ``--allow-outside``.

Exit codes: 0 success; 2 bad input or failure (one line ``error: …`` on stderr naming the
file or object, no file written); 130 interrupted. Progress lines ``[ 42%] …`` and
``note: …`` lines go to stdout.

The promise: an output never replaces an input or another output (``--out``
equal to ``--blend`` is refused: omit ``--out`` to save in place); the .blend is saved
atomically under a unique temporary name (core.atomic); a PC2 path the .blend names is
resolved against it and must lie inside the folders of the command line's files or the
.blend's own folder unless ``--allow-outside``; every stored array and number is
validated and every result checked finite before it is written.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from .. import core
from ..core.cli import _common as common
from .bake import cache_files, cache_rules, checks, cost, pc2, segments
from .blendfile import open_blend, save_blend


class _ArgError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2, never SystemExit inside Blender
        raise _ArgError(f"{self.prog}: {message}")


def build_parser(prog="cwf"):
    p = _Parser(prog=prog, description="Complex Wrinkle Fields: bake wrinkle keyframes "
                                        "to shape keys or a PC2 cache, headless.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    b = sub.add_parser("bake", help="bake an object's wrinkle keyframes")
    b.add_argument("--object", required=True, metavar="NAME", help="base mesh object")
    b.add_argument("--blend", metavar="FILE", help="open this .blend first")
    b.add_argument("--layer", action="append", metavar="NAME",
                   help="bake only this wrinkle layer (repeat for several; default: every "
                        "layer that is not muted, only the soloed ones if any is)")
    _common(b)
    b.add_argument("--out", metavar="OUT.blend",
                   help="save the result here (default: save the open file in place)")
    cache_help = cache_rules.HELP
    where = b.add_mutually_exclusive_group()
    where.add_argument("--cache", metavar="DIR", help=cache_help)
    where.add_argument("--no-cache", action="store_true",
                       help="solve every segment, read and write no segment cache")
    d = sub.add_parser("bake-data", help="import a reference data set (data.json) and bake it")
    d.add_argument("data_json", metavar="DATA.json")
    d.add_argument("--out", required=True, metavar="OUT.blend")
    d.add_argument("--name", help="object name (default: the data folder's name)")
    _common(d)
    from .farm import cli as farm_cli  # farm-job and the farm task commands (render farms)
    farm_cli.add_commands(sub)
    return p


def _common(p):
    p.add_argument("--frames", metavar="A:B", help="frames to bake, inclusive "
                                                   "(default: the object's/scene's range)")
    p.add_argument("--levels", type=int, metavar="N", help="Loop levels (default: the object's)")
    p.add_argument("--pc2", metavar="PATH", help="write a PC2 cache + Mesh Cache modifier "
                                                 "instead of shape keys")
    p.add_argument("--single", action="store_true",
                   help="upsample in single precision (faster; default: the object's setting, "
                        "double for bake-data)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes solving segments at once, at most one per segment "
                        "(1: one after the other; default: one per core); the result is the "
                        "same either way")
    p.add_argument("--max-memory", metavar="SIZE", default=None,
                   help="refuse bakes estimated to need more memory than this, e.g. 4G "
                        "(default: half the physical memory)")
    p.add_argument("--allow-outside", action="store_true",
                   help="let the .blend / data.json name files outside the folders on the "
                        "command line (PC2 cache, data files); refused by default")


def _check_workers(args):
    if args.workers is not None:
        from .bake.checks import check_workers
        check_workers(args.workers, "--workers")


def _bake_args(args):
    """(out, pc2, frames, memory limit) of the options bake and bake-data share, checked
    before anything is read (--workers too)."""
    _check_workers(args)
    return _check_out(args.out), _check_pc2(args.pc2), _frames(args), _limit(args)


def _check_out(out, what="--out"):
    if out is None:
        return None
    out = Path(out)
    if out.is_dir():
        raise core.CWFError(f"{out}: {what} is a folder, expected a .blend file name")
    if out.suffix.lower() != ".blend":
        raise core.CWFError(f"{what}: expected a .blend path, got {out}")
    if not out.resolve().parent.is_dir():
        raise core.CWFError(f"{what}: folder {out.resolve().parent} does not exist")
    return out


def _check_pc2(path):
    if path is None:
        return None
    p = Path(path)
    if not str(path) or str(path).endswith(("/", os.sep)) or p.is_dir():
        raise core.CWFError(f"{path}: --pc2 is a folder, expected a file name")
    if not p.resolve().parent.is_dir():
        raise core.CWFError(f"{path}: --pc2: folder {p.resolve().parent} does not exist")
    return p


def _frames(args):
    from .bake.checks import parse_frames
    return parse_frames(args.frames) if args.frames else None


def _limit(args):
    return (core.budget.default_max_memory() if args.max_memory is None
            else core.budget.parse_size(args.max_memory))


def _preflight(obj, args, frames, limit, levels=None):
    """Numbers and budget of the bake of ``obj`` before anything is allocated (the add-on's
    one estimate, :func:`cwf_addon.bake.cost.estimate_object`, on the wrinkle mesh)."""
    import bpy
    from .bake.bake import frames_to_bake
    scene = bpy.context.scene
    s = obj.cwf
    levels = (args.levels if args.levels is not None else s.levels) if levels is None \
        else levels
    rng = frames or ((s.frame_start, s.frame_end) if s.use_frame_range else None) \
        or (scene.frame_start, scene.frame_end)
    from .data import layers
    names = getattr(args, "layer", None)
    for layer in layers.baked(obj, names):
        kf = [int(k.frame) for k in layer.keyframes]
        where = f"object '{obj.name}'" if len(s.layers) < 2 \
            else f"object '{obj.name}': layer '{layer.name}'"
        checks.check_settings(where, levels, float(layer.displacement_scale), rng, kf)
    fr = frames_to_bake(rng[:2], None, None)          # A <= B
    cost.announce(cost.check(cost.estimate_object(obj, fr, levels), limit,
                             f"object '{obj.name}'", cost.CLI_ADVICE), args.quiet)
    return levels


def _pc2_target(obj, args):
    """The PC2 path the bake will write (None for shape keys), resolved like gather()."""
    import bpy
    if args.pc2 is not None:
        return Path(args.pc2).absolute()
    if not obj.cwf.use_pc2:
        return None
    raw = obj.cwf.pc2_path
    path = bpy.path.abspath(raw) if raw else ""
    if not path or path.endswith(("/", os.sep)) or os.path.isdir(path):
        raise core.CWFError(f"object '{obj.name}': pc2_path: expected a file path, got "
                             f"{core.reading.excerpt(raw, 40)}")
    return Path(path)


def _report(ob, res, target, pc2_path, t0):
    for note in res.notes:
        print(f"note: {note}", flush=True)
    print(f"baked {ob.name}: {res.frames.size} frames {res.frames[0]}..{res.frames[-1]}, "
          f"{res.Vf.shape[0]} vertices, {'PC2 ' + str(pc2_path) if pc2_path else 'shape keys'}"
          f"; saved {target} ({time.perf_counter() - t0:.1f} s)", flush=True)
    if res.report is not None:
        print(f"quality: {res.report.line()}", flush=True)


def _run_bake(args):
    import bpy
    from .bake import bake, jobs
    out, pc2_arg, frames, limit = _bake_args(args)
    blend = Path(args.blend) if args.blend else None
    if blend is not None:
        if not blend.exists():
            raise core.CWFError(f"--blend: no such file {blend}")
        checks.check_blend_header(blend)
    source = blend if blend is not None else (Path(bpy.data.filepath)
                                              if bpy.data.filepath else None)
    if out is None and source is None:
        raise core.CWFError("--out: no file is open to save in place; give --out OUT.blend")
    # An output never replaces an input or another output; in place (no --out) is the one
    # way to write over the .blend.
    common.check_paths([source], files=[("--out", out), ("--pc2", pc2_arg)])
    if blend is not None:
        open_blend(blend)
    obj = bpy.data.objects.get(args.object)
    if obj is None or obj.type != 'MESH':
        names = ", ".join(o.name for o in bpy.data.objects if o.type == 'MESH') or "none"
        what = "no object" if obj is None else f"not a mesh object ({obj.type}):"
        raise core.CWFError(f"--object: {what} named '{args.object}' (mesh objects: {names})")
    where = source if source is not None else "the open file"
    with common.naming(where):
        levels = _preflight(obj, args, frames, limit)
        target = out if out is not None else Path(bpy.data.filepath)
        pc2_path = _pc2_target(obj, args)
        if pc2_path is not None and args.pc2 is None:
            # The path comes from the .blend: resolved against it, checked like an output.
            if not args.allow_outside:
                allowed = [Path(p).absolute().parent for p in (blend, out) if p is not None]
                allowed.append(Path(bpy.data.filepath).parent)
                checks.check_inside(pc2_path, allowed, "the PC2 path the .blend names")
            common.check_paths([source, target], files=[("pc2_path", pc2_path)])
            if not pc2_path.parent.is_dir():
                raise core.CWFError(f"{pc2_path}: pc2_path: folder does not exist")
        progress = (lambda f, m="": None) if args.quiet else jobs.print_progress()
        t0 = time.perf_counter()
        root = cache_rules.cli_root(args.cache, args.no_cache, target)
        with cache_files.placed(root):
            ob, res = bake.bake_object(obj, frames=frames, levels=levels,
                                       pc2_path=str(pc2_path) if pc2_path else None,
                                       progress=progress,
                                       precision="single" if args.single else None,
                                       max_memory=limit, layers=args.layer,
                                       workers=args.workers)
    target = save_blend(target)
    for line in cache_rules.cli_notes(root, segments.layer_stats(obj, args.layer)):
        print(f"note: {line}", flush=True)
    _report(ob, res, target, pc2_path, t0)
    return 0



def _data_inputs(data, allow_outside):
    """data.json validated and every file it names (for the collision checks)."""
    cfg = core.io.read_data_json(data)
    keys = ("mesh_name", "init_omega", "init_amp", "init_zvals", "tar_omega", "tar_amp",
            "tar_zvals")
    files = [data] + [core.reading.resolve_inside(data.parent, cfg[k], data, k, allow_outside)
                      for k in keys]
    return cfg, files


def _run_bake_data(args):
    import bpy
    from . import api
    from .bake import bake, jobs
    out, pc2_arg, frames, limit = _bake_args(args)
    data = Path(args.data_json)
    if not data.is_file():
        raise core.CWFError(f"DATA.json: no such file {data}")
    cfg, inputs = _data_inputs(data, args.allow_outside)
    common.check_paths(inputs, files=[("--out", out), ("--pc2", pc2_arg)])
    levels = int(cfg["upsampled_times"]) if args.levels is None else args.levels
    # Budget before reading the arrays: the mesh's vertex count is the only size needed.
    n = _count_vertices(inputs[1])
    rng = frames or (1, int(cfg["num_frame"]))
    checks.check_settings(str(data), levels, float(cfg["wrinkle_amp_ratio"]), rng,
                          [1, int(cfg["num_frame"])])
    k = len(bake.frames_to_bake(rng[:2]))
    cost.check(cost.estimate_bake(n, levels, k, cost.solved_frames([1, int(cfg["num_frame"])])),
               limit, str(data), cost.CLI_ADVICE)
    bpy.ops.wm.read_homefile(use_empty=True)
    progress = (lambda f, m="": None) if args.quiet else jobs.print_progress()
    progress(0.0, f"importing {data}")
    t0 = time.perf_counter()
    with common.naming(data, out, pc2_arg):
        obj = api.import_reference(data, name=args.name, allow_outside=args.allow_outside)
        options = api.reference_interp_options(data, obj)
        ob, res = bake.bake_object(obj, frames=frames, levels=levels,
                                   pc2_path=str(pc2_arg.absolute()) if pc2_arg else None,
                                   progress=progress, interp_options=options,
                                   precision="single" if args.single else None,
                                   max_memory=limit, workers=args.workers)
    if pc2_arg is not None:   # no file was open: store the cache path relative to OUT
        for mod in ob.modifiers:
            if mod.type == 'MESH_CACHE':
                mod.filepath = pc2.blend_relative(pc2_arg, out.absolute())
    target = save_blend(out)
    _report(ob, res, target, pc2_arg, t0)
    return 0


def _count_vertices(obj_path):
    """Vertex lines of an OBJ (bounded, strict read) — sizes the budget before parsing."""
    text = core.reading.read_text(obj_path, "mesh")
    return sum(1 for line in text.splitlines() if line.startswith("v "))


def main(argv=None, standalone=False, register=None):
    """Parse ``argv`` (without the program name) and run; returns the exit code.

    ``register``: called once the command line is parsed, before a command runs
    (``python -m cwf_addon`` passes ``cwf_addon.ensure_registered``; inside Blender the
    extension is registered already). With ``standalone`` and no ``register``, the
    package's ``ensure_registered`` is used (scripts calling ``main(argv,
    standalone=True)``): the package is loaded before any of its modules, so it is read
    from ``sys.modules``, not imported back. Every failure is one line ``error: …`` on stderr
    and exit code 2 (130 when interrupted); RuntimeWarnings are silenced (every result is
    checked instead)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    prog = "python -m cwf_addon" if standalone else "blender -c cwf"
    try:
        parser = build_parser(prog)
        if not argv:
            parser.print_usage(sys.stderr)
            raise _ArgError(f"{prog}: expected a command (bake, bake-data, farm-job, …); "
                            f"--help lists them")
        try:
            args = parser.parse_args(argv)
        except SystemExit as done:  # --help
            return int(done.code or 0)
        if register is None and standalone:
            register = sys.modules[__package__].ensure_registered
        if register is not None:
            register()
        from .farm.cli import HANDLERS as farm_handlers
        run = {"bake": _run_bake, "bake-data": _run_bake_data, **farm_handlers}[args.command]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            with np.errstate(all="ignore"):
                return int(run(args) or 0)
    except _ArgError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except core.CWFError as err:
        print(f"error: {_one_line(err)}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, core.Cancelled):
        print("error: cancelled", file=sys.stderr)
        return 130
    except MemoryError:
        print("error: out of memory: lower --frames / --levels or --max-memory",
              file=sys.stderr)
        return 2
    except OSError as err:
        print(f"error: {err.filename or 'file'}: {err.strerror or err}", file=sys.stderr)
        return 2


def _one_line(err):
    return " ".join(str(err).split())


def cli_command(argv):
    """The handler given to ``bpy.utils.register_cli_command("cwf", …)``."""
    return main(argv, standalone=False)
