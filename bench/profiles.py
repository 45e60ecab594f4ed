"""Benchmark of wrinkle profiles (core/profiles.py, issue 14 §1): per-frame cost vs Sine.

Run: ``.venv/bin/python bench/profiles.py [--levels 4] [--repeat 7]``

The example bunny (502 vertices) Loop-upsampled ``--levels`` times (4: 128k fine vertices)
with the bunny's keyframe (omega.txt, zvals.txt). For each profile it prints, best of
``--repeat`` interleaved runs in this process:

* disp: ``result.wrinkled(1.0, profile)`` alone (V + s·a·P(φ)·N), and its ratio to Sine's;
* frame: one upsampled frame plus its displacement (``up(ω, None, z).wrinkled(1, profile)``,
  what a bake does per frame), and its ratio to the Sine frame;
* the estimate ``vertices_per_wavelength`` (once per bake / panel refresh, not per frame).

Figures (``--levels 4 --repeat 7``, 128 002 fine vertices, this shared 2-core machine with
other jobs running, 2026-12-17; wall ms, ratio to Sine):

    profile              disp ms  /sine   frame ms  /sine
    SINE                     1.0   1.00       74.5   1.00
    FOLD  k=0.5              5.5   5.37       81.6   1.10
    FOLD  k=1                3.8   3.73       76.5   1.03
    CREASE k=1               3.7   3.65       75.5   1.01
    RIDGE k=1                3.7   3.63       78.6   1.05
    CUSTOM (64 samples)      9.3   9.13       83.3   1.12
    vertices_per_wavelength: 1.9 ms (0.03 of a Sine frame)

A preset adds ≈ 3–5 ms per 128k fine vertices (one pass: |z|, the cancellation-free
half-angle terms, one or two ``power``; k = 1 is cheaper because numpy's ``power`` takes
its sqrt/square fast paths for the exponents 0.5 and 2), a Custom curve ≈ 8 ms (angle plus
the Hermite gather): 1–12 % of a frame, whose cost is the upsampling itself.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core.io import read_obj, read_omega, read_zvals  # noqa: E402
from core.mesh import TriMesh  # noqa: E402
from core.profiles import Profile, vertices_per_wavelength  # noqa: E402
from core.subdivision import Upsampler  # noqa: E402

BUNNY = ROOT.parent / "shared" / "data" / "bunny_localRotation"


def best_times(fns, repeat):
    """Round-robin best-of-``repeat`` wall time (s) of named callables (shared machine)."""
    best = {k: np.inf for k in fns}
    for _ in range(repeat):
        for k, f in fns.items():
            t = time.perf_counter()
            f()
            best[k] = min(best[k], time.perf_counter() - t)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--levels", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args(argv)
    mesh = TriMesh(*read_obj(BUNNY / "mesh.obj"))
    omega, z = read_omega(BUNNY / "omega.txt"), read_zvals(BUNNY / "zvals.txt")
    up = Upsampler(mesh, args.levels)
    res = up(omega, None, z)
    rng = np.random.default_rng(0)
    profiles = {
        "SINE": Profile("SINE"),
        "FOLD  k=0.5": Profile("FOLD", 0.5),
        "FOLD  k=1": Profile("FOLD", 1.0),
        "CREASE k=1": Profile("CREASE", 1.0),
        "RIDGE k=1": Profile("RIDGE", 1.0),
        "CUSTOM (64 samples)": Profile.custom(np.clip(np.cos(np.arange(64) * np.pi / 32)
                                                      + 0.1 * rng.standard_normal(64), -1, 1)),
    }
    disp = best_times({k: (lambda p=p: res.wrinkled(1.0, p)) for k, p in profiles.items()},
                      args.repeat)
    frame = best_times({k: (lambda p=p: up(omega, None, z).wrinkled(1.0, p))
                        for k, p in profiles.items()}, args.repeat)
    nf = res.V.shape[0]
    vpw = best_times({"vpw": lambda: vertices_per_wavelength(res.E, res.omega, nf)},
                     args.repeat)["vpw"]
    print(f"bunny Loop x{args.levels}: {nf} fine vertices, best of {args.repeat}")
    print(f"    {'profile':<20} disp ms  /sine   frame ms  /sine")
    for k in profiles:
        print(f"    {k:<20} {1e3 * disp[k]:7.1f} {disp[k] / disp['SINE']:6.2f}"
              f"   {1e3 * frame[k]:8.1f} {frame[k] / frame['SINE']:6.2f}")
    print(f"    vertices_per_wavelength: {1e3 * vpw:.1f} ms "
          f"({vpw / frame['SINE']:.2f} of a Sine frame)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
