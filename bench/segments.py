"""Issue 13 items 2 and 4 on the bunny: segments in parallel, guide frames.

    .venv/bin/python bench/segments.py [--cases parallel,guides]

* ``parallel``: the bunny edit keyed back and forth (keyframes at 0, 25, 50, 75: three
  segments of 26 frames), solved serially, on 2 threads and on 2 spawned processes (same
  process, same inputs); wall seconds and ratios against serial, and whether the results are
  bit-identical.
* ``guides``: Solve Every N Frames (§4.1) for N = 2, 4 on the bunny's 51 frames: seconds,
  ratio to the exact solve, max and mean |Δz̃| against it, E on all 51 frames.
(Resolution independence, item 3, is measured by bench/resolution.py.)
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.interpolate import _bunny_problem, _refined   # noqa: E402


def _timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def case_parallel():
    from dataclasses import replace
    from core.interpolation import interpolate_keyframes
    mesh, kfs, labels = _bunny_problem()
    keys = [kfs[0], replace(kfs[1], frame=25), replace(kfs[0], frame=50),
            replace(kfs[1], frame=75)]
    rows = {}
    for mode in ("serial", "thread", "process"):
        seq, t = _timed(lambda: interpolate_keyframes(mesh, keys, region=labels, parallel=mode,
                                                      workers=2))
        rows[mode] = (seq, t)
    base = rows["serial"][1]
    print("parallel: bunny, 3 segments x 26 frames, 2 workers")
    for mode, (seq, t) in rows.items():
        same = np.array_equal(seq.z, rows["serial"][0].z)
        print(f"  {mode:8s} {t:7.2f} s  {t / base:5.2f}x serial  Newton "
              f"{[s['iterations'] for s in seq.stats['segments']]}  identical={same}")


def case_guides():
    from core.interpolation import interpolate_keyframes
    mesh, kfs, labels = _bunny_problem()
    exact, t0 = _timed(lambda: interpolate_keyframes(mesh, kfs, region=labels))
    print(f"guides: bunny 51 frames, exact {t0:.2f} s, E = {exact.stats['energy']:.4f}")
    for n in (2, 4):
        g = (len(exact) - 1) // n + 1
        seq, t = _timed(lambda: interpolate_keyframes(mesh, kfs, region=labels, guide_frames=g))
        d = np.abs(seq.z - exact.z)
        print(f"  every {n} frames ({g} solved): {t:6.2f} s  {t / t0:5.2f}x exact  "
              f"max |dz| {d.max():.3f}  mean |dz| {d.mean():.4f}  "
              f"E(all frames) {seq.stats['energy_full_frames']:.2f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default="parallel,guides")
    a = ap.parse_args()
    for c in a.cases.split(","):
        {"parallel": case_parallel, "guides": case_guides}[c]()
        sys.stdout.flush()


if __name__ == "__main__":
    main()
