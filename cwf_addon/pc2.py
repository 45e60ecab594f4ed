"""PC2 point caches (the format of Blender's Mesh Cache modifier) and the modifier itself.

File layout (little endian): ``char[12] "POINTCACHE2\\0"``, ``int32 version = 1``,
``int32 n_points``, ``float32 start_frame``, ``float32 sample_rate``, ``int32 n_samples``,
then ``n_samples × n_points × 3`` float32 positions. Writes are atomic (temporary file in the
target folder, renamed on success), so an interrupted bake leaves no partial cache.
"""
from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np

from . import _core

_MAGIC = b"POINTCACHE2\0"
_HEADER = struct.Struct("<12siiffi")


def write_pc2(path, positions, start_frame=1.0, sample_rate=1.0):
    """Write (k, n, 3) positions as a PC2 file atomically; returns the path."""
    pos = np.ascontiguousarray(positions, dtype="<f4")
    if pos.ndim != 3 or pos.shape[2] != 3:
        raise _core.CWFError(f"positions: expected shape (k, n, 3), got {pos.shape}")
    path = Path(path)
    with _core.core.io.atomic_write(path, "wb") as fh:
        fh.write(_HEADER.pack(_MAGIC, 1, pos.shape[1], float(start_frame), float(sample_rate),
                              pos.shape[0]))
        fh.write(pos.tobytes())
    return path


def read_pc2(path):
    """Read a PC2 file: (positions (k, n, 3) float32, start_frame, sample_rate)."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(_HEADER.size)
            if len(head) < _HEADER.size:
                raise _core.CWFError(f"{path}: not a PC2 file (header too short)")
            magic, version, n, start, rate, k = _HEADER.unpack(head)
            if magic != _MAGIC:
                raise _core.CWFError(f"{path}: not a PC2 file (signature {magic!r})")
            data = np.frombuffer(fh.read(), dtype="<f4")
    except OSError as err:
        raise _core.CWFError(f"{path}: cannot read ({err.strerror})") from None
    if data.size != k * n * 3:
        raise _core.CWFError(f"{path}: expected {k} samples of {n} points "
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
