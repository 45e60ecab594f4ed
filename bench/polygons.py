"""Benchmark of polygon triangulation (core.polygons), issue 12.

Run: ``.venv/bin/python bench/polygons.py [--n 300] [--ngons 5000] [--repeat 3]``

Mesh: an n × n grid of quads (z = a gentle wave), and the same grid with ``--ngons`` of its
quads merged pairwise into 6-gons along rows (concave-free n-gons with collinear corners).
Printed (best of ``--repeat`` runs in this process): the baseline ``validate_mesh`` of the
triangulated grid (the check every mesh goes through anyway), ``triangulate`` of the quad grid
and of the grid with n-gons, as ratios to the baseline, and the cost per n-gon.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from core.mesh import validate_mesh  # noqa: E402
from core.polygons import polygons_from_lists, triangulate  # noqa: E402


def best(fn, repeat):
    t = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        t = min(t, time.perf_counter() - t0)
    return t, out


def grid(n):
    x = np.linspace(0, 1, n + 1)
    X, Y = np.meshgrid(x, x, indexing="xy")
    V = np.c_[X.ravel(), Y.ravel(), 0.02 * np.sin(6 * X.ravel()) * np.cos(5 * Y.ravel())]
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    Q = np.stack([idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]], -1).reshape(-1, 4)
    return V, Q


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--ngons", type=int, default=5000)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    V, Q = grid(a.n)
    cq = Q.ravel()
    ls = np.arange(Q.shape[0]) * 4
    lt = np.full(Q.shape[0], 4)
    t_q, (F, tp) = best(lambda: triangulate(V, cq, ls, lt), a.repeat)
    t_v, _ = best(lambda: validate_mesh(V, F, tp), a.repeat)
    # merge quads (i, 2j) and (i, 2j+1) into 6-gons: a, b, b', c', c, d
    polys = [list(q) for q in Q]
    merged, k = [], 0
    for r in range(a.n):
        for j in range(0, a.n - 1, 2):
            if k == a.ngons:
                break
            q1, q2 = Q[r * a.n + j], Q[r * a.n + j + 1]
            merged.append((r * a.n + j, [q1[0], q1[1], q2[1], q2[2], q1[2], q1[3]]))
            k += 1
    drop = {i for i, _ in merged} | {i + 1 for i, _ in merged}
    polys = [p for i, p in enumerate(polys) if i not in drop] + [p for _, p in merged]
    arrs = polygons_from_lists(polys)
    t_n, (Fn, tpn) = best(lambda: triangulate(V, *arrs), a.repeat)
    validate_mesh(V, Fn, tpn)
    only = polygons_from_lists([p for _, p in merged])
    t_6, _ = best(lambda: triangulate(V, *only), a.repeat)
    print(f"mesh: {a.n}x{a.n} quads ({Q.shape[0]} polygons, {F.shape[0]} triangles)")
    print(f"baseline  validate_mesh(triangles):  {1e3 * t_v:8.1f} ms")
    print(f"quads     triangulate:               {1e3 * t_q:8.1f} ms  ({t_q / t_v:.2f} x baseline)")
    print(f"mixed     triangulate (+{k} 6-gons): {1e3 * t_n:8.1f} ms  ({t_n / t_v:.2f} x baseline)")
    print(f"6-gons    triangulate ({k} alone):   {1e3 * t_6:8.1f} ms  ({t_6 / t_v:.3f} x baseline; "
          f"{1e6 * t_6 / max(k, 1):.1f} us per 6-gon, {1e6 * t_q / Q.shape[0]:.2f} us per quad)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
