"""What a bake is checked against before anything is allocated or written (bpy-free); its
memory budget is :mod:`cwf_addon.bake.cost`'s one estimate.

* :func:`check_blend_header` — a file is a .blend (plain, zstd or gzip) before Blender
  opens it: an empty, truncated-to-nothing or foreign file is refused with one line.
* :func:`check_levels` — the Loop levels, one rule and one message everywhere.
* :func:`check_settings` — the numbers a .blend or data.json hands the bake (levels,
  displacement scale, frames) are finite and in range; nothing is clamped silently.
* :func:`check_inside` — a path a .blend names lies inside the folders a command line
  named.
* :func:`parse_frames`, :func:`check_workers` — the ``--frames`` and ``workers`` arguments.
"""
from __future__ import annotations

import math
import os
import re
import stat
from pathlib import Path

import numpy as np

from ... import core

MAX_FRAME = 1_048_574               # Blender's MAXFRAME: scene frames and F-curve keys
MAX_DISPLACEMENT_SCALE = 1e6        # as core.io_reference (wrinkle_amp_ratio)
_BLEND = re.compile(rb"BLENDER(?:[_-][vV]\d{3}|\d\d[_-]\d\d[vV]\d{4})")
_COMPRESSED = (b"\x28\xb5\x2f\xfd", b"\x1f\x8b")     # zstd (3.0+), gzip (older)


def check_blend_header(path, what="--blend"):
    """CWFError unless ``path`` is a regular file starting like a .blend."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as err:
        raise core.CWFError(f"{path}: {what}: cannot read ({err.strerror})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
            raise core.CWFError(f"{path}: {what}: is {kind}, expected a .blend file")
        head = os.read(fd, 24)
    except OSError as err:
        raise core.CWFError(f"{path}: {what}: cannot read ({err.strerror})") from None
    finally:
        os.close(fd)
    if not head:
        raise core.CWFError(f"{path}: {what}: the file is empty, expected a .blend file")
    if _BLEND.match(head) or head.startswith(_COMPRESSED):
        return path
    raise core.CWFError(f"{path}: {what}: not a .blend file (header "
                         f"{core.reading.excerpt(head[:12].decode('latin-1'))})")


def check_levels(levels, where=None):
    """``levels`` as an int; CWFError unless it is an integer 0 .. core.budget.MAX_LEVELS
    (never clamped). The one check of the Loop levels of the bake, the preview, the scrub,
    the command line and the farm; ``where`` names what the message is about."""
    hi = core.budget.MAX_LEVELS
    ok = isinstance(levels, (int, np.integer)) and not isinstance(levels, (bool, np.bool_))
    if not ok or not 0 <= int(levels) <= hi:
        raise core.CWFError(f"{where + ': ' if where else ''}levels: expected an integer "
                             f"0 .. {hi}, got {core.reading.excerpt(levels)} (each level has "
                             "4 times the vertices: lower Levels)")
    return int(levels)


def check_settings(where, levels, scale, frames, kf_frames):
    """Refuse non-finite or out-of-range numbers before a bake.

    Parameters
    ----------
    where : str           what the message names ("object 'Base'", a data.json path)
    levels : int          Loop levels, 0 .. core.budget.MAX_LEVELS
    scale : float         displacement scale, finite, 0 .. MAX_DISPLACEMENT_SCALE
    frames : (A, B)       scene frames to bake, within ±MAX_FRAME
    kf_frames : list of int   the keyframes' frames, within ±MAX_FRAME
    """
    check_levels(levels, where)
    if not (isinstance(scale, (int, float)) and math.isfinite(scale)
            and 0 <= scale <= MAX_DISPLACEMENT_SCALE):
        raise core.CWFError(f"{where}: displacement scale: expected a number 0 .. "
                             f"{MAX_DISPLACEMENT_SCALE:g}, got {core.reading.excerpt(scale)}")
    for what, values in (("frames", frames), ("keyframe frame", kf_frames)):
        for f in values:
            if not -MAX_FRAME <= int(f) <= MAX_FRAME:
                raise core.CWFError(f"{where}: {what} {int(f)} is outside "
                                     f"Blender's frame range ±{MAX_FRAME}")


def check_inside(path, folders, what):
    """CWFError unless ``path`` lies in (or below) one of ``folders``."""
    real = os.path.realpath(os.fspath(path))
    for folder in folders:
        base = os.path.realpath(os.fspath(folder))
        if os.path.commonpath([base, real]) == base:
            return
    raise core.CWFError(f"{path}: {what} is outside the folders named on the command line "
                         f"and the .blend's folder (pass --allow-outside to write it)")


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


def check_workers(n, what="workers"):
    """``n`` as an int >= 1 (CWFError otherwise)."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise core.CWFError(f"{what}: expected an integer >= 1, got {n!r}")
    return int(n)
