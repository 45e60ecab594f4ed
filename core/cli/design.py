"""``python -m core design SPEC.json [--mesh MESH.obj] --out DIR``: a keyframe from sources
(B.9) or a whole-mesh pattern; the spec format is documented in docs/design_spec.md."""
from __future__ import annotations

from pathlib import Path

from ..budget import upsample_bytes
from ..design_spec import load_design_spec, spec_global, spec_number, spec_to_sources
from ..errors import CWFError
from ..reading import resolve_inside
from ._common import (add_budget_option, add_outside_option, check_budget, check_paths,
                      load_mesh, max_memory, naming, write_keyframe)

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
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
    add_outside_option(p)
    add_budget_option(p)
    return p


def run(args):
    """Handler of ``python -m core design``."""
    from ..design import Designer, design_from_field
    limit = max_memory(args)
    spec_path = Path(args.spec)
    check_paths((spec_path, args.mesh), folders=(("--out", args.out),))
    spec = load_design_spec(spec_path)
    if args.mesh is None:
        if "mesh_name" not in spec:
            raise CWFError(f"{spec_path}: no --mesh given and the spec has no 'mesh_name'")
        mesh_path = resolve_inside(spec_path.parent, spec["mesh_name"], spec_path,
                                   "mesh_name", args.allow_outside)
        check_paths((spec_path, mesh_path), folders=(("--out", args.out),))
    else:
        mesh_path = Path(args.mesh)
    mesh = load_mesh(mesh_path)
    check_budget(upsample_bytes(mesh.n_vertices, 0), limit,
                 f"{mesh_path}: a design on {mesh.n_vertices} vertices", "a smaller mesh")
    with naming(spec_path, mesh_path):
        if "global" in spec:
            kf = design_from_field(mesh, *spec_global(spec, mesh.n_vertices))
        else:
            t_coef = spec_number(spec, ("t_coef", "vector_heat_timeStep"), 1.0)
            s_coef = spec_number(spec, ("s_coef", "amplitude_extend_coeff"), 1.0)
            scaling = spec.get("amplitude_scaling", "normalised")
            if scaling not in ("normalised", "reference"):
                raise CWFError("amplitude_scaling: expected \"normalised\" or \"reference\"")
            kf = Designer(mesh, t_coef, s_coef, scaling == "normalised").design(
                spec_to_sources(spec))
    write_keyframe(args.out, mesh, kf.omega, kf.amp, kf.amp * kf.z,
                   note={"command": "design", "spec": str(spec_path)})
    return 0
