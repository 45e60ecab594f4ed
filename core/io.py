"""File formats: OBJ, the reference keyframe files (ALGORITHMS.md A §4), our ``.npz``.

This module owns every writer of the core: OBJ, omega/amp/zvals, the reference's ``.cvs``
per-vertex files, a keyframe folder (the omega/amp/zvals triple) and the interpolation
output folder. Every write is atomic (:mod:`core.atomic`): a file replaces its target in
one rename, a folder of files in one swap, so an interrupted write leaves the complete old
or the complete new output. Every array is checked before it is written: finite and
within float32 range (Blender's vertex buffers); otherwise nothing is written.

Readers are bounded and strict (:mod:`core.reading`): a regular UTF-8 file of bounded size,
every number finite and within the bounds below, messages naming file and line without
quoting the file's content. OBJ reading triangulates quads and n-gons by a fan from their
first corner and warns (``warnings.warn``) when it does so; texture/normal indices are
ignored. The reference data set (data.json) is read by :mod:`core.io_reference`.
"""
from __future__ import annotations

import io as _io
import json
import os
import warnings
from pathlib import Path

import numpy as np

from .atomic import atomic_folder, atomic_write
from .errors import CWFError
from .reading import check_array, excerpt, read_text

__all__ = [
    "atomic_write", "read_obj", "write_obj", "read_omega", "write_omega", "read_amp",
    "write_amp", "read_zvals", "write_zvals", "write_values_csv", "write_keyframe_folder",
    "write_interpolation_folder", "write_wrinkled", "check_output_values", "read_json_object",
    "read_data_json", "ReferenceData", "load_reference", "save_sequence", "load_sequence",
    "drop_unreferenced", "MAX_COORDINATE", "MAX_OMEGA", "MAX_AMPLITUDE", "FLOAT32_MAX",
]

MAX_COORDINATE = 1e12    # |x| of a vertex; squared areas and cotangents stay finite
MAX_OMEGA = 1e6          # |ω| per edge in radians (a wavelength far below an edge length)
MAX_AMPLITUDE = 1e12     # a and |Re z|, |Im z|
FLOAT32_MAX = float(np.finfo(np.float32).max)
_MAX_INDEX = 1 << 53


def _fmt19(x):
    """C++ ``setprecision(19)`` (%.19g) of a float array, as strings."""
    return np.char.mod("%.19g", np.asarray(x, dtype=np.float64))


def check_output_values(x, label):
    """Refuse to write ``x`` unless every value is finite and within float32 range.

    label : str   the output file, for the message"""
    x = np.asarray(x)
    parts = (x.real, x.imag) if np.iscomplexobj(x) else (x,)
    for part in parts:
        part = part.reshape(len(part), -1) if part.ndim else part.reshape(1, 1)
        with np.errstate(invalid="ignore", over="ignore"):
            bad = ~(np.abs(part) <= FLOAT32_MAX)
        if bad.any():
            k = int(np.flatnonzero(bad.any(axis=1))[0])
            raise CWFError(f"{label}: result is not finite or beyond float32 range at row "
                           f"{k} (value {part[k][bad[k]][0]:.3g}); nothing written")


# --------------------------------------------------------------------------- OBJ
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


def _obj_text(V, F):
    buf = _io.StringIO()
    np.savetxt(buf, np.asarray(V, dtype=np.float64), fmt="v %.15g %.15g %.15g")
    np.savetxt(buf, np.asarray(F, dtype=np.int64) + 1, fmt="f %d %d %d")
    return buf.getvalue()


