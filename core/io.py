"""File formats: OBJ, the reference data format (ALGORITHMS.md A §4), our CWF ``.npz``.

Every write is atomic: the data goes to a temporary file in the target folder
which is then renamed over the target, so an interrupted write leaves either
the old file or none, never a partial one.

OBJ reading triangulates quads and n-gons by a fan from their first corner and
warns (``warnings.warn``) when it does so; texture/normal indices are ignored.
"""
from __future__ import annotations

import contextlib
import io as _io
import json
import os
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import CWFError

__all__ = [
    "atomic_write", "read_obj", "write_obj", "read_omega", "write_omega", "read_amp",
    "write_amp", "read_zvals", "write_zvals", "write_values_csv", "read_json_object", "read_data_json",
    "ReferenceData", "load_reference", "save_sequence", "load_sequence",
    "drop_unreferenced",
]


# --------------------------------------------------------------------------- atomic
_UMASK = os.umask(0)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_write(path, mode="w"):
    """Open a temporary file beside ``path``; rename it over ``path`` on success only."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)   # mkstemp makes 0600; give the usual file mode
        with os.fdopen(fd, mode) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _fmt19(x):
    """C++ ``setprecision(19)`` (%.19g) of a float array, as strings."""
    return np.char.mod("%.19g", np.asarray(x, dtype=np.float64))


# --------------------------------------------------------------------------- OBJ
def read_obj(path):
    """Read ``v`` and ``f`` lines of an OBJ file.

    Returns
    -------
    V : (n, 3) float64, F : (m, 3) int64 (0-based)

    Polygons with more than three corners are fan-triangulated with a warning.
    Negative (relative) indices are resolved. Raises CWFError naming the file
    and line for anything unreadable.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise CWFError(f"{path}: cannot read ({err.strerror})") from None
    verts, faces = [], []
    n_poly = 0
    for lineno, line in enumerate(text.splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            try:
                verts.append([float(p) for p in parts[1:4]])
            except ValueError:
                raise CWFError(f"{path}:{lineno}: bad vertex line {line.strip()!r}") from None
            if len(verts[-1]) != 3:
                raise CWFError(f"{path}:{lineno}: vertex needs 3 coordinates")
        elif parts[0] == "f":
            try:
                idx = [int(p.split("/")[0]) for p in parts[1:]]
            except ValueError:
                raise CWFError(f"{path}:{lineno}: bad face line {line.strip()!r}") from None
            if len(idx) < 3:
                raise CWFError(f"{path}:{lineno}: face with fewer than 3 corners")
            nv = len(verts)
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


def write_obj(path, V, F):
    """Write positions (15 significant digits, as libigl) and 1-based faces."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    buf = _io.StringIO()
    np.savetxt(buf, V, fmt="v %.15g %.15g %.15g")
    np.savetxt(buf, F + 1, fmt="f %d %d %d")
    with atomic_write(path) as fh:
        fh.write(buf.getvalue())


def drop_unreferenced(V, F):
    """Remove vertices in no face. Returns (V', F', kept) with kept the old indices."""
    V = np.asarray(V)
    F = np.asarray(F, dtype=np.int64)
    kept = np.unique(F.ravel())
    remap = np.full(len(V), -1, dtype=np.int64)
    remap[kept] = np.arange(kept.size)
    return V[kept], remap[F], kept


# ----------------------------------------------------------------- reference txt
def _read_table(path, what):
    path = Path(path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rows = [ln.split() for ln in path.read_text().splitlines() if ln.strip()]
    except OSError as err:
        raise CWFError(f"{path}: cannot read {what} ({err.strerror})") from None
    widths = {len(r) for r in rows}
    if len(widths) > 1:
        w = len(rows[0])
        bad = next(i for i, r in enumerate(rows) if len(r) != w)
        raise CWFError(f"{path}:{bad + 1}: expected {w} columns, got {len(rows[bad])}")
    try:
        arr = np.array(rows, dtype=np.float64).reshape(len(rows), -1)
    except ValueError:
        raise CWFError(f"{path}: {what} file holds non-numeric values") from None
    if not np.all(np.isfinite(arr)):
        bad = np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0]
        raise CWFError(f"{path}:{bad + 1}: non-finite value")
    return arr


def _expect_rows(arr, n, path, what):
    if n is not None and arr.shape[0] != n:
        raise CWFError(f"{path}: expected {n} {what} lines, got {arr.shape[0]}")


def read_omega(path, n_edges=None):
    """ω per edge: 1 column, or 2 half-edge columns read as (x - y)/2 (A §1.2). (e,)"""
    arr = _read_table(path, "omega")
    _expect_rows(arr, n_edges, path, "edge")
    if arr.shape[1] == 1:
        return arr[:, 0].copy()
    if arr.shape[1] == 2:
        return 0.5 * (arr[:, 0] - arr[:, 1])
    raise CWFError(f"{path}: omega needs 1 or 2 columns, got {arr.shape[1]}")


def read_amp(path, n_vertices=None):
    """Amplitude per vertex, one per line. (n,)"""
    arr = _read_table(path, "amplitude")
    _expect_rows(arr, n_vertices, path, "vertex")
    if arr.shape[1] != 1:
        raise CWFError(f"{path}: amplitude needs 1 column, got {arr.shape[1]}")
    if np.any(arr < 0):
        bad = np.flatnonzero(arr[:, 0] < 0)[0]
        raise CWFError(f"{path}:{bad + 1}: negative amplitude {arr[bad, 0]}")
    return arr[:, 0].copy()


def read_zvals(path, n_vertices=None):
    """Complex z per vertex, "re im" per line. (n,) complex128"""
    arr = _read_table(path, "zvals")
    _expect_rows(arr, n_vertices, path, "vertex")
    if arr.shape[1] != 2:
        raise CWFError(f"{path}: zvals needs 2 columns (re im), got {arr.shape[1]}")
    return arr[:, 0] + 1j * arr[:, 1]


def _write_column(path, x):
    s = _fmt19(x)
    width = max((len(t) for t in s), default=0)
    with atomic_write(path) as fh:
        fh.write("".join(t.rjust(width) + "\n" for t in s))


def write_omega(path, omega):
    """One value per edge, 19 significant digits, right-aligned (the reference's printer)."""
    _write_column(path, omega)


def write_amp(path, amp):
    """One value per vertex, 19 significant digits, right-aligned."""
    _write_column(path, amp)


def write_zvals(path, z):
    """"re im" per vertex, 19 significant digits."""
    z = np.asarray(z, dtype=np.complex128)
    re, im = _fmt19(z.real), _fmt19(z.imag)
    with atomic_write(path) as fh:
        fh.write("".join(f"{a} {b}\n" for a, b in zip(re, im)))


def write_values_csv(path, x):
    """The reference's ``.cvs`` per-vertex files: "<value>,\\t3.14159" per line (B.6)."""
    s = _fmt19(x)
    with atomic_write(path) as fh:
        fh.write("".join(f"{t},\t3.14159\n" for t in s))


# ----------------------------------------------------------------- data.json
_DATA_DEFAULTS = {
    "init_omega": "omega.txt", "init_amp": "amp.txt", "init_zvals": "zvals.txt",
    "tar_omega": "omega_tar.txt", "tar_amp": "amp_tar.txt", "tar_zvals": "zvals_tar.txt",
    "num_frame": 2, "upsampled_times": 2, "wrinkle_amp_ratio": 1.0,
    "region_local_details": [], "region_global_details": {},
}


def read_json_object(path):
    """Read a JSON file holding one object (dict); CWFError naming the file and line."""
    path = Path(path)
    try:
        raw = json.loads(path.read_text())
    except OSError as err:
        raise CWFError(f"{path}: cannot read ({err.strerror})") from None
    except json.JSONDecodeError as err:
        raise CWFError(f"{path}:{err.lineno}: invalid JSON ({err.msg})") from None
    if not isinstance(raw, dict):
        raise CWFError(f"{path}: expected a JSON object")
    return raw


def read_data_json(path):
    """Parse data.json into a dict with defaults filled in (A §4.1).

    Note: the bunny file spells ``init_zvls``; like the reference we ignore it
    and use the default ``zvals.txt``.
    """
    path = Path(path)
    raw = read_json_object(path)
    if "mesh_name" not in raw:
        raise CWFError(f"{path}: missing key 'mesh_name'")
    d = dict(_DATA_DEFAULTS)
    d.update(raw)
    sr = dict(raw.get("spatial_ratio") or {})
    d["spatial_ratio"] = {"amp_ratio": float(sr.get("amp_ratio", 1000.0)),
                          "knoppel_ratio": float(sr.get("knoppel_ratio", 1000.0)),
                          "edge_ratio": float(sr.get("edge_ratio", 1000.0))}
    try:
        d["num_frame"] = int(d["num_frame"])
        d["upsampled_times"] = int(d["upsampled_times"])
        d["wrinkle_amp_ratio"] = float(d["wrinkle_amp_ratio"])
    except (TypeError, ValueError) as err:
        raise CWFError(f"{path}: bad number in num_frame/upsampled_times/"
                       f"wrinkle_amp_ratio ({err})") from None
    if d["num_frame"] < 2:
        raise CWFError(f"{path}: num_frame must be >= 2, got {d['num_frame']}")
    if d["upsampled_times"] < 0:
        raise CWFError(f"{path}: upsampled_times must be >= 0, got {d['upsampled_times']}")
    return d


@dataclass
class ReferenceData:
    """A reference-format data set: mesh, keyframe 0, optional target keyframe files.

    z0 / z1 are full complex values (amplitude included, A §1.3)."""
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
    extra: dict = field(default_factory=dict)


def load_reference(data_json):
    """Load data.json and the files it names (the mesh is validated by the caller's TriMesh).

    If zvals.txt is missing, ``z0`` is None and ``z0_from_file`` False: the caller
    generates it with the amplitude-weighted stripe solve (A §1.3).
    """
    from .mesh import TriMesh

    data_json = Path(data_json)
    cfg = read_data_json(data_json)
    folder = data_json.parent
    V, F = read_obj(folder / cfg["mesh_name"])
    try:
        mesh = TriMesh(V, F)
    except CWFError as err:
        raise CWFError(f"{folder / cfg['mesh_name']}: {err}") from None
    nv, ne = mesh.n_vertices, mesh.n_edges
    omega0 = read_omega(folder / cfg["init_omega"], ne)
    zpath = folder / cfg["init_zvals"]
    if zpath.exists():
        z0 = read_zvals(zpath, nv)
        amp0 = np.abs(z0)
    else:
        z0 = None
        amp0 = read_amp(folder / cfg["init_amp"], nv)
    ref = ReferenceData(folder, cfg, mesh.V, mesh.F, omega0, z0, amp0,
                        z0_from_file=z0 is not None)
    tz, to = folder / cfg["tar_zvals"], folder / cfg["tar_omega"]
    if to.exists() and tz.exists():
        ref.omega1 = read_omega(to, ne)
        ref.z1 = read_zvals(tz, nv)
        ref.amp1 = np.abs(ref.z1)
    return ref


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
    with atomic_write(path, "wb") as fh:
        np.savez_compressed(fh, version=np.int64(_NPZ_VERSION), fingerprint=np.str_(fingerprint),
                            frames=frames, omega=omega, amp=amp, z=z, **extra)


def load_sequence(path, fingerprint=None):
    """Load a sequence saved by :func:`save_sequence`; check the mesh fingerprint if given.

    Returns a dict of arrays (``fingerprint`` as str)."""
    from .errors import TopologyMismatchError

    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            d = {k: npz[k] for k in npz.files}
    except (OSError, ValueError) as err:
        raise CWFError(f"{path}: not a readable .npz ({err})") from None
    for key in ("fingerprint", "frames", "omega", "amp", "z"):
        if key not in d:
            raise CWFError(f"{path}: missing array '{key}'")
    d["fingerprint"] = str(d["fingerprint"])
    if fingerprint is not None and d["fingerprint"] != fingerprint:
        raise TopologyMismatchError(f"{path}: made on a different mesh topology "
                                    f"(fingerprint {d['fingerprint'][:12]}…, "
                                    f"mesh has {fingerprint[:12]}…)")
    return d
