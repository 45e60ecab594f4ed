"""Benchmark of core.subdivision.Upsampler (issue 2): build and per-frame cost.

Run: ``.venv/bin/python bench/upsample.py [--repeat N]``

For each base mesh (the example bunny, and the bunny Loop-subdivided twice) and
2 and 3 levels it prints
* build: ``Upsampler(mesh, L)`` construction time, and its ratio to ``igl.loop`` of
  the same levels (positions + faces only; target ≤ 3),
* frame: one ``Upsampler.__call__`` (ω, z → fine ω, z', |z'|), its ratio to a plain
  sparse Loop mat-vec chain ``S0_L ⋯ S0_1 @ V`` on (n, 3) positions (target ≤ 2),
* with_positions: the cost of rebuilding the geometry for a deformed base.
All timings are the best of ``--repeat`` runs in this process.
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


def best(f, repeat):
    t = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        t.append(time.perf_counter() - t0)
    return min(t), out


def frame_data(mesh, V0=None, omega0=None, z0=None):
    """Bunny frame 0 on the bunny; on a refined base, the frame upsampled onto it."""
    if V0 is None:
        return omega0, z0
    return omega0, z0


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
    print(f"{'mesh':>10} {'faces':>7} {'L':>2} {'fine faces':>10} | {'build s':>8} {'igl.loop s':>10}"
          f" {'ratio':>6} | {'frame s':>8} {'S0 V s':>8} {'ratio':>6} | {'with_pos s':>10}")
    for name, mesh, omega, zz in cases:
        for L in (2, 3):
            Vc, Fc = np.ascontiguousarray(mesh.V), np.ascontiguousarray(mesh.F)
            t_igl, _ = best(lambda: igl.loop(Vc, Fc, L), args.repeat)
            t_build, up = best(lambda: Upsampler(mesh, L), args.repeat)
            t_frame, res = best(lambda: up(omega, None, zz), args.repeat)
            assert np.all(np.isfinite(res.z))

            def loop_positions():
                x = mesh.V
                for S in up.S0:
                    x = S @ x
                return x
            t_s0, _ = best(loop_positions, max(args.repeat, 5))
            Vd = mesh.V * 1.01
            t_wp, _ = best(lambda: up.with_positions(Vd), args.repeat)
            print(f"{name:>10} {mesh.n_faces:>7} {L:>2} {up.F.shape[0]:>10} | {t_build:8.3f} "
                  f"{t_igl:10.3f} {t_build / t_igl:6.2f} | {t_frame:8.4f} {t_s0:8.4f} "
                  f"{t_frame / t_s0:6.2f} | {t_wp:10.3f}")


if __name__ == "__main__":
    main()
