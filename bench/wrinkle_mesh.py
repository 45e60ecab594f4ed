"""Cost of reading the wrinkle mesh (cwf_addon.mesh.bridge.wrinkle_mesh) against the old fan path.

Baseline (same process): the base polygons fan-triangulated from corner 0 + TriMesh
validation. Measured: wrinkle_mesh without modifiers (core.polygons.triangulate +
face_polygons), and with Mirror + Subdivision Surface (level 1: depsgraph evaluation with
the deforming modifiers off). Prints ratios to the baseline.

    .venv/bin/python bench/wrinkle_mesh.py [n]       (n × n quad grid, default 150)
"""
import sys
import time
from pathlib import Path

import bpy
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import core  # noqa: E402
from cwf_addon.mesh import bridge  # noqa: E402


def best(fn, reps=5):
    t = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return min(t)


def fan(ob):
    start, total, cv = bridge.mesh_corners(ob.data)
    ntri = total - 2
    tri_poly = np.repeat(np.arange(start.size), ntri)
    k = np.arange(tri_poly.size) - np.repeat(np.cumsum(ntri) - ntri, ntri)
    s = start[tri_poly]
    F = np.stack([cv[s], cv[s + k + 1], cv[s + k + 2]], axis=1)
    return core.TriMesh(bridge.mesh_positions(ob.data), F)


def main(n=150):
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=n, y_subdivisions=n)
    ob = bpy.context.object
    for v in ob.data.vertices:          # y in [0, 2]: the mirror adds the other half
        v.co.y += 1.0
    base = best(lambda: fan(ob))
    plain = best(lambda: bridge.wrinkle_mesh(ob))
    ob.modifiers.new("Mirror", 'MIRROR').use_axis = (False, True, False)
    ob.modifiers.new("Subdivision", 'SUBSURF').levels = 1
    wm = bridge.wrinkle_mesh(ob)
    stack = best(lambda: bridge.wrinkle_mesh(ob))
    print(f"grid {len(ob.data.vertices)} vertices; wrinkle mesh with modifiers "
          f"{wm.mesh.n_vertices} vertices")
    print(f"baseline fan + TriMesh      1.00  ({base * 1e3:.1f} ms)")
    print(f"wrinkle_mesh, no modifiers  {plain / base:.2f}")
    print(f"wrinkle_mesh, Mirror+Subsurf {stack / base:.2f}  (a mesh "
          f"{wm.mesh.n_vertices / len(ob.data.vertices):.1f}x larger)")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
