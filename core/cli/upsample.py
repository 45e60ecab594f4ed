"""``python -m core upsample``: CWF Loop upsampling of one frame to a wrinkled OBJ (B.1–B.6)."""
from __future__ import annotations

import argparse
import math

from ..budget import MAX_LEVELS, upsample_bytes
from ..errors import CWFError
from ..io import read_amp, read_omega, read_zvals, write_wrinkled
from ._common import add_budget_option, check_budget, check_paths, load_mesh, max_memory

__all__ = ["add_parser", "run", "MAX_DISPLACEMENT_SCALE"]

MAX_DISPLACEMENT_SCALE = 1e6

_DESCRIPTION = """\
Upsample a complex wrinkle field with CWF Loop subdivision (ALGORITHMS.md B.1-B.6)
and write the wrinkled surface y = x + s*Re(z')*n of the subdivided mesh.

Input files use the reference formats: OMEGA one value per edge in sorted-edge order
(or two half-edge columns), ZVALS "re im" per vertex, AMP one value per vertex.
ZVALS carry the amplitude (as the reference's optZvals files). If --amp is given,
z is renormalised to unit modulus and multiplied by AMP (z_full = amp * z/|z|).
"""


class _DeprecatedScale(argparse.Action):
    def __call__(self, parser, namespace, values, option_string=None):
        namespace.displacement_scale = values
        namespace.deprecated = ["--scale is deprecated, use --displacement-scale"]


def add_parser(subparsers):
    """Register the ``upsample`` sub-command; returns its parser."""
    p = subparsers.add_parser(
        "upsample", help="CWF Loop upsampling to a wrinkled OBJ",
        description=_DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mesh", metavar="MESH.obj", help="coarse triangle mesh (OBJ)")
    p.add_argument("--omega", required=True, metavar="OMEGA.txt",
                   help="frequency one-form, one value per edge (sorted (i<j) edge order)")
    p.add_argument("--zvals", required=True, metavar="ZVALS.txt",
                   help="complex z per vertex, 're im' per line, amplitude included")
    p.add_argument("--amp", metavar="AMP.txt", default=None,
                   help="optional amplitude per vertex; if given, z is renormalised to "
                        "|z| = 1 and multiplied by it (vertices with z = 0 stay 0)")
    p.add_argument("--levels", type=int, default=2, metavar="N",
                   help=f"number of Loop levels, 0..{MAX_LEVELS} (default 2, the "
                        f"reference's upsampled_times)")
    p.add_argument("--out", required=True, metavar="WRINKLED.obj",
                   help="output: wrinkled fine mesh (OBJ, faces in the reference order B.5)")
    p.add_argument("--fields", metavar="FINE.npz", default=None,
                   help="optional output: fine level as .npz with V (n,3) base positions before "
                        "displacement, F (m,3), E (e,2) fine edges, omega (e,) per fine edge, "
                        "amp (n,) = |z'|, z (n,) complex, N (n,3) unit normals used")
    p.add_argument("--displacement-scale", type=float, default=1.0, metavar="S",
                   help="wrinkle displacement scale s (the reference's wrinkle_amp_ratio; "
                        "default 1)")
    p.add_argument("--scale", type=float, action=_DeprecatedScale, metavar="S",
                   help="deprecated alias of --displacement-scale")
    p.add_argument("--fix-boundary", action="store_true",
                   help="keep boundary vertices fixed (the reference's fixBnd variants; "
                        "default off, as in the reference CLI)")
    add_budget_option(p)
    return p


def run(args):
    """Handler of ``python -m core upsample``; returns the exit code."""
    from ..subdivision import Upsampler
    if not 0 <= args.levels <= MAX_LEVELS:
        raise CWFError(f"--levels: expected 0..{MAX_LEVELS}, got {args.levels}")
    s = args.displacement_scale
    if not (math.isfinite(s) and abs(s) <= MAX_DISPLACEMENT_SCALE):
        raise CWFError(f"--displacement-scale: expected a finite number of magnitude <= "
                       f"{MAX_DISPLACEMENT_SCALE:g}, got {s}")
    limit = max_memory(args)
    check_paths((args.mesh, args.omega, args.zvals, args.amp),
                files=(("--out", args.out), ("--fields", args.fields)))
    mesh = load_mesh(args.mesh)
    check_budget(upsample_bytes(mesh.n_vertices, args.levels), limit,
                 f"{args.mesh}: {args.levels} Loop levels of {mesh.n_vertices} vertices",
                 "fewer --levels")
    omega = read_omega(args.omega, mesh.n_edges)
    z = read_zvals(args.zvals, mesh.n_vertices)
    amp = read_amp(args.amp, mesh.n_vertices) if args.amp else None
    res = Upsampler(mesh, args.levels, fix_boundary=args.fix_boundary)(omega, amp, z)
    fields = None
    if args.fields is not None:
        fields = dict(V=res.V, F=res.F, E=res.E, omega=res.omega, amp=res.amp, z=res.z,
                      N=res.N)
    write_wrinkled(args.out, res.wrinkled(s), res.F, args.fields, fields)
    return 0
