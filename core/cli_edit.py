"""``python -m core edit | design | stripes``: keyframe editing, design and stripe solves.

* ``edit DATA.json --out DIR``: the target keyframe of a reference data set (A §3) from its
  ``region_local_details`` / ``region_global_details``.
* ``design SPEC.json [--mesh MESH.obj] --out DIR``: a keyframe from sources (B.9); the JSON
  format is documented in docs/design_spec.md.
* ``stripes MESH.obj --omega OMEGA.txt [--amp AMP.txt] --out ZVALS.txt``: Knöppel stripes (B.7).

``edit`` and ``design`` write DIR/omega.txt, DIR/amp.txt, DIR/zvals.txt in the reference
formats (zvals carry the amplitude, z = a·z̃). Exit codes: 0 success; 2 bad input (one line
``error: …`` on stderr, nothing written).
"""
from __future__ import annotations

import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from .errors import CWFError
from .io import read_json_object

__all__ = ["add_edit_parser", "run_edit", "add_design_parser", "run_design",
           "add_stripes_parser", "run_stripes", "load_design_spec", "spec_to_sources"]


# ----------------------------------------------------------------- helpers
def _load_mesh(path):
    from .io import read_obj
    from .mesh import TriMesh
    path = Path(path)
    V, F = read_obj(path)
    try:
        return TriMesh(V, F)
    except CWFError as err:
        raise CWFError(f"{path}: {err}") from None


def _check_out_dir(out):
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise CWFError(f"--out: {out} exists and is not a folder")
    return out


