"""PC2 point caches (the format of Blender's Mesh Cache modifier) and the modifier itself.

File layout (little endian): ``char[12] "POINTCACHE2\\0"``, ``int32 version = 1``,
``int32 n_points``, ``float32 start_frame``, ``float32 sample_rate``, ``int32 n_samples``,
then ``n_samples × n_points × 3`` float32 positions. Writes are atomic (core.atomic: a
unique temporary file in the target folder, renamed on success), so an interrupted bake
leaves no partial cache; the modifier stores the path ``//``-relative to the .blend.
"""
from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np

from ... import core

_MAGIC = b"POINTCACHE2\0"
_HEADER = struct.Struct("<12siiffi")


def write_pc2_to(fh, positions, start_frame=1.0, sample_rate=1.0):
    """Write (k, n, 3) positions in PC2 layout to the open binary file ``fh``.

    CWFError unless the positions are finite and within float32 range (checked before
    anything is written)."""
    pos = np.asarray(positions)
    if pos.ndim != 3 or pos.shape[2] != 3:
        raise core.CWFError(f"positions: expected shape (k, n, 3), got {pos.shape}")
    fmax = float(np.finfo(np.float32).max)
    with np.errstate(invalid="ignore", over="ignore"):
        bad = ~np.isfinite(pos) | (np.abs(pos) > fmax)
    if bad.any():
        k, i, _ = np.unravel_index(int(np.flatnonzero(bad)[0]), pos.shape)
        raise core.CWFError(f"positions: sample {k}, point {i} is not finite or exceeds "
                             "the float32 range")
    fh.write(_HEADER.pack(_MAGIC, 1, pos.shape[1], float(start_frame), float(sample_rate),
                          pos.shape[0]))
    fh.write(np.ascontiguousarray(pos, dtype="<f4").tobytes())


def write_pc2(path, positions, start_frame=1.0, sample_rate=1.0):
    """Write (k, n, 3) positions as a PC2 file atomically (core.atomic); returns the path."""
    path = Path(path)
    with core.atomic.atomic_write(path, "wb") as fh:
        write_pc2_to(fh, positions, start_frame, sample_rate)
    return path


def blend_relative(path, blend=None):
    """``path`` as Blender stores it: ``//``-relative to the folder of ``blend`` (default:
    the open file), absolute when no file is given/open or on another drive."""
    import bpy
    blend = bpy.data.filepath if blend is None else os.fspath(blend)
    path = os.path.abspath(os.fspath(path))
    if not blend:
        return path
    try:
        rel = os.path.relpath(path, os.path.dirname(os.path.abspath(blend)))
    except ValueError:            # Windows: another drive
        return path
    return "//" + rel.replace(os.sep, "/")


def read_pc2(path):
    """Read a PC2 file: (positions (k, n, 3) float32, start_frame, sample_rate)."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(_HEADER.size)
            if len(head) < _HEADER.size:
                raise core.CWFError(f"{path}: not a PC2 file (header too short)")
            magic, version, n, start, rate, k = _HEADER.unpack(head)
            if magic != _MAGIC:
                raise core.CWFError(f"{path}: not a PC2 file (signature "
                                     f"{core.reading.excerpt(repr(magic))})")
            size = os.fstat(fh.fileno()).st_size - _HEADER.size
            if n < 0 or k < 0 or size != 12 * k * n:
                raise core.CWFError(f"{path}: expected {k} samples of {n} points "
                                     f"({max(k * n * 3, 0)} floats), found {size // 4} floats")
            data = np.frombuffer(fh.read(size), dtype="<f4")
    except OSError as err:
        raise core.CWFError(f"{path}: cannot read ({err.strerror})") from None
    if data.size != k * n * 3:
        raise core.CWFError(f"{path}: expected {k} samples of {n} points "
                             f"({k * n * 3} floats), found {data.size} floats")
    return data.reshape(k, n, 3).astype(np.float32), float(start), float(rate)


def add_mesh_cache(obj, path, frame_start):
    """Add a Mesh Cache modifier reading ``path`` so sample 0 plays at ``frame_start``.

    With ``time_mode='FRAME'`` and ``play_mode='SCENE'`` Blender reads sample
    ``scene_frame - frame_start``; ``interpolation='NONE'`` picks the nearest sample (so
    the positions at half frames are those of the rounded frame)."""
    mod = obj.modifiers.new(name="CWF Wrinkles", type='MESH_CACHE')
    mod.cache_format = 'PC2'
    mod.filepath = os.fspath(path)
    mod.time_mode = 'FRAME'
    mod.play_mode = 'SCENE'
    mod.frame_start = float(frame_start)
    mod.frame_scale = 1.0
    mod.interpolation = 'NONE'
    mod.deform_mode = 'OVERWRITE'
    return mod
