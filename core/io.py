"""File formats: OBJ, the reference keyframe files (ALGORITHMS.md A §4), our ``.npz``.

The public face of the core's files, and the writers of its output folders. The formats
live in small modules, re-exported here (callers use ``core.io.<name>``):

* :mod:`core.io_bounds` — the readers' bounds and the check of every write (finite and
  within float32 range, Blender's vertex buffers; otherwise nothing is written);
* :mod:`core.obj_file` — OBJ meshes; :mod:`core.value_files` — omega/amp/zvals and the
  reference's ``.cvs`` per-vertex files; :mod:`core.sequence_file` — our ``.npz``;
* :mod:`core.io_reference` — the reference data set (data.json and the files it names).

Every write is atomic (:mod:`core.atomic`): a file replaces its target in one rename, a
folder of files (a keyframe folder: the omega/amp/zvals triple; the interpolation output
folder) in one swap, so an interrupted write leaves the complete old or the complete new
output. The folder writers call the file writers through this module's names.

Readers are bounded and strict (:mod:`core.reading`): a regular UTF-8 file of bounded size,
every number finite and within the bounds, messages naming file and line without quoting
the file's content.
"""
from __future__ import annotations

import contextlib
import json
from pathlib import Path

import numpy as np

from .atomic import atomic_folder, atomic_write
from .errors import CWFError
from .io_bounds import FLOAT32_MAX, MAX_AMPLITUDE, MAX_COORDINATE, MAX_OMEGA, check_output_values
from .io_reference import ReferenceData, load_reference, read_data_json
from .obj_file import drop_unreferenced, obj_text, read_obj, write_obj
from .reading import read_json
from .sequence_file import load_sequence, save_sequence
from .value_files import (read_amp, read_omega, read_zvals, write_amp, write_omega,
                          write_values_csv, write_zvals)

__all__ = [
    "atomic_write", "read_obj", "write_obj", "read_omega", "write_omega", "read_amp",
    "write_amp", "read_zvals", "write_zvals", "write_values_csv", "write_keyframe_folder",
    "write_interpolation_folder", "write_wrinkled", "check_output_values", "read_json_object",
    "read_data_json", "ReferenceData", "load_reference", "save_sequence", "load_sequence",
    "drop_unreferenced", "MAX_COORDINATE", "MAX_OMEGA", "MAX_AMPLITUDE", "FLOAT32_MAX",
]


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
    return read_json(path)


def write_wrinkled(path, Y, F, fields_path=None, fields=None):
    """The upsample command's outputs: the wrinkled OBJ and, optionally, the fine level as
    ``.npz`` (``fields``: dict of arrays). Both are checked first, written to temporaries
    and renamed only when both are complete."""
    check_output_values(Y, path)
    for key, x in (fields or {}).items():
        check_output_values(x, f"{fields_path} ({key})")
    text = obj_text(Y, F)
    try:
        with contextlib.ExitStack() as stack:
            if fields_path is not None:
                fh = stack.enter_context(atomic_write(fields_path, "wb"))
                np.savez(fh, **fields)
            stack.enter_context(atomic_write(path)).write(text)
    except OSError as err:
        raise CWFError(f"{err.filename or path}: cannot write ({err.strerror})") from None
