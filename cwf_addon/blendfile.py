"""Opening and saving whole .blend files for the command line and the farm tasks.

:func:`open_blend` refuses a missing, empty, truncated or foreign file with one line before
Blender reads it (:func:`cwf_addon.bake.checks.check_blend_header`); :func:`save_blend`
writes a copy atomically (``core.atomic.atomic_path``).
"""
from __future__ import annotations

import os
from pathlib import Path

from .. import core
from .bake import checks


def open_blend(blend, what="--blend"):
    """Open ``blend`` in Blender (absolute path, no UI); CWFError naming ``what`` when it is
    missing, not a .blend or Blender refuses it."""
    import bpy
    blend = Path(blend)
    if not blend.exists():
        raise core.CWFError(f"{what}: no such file {blend}")
    checks.check_blend_header(blend, what)
    try:   # absolute: Blender resolves relative paths against $PWD, not the cwd
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(blend), load_ui=False)
    except RuntimeError as err:
        raise core.CWFError(f"{blend}: {what}: Blender could not open it "
                             f"({bpy_message(err)})") from None


def save_blend(path):
    """Save a copy of the open file over ``path`` atomically (core.atomic.atomic_path: a
    unique ``.<name>.cwf-tmp.<pid>.<random>`` beside it, renamed on success; leftovers of
    killed runs are removed by the next save of the same target; a Ctrl-C during the save is
    raised after it, :mod:`cwf_addon.interrupts`). Returns the path."""
    import bpy
    from .interrupts import deferred
    path = Path(path).absolute()
    with core.atomic.atomic_path(path) as tmp:
        try:
            with deferred():      # Ctrl-C in a save handler: raised after the save, tmp removed
                bpy.ops.wm.save_as_mainfile(filepath=str(tmp), copy=True,
                                            check_existing=False)
        except RuntimeError as err:
            raise core.CWFError(f"{path}: Blender could not save the file "
                                 f"({bpy_message(err)})") from None
    return path


def bpy_message(err):
    """The first line of a bpy RuntimeError, without its 'Error: ' prefix."""
    text = (str(err).strip().splitlines() or [""])[0]
    return text[7:] if text.startswith("Error: ") else text
