"""Benchmark of region edits (core.edit) and design from sources (core.design), issue 4.

Run: ``.venv/bin/python bench/edit.py [--levels 3] [--repeat 3]``

Mesh: the example bunny Loop-subdivided ``--levels`` times with ``igl.loop`` (3 levels: 64 000
faces; 2 levels: 16 000). Keyframe: a plane wave ω = k·(x_b − x_a), |k| = 2π/(20 h̄), a = 0.01.

Printed (best of ``--repeat`` runs in this process):
* baseline: ``splu`` of the cot Laplacian + I (one sparse factorisation of the mesh's size);
* edit fields: regions + edited ω/a (A §3.3) + ω and a interface blends (A §3.4–3.5), i.e.
  everything but the stripe solve; ratio to the baseline;
* edit stripes: the fixed-region Knöppel solve (A §3.6);
* global stripes: the whole-mesh amplitude-weighted solve (select_all edits, whole-mesh design);
* design setup: ``Designer(mesh)`` (vector-heat and geodesic precomputation, once per mesh);
* design fields: vector heat extension + ω + amplitude solve for 3 sources;
* design stripes: the fixed-region stripe solve (c = 0);
* the bunny data.json edit end to end (502 vertices) for reference.

BLAS runs single-threaded unless OPENBLAS_NUM_THREADS is set (see below).
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

# Single-threaded BLAS: on the shared 2-core machine OpenBLAS's spinning worker threads made the
# ARPACK solves 5-10x slower and the figures irreproducible. Override by setting the variable.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import igl  # noqa: E402
from scipy.sparse import identity  # noqa: E402
from scipy.sparse.linalg import splu  # noqa: E402

from core.design import Designer, Source  # noqa: E402
from core.edit import (VertexOps, blend_amp, blend_omega, edited_omega_amp,  # noqa: E402
                       target_z)
from core.edit_reference import edit_from_reference  # noqa: E402
from core.io import load_reference, read_obj  # noqa: E402
from core.mesh import TriMesh  # noqa: E402
from core.regions import labels_from_regions, region_from_seed  # noqa: E402
from core.stripes import StripeSolver  # noqa: E402

BUNNY = ROOT.parent / "shared" / "data" / "bunny_localRotation"


def best(f, repeat):
    t, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        t.append(time.perf_counter() - t0)
    return min(t), out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)

    V0, F0 = read_obj(BUNNY / "mesh.obj")
    V, F = igl.loop(V0, F0, args.levels)
    mesh = TriMesh(V, F)
    scale = 2 ** args.levels
    print(f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}")
    print(f"mesh: bunny Loop x{args.levels}: {mesh.n_vertices} vertices, {mesh.n_faces} faces")
    h = mesh.mean_edge_length
    k = np.array([1.0, 0.3, 0.2])
    k *= 2 * np.pi / (20 * h) / np.linalg.norm(k)
    dx = mesh.V[mesh.E[:, 1]] - mesh.V[mesh.E[:, 0]]
    omega0 = dx @ k
    amp0 = np.full(mesh.n_vertices, 0.01)
    z0 = amp0 * np.exp(1j * mesh.V @ k)
    # seed: the fine face nearest to the centroid of the reference's face 532
    c532 = V0[F0[532]].mean(0)
    seed = int(np.argmin(np.linalg.norm(mesh.V[mesh.F].mean(1) - c532, axis=1)))
    # force caches that any caller would have anyway (mesh topology/geometry)
    _ = (mesh.corner_frames(), mesh.cotan_laplacian, mesh.d0, mesh.d1, mesh.face_adjacency)

    L = mesh.cotan_laplacian
    t_base, _ = best(lambda: splu((-L + identity(mesh.n_vertices)).tocsc()), args.repeat)
    print(f"baseline  splu(-L + I):            {t_base * 1e3:8.1f} ms")

    def edit_fields():
        reg = region_from_seed(mesh, seed, 7 * scale, 3 * scale)
        labels = labels_from_regions(mesh, [reg])
        ops = VertexOps.none(mesh.n_vertices)
        ops.set(reg.vertices(mesh), np.pi / 2)
        om_e, a_e = edited_omega_amp(mesh, omega0, amp0, ops)
        om1 = blend_omega(mesh, labels, om_e, omega0)
        a1 = blend_amp(mesh, labels, a_e, amp0, om1)
        return labels, om1, a1

    t_ef, (labels, om1, a1) = best(edit_fields, args.repeat)
    print(f"edit      fields (no stripe solve):  {t_ef * 1e3:8.1f} ms  "
          f"({t_ef / t_base:.2f} x baseline; {labels.selected_faces.sum()} selected, "
          f"{labels.interface_faces.sum()} interface faces)")
    solver = StripeSolver(mesh)
    t_es, _ = best(lambda: target_z(mesh, labels, om1, a1, z0, solver), args.repeat)
    print(f"edit      stripes (fixed region):   {t_es * 1e3:8.1f} ms  "
          f"({t_es / t_base:.2f} x baseline; {labels.free_vertices.sum()} free vertices)")

    t_ws, _ = best(lambda: solver.solve(omega0, amp0), args.repeat)
    print(f"global    stripes (whole mesh):     {t_ws * 1e3:8.1f} ms  ({t_ws / t_base:.2f} x baseline; "
          f"select_all edits, design_from_field)")

    t_ds, des = best(lambda: Designer(mesh), args.repeat)
    print(f"design    setup (vector heat):      {t_ds * 1e3:8.1f} ms  ({t_ds / t_base:.2f} x)")
    rng = np.random.default_rng(0)
    verts = rng.choice(mesh.n_vertices, 3, replace=False)
    lam = 20 * h
    sources = [Source(wavelength=lam, amplitude=0.01, radius=6 * scale, vertex=int(v),
                      direction=[1.0, 0.0, 0.0]) for v in verts]
    t_df, (om, amp, infl) = best(lambda: des.fields(sources), args.repeat)
    print(f"design    fields (3 sources):       {t_df * 1e3:8.1f} ms  "
          f"({t_df / t_base:.2f} x baseline; {infl.sum()} influenced vertices)")
    zero = np.zeros(mesh.n_vertices)
    t_dz, _ = best(lambda: des.stripes.solve_fixed(om, ~infl, zero, None, raw=True),
                   args.repeat)
    print(f"design    stripes (c = 0):          {t_dz * 1e3:8.1f} ms  ({t_dz / t_base:.2f} x)")

    ref = load_reference(BUNNY / "data.json")
    bm = TriMesh(ref.V, ref.F)
    t_b, _ = best(lambda: edit_from_reference(bm, ref.omega0, ref.z0, ref.config), args.repeat)
    print(f"bunny     data.json edit, total:    {t_b * 1e3:8.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