def _put(path, text, label, direct):
    """Write ``text`` to ``path``: atomically, or directly inside a temporary folder."""
    if direct:
        with open(path, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        return
    try:
        with atomic_write(path) as fh:
            fh.write(text)
    except OSError as err:
        raise CWFError(f"{label}: cannot write ({err.strerror})") from None


def write_obj(path, V, F, *, label=None, _direct=False):
    """Write positions (15 significant digits, as libigl) and 1-based faces."""
    check_output_values(V, label or path)
    _put(path, _obj_text(V, F), label or path, _direct)


def drop_unreferenced(V, F):
    """Remove vertices in no face. Returns (V', F', kept) with kept the old indices."""
    V = np.asarray(V)
    F = np.asarray(F, dtype=np.int64)
    kept = np.unique(F.ravel())
    remap = np.full(len(V), -1, dtype=np.int64)
    remap[kept] = np.arange(kept.size)
    return V[kept], remap[F], kept


# ----------------------------------------------------------------- reference txt
def _read_table(path, what, bound):
    path = Path(path)
    rows = [ln.split() for ln in read_text(path, what).splitlines() if ln.strip()]
    widths = {len(r) for r in rows}
    if len(widths) > 1:
        w = len(rows[0])
        bad = next(i for i, r in enumerate(rows) if len(r) != w)
        raise CWFError(f"{path}:{bad + 1}: expected {w} columns, got {len(rows[bad])}")
    try:
        arr = np.array(rows, dtype=np.float64).reshape(len(rows), -1)
    except (ValueError, OverflowError):
        raise CWFError(f"{path}: {what} file holds non-numeric values") from None
    if not np.all(np.isfinite(arr)):
        bad = np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0]
        raise CWFError(f"{path}:{bad + 1}: non-finite value")
    check_array(arr, path, what, -bound, bound)
    return arr


def _expect_rows(arr, n, path, what):
    if n is not None and arr.shape[0] != n:
        raise CWFError(f"{path}: expected {n} {what} lines, got {arr.shape[0]}")


def read_omega(path, n_edges=None):
    """ω per edge: 1 column, or 2 half-edge columns read as (x - y)/2 (A §1.2). (e,)"""
    arr = _read_table(path, "omega", MAX_OMEGA)
    _expect_rows(arr, n_edges, path, "edge")
    if arr.shape[1] == 1:
        return arr[:, 0].copy()
    if arr.shape[1] == 2:
        return 0.5 * (arr[:, 0] - arr[:, 1])
    raise CWFError(f"{path}: omega needs 1 or 2 columns, got {arr.shape[1]}")


def read_amp(path, n_vertices=None):
    """Amplitude per vertex, one per line. (n,)"""
    arr = _read_table(path, "amplitude", MAX_AMPLITUDE)
    _expect_rows(arr, n_vertices, path, "vertex")
    if arr.shape[1] != 1:
        raise CWFError(f"{path}: amplitude needs 1 column, got {arr.shape[1]}")
    if np.any(arr < 0):
        bad = np.flatnonzero(arr[:, 0] < 0)[0]
        raise CWFError(f"{path}:{bad + 1}: negative amplitude {arr[bad, 0]}")
    return arr[:, 0].copy()


def read_zvals(path, n_vertices=None):
    """Complex z per vertex, "re im" per line. (n,) complex128"""
    arr = _read_table(path, "zvals", MAX_AMPLITUDE)
    _expect_rows(arr, n_vertices, path, "vertex")
    if arr.shape[1] != 2:
        raise CWFError(f"{path}: zvals needs 2 columns (re im), got {arr.shape[1]}")
    return arr[:, 0] + 1j * arr[:, 1]


def _column_text(x):
    s = _fmt19(x)
    width = max((len(t) for t in s), default=0)
    return "".join(t.rjust(width) + "\n" for t in s)


def _zvals_text(z):
    z = np.asarray(z, dtype=np.complex128)
    re, im = _fmt19(z.real), _fmt19(z.imag)
    return "".join(f"{a} {b}\n" for a, b in zip(re, im))


def _csv_text(x):
    return "".join(f"{t},\t3.14159\n" for t in _fmt19(x))


def write_omega(path, omega, *, label=None, _direct=False):
    """One value per edge, 19 significant digits, right-aligned (the reference's printer)."""
    check_output_values(omega, label or path)
    _put(path, _column_text(omega), label or path, _direct)


