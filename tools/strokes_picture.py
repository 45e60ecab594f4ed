"""``docs/img/strokes.png``: a sleeve with two drawn creases (crest strokes, core.strokes).

Two closed crest strokes drawn round a cylinder (a ring and a tilted ring) designed into one
keyframe by :mod:`core.stroke_design`, upsampled by Loop ×2 and rendered with Cycles on the
CPU next to the same sleeve with the strokes drawn as thin orange tubes (what the artist
drew). Computed with the core directly, the scene made with bpy directly (the gallery's
helpers). Run: ``.venv/bin/python tools/strokes_picture.py [--tiny] [--out DIR]``.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT, ROOT / "tools"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

import gallery as g  # noqa: E402

LAM, AMP, WIDTH = 0.12, 0.022, 0.3


def creases(n=48):
    """Object-space points of the two strokes: a ring at z = 0.55, a tilted ring at
    z = 1.45 ± 0.18 (their reaches do not overlap)."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.c_[0.5 * np.cos(a), 0.5 * np.sin(a), np.full(n, 0.55)]
    tilted = np.c_[0.5 * np.cos(a), 0.5 * np.sin(a), 1.45 + 0.18 * np.sin(a)]
    return ring, tilted


def design(n_around, n_up):
    from core.mesh import TriMesh
    from core.stroke_design import StrokeDesigner
    from core.strokes import stroke_from_points
    V, F = g._sleeve(n_around, n_up)
    mesh = TriMesh(V, F)
    strokes = [stroke_from_points(mesh, P, LAM, AMP, WIDTH, "CREST", closed=True)
               for P in creases()]
    kf, report = StrokeDesigner(mesh).design(strokes)
    return mesh, strokes, kf, report


def _tube(scene, name, P, mat, radius=0.007):
    import bpy
    cu = bpy.data.curves.new(name, "CURVE")
    cu.dimensions = "3D"
    cu.bevel_depth = radius
    sp = cu.splines.new("POLY")
    sp.points.add(len(P) - 1)
    for p, x in zip(sp.points, P):
        p.co = (*x, 1.0)
    sp.use_cyclic_u = True
    cu.materials.append(mat)
    ob = bpy.data.objects.new(name, cu)
    scene.collection.objects.link(ob)
    return ob


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img")
    ap.add_argument("--tiny", action="store_true")
    args = ap.parse_args(argv)
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="cwf-strokes-"))
    n_around, n_up, levels, size, samples = ((32, 20, 1, (160, 100), 1) if args.tiny
                                             else (128, 64, 2, (1000, 640), 24))
    from core.strokes import stroke_samples
    from core.subdivision import Upsampler
    mesh, strokes, kf, report = design(n_around, n_up)
    print(report.summary(), "crest error (rad):", np.round(report.crest_error, 4))
    up = Upsampler(mesh, levels)
    r = up(kf.omega, kf.amp, kf.z)
    Y = r.wrinkled()
    scene = g._reset()
    g._render_settings(scene, size, samples)
    g._world_and_sun(scene, (math.radians(55), 0, math.radians(-35)), 4.0)
    cloth = g._material("cloth", (0.32, 0.42, 0.66))
    pen = g._material("pen", (1.0, 0.45, 0.05))
    gap = 1.6
    g._mesh_object(scene, "drawn", r.V, r.F, cloth, (0, -gap / 2, 0))
    g._mesh_object(scene, "wrinkled", Y, r.F, cloth, (0, gap / 2, 0))
    for i, s in enumerate(strokes):
        P, _, _, _ = stroke_samples(mesh, s)
        N = P - np.c_[np.zeros((len(P), 2)), P[:, 2]]
        P = P + 0.01 * N / np.linalg.norm(N, axis=1, keepdims=True) + [0, -gap / 2, 0]
        _tube(scene, f"stroke_{i}", P, pen)
    g._camera(scene, (8.0, 0, 1.9), (math.radians(83), 0, math.radians(90)),
              ortho_scale=3.6)
    with tempfile.TemporaryDirectory() as work:
        args.out.mkdir(parents=True, exist_ok=True)
        g._atomic_copy(g._render(scene, Path(work) / "strokes.png"), args.out / "strokes.png")
    print("written", args.out / "strokes.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
