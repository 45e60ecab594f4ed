"""``python -m core stripes MESH.obj --omega OMEGA.txt [--amp AMP.txt] --out ZVALS.txt``:
Knöppel stripes (ALGORITHMS.md B.7)."""
from __future__ import annotations

from ..budget import upsample_bytes
from ..io import read_amp, read_omega, write_zvals
from ._common import add_budget_option, check_budget, check_paths, load_mesh, max_memory

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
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
    add_budget_option(p)
    return p


def run(args):
    """Handler of ``python -m core stripes``."""
    from ..stripes import stripes
    limit = max_memory(args)
    check_paths((args.mesh, args.omega, args.amp), files=(("--out", args.out),))
    mesh = load_mesh(args.mesh)
    check_budget(upsample_bytes(mesh.n_vertices, 0), limit,
                 f"{args.mesh}: a stripe solve on {mesh.n_vertices} vertices", "a smaller mesh")
    omega = read_omega(args.omega, mesh.n_edges)
    amp = read_amp(args.amp, mesh.n_vertices) if args.amp else None
    z = stripes(mesh, omega, amp)
    write_zvals(args.out, z)
    print(f"wrote {args.out} ({mesh.n_vertices} vertices)")
    return 0