def write_amp(path, amp, *, label=None, _direct=False):
    """One value per vertex, 19 significant digits, right-aligned."""
    check_output_values(amp, label or path)
    _put(path, _column_text(amp), label or path, _direct)


def write_zvals(path, z, *, label=None, _direct=False):
    """"re im" per vertex, 19 significant digits."""
    check_output_values(z, label or path)
    _put(path, _zvals_text(z), label or path, _direct)


def write_values_csv(path, x, *, label=None, _direct=False):
    """The reference's ``.cvs`` per-vertex files: "<value>,\\t3.14159" per line (B.6)."""
    check_output_values(x, label or path)
    _put(path, _csv_text(x), label or path, _direct)


# ----------------------------------------------------------------- output folders
def write_keyframe_folder(folder, omega, amp, zfull, note=None):
    """Write one keyframe as ``folder``/omega.txt, amp.txt, zvals.txt (z = a·z̃), atomically
    as a whole (:func:`core.atomic.atomic_folder`; a non-empty folder not ours is refused).

    omega : (e,) float64; amp : (n,) float64; zfull : (n,) complex128"""
    folder = Path(folder)
    for name, x in (("omega.txt", omega), ("amp.txt", amp), ("zvals.txt", zfull)):
        check_output_values(x, folder / name)
    with atomic_folder(folder, "--out", note) as tmp:
        write_omega(tmp / "omega.txt", omega, _direct=True)
        write_amp(tmp / "amp.txt", amp, _direct=True)
        write_zvals(tmp / "zvals.txt", zfull, _direct=True)


def write_interpolation_folder(folder, seq, zfull, summary, upsampled=None, note=None):
    """The interpolation output in the reference layout (A §4.2), atomic as a whole.

    Writes refOmega/omega_i.txt, refAmp/amp_i.txt, optOmega/omega_i.txt,
    optZvals/zvals_i.txt for i = 0..K−1 and summary.json; with ``upsampled`` also
    wrinkledMesh/wrinkledMesh_i.obj, upsampledAmp/upAmp_i.cvs, upsampledPhase/upPhase<i>.cvs.

    Parameters
    ----------
    seq : Sequence-like with ``ref_omega``, ``omega`` (K, e) and ``amp`` (K, n)
    zfull : (K, n) complex128   the written z (z̃·a; keyframes verbatim)
    summary : dict              written as summary.json
    upsampled : iterable of (Y (p, 3), F (q, 3), amp (p,), phase (p,)) per frame, or None;
                consumed lazily, so one fine frame is in memory at a time
    """
    folder = Path(folder)
    K = len(zfull)
    for name, x in (("refOmega", seq.ref_omega), ("refAmp", seq.amp),
                    ("optOmega", seq.omega), ("optZvals", zfull)):
        check_output_values(x, folder / name)
    with atomic_folder(folder, "--out", note) as tmp:
        for sub in ("refOmega", "refAmp", "optOmega", "optZvals"):
            (tmp / sub).mkdir()
        for i in range(K):
            write_omega(tmp / "refOmega" / f"omega_{i}.txt", seq.ref_omega[i], _direct=True)
            write_amp(tmp / "refAmp" / f"amp_{i}.txt", seq.amp[i], _direct=True)
            write_omega(tmp / "optOmega" / f"omega_{i}.txt", seq.omega[i], _direct=True)
            write_zvals(tmp / "optZvals" / f"zvals_{i}.txt", zfull[i], _direct=True)
        if upsampled is not None:
            for sub in ("wrinkledMesh", "upsampledAmp", "upsampledPhase"):
                (tmp / sub).mkdir()
            for i, (Y, F, up_amp, phase) in enumerate(upsampled):
                name = f"wrinkledMesh/wrinkledMesh_{i}.obj"
                write_obj(tmp / name, Y, F, label=folder / name, _direct=True)
                name = f"upsampledAmp/upAmp_{i}.cvs"
                write_values_csv(tmp / name, up_amp, label=folder / name, _direct=True)
                name = f"upsampledPhase/upPhase{i}.cvs"
                write_values_csv(tmp / name, phase, label=folder / name, _direct=True)
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, default=_jsonable)
                                          + "\n", encoding="utf-8")


