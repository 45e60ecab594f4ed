"""The authors' reference data set: data.json and the files it names (ALGORITHMS.md A §4.1).

Every field of data.json is type- and range-checked here, with the file and the field
named; the files it names must lie inside its folder unless ``allow_outside`` is given.
If zvals.txt is missing, keyframe 0 is completed by the amplitude-weighted stripe solve
(A §1.3) here, in one place, for every caller.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .budget import MAX_LEVELS
from .errors import CWFError
from .obj_file import read_obj
from .reading import excerpt, read_json, resolve_inside
from .value_files import read_amp, read_omega, read_zvals

__all__ = ["read_data_json", "ReferenceData", "load_reference", "MAX_FRAMES", "MAX_RATIO"]

MAX_FRAMES = 1_000_000        # the memory budget refuses far fewer on most machines
MAX_RATIO = 1e8               # spatial ratios: 1000 in every reference data set
MAX_DISPLACEMENT_SCALE = 1e6
MAX_VALUE = 1e6               # region operation values (degrees, factors)
MAX_RINGS = 1_000_000

_FILE_KEYS = ("init_omega", "init_amp", "init_zvals", "tar_omega", "tar_amp", "tar_zvals")
_DATA_DEFAULTS = {
    "init_omega": "omega.txt", "init_amp": "amp.txt", "init_zvals": "zvals.txt",
    "tar_omega": "omega_tar.txt", "tar_amp": "amp_tar.txt", "tar_zvals": "zvals_tar.txt",
    "num_frame": 2, "upsampled_times": 2, "wrinkle_amp_ratio": 1.0,
    "region_local_details": [], "region_global_details": {},
}


def _bad(path, key, expected, got):
    return CWFError(f"{path}: {key}: expected {expected}, got {excerpt(got, 16)}")


def _int(path, key, v, lo, hi):
    if isinstance(v, float) and math.isfinite(v) and v == int(v):
        v = int(v)
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise _bad(path, key, f"an integer {lo} .. {hi}", v)
    return v


def _num(path, key, v, lo, hi, lo_open=False):
    ok = (not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
          and (v > lo if lo_open else v >= lo) and v <= hi)
    if not ok:
        raise _bad(path, key, f"a number {'>' if lo_open else '>='} {lo:g} and <= {hi:g}", v)
    return float(v)


def _flag(path, key, v):
    if v in (0, 1) and not isinstance(v, float):
        return bool(v)
    raise _bad(path, key, "true or false", v)


def _check_region(path, where, ent, keys):
    if not isinstance(ent, dict):
        raise _bad(path, where, "an object", type(ent).__name__)
    for key in ("face_id", "effective_radius", "interface_dilation"):
        if key in ent and key in keys:
            hi = 1 << 53 if key == "face_id" else MAX_RINGS
            _int(path, f"{where}.{key}", ent[key], 0, hi)
    for key in ("omega_opereation_value", "omega_operation_value"):
        if key in ent:
            _num(path, f"{where}.{key}", ent[key], -MAX_VALUE, MAX_VALUE)
    if "amp_operation_value" in ent:
        _num(path, f"{where}.amp_operation_value", ent["amp_operation_value"], 0, MAX_VALUE)
    if "omega_operation_motion" in ent and not isinstance(ent["omega_operation_motion"], str):
        raise _bad(path, f"{where}.omega_operation_motion", "a string",
                   ent["omega_operation_motion"])
    for key in ("amp_omega_coupling", "select_all"):
        if key in ent:
            ent[key] = _flag(path, f"{where}.{key}", ent[key])


def read_data_json(path):
    """Parse and validate data.json into a dict with defaults filled in (A §4.1).

    Every field used is type- and range-checked (num_frame 2 .. MAX_FRAMES,
    upsampled_times 0 .. MAX_LEVELS — refused, not clamped —, wrinkle_amp_ratio
    0 .. 1e6, spatial ratios in (0, MAX_RATIO], region fields). Note: the bunny file
    spells ``init_zvls``; like the reference we ignore it and use ``zvals.txt``.
    """
    path = Path(path)
    raw = read_json(path, "data.json")
    if "mesh_name" not in raw:
        raise CWFError(f"{path}: missing key 'mesh_name'")
    d = dict(_DATA_DEFAULTS)
    d.update(raw)
    for key in ("mesh_name",) + _FILE_KEYS:
        if not isinstance(d[key], str) or not d[key]:
            raise _bad(path, key, "a file name", d[key])
    d["num_frame"] = _int(path, "num_frame", d["num_frame"], 2, MAX_FRAMES)
    d["upsampled_times"] = _int(path, "upsampled_times", d["upsampled_times"], 0, MAX_LEVELS)
    d["wrinkle_amp_ratio"] = _num(path, "wrinkle_amp_ratio", d["wrinkle_amp_ratio"], 0,
                                  MAX_DISPLACEMENT_SCALE)
    sr = raw.get("spatial_ratio")
    if sr is None:
        sr = {}
    if not isinstance(sr, dict):
        raise _bad(path, "spatial_ratio", "an object", type(sr).__name__)
    d["spatial_ratio"] = {k: _num(path, f"spatial_ratio.{k}", sr.get(k, 1000.0), 0,
                                  MAX_RATIO, lo_open=True)
                          for k in ("amp_ratio", "knoppel_ratio", "edge_ratio")}
    local = d["region_local_details"] if d["region_local_details"] is not None else []
    if not isinstance(local, list):
        raise _bad(path, "region_local_details", "a list", type(local).__name__)
    d["region_local_details"] = [dict(e) if isinstance(e, dict) else e for e in local]
    for i, ent in enumerate(d["region_local_details"]):
        _check_region(path, f"region_local_details[{i}]", ent,
                      ("face_id", "effective_radius", "interface_dilation"))
    glob = d["region_global_details"] if d["region_global_details"] is not None else {}
    if not isinstance(glob, dict):
        raise _bad(path, "region_global_details", "an object", type(glob).__name__)
    d["region_global_details"] = dict(glob)
    _check_region(path, "region_global_details", d["region_global_details"], ())
    return d


@dataclass
class ReferenceData:
    """A reference-format data set: mesh, keyframe 0, optional target keyframe files.

    z0 / z1 are full complex values (amplitude included, A §1.3); ``z0_from_file`` is
    False when zvals.txt was missing and z0 came from the stripe solve."""
    folder: Path
    config: dict
    V: np.ndarray
    F: np.ndarray
    omega0: np.ndarray
    z0: np.ndarray
    amp0: np.ndarray
    omega1: np.ndarray | None = None
    z1: np.ndarray | None = None
    amp1: np.ndarray | None = None
    z0_from_file: bool = True
    files: tuple = ()


def load_reference(data_json, *, allow_outside=False, solve_missing_z=True):
    """Load data.json and the files it names, validated.

    Parameters
    ----------
    data_json : str or Path
    allow_outside : bool     accept file names that leave data.json's folder
    solve_missing_z : bool   if zvals.txt is missing, z0 = the amplitude-weighted stripe
                             solve on (omega, amp) (A §1.3); else z0 stays None

    Returns
    -------
    ReferenceData; ``files`` lists every file read (for output-collision checks).
    """
    from .mesh import TriMesh

    data_json = Path(data_json)
    cfg = read_data_json(data_json)
    folder = data_json.parent

    def where(key):
        return resolve_inside(folder, cfg[key], data_json, key, allow_outside)

    mesh_path = where("mesh_name")
    V, F = read_obj(mesh_path)
    try:
        mesh = TriMesh(V, F)
    except CWFError as err:
        raise CWFError(f"{mesh_path}: {err}") from None
    nv, ne = mesh.n_vertices, mesh.n_edges
    files = [data_json, mesh_path, where("init_omega")]
    omega0 = read_omega(files[-1], ne)
    zpath = where("init_zvals")
    if zpath.exists():
        z0 = read_zvals(zpath, nv)
        amp0 = np.abs(z0)
        files.append(zpath)
    else:
        files.append(where("init_amp"))
        amp0 = read_amp(files[-1], nv)
        z0 = None
        if solve_missing_z:
            from .stripes import stripes
            z0 = stripes(mesh, omega0, amp0)
    ref = ReferenceData(folder, cfg, mesh.V, mesh.F, omega0, z0, amp0,
                        z0_from_file=zpath.exists())
    tz, to = where("tar_zvals"), where("tar_omega")
    if to.exists() and tz.exists():
        ref.omega1 = read_omega(to, ne)
        ref.z1 = read_zvals(tz, nv)
        ref.amp1 = np.abs(ref.z1)
        files += [to, tz]
    ref.files = tuple(files)
    return ref
