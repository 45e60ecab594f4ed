"""``python -m core interpolate DATA.json --out DIR``: the reference interpolation pipeline.

Writes, for i = 0..num_frame−1 (A §4.2, reference formats, 19 significant digits):
DIR/refOmega/omega_i.txt, DIR/refAmp/amp_i.txt, DIR/optOmega/omega_i.txt,
DIR/optZvals/zvals_i.txt (z = z̃·a), DIR/summary.json; with --upsample also
DIR/wrinkledMesh/wrinkledMesh_i.obj, DIR/upsampledAmp/upAmp_i.cvs and
DIR/upsampledPhase/upPhase<i>.cvs (B.6). Everything is written into a temporary folder
beside DIR and renamed at the end, so an error or a cancel (Ctrl-C) writes nothing.
Exit codes: 0 success, 2 bad input, 130 cancelled.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .errors import Cancelled, CWFError
from .interpolation import METHODS, interpolate_reference
from .io import write_amp, write_omega, write_zvals

__all__ = ["add_interpolate_parser", "run_interpolate", "write_sequence_reference"]

_DESCRIPTION = """\
Interpolate between the keyframe of a reference data folder (omega.txt, zvals.txt,
mesh.obj) and its target keyframe (omega_tar.txt / zvals_tar.txt beside data.json, or
else the edit described by data.json), paper section 4 / ALGORITHMS.md A section 2.
"""


def add_interpolate_parser(subparsers):
    """Register the ``interpolate`` sub-command; returns its parser."""
    p = subparsers.add_parser("interpolate", help="space-time interpolation of wrinkle keyframes",
                              description=_DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("data", metavar="DATA.json", help="reference data.json")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output folder (created; an existing one is replaced only on success)")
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
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    return p


def write_sequence_reference(folder, mesh, seq, *, key_z=None, upsample_levels=None,
                             scale=1.0, should_cancel=None):
    """Write a Sequence in the reference folder layout under ``folder`` (must exist).

    key_z : dict {row: (n,) complex} full keyframe values written verbatim (z̃·a would
            differ from the input file in the last bit)."""
    folder = Path(folder)
    for sub in ("refOmega", "refAmp", "optOmega", "optZvals"):
        (folder / sub).mkdir()
    zfull = seq.full_z()
    for row, zk in (key_z or {}).items():
        zfull[row] = zk
    for i in range(len(seq)):
        write_omega(folder / "refOmega" / f"omega_{i}.txt", seq.ref_omega[i])
        write_amp(folder / "refAmp" / f"amp_{i}.txt", seq.amp[i])
        write_omega(folder / "optOmega" / f"omega_{i}.txt", seq.omega[i])
        write_zvals(folder / "optZvals" / f"zvals_{i}.txt", zfull[i])
    if upsample_levels is None:
        return
    from .subdivision import Upsampler
    up = Upsampler(mesh, int(upsample_levels))
    for sub in ("wrinkledMesh", "upsampledAmp", "upsampledPhase"):
        (folder / sub).mkdir()
    for i in range(len(seq)):
        if should_cancel is not None and should_cancel():
            raise Cancelled("cancelled")
        res = up(seq.omega[i], None, zfull[i])
        Y = res.wrinkled(scale)
        with open(folder / "wrinkledMesh" / f"wrinkledMesh_{i}.obj", "w") as fh:
            np.savetxt(fh, Y, fmt="v %.15g %.15g %.15g")
            np.savetxt(fh, res.F + 1, fmt="f %d %d %d")
        _write_cvs(folder / "upsampledAmp" / f"upAmp_{i}.cvs", res.amp)
        _write_cvs(folder / "upsampledPhase" / f"upPhase{i}.cvs", res.phase)


def _write_cvs(path, x):
    with open(path, "w") as fh:
        fh.write("".join(f"{v:.19g},\t3.14159\n" for v in x))


def run_interpolate(args):
    """Handler of ``python -m core interpolate``; returns the exit code."""
    t0 = time.perf_counter()
    out = Path(args.out)
    tmp = None
    try:
        if out.exists() and not out.is_dir():
            raise CWFError(f"{out}: --out exists and is not a folder")
        if args.guide_frames is not None and args.guide_frames < 2:
            raise CWFError(f"--guide-frames: expected >= 2, got {args.guide_frames}")
        progress = None
        if not args.quiet:
            def progress(frac, msg):
                print(f"[{100 * frac:5.1f}%] {msg}", file=sys.stderr, flush=True)
        mesh, seq, ref = interpolate_reference(args.data, method=args.method,
                                               guide_frames=args.guide_frames,
                                               progress=progress, solver=args.solver)
        parent = out.resolve().parent
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=parent))
        levels = ref.config["upsampled_times"] if args.upsample else None
        write_sequence_reference(tmp, mesh, seq, key_z={0: ref.z0, len(seq) - 1: ref.z1},
                                 upsample_levels=levels,
                                 scale=ref.config["wrinkle_amp_ratio"])
        st = dict(seq.stats)
        summary = {"data": str(Path(args.data)), "method": args.method,
                   "frames": len(seq), "iterations": st.get("iterations", 0),
                   "final_objective": st.get("energy"), "initial_objective": st.get("energy_initial"),
                   "gradient_norm": st.get("grad_norm"), "stop_reason": st.get("stop_reason"),
                   "guide_frames": args.guide_frames, "solver": args.solver,
                   "solve_seconds": st.get("solve_seconds"),
                   "seconds": time.perf_counter() - t0, "stats": _jsonable(st)}
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=parent))
            os.rename(out, old / "x")
            os.rename(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, out)
        tmp = None
    except CWFError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except (Cancelled, KeyboardInterrupt):
        print("cancelled", file=sys.stderr)
        return 130
    except OSError as err:
        print(f"error: {err.filename or out}: {err.strerror}", file=sys.stderr)
        return 2
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return 0


def _jsonable(d):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out[k] = _jsonable(v)
        elif isinstance(v, (np.integer,)):
            out[k] = int(v)
        elif isinstance(v, (np.floating,)):
            out[k] = float(v)
        elif isinstance(v, np.ndarray):
            out[k] = v.tolist()
        else:
            out[k] = v
    return out
