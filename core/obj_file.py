"""Wavefront OBJ meshes: ``v`` and ``f`` lines read strictly, written with 15 digits.

Reading triangulates quads and n-gons by a fan from their first corner and warns
(``warnings.warn``) when it does so; texture/normal indices are ignored. Readers are
bounded and strict (:mod:`core.reading`); the writer is checked and atomic
(:mod:`core.io_bounds`).
"""
from __future__ import annotations

import io as _io
import warnings
from pathlib import Path

import numpy as np

from .errors import CWFError
from .io_bounds import MAX_COORDINATE, write_checked
from .reading import excerpt, read_text

__all__ = ["read_obj", "write_obj", "obj_text", "drop_unreferenced"]

_MAX_INDEX = 1 << 53


def read_obj(path):
    """Read ``v`` and ``f`` lines of an OBJ file.

    Returns
    -------
    V : (n, 3) float64, F : (m, 3) int64 (0-based)

    Polygons with more than three corners are fan-triangulated with a warning.
    Negative (relative) indices are resolved. Coordinates must be finite with
    |x| <= MAX_COORDINATE. Raises CWFError naming the file and line for anything
    unreadable.
    """
    path = Path(path)
    text = read_text(path, "mesh")
    verts, faces = [], []
    n_poly = 0
    for lineno, line in enumerate(text.splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            if len(parts) < 4:
                raise CWFError(f"{path}:{lineno}: vertex needs 3 coordinates")
            try:
                xyz = [float(p) for p in parts[1:4]]
            except ValueError:
                raise CWFError(f"{path}:{lineno}: bad vertex line (coordinates "
                               f"{excerpt(' '.join(parts[1:4]), 8)} are not numbers)") from None
            if not all(abs(c) <= MAX_COORDINATE for c in xyz):
                raise CWFError(f"{path}:{lineno}: vertex coordinate not finite or beyond "
                               f"{MAX_COORDINATE:g}")
            verts.append(xyz)
        elif parts[0] == "f":
            try:
                idx = [int(p.split("/")[0]) for p in parts[1:]]
            except ValueError:
                raise CWFError(f"{path}:{lineno}: bad face line (corner indices are not "
                               f"integers)") from None
            if len(idx) < 3:
                raise CWFError(f"{path}:{lineno}: face with fewer than 3 corners")
            nv = len(verts)
            if any(i == 0 or abs(i) > _MAX_INDEX for i in idx):
                raise CWFError(f"{path}:{lineno}: face corner index 0 or beyond 2^53")
            idx = [i - 1 if i > 0 else nv + i for i in idx]
            if len(idx) > 3:
                n_poly += 1
            for k in range(1, len(idx) - 1):
                faces.append((idx[0], idx[k], idx[k + 1]))
    if n_poly:
        warnings.warn(f"{path}: {n_poly} polygons with more than 3 corners were "
                      f"fan-triangulated", stacklevel=2)
    V = np.array(verts, dtype=np.float64).reshape(-1, 3)
    F = np.array(faces, dtype=np.int64).reshape(-1, 3)
    if F.size and (F.min() < 0 or F.max() >= len(V)):
        bad = np.flatnonzero(np.any((F < 0) | (F >= len(V)), axis=1))[0]
        raise CWFError(f"{path}: face {bad} refers to vertex {F[bad].max() + 1} "
                       f"of {len(V)}")
    return V, F


def obj_text(V, F):
    """The OBJ text of positions V (n, 3) and 0-based faces F (m, 3), written 1-based."""
    buf = _io.StringIO()
    np.savetxt(buf, np.asarray(V, dtype=np.float64), fmt="v %.15g %.15g %.15g")
    np.savetxt(buf, np.asarray(F, dtype=np.int64) + 1, fmt="f %d %d %d")
    return buf.getvalue()


def write_obj(path, V, F, *, label=None, _direct=False):
    """Write positions (15 significant digits, as libigl) and 1-based faces."""
    write_checked(path, V, lambda V: obj_text(V, F), label, _direct)


def drop_unreferenced(V, F):
    """Remove vertices in no face. Returns (V', F', kept) with kept the old indices."""
    V = np.asarray(V)
    F = np.asarray(F, dtype=np.int64)
    kept = np.unique(F.ravel())
    remap = np.full(len(V), -1, dtype=np.int64)
    remap[kept] = np.arange(kept.size)
    return V[kept], remap[F], kept
