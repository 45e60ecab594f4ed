"""The multigrid preconditioner against today's space-time one (issue 13 item 6).

    PYTHONPATH=<pyamg site> python bench/multilevel.py [--cases bunny,loop1,loop1res,sleeve24]

Each case is solved twice in one process, ``NewtonOptions.preconditioner = 'spacetime'``
(the baseline) then ``'amg'`` (core.interpolation.multilevel, needs pyamg), and prints for
both: Newton and CG iterations, CG per Newton step, seconds per Newton step, total solve
seconds, final energy, and for AMG the seconds in its setups and V-cycles; then the ratios
amg / spacetime. Cases (bench/interpolate.py, bench/scaling.py):

* bunny: the reference edit, 51 frames (also frame 10 against optZvals);
* loop1, loop2: its Loop ×1 / ×2 refinement with R_kn × 4^L (the bunny's balance);
* loop1res, loop2res: the same refinements with the add-on's resolution ratios;
* sleeve24, sleeve48, sleeve96: one segment (40 → 80) of the sleeve scene, from the dumps
  of bench/scaling.py (run it once with ``--shapes sleeve`` to make them).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _problem(case, dump_dir):
    from bench.interpolate import _refined
    from bench.scaling import _sleeve_problem
    if case.startswith("sleeve"):
        size = {"sleeve24": 0, "sleeve48": 1, "sleeve96": 2}[case]
        return _sleeve_problem(size, dump_dir)
    lev = {"bunny": 0, "loop1": 1, "loop2": 2, "loop1res": 1, "loop2res": 2}[case]
    mesh, kfs, labels = _refined(lev)
    if case.endswith("res"):
        return mesh, kfs, labels, (1000.0, 1000.0), True
    return mesh, kfs, labels, (1000.0, 1000.0 * 4.0 ** lev), False


def _timers():
    """Wrap AMGPreconditioner.update / solve with accumulating timers."""
    from core.interpolation import multilevel
    acc = {"setup_s": 0.0, "setups": 0, "vcycle_s": 0.0, "vcycles": 0}
    cls = multilevel.AMGPreconditioner
    up, so = cls.update, cls.solve

    def update(self, *a, **k):
        t = time.perf_counter()
        try:
            return up(self, *a, **k)
        finally:
            acc["setup_s"] += time.perf_counter() - t
            acc["setups"] += 1

    def solve(self, r):
        t = time.perf_counter()
        try:
            return so(self, r)
        finally:
            acc["vcycle_s"] += time.perf_counter() - t
            acc["vcycles"] += 1
    cls.update, cls.solve = update, solve
    return acc


def run(case, dump_dir):
    from core.interpolation import interpolate_keyframes
    from core.io import read_zvals
    from bench.interpolate import BUNNY
    mesh, kfs, region, ratios, resolution = _problem(case, dump_dir)
    acc = _timers()
    rows = {}
    for prec in ("spacetime", "amg"):
        for k in acc:
            acc[k] = 0
        t = time.perf_counter()
        seq = interpolate_keyframes(mesh, kfs, region=region, ratios=ratios,
                                    resolution=resolution,
                                    solver_options={"preconditioner": prec})
        wall = time.perf_counter() - t
        st = seq.stats
        r = {"newton": st["iterations"], "cg": st["linear_iterations"], "wall_s": wall,
             "solve_s": st["solve_seconds"], "energy": st["energy"], **acc}
        if case == "bunny":
            z10 = read_zvals(BUNNY / "optZvals" / "zvals_10.txt")
            r["frame10"] = float(np.abs(seq.full_z()[10] - z10).max() / np.abs(z10).max())
        rows[prec] = r
    return mesh.n_vertices, kfs[1].frame - kfs[0].frame + 1, rows


def main(argv=None):
    from core.interpolation import multilevel
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default="bunny,loop1,loop1res,sleeve24")
    ap.add_argument("--dump-dir", default=None)
    a = ap.parse_args(argv)
    if not multilevel.amg_available():
        print("pyamg is not importable: nothing to compare (set PYTHONPATH to a pyamg install)")
        return 1
    from bench.scaling import DUMP_DIR
    dump = a.dump_dir or DUMP_DIR
    print(f"{sys.executable} {' '.join(sys.argv)}")
    print(f"{'case':9s} {'prec':9s} {'verts':>6s} {'frames':>6s} {'Newton':>6s} {'CG':>6s} "
          f"{'CG/N':>5s} {'s/N':>6s} {'solve s':>8s} {'E':>14s} {'setup s':>8s} {'V-cyc ms':>8s}")
    for case in a.cases.split(","):
        n, frames, rows = run(case, dump)
        for prec, r in rows.items():
            extra = (f"{r['setup_s']:8.2f} {1e3 * r['vcycle_s'] / max(r['vcycles'], 1):8.1f}"
                     if prec == "amg" else f"{'-':>8s} {'-':>8s}")
            f10 = f"  frame 10 {r['frame10']:.1e}" if "frame10" in r else ""
            print(f"{case:9s} {prec:9s} {n:6d} {frames:6d} {r['newton']:6d} {r['cg']:6d} "
                  f"{r['cg'] / max(r['newton'], 1):5.1f} {r['solve_s'] / max(r['newton'], 1):6.3f} "
                  f"{r['solve_s']:8.2f} {r['energy']:14.8f} {extra}{f10}", flush=True)
        b, m = rows["spacetime"], rows["amg"]
        print(f"{case:9s} amg/spacetime: Newton {m['newton'] / b['newton']:.2f}, CG "
              f"{m['cg'] / b['cg']:.2f}, "
              f"CG/N {(m['cg'] / m['newton']) / (b['cg'] / b['newton']):.2f}, "
              f"s/N {(m['solve_s'] / m['newton']) / (b['solve_s'] / b['newton']):.2f}, total "
              f"{m['solve_s'] / b['solve_s']:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
