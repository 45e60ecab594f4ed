"""``python -m core interpolate DATA.json --out DIR``: the reference interpolation pipeline.

Writes, for i = 0..num_frame−1 (A §4.2, reference formats, 19 significant digits):
DIR/refOmega/omega_i.txt, DIR/refAmp/amp_i.txt, DIR/optOmega/omega_i.txt,
DIR/optZvals/zvals_i.txt (z = z̃·a), DIR/summary.json; with --upsample also
DIR/wrinkledMesh/wrinkledMesh_i.obj, DIR/upsampledAmp/upAmp_i.cvs and
DIR/upsampledPhase/upPhase<i>.cvs (B.6), all by :func:`core.io.write_interpolation_folder`
(atomic as a whole: an error or a cancel (Ctrl-C) leaves DIR as it was).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..budget import interpolate_bytes
from ..errors import Cancelled, CWFError
from ..interpolation import METHODS, interpolate_reference
from ..io import write_interpolation_folder
from ._common import (add_budget_option, add_outside_option, check_budget, load_data_set,
                      max_memory, naming)

__all__ = ["add_parser", "run", "upsampled_frames"]

_DESCRIPTION = """\
Interpolate between the keyframe of a reference data folder (omega.txt, zvals.txt,
mesh.obj) and its target keyframe (omega_tar.txt / zvals_tar.txt beside data.json, or
else the edit described by data.json), paper section 4 / ALGORITHMS.md A section 2.
DIR is written as a whole; an existing non-empty DIR not written by this program is
refused, and DIR may not hold the data set.
"""


def add_parser(subparsers):
    """Register the ``interpolate`` sub-command; returns its parser."""
    p = subparsers.add_parser("interpolate", help="space-time interpolation of wrinkle keyframes",
                              description=_DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("data", metavar="DATA.json", help="reference data.json")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output folder (created; an existing one of ours is replaced only "
                        "on success)")
    p.add_argument("--method", choices=METHODS, default="cwf",
                   help="cwf: space-time solve (default); linear: linear blend of z; "
                        "knoppel: independent stripe solve per frame")
    p.add_argument("--guide-frames", type=int, default=None, metavar="N",
                   help="solve N guide frames and blend z linearly between them (paper 4.1)")
    p.add_argument("--upsample", action="store_true",
                   help="also write the Loop-upsampled wrinkled mesh per frame "
                        "(levels = data.json upsampled_times)")
    p.add_argument("--solver", choices=("pcg", "direct"), default="pcg",
                   help="pcg: fast preconditioned solver (default); direct: the reference's "
                        "Newton with one sparse factorisation per iteration (slow)")
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="worker processes solving segments at once (default 1; the reference "
                        "data has one segment between its two keyframes)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    add_outside_option(p)
    add_budget_option(p)
    return p


def upsampled_frames(mesh, omega, zfull, levels, scale, should_cancel=None):
    """Yield (Y, F, amp, phase) per frame: the wrinkled Loop mesh and its .cvs fields.

    omega : (K, e); zfull : (K, n) complex; levels : int; scale : displacement scale"""
    from ..subdivision import Upsampler
    up = Upsampler(mesh, int(levels))
    for i in range(len(zfull)):
        if should_cancel is not None and should_cancel():
            raise Cancelled("cancelled")
        res = up(omega[i], None, zfull[i])
        yield res.wrinkled(scale), res.F, res.amp, res.phase


def run(args):
    """Handler of ``python -m core interpolate``; returns the exit code."""
    t0 = time.perf_counter()
    if args.workers < 1:
        raise CWFError(f"--workers: expected an integer >= 1, got {args.workers}")
    limit = max_memory(args)
    data = Path(args.data)
    ref = load_data_set(data, args.out, args.allow_outside)
    cfg = ref.config
    K = cfg["num_frame"]
    if args.guide_frames is not None and not 2 <= args.guide_frames <= K:
        raise CWFError(f"--guide-frames: expected 2 .. {K} (num_frame of {data}), "
                       f"got {args.guide_frames}")
    solved = K if args.method == "linear" or args.guide_frames is None else args.guide_frames
    levels = cfg["upsampled_times"] if args.upsample else None
    nv = len(ref.V)
    check_budget(interpolate_bytes(nv, solved, levels) + interpolate_bytes(nv, K) / 10,
                 limit, f"{data}: {K} frames × {nv} vertices"
                 + (f" × {levels} Loop levels" if levels is not None else ""),
                 "fewer frames (num_frame), --guide-frames" +
                 (", fewer levels (upsampled_times)" if levels is not None else ""))
    progress = None
    if not args.quiet:
        def progress(frac, msg):
            print(f"[{100 * frac:5.1f}%] {msg}", file=sys.stderr, flush=True)
    with naming(data, *ref.files):
        mesh, seq, ref = interpolate_reference(ref, method=args.method,
                                               guide_frames=args.guide_frames,
                                               progress=progress, solver=args.solver,
                                               workers=args.workers)
    zfull = seq.full_z()
    zfull[0], zfull[-1] = ref.z0, ref.z1   # keyframes verbatim (z̃·a differs in the last bit)
    st = dict(seq.stats)
    summary = {"data": str(data), "method": args.method,
               "frames": len(seq), "iterations": st.get("iterations", 0),
               "final_objective": st.get("energy"), "initial_objective": st.get("energy_initial"),
               "gradient_norm": st.get("grad_norm"), "stop_reason": st.get("stop_reason"),
               "guide_frames": args.guide_frames, "solver": args.solver,
               "solve_seconds": st.get("solve_seconds"),
               "seconds": time.perf_counter() - t0, "stats": st}
    upsampled = None
    if levels is not None:
        upsampled = upsampled_frames(mesh, seq.omega, zfull, levels, cfg["wrinkle_amp_ratio"])
    write_interpolation_folder(args.out, seq, zfull, summary, upsampled,
                               note={"command": "interpolate", "data": str(data)})
    return 0