def _jsonable(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


def read_json_object(path):
    """Read a JSON file holding one object (dict), strictly (:func:`core.reading.read_json`)."""
    from .reading import read_json
    return read_json(path)


# ----------------------------------------------------------------- our npz
_NPZ_VERSION = 1


def save_sequence(path, fingerprint, frames, omega, amp, z, **extra):
    """Save a CWF sequence atomically.

    Parameters
    ----------
    fingerprint : str            TriMesh.fingerprint of the base mesh
    frames : (k,) int            frame numbers
    omega : (k, e) float64, amp : (k, n) float64, z : (k, n) complex128 (unit z̃)
    extra : further arrays saved as is
    """
    omega = np.atleast_2d(np.asarray(omega, dtype=np.float64))
    amp = np.atleast_2d(np.asarray(amp, dtype=np.float64))
    z = np.atleast_2d(np.asarray(z, dtype=np.complex128))
    frames = np.asarray(frames, dtype=np.int64).reshape(-1)
    k = frames.size
    if not (omega.shape[0] == amp.shape[0] == z.shape[0] == k):
        raise CWFError(f"{path}: frame counts differ: frames {k}, omega {omega.shape[0]}, "
                       f"amp {amp.shape[0]}, z {z.shape[0]}")
    for key, x in (("omega", omega), ("amp", amp), ("z", z)):
        check_output_values(x, f"{path} ({key})")
    with atomic_write(path, "wb") as fh:
        np.savez_compressed(fh, version=np.int64(_NPZ_VERSION), fingerprint=np.str_(fingerprint),
                            frames=frames, omega=omega, amp=amp, z=z, **extra)


def load_sequence(path, fingerprint=None):
    """Load a sequence saved by :func:`save_sequence`; check the mesh fingerprint if given.

    Returns a dict of arrays (``fingerprint`` as str)."""
    from .errors import TopologyMismatchError

    import zipfile

    path = Path(path)
    if not path.is_file():
        raise CWFError(f"{path}: cannot read (not a regular file)")
    try:
        with np.load(path, allow_pickle=False) as npz:
            d = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as err:
        raise CWFError(f"{path}: not a readable .npz ({type(err).__name__})") from None
    for key in ("fingerprint", "frames", "omega", "amp", "z"):
        if key not in d:
            raise CWFError(f"{path}: missing array '{key}'")
    d["fingerprint"] = str(d["fingerprint"])
    if fingerprint is not None and d["fingerprint"] != fingerprint:
        raise TopologyMismatchError(f"{path}: made on a different mesh topology "
                                    f"(fingerprint {d['fingerprint'][:12]}…, "
                                    f"mesh has {fingerprint[:12]}…)")
    return d



def write_wrinkled(path, Y, F, fields_path=None, fields=None):
    """The upsample command's outputs: the wrinkled OBJ and, optionally, the fine level as
    ``.npz`` (``fields``: dict of arrays). Both are checked first, written to temporaries
    and renamed only when both are complete."""
    import contextlib
    check_output_values(Y, path)
    for key, x in (fields or {}).items():
        check_output_values(x, f"{fields_path} ({key})")
    text = _obj_text(Y, F)
    try:
        with contextlib.ExitStack() as stack:
            if fields_path is not None:
                fh = stack.enter_context(atomic_write(fields_path, "wb"))
                np.savez(fh, **fields)
            stack.enter_context(atomic_write(path)).write(text)
    except OSError as err:
        raise CWFError(f"{err.filename or path}: cannot write ({err.strerror})") from None

# The reference data set reader lives in its own module; re-exported here (io is imported
# first by core/__init__, so the circular import resolves).
from .io_reference import ReferenceData, load_reference, read_data_json  # noqa: E402
