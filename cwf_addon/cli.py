"""Headless command line: ``blender -b scene.blend -c cwf …`` and ``python -m cwf_addon …``.

One handler, :func:`main` (``argv -> int``), serves both: Blender calls
:func:`cli_command` (registered with ``bpy.utils.register_cli_command("cwf", …)``), and
``python -m cwf_addon`` (the PyPI ``bpy`` module) calls :func:`main` with ``standalone=True``.

Commands
--------
``bake --object NAME [--blend FILE] [--frames A:B] [--levels N] [--pc2 PATH] [--single] [--out OUT.blend]``
    Bake the object's wrinkle keyframes. Without ``--out`` the open file is saved in place.
``bake-data DATA.json --out OUT.blend [--frames A:B] [--levels N] [--pc2 PATH] [--single] [--name NAME]``
    Import a reference-format data set into an empty file (mesh, keyframe 0, data.json's
    edit as the target keyframe; scene frames 1..num_frame = data frames 0..num_frame−1),
    bake it and save.

``farm-job …``, ``farm-solve …``, ``farm-bake …``, ``farm-render …``
    Render-farm job bundles and their tasks (:mod:`cwf_addon.farm_cli`).

Exit codes: 0 success; 2 bad input or failure (one line ``error: …`` on stderr, no file
written); 130 interrupted. Progress lines ``[ 42%] …`` go to stdout.
"""
from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
from pathlib import Path

from . import _core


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
    _common(b)
    b.add_argument("--out", metavar="OUT.blend",
                   help="save the result here (default: save the open file in place)")
    d = sub.add_parser("bake-data", help="import a reference data set (data.json) and bake it")
    d.add_argument("data_json", metavar="DATA.json")
    d.add_argument("--out", required=True, metavar="OUT.blend")
    d.add_argument("--name", help="object name (default: the data folder's name)")
    _common(d)
    from . import farm_cli      # farm-job and the farm task commands (render farms)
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


def _save_blend(path):
    """Save a copy of the open file to ``path`` atomically (temporary file + rename)."""
    import bpy
    path = Path(path).resolve()
    if not path.parent.is_dir():
        raise _core.CWFError(f"--out: folder {path.parent} does not exist")
    tmp = path.with_name(f".{path.stem}.cwf_tmp.blend")
    try:
        bpy.ops.wm.save_as_mainfile(filepath=str(tmp), copy=True, check_existing=False)
        if not tmp.exists():
            raise _core.CWFError(f"--out: Blender did not write {path}")
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()
    return path


def _check_out(out):
    if out is None:
        return None
    out = Path(out)
    if out.suffix.lower() != ".blend":
        raise _core.CWFError(f"--out: expected a .blend path, got {out}")
    if not out.resolve().parent.is_dir():
        raise _core.CWFError(f"--out: folder {out.resolve().parent} does not exist")
    return out


def _frames(args):
    from .bake import parse_frames
    return parse_frames(args.frames) if args.frames else None


def _run_bake(args):
    import bpy
    from . import bake, jobs
    out = _check_out(args.out)
    frames = _frames(args)
    if args.blend:
        blend = Path(args.blend)
        if not blend.is_file():
            raise _core.CWFError(f"--blend: no such file {blend}")
        bpy.ops.wm.open_mainfile(filepath=str(blend))
    if out is None and not bpy.data.filepath:
        raise _core.CWFError("--out: no file is open to save in place; give --out OUT.blend")
    obj = bpy.data.objects.get(args.object)
    if obj is None:
        names = ", ".join(o.name for o in bpy.data.objects if o.type == 'MESH') or "none"
        raise _core.CWFError(f"--object: no object named '{args.object}' "
                             f"(mesh objects: {names})")
    progress = (lambda f, m="": None) if args.quiet else jobs.print_progress()
    t0 = time.perf_counter()
    ob, res = bake.bake_object(obj, frames=frames, levels=args.levels, pc2_path=args.pc2,
                               progress=progress, precision="single" if args.single else None)
    target = _save_blend(out if out is not None else bpy.data.filepath)
    k = res.frames.size
    print(f"baked {ob.name}: {k} frames {res.frames[0]}..{res.frames[-1]}, "
          f"{res.Vf.shape[0]} vertices, {'PC2 ' + args.pc2 if args.pc2 else 'shape keys'}; "
          f"saved {target} ({time.perf_counter() - t0:.1f} s)", flush=True)
    return 0


def _run_bake_data(args):
    import bpy
    from . import api, bake, jobs
    out = _check_out(args.out)
    frames = _frames(args)
    data = Path(args.data_json)
    if not data.is_file():
        raise _core.CWFError(f"DATA.json: no such file {data}")
    bpy.ops.wm.read_homefile(use_empty=True)
    progress = (lambda f, m="": None) if args.quiet else jobs.print_progress()
    progress(0.0, f"importing {data}")
    t0 = time.perf_counter()
    obj = api.import_reference(data, name=args.name)
    options = api.reference_interp_options(data, obj)
    ob, res = bake.bake_object(obj, frames=frames, levels=args.levels, pc2_path=args.pc2,
                               progress=progress, interp_options=options,
                               precision="single" if args.single else None)
    target = _save_blend(out)
    print(f"baked {ob.name}: {res.frames.size} frames {res.frames[0]}..{res.frames[-1]}, "
          f"{res.Vf.shape[0]} vertices; saved {target} ({time.perf_counter() - t0:.1f} s)",
          flush=True)
    return 0


def main(argv=None, standalone=False):
    """Parse ``argv`` (without the program name) and run; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    prog = "python -m cwf_addon" if standalone else "blender -c cwf"
    try:
        parser = build_parser(prog)
        if not argv:
            parser.print_help()
            return 2
        try:
            args = parser.parse_args(argv)
        except SystemExit as done:  # --help
            return int(done.code or 0)
        if standalone:
            _ensure_registered()
        from .farm_cli import HANDLERS as farm_handlers
        run = {"bake": _run_bake, "bake-data": _run_bake_data, **farm_handlers}[args.command]
        return int(run(args) or 0)
    except _ArgError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except _core.CWFError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, _core.Cancelled):
        print("error: cancelled", file=sys.stderr)
        return 130


def _ensure_registered():
    """With the bpy module (python -m cwf_addon) register the property groups once."""
    from . import is_registered, register
    if not is_registered():
        register(cli=False)


def cli_command(argv):
    """The handler given to ``bpy.utils.register_cli_command("cwf", …)``."""
    return main(argv, standalone=False)
