"""``python -m core upsample``: CWF Loop upsampling of one frame to a wrinkled OBJ (B.1–B.6).

Exit codes: 0 success; 2 bad input (one line ``error: <file>: <what>`` on stderr,
nothing written).
"""
from __future__ import annotations

import argparse
import contextlib
import io as _io
import sys
from pathlib import Path

import numpy as np

from .errors import CWFError
from .io import atomic_write, read_amp, read_obj, read_omega, read_zvals

__all__ = ["add_upsample_parser", "run_upsample", "MAX_LEVELS"]

MAX_LEVELS = 7   # 4^7 ≈ 16 000 fine faces per coarse face; beyond that memory explodes

_DESCRIPTION = """\
Upsample a complex wrinkle field with CWF Loop subdivision (ALGORITHMS.md B.1-B.6)
and write the wrinkled surface y = x + s*Re(z')*n of the subdivided mesh.

Input files use the reference formats: OMEGA one value per edge in sorted-edge order
(or two half-edge columns), ZVALS "re im" per vertex, AMP one value per vertex.
ZVALS carry the amplitude (as the reference's optZvals files). If --amp is given,
z is renormalised to unit modulus and multiplied by AMP (z_full = amp * z/|z|).
"""


def add_upsample_parser(subparsers):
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
    p.add_argument("--scale", type=float, default=1.0, metavar="S",
                   help="wrinkle displacement scale s (the reference's wrinkle_amp_ratio; "
                        "default 1)")
    p.add_argument("--fix-boundary", action="store_true",
                   help="keep boundary vertices fixed (the reference's fixBnd variants; "
                        "default off, as in the reference CLI)")
    return p


def _load(args):
    from .mesh import TriMesh
    mesh_path = Path(args.mesh)
    V, F = read_obj(mesh_path)
    try:
        mesh = TriMesh(V, F)
    except CWFError as err:
        raise CWFError(f"{mesh_path}: {err}") from None
    if not (0 <= args.levels <= MAX_LEVELS):
        raise CWFError(f"--levels: expected 0..{MAX_LEVELS}, got {args.levels}")
    if not np.isfinite(args.scale):
        raise CWFError(f"--scale: expected a finite number, got {args.scale}")
    omega = read_omega(args.omega, mesh.n_edges)
    z = read_zvals(args.zvals, mesh.n_vertices)
    amp = read_amp(args.amp, mesh.n_vertices) if args.amp else None
    for name, path in (("--out", args.out), ("--fields", args.fields)):
        if path is not None and Path(path).is_dir():
            raise CWFError(f"{path}: {name} is a directory")
    if args.fields is not None and Path(args.fields).resolve() == Path(args.out).resolve():
        raise CWFError(f"{args.fields}: --fields and --out are the same file")
    return mesh, omega, amp, z


def run_upsample(args):
    """Handler of ``python -m core upsample``; returns the exit code."""
    try:
        mesh, omega, amp, z = _load(args)
        from .subdivision import Upsampler
        res = Upsampler(mesh, args.levels, fix_boundary=args.fix_boundary)(omega, amp, z)
        Y = res.wrinkled(args.scale)
        with contextlib.ExitStack() as stack:
            # both files go to temporaries and are renamed only when both are complete
            if args.fields is not None:
                fh = stack.enter_context(atomic_write(args.fields, "wb"))
                np.savez(fh, V=res.V, F=res.F, E=res.E, omega=res.omega, amp=res.amp,
                         z=res.z, N=res.N)
            _write_obj_to(stack, args.out, Y, res.F)
    except CWFError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"error: {err.filename or args.out}: cannot write ({err.strerror})", file=sys.stderr)
        return 2
    return 0


def _write_obj_to(stack, path, V, F):
    """core.io.write_obj's format (15 significant digits, 1-based faces) inside ``stack``."""
    buf = _io.StringIO()
    np.savetxt(buf, V, fmt="v %.15g %.15g %.15g")
    np.savetxt(buf, np.asarray(F, dtype=np.int64) + 1, fmt="f %d %d %d")
    fh = stack.enter_context(atomic_write(path))
    fh.write(buf.getvalue())