def _write_keyframe(out, omega, amp, zfull):
    """Write the three files into a temporary folder, then move them into ``out``."""
    from .io import write_amp, write_omega, write_zvals
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".cwf-", dir=out))
    try:
        write_omega(tmp / "omega.txt", omega)
        write_amp(tmp / "amp.txt", amp)
        write_zvals(tmp / "zvals.txt", zfull)
        for name in ("omega.txt", "amp.txt", "zvals.txt"):
            os.replace(tmp / name, out / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


# ----------------------------------------------------------------- edit
def add_edit_parser(subparsers):
    """Register ``edit``; returns its parser."""
    p = subparsers.add_parser(
        "edit", help="build the edited target keyframe of a reference data.json",
        description="Apply data.json's region_local_details / region_global_details to "
                    "keyframe 0 (ALGORITHMS.md A §3) and write the target keyframe as "
                    "DIR/omega.txt, DIR/amp.txt, DIR/zvals.txt (z with amplitude).")
    p.add_argument("data", metavar="DATA.json", help="reference data set (data.json)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    return p


def run_edit(args):
    from .edit import edit_from_reference
    from .io import load_reference
    from .mesh import TriMesh
    out = _check_out_dir(args.out)
    ref = load_reference(args.data)
    mesh = TriMesh(ref.V, ref.F)
    z0 = ref.z0
    if z0 is None:               # A §1.3: zvals.txt missing → amplitude-weighted stripes
        from .stripes import stripes
        z0 = stripes(mesh, ref.omega0, ref.amp0)
    try:
        omega1, amp1, z1 = edit_from_reference(mesh, ref.omega0, z0, ref.config)
    except CWFError as err:
        raise CWFError(f"{args.data}: {err}") from None
    _write_keyframe(out, omega1, amp1, z1)
    print(f"wrote {out / 'omega.txt'}, amp.txt, zvals.txt "
          f"({mesh.n_edges} edges, {mesh.n_vertices} vertices)")
    return 0


# ----------------------------------------------------------------- design
def load_design_spec(path):
    """Read a design spec (docs/design_spec.md) into a dict; CWFError on bad JSON."""
    return read_json_object(path)


_SOURCE_KEYS = {"vertex", "face", "bary", "direction", "angle", "wavelength", "frequency",
                "amplitude", "radius", "distance"}


def _src_from_reference(i, d):
    """design.json ``source_points`` entry → our keys (B.9)."""
    where = f"source_points[{i}]"
    for key in ("vert_id", "vector_magnitude", "vector_radiusAngle", "scalar_value"):
        if key not in d:
            raise CWFError(f"{where}: missing key '{key}'")
    mag = d["vector_magnitude"]
    if not isinstance(mag, (int, float)) or isinstance(mag, bool) or mag <= 0:
        raise CWFError(f"{where}.vector_magnitude: expected a number > 0, got {mag!r}")
    out = {"vertex": d["vert_id"], "angle": d["vector_radiusAngle"],
           "wavelength": 2 * math.pi / mag, "amplitude": d["scalar_value"]}
    r = d.get("effective_domain_radius", 0)
    out["radius"] = r
    return out


def spec_to_sources(spec):
    """The :class:`~core.design.Source` list of a spec dict (``sources`` or the reference's
    ``source_points``). Validation of values happens in :mod:`core.design`."""
    from .design import Source
    if "sources" in spec and "source_points" in spec:
        raise CWFError("spec: give either 'sources' or 'source_points', not both")
    if "source_points" in spec:
        raw = spec["source_points"]
        if not isinstance(raw, list):
            raise CWFError("source_points: expected a list")
        raw = [_src_from_reference(i, d if isinstance(d, dict) else {})
               for i, d in enumerate(raw)]
    else:
        if "sources" not in spec:
            raise CWFError("spec: no 'sources' list (nor 'source_points' or 'global'): "
                           "nothing to design")
        raw = spec.get("sources")
        if not isinstance(raw, list):
            raise CWFError("sources: expected a list of source objects")
    out = []
    for i, d in enumerate(raw):
        if not isinstance(d, dict):
            raise CWFError(f"sources[{i}]: expected an object")
        unknown = sorted(set(d) - _SOURCE_KEYS)
        if unknown:
            raise CWFError(f"sources[{i}]: unknown key '{unknown[0]}'")
        d = dict(d)
        if "frequency" in d:
            if "wavelength" in d:
                raise CWFError(f"sources[{i}]: give wavelength or frequency, not both")
            f = d.pop("frequency")
            if isinstance(f, bool) or not isinstance(f, (int, float)) or f <= 0:
                raise CWFError(f"sources[{i}]: frequency: expected > 0, got {f!r}")
            d["wavelength"] = 2 * math.pi / f
        for key in ("wavelength", "amplitude"):
            if key not in d:
                raise CWFError(f"sources[{i}]: missing key '{key}'")
        out.append(Source(**d))
    return out


def add_design_parser(subparsers):
    """Register ``design``; returns its parser."""
    p = subparsers.add_parser(
        "design", help="design a keyframe from sources (docs/design_spec.md)",
        description="Build a keyframe from a JSON list of sources (surface point, direction, "
                    "wavelength, amplitude, radius of influence; ALGORITHMS.md B.9) or a "
                    "whole-mesh pattern, and write DIR/omega.txt, DIR/amp.txt, DIR/zvals.txt.")
    p.add_argument("spec", metavar="SPEC.json", help="design spec (docs/design_spec.md)")
    p.add_argument("--mesh", metavar="MESH.obj", default=None,
                   help="triangle mesh; default: the spec's mesh_name, relative to SPEC.json")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    return p


def _number(spec, keys, default, what, positive=True):
    for k in keys:
        if k in spec:
            v = spec[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or (positive and v <= 0):
                raise CWFError(f"{k}: expected a number > 0, got {v!r}")
            return float(v)
    return default


def run_design(args):
    from .design import Designer, design_from_field
    out = _check_out_dir(args.out)
    spec_path = Path(args.spec)
    spec = load_design_spec(spec_path)
    if args.mesh is None:
        if "mesh_name" not in spec:
            raise CWFError(f"{spec_path}: no --mesh given and the spec has no 'mesh_name'")
        mesh_path = spec_path.parent / spec["mesh_name"]
    else:
        mesh_path = Path(args.mesh)
    mesh = _load_mesh(mesh_path)
    try:
        if "global" in spec:
            g = spec["global"]
            if not isinstance(g, dict):
                raise CWFError("global: expected an object")
            if "sources" in spec or "source_points" in spec:
                raise CWFError("spec: give either 'global' or sources, not both")
            for key in ("wavelength", "amplitude"):
                if key not in g:
                    raise CWFError(f"global: missing key '{key}'")
            try:
                lam = _number(g, ("wavelength",), None, "wavelength")
            except CWFError as err:
                raise CWFError(f"global.{err}") from None
            amp = g["amplitude"]
            if isinstance(amp, bool) or not isinstance(amp, (int, float)) or amp < 0:
                raise CWFError(f"global.amplitude: expected a number >= 0, got {amp!r}")
            direction = g.get("direction", "smoothest")
            field = direction
            if not isinstance(direction, str):
                try:
                    d = np.asarray(direction, dtype=np.float64) \
                        if isinstance(direction, list) else None
                except (TypeError, ValueError):
                    d = None
                if d is None or d.shape != (3,) or not np.all(np.isfinite(d)):
                    raise CWFError(f"global.direction: expected \"smoothest\", "
                                   f"\"min_curvature\", \"max_curvature\" or [x, y, z], "
                                   f"got {direction!r}")
                field = np.tile(d, (mesh.n_vertices, 1))
            kf = design_from_field(mesh, lam, amp, field)
        else:
            t_coef = _number(spec, ("t_coef", "vector_heat_timeStep"), 1.0, "t_coef")
            s_coef = _number(spec, ("s_coef", "amplitude_extend_coeff"), 1.0, "s_coef")
            scaling = spec.get("amplitude_scaling", "normalised")
            if scaling not in ("normalised", "reference"):
                raise CWFError(f"amplitude_scaling: expected \"normalised\" or \"reference\", "
                               f"got {scaling!r}")
            sources = spec_to_sources(spec)
            kf = Designer(mesh, t_coef, s_coef, scaling == "normalised").design(sources)
    except CWFError as err:
        raise CWFError(f"{spec_path}: {err}") from None
    _write_keyframe(out, kf.omega, kf.amp, kf.amp * kf.z)
    print(f"wrote {out / 'omega.txt'}, amp.txt, zvals.txt "
          f"({mesh.n_edges} edges, {mesh.n_vertices} vertices)")
    return 0


# ----------------------------------------------------------------- stripes
def add_stripes_parser(subparsers):
    """Register ``stripes``; returns its parser."""
    p = subparsers.add_parser(
        "stripes", help="Knöppel stripe pattern z from an edge one-form",
        description="Smallest generalised eigenvector of the Knöppel matrix (ALGORITHMS.md "
                    "B.7; edge-area weights, barycentric mass). Without --amp: the plain "
                    "B-normalised eigenvector z = x. With --amp: the amplitude-weighted "
                    "matrix and z = a·exp(i arg x). The global phase is fixed (the first "
                    "vertex with |z| > 0 is real positive).")
    p.add_argument("mesh", metavar="MESH.obj", help="triangle mesh (OBJ)")
    p.add_argument("--omega", required=True, metavar="OMEGA.txt",
                   help="one value per edge (sorted (i<j) order), or two half-edge columns")
    p.add_argument("--amp", metavar="AMP.txt", default=None, help="amplitude per vertex")
    p.add_argument("--out", required=True, metavar="ZVALS.txt", help="output 're im' per vertex")
    return p


def run_stripes(args):
    from .io import read_amp, read_omega, write_zvals
    from .stripes import stripes
    out = Path(args.out)
    if out.exists() and out.is_dir():
        raise CWFError(f"--out: {out} is a folder, expected a file name")
    mesh = _load_mesh(args.mesh)
    omega = read_omega(args.omega, mesh.n_edges)
    amp = read_amp(args.amp, mesh.n_vertices) if args.amp else None
    z = stripes(mesh, omega, amp)
    write_zvals(out, z)
    print(f"wrote {out} ({mesh.n_vertices} vertices)")
    return 0
