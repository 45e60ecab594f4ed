"""Keyframes-from-deformation benchmark: cost of one generated keyframe against the stripe
solve alone (the baseline every keyframe pays anyway), on bent cylinders of growing size.

For each size: seconds of the baseline (one whole-mesh Knöppel eigen-solve on the same ω), of
one seeded keyframe (strain + line-field smoothing + orientation eigen-solve + stripe solve),
of building the DeformationKeyframer once (rest frames, connection, stripe solver), and the
ratios keyframe / baseline and build / keyframe. Also the temporal figure of the module
docstring: max per-frame jump of the Loop ×1 displacement over the max amplitude, for 5
keyframes 5 frames apart interpolated by CWF (global-phase seeding vs unseeded keyframes).

    .venv/bin/python bench/deformation.py [--sizes 24x16,48x32,96x64] [--no-jumps]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core.deformation import DeformationKeyframer, keyframes_from_deformation  # noqa: E402
from core.interpolation import interpolate_keyframes  # noqa: E402
from core.mesh import TriMesh  # noqa: E402
from core.subdivision import Upsampler  # noqa: E402
from tests.core.fixtures import cylinder  # noqa: E402


def bend(V, curvature):
    R = 1.0 / curvature
    th = V[:, 2] / R
    return np.stack([V[:, 0], R - (R - V[:, 1]) * np.cos(th), (R - V[:, 1]) * np.sin(th)], 1)


def timed(fn, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def sizes_table(sizes):
    print(f"{'mesh':>8} {'verts':>6} {'stripe s':>9} {'keyframe s':>11} {'kf/stripe':>10} "
          f"{'build s':>8} {'build/kf':>9}")
    for na, nu in sizes:
        V0, F = cylinder(na, nu, height=2.0, radius=0.5)
        t_build, maker = timed(lambda: DeformationKeyframer(V0, F), 1)
        V1, V2 = bend(V0, 0.4), bend(V0, 0.5)
        prev = maker.keyframe(V1, 0.2)
        t_kf, kf = timed(lambda: maker.keyframe(V2, 0.2, previous=prev))
        t_st, _ = timed(lambda: maker.stripes.eigenvector(kf.omega))
        print(f"{na}x{nu:<5} {len(V0):6d} {t_st:9.3f} {t_kf:11.3f} {t_kf / t_st:10.2f} "
              f"{t_build:8.3f} {t_build / t_kf:9.2f}")


def jumps():
    V0, F = cylinder(24, 16, height=2.0, radius=0.5)
    frames = np.arange(0, 21, 5)
    pos = [bend(V0, 0.1 + 0.4 * f / 20) for f in frames]
    mesh = TriMesh(V0, F)
    up = Upsampler(mesh, 1)
    maker = DeformationKeyframer(V0, F)
    cases = {"seeded (global phase)": keyframes_from_deformation(V0, F, frames, pos, 0.2),
             "warm start mu=1e-2": keyframes_from_deformation(V0, F, frames, pos, 0.2,
                                                               seed_weight=1e-2),
             "unseeded": [maker.keyframe(p, 0.2, frame=int(f)) for f, p in zip(frames, pos)]}
    base = None
    for name, kfs in cases.items():
        t0 = time.perf_counter()
        seq = interpolate_keyframes(mesh, kfs)
        t = time.perf_counter() - t0
        base = base or t
        D, A = [], []
        for i in range(len(seq)):
            r = up(seq.omega[i], seq.amp[i], seq.z[i])
            D.append(r.z.real)
            A.append(r.amp.max())
        jump = np.abs(np.diff(np.array(D), axis=0)).max() / max(A)
        print(f"{name:>24}: max jump / max amplitude {jump:5.2f}; interpolation "
              f"{seq.stats['iterations']} Newton iterations, {t / base:5.2f}x the seeded time")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="24x16,48x32,96x64")
    ap.add_argument("--no-jumps", action="store_true")
    args = ap.parse_args(argv)
    sizes = [tuple(int(x) for x in s.split("x")) for s in args.sizes.split(",")]
    sizes_table(sizes)
    if not args.no_jumps:
        jumps()
    return 0


if __name__ == "__main__":
    sys.exit(main())
