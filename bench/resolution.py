"""Issue 13 item 3: the same edit on the bunny and its Loop refinements, literal objective vs
resolution-independent ratios (``resolution=True``).

    .venv/bin/python bench/resolution.py [--levels 2] [--modes literal,resolution]

The bunny edit (51 frames) on Loop levels 0 .. L (keyframes upsampled with CWF Loop, region
by parent face): Newton and CG counts, seconds (and the ratio to level 0), and the
difference of the interpolated fields at the finest level — every coarser solve upsampled
by CWF Loop to level L — as the mean over frames of mean |Δ(a z̃)| / mean |a z̃| and its
worst frame. |Δ(a z̃)|/|a z̃| is the phase difference in radians where the amplitudes
agree: 0.1 is a crest shifted by 1.6 % of a wavelength. Level 2 takes minutes.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.interpolate import _refined   # noqa: E402


def _difference(coarse, seq, L, finest, ref):
    """(mean, worst frame) of mean |z_L↑ − z_ref| / mean |z_ref| over the frames."""
    from scipy.spatial import cKDTree
    from core.subdivision import Upsampler
    up = Upsampler(coarse, L)
    idx = cKDTree(up.V).query(finest.V)[1]     # vertex order of the two finest meshes
    rel = np.array([np.abs(up(seq.omega[i], None, seq.full_z()[i]).z[idx]
                           - ref.full_z()[i]).mean() / np.abs(ref.full_z()[i]).mean()
                    for i in range(len(seq))])
    return rel.mean(), rel.max()


def main():
    from core.interpolation import interpolate_keyframes
    ap = argparse.ArgumentParser()
    ap.add_argument("--levels", type=int, default=2)
    ap.add_argument("--modes", default="literal,resolution")
    args = ap.parse_args()
    problems = [_refined(L) for L in range(args.levels + 1)]
    for mode in args.modes.split(","):
        res = mode == "resolution"
        rows = []
        for mesh, kfs, labels in problems:
            t = time.perf_counter()
            seq = interpolate_keyframes(mesh, kfs, region=labels, resolution=res)
            rows.append((mesh, seq, time.perf_counter() - t))
        finest, ref = rows[-1][0], rows[-1][1]
        print(f"{mode}: bunny Loop x0..x{args.levels}, same edit, compared at x{args.levels}")
        n0, t0 = rows[0][1].stats["iterations"], rows[0][2]
        for L, (mesh, seq, t) in enumerate(rows):
            st = seq.stats
            line = (f"  x{L}: {mesh.n_vertices:6d} v  Newton {st['iterations']:4d} "
                    f"({st['iterations'] / n0 - 1:+5.0%})  CG {st['linear_iterations']:5d}  "
                    f"{t:7.1f} s ({t / t0:5.1f}x)")
            if L < args.levels:
                mean, worst = _difference(mesh, seq, args.levels - L, finest, ref)
                line += f"  vs x{args.levels}: mean {mean:.4f}, worst frame {worst:.4f}"
            print(line, flush=True)


if __name__ == "__main__":
    main()
