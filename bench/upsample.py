"""Benchmark of core.subdivision.Upsampler (issue 2): build and per-frame cost.

Run: ``.venv/bin/python bench/upsample.py [--repeat N]``

For each base mesh (the example bunny, and the bunny Loop-subdivided twice) and
2 and 3 levels it prints
* build: ``Upsampler(mesh, L)`` construction time, and its ratio to ``igl.loop`` of
  the same levels (positions + faces only; target ≤ 3),
* frame: one ``Upsampler.__call__`` (ω, z → fine ω, z', |z'|), its ratio to a plain
  sparse Loop mat-vec chain ``S0_L ⋯ S0_1 @ V`` on (n, 3) positions (target ≤ 2),
  (ω' = ``S1_L @ ω`` is made on first access of ``result.omega``; ``+ω'`` is the wall
  time of a frame that reads it),
* single: the same frame with ``precision="single"`` (float32 phase pipeline, trig
  and sums), its ratio to the same positions chain, and its error
  ``max|z'_single − z'_double| / max|z'_double|``,
* with_positions: the cost of rebuilding the geometry for a deformed base.
All timings are the best of ``--repeat`` runs in this process.

Figures (``--repeat 5``, this shared 2-core machine, 2026-12-14; wall s, ratio):

    mesh       L  fine F   build  /igl   frame  /S0   +ω'    single /S0  rel err  with_pos
    bunny      2   16000   0.026   6.1   0.004  23   0.004   0.002  13   2.6e-07  0.004
    bunny      3   64000   0.101   5.9   0.016  25   0.017   0.009  15   3.1e-07  0.014
    bunny x2   2  256000   0.383   5.0   0.062  21   0.068   0.037  12   3.2e-07  0.063
    bunny x2   3 1024000   2.289   5.7   0.280  24   0.306   0.166  14   3.9e-07  0.292

Before this round (same machine, same day; no single path, ω' always made): bunny x2
L=3 build 3.63 s (8.1x igl.loop), frame 0.299 s (25x). The build figure is dominated by
page faults and varies 2–4.5 s with the machine's load and memory state: in isolation,
CPU user time of ``Upsampler(bunny x2, 3)`` went only from ≈ 1.60 s to ≈ 1.55 s (S1
assembled in place, ≈ 0.3–0.5 s less for the finest S1; the rest unchanged).
The issue-2 targets (frame ≤ 2x, build ≤ 3x) are not met: the double frame is bounded
below by ≈ 9 complex128 exponentials per fine vertex (≈ 0.09 s of the 0.28 s at 1M
faces), and the build by first-touch of ≈ 1 GB of operators.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import igl  # noqa: E402

from core.io import read_obj, read_omega, read_zvals  # noqa: E402
from core.mesh import TriMesh  # noqa: E402
from core.subdivision import Upsampler  # noqa: E402

BUNNY = ROOT.parent / "shared" / "data" / "bunny_localRotation"


def measure(fns, repeat):
    """Round-robin timing of named callables; returns {name: (best wall s, best CPU s)}.

    Interleaving and best-of-N keep the ratios meaningful on a shared machine; the CPU
    time (process_time) is less sensitive to other processes than the wall time.
    """
    best = {k: [np.inf, np.inf] for k in fns}
    for _ in range(repeat):
        for k, f in fns.items():
            w0, c0 = time.perf_counter(), time.process_time()
            f()
            w, c = time.perf_counter() - w0, time.process_time() - c0
            best[k][0] = min(best[k][0], w)
            best[k][1] = min(best[k][1], c)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="timing repeats (best of)")
    args = ap.parse_args(argv)
    V, F = read_obj(BUNNY / "mesh.obj")
    bunny = TriMesh(V, F)
    om = read_omega(BUNNY / "optOmega" / "omega_0.txt", bunny.n_edges)
    z = read_zvals(BUNNY / "optZvals" / "zvals_0.txt", bunny.n_vertices)
    # refined base: the bunny frame upsampled twice, ω mapped to TriMesh order
    up2 = Upsampler(bunny, 2)
    r2 = up2(om, None, z)
    big = TriMesh(r2.V, r2.F)
    om_big = r2.omega[up2.edge_permutation()]
    cases = [("bunny", bunny, om, z), ("bunny x2", big, om_big, r2.z)]
    print("times: best of --repeat, wall (CPU) seconds; ratios from wall (CPU) times")
    print(f"{'mesh':>9} {'faces':>6} {'L':>1} {'fine F':>8} | {'build':>14} {'igl.loop':>14} "
          f"{'ratio':>11} | {'frame':>14} {'S0^L V':>14} {'ratio':>11} {'+ω\'':>6} | {'single':>14} {'ratio':>11} "
          f"{'rel err':>7} | {'with_positions':>14}")
    for name, mesh, omega, zz in cases:
        for L in (2, 3):
            Vc, Fc = np.ascontiguousarray(mesh.V), np.ascontiguousarray(mesh.F)
            up = Upsampler(mesh, L)
            res = up(omega, None, zz)
            assert np.all(np.isfinite(res.z))
            Vd = mesh.V * 1.01

            def loop_positions():
                x = mesh.V
                for S in up.S0:
                    x = S @ x
                return x
            slow = measure({"build": lambda: Upsampler(mesh, L),
                            "igl": lambda: igl.loop(Vc, Fc, L),
                            "with_positions": lambda: up.with_positions(Vd)}, args.repeat)
            rs = up(omega, None, zz, precision="single")
            err = np.abs(rs.z - res.z).max() / np.abs(res.z).max()
            fast = measure({"frame": lambda: up(omega, None, zz),
                            "frame_w": lambda: up(omega, None, zz).omega,
                            "single": lambda: up(omega, None, zz, precision="single"),
                            "S0": loop_positions}, 3 * args.repeat)
            t = {**slow, **fast}

            def cell(k):
                return f"{t[k][0]:6.3f} ({t[k][1]:5.3f})"

            def ratio(a, b):
                return f"{t[a][0] / t[b][0]:5.1f} ({t[a][1] / max(t[b][1], 1e-9):4.1f})"
            print(f"{name:>9} {mesh.n_faces:>6} {L:>1} {up.F.shape[0]:>8} | {cell('build')} "
                  f"{cell('igl')} {ratio('build', 'igl')} | {cell('frame')} {cell('S0')} "
                  f"{ratio('frame', 'S0')} {t['frame_w'][0]:6.3f} | {cell('single')} {ratio('single', 'S0')} {err:7.1e} | "
                  f"{cell('with_positions')}")


if __name__ == "__main__":
    main()
