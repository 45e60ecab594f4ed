"""Benchmark of wrinkle layers (issue 14 §2): a two-layer bake against the one-layer bake.

Run: ``.venv/bin/python bench/layers.py [--n 24] [--levels 3] [--frames 21] [--repeat 3]``

The scene (the gallery's ``layers.png``): a flat n × n grid; layer "Folds" interpolates a
broad plane wave turning by 40° over frames 0..F−1 (Fold profile), layer "Fine" a wave of
four times the frequency along another direction, held until frame F/4 and then turning the
other way (Crease profile). Both bakes go through ``cwf_addon.bake.bake.compute`` (the add-on's
job: per-layer interpolation through core.interpolation, per-frame upsampling on the shared
Loop mesh, the summed displacement) with no segment cache, so every run solves.

Printed, best of ``--repeat`` interleaved runs in this process (wall s; ratio to the
one-layer bake): the whole bake, its interpolation part, and the per-frame displacement
cost (upsampling + displacement per frame, everything after the interpolation).

Figures (``--n 24 --levels 3 --frames 21 --repeat 3``, 37 249 fine vertices, this shared
2-core machine with other jobs running, 2026-12-17)::

    bake        total s   /one  interp s   /one  ms/frame   /one
    one layer      3.75   1.00      2.94   1.00      38.6   1.00
    two layers     8.04   2.14      6.71   2.29      62.9   1.63

Each layer is its own interpolation (the fine layer, four times the frequency, solves
slower than the folds: 2.29× the interpolation), and each frame upsamples once per layer
on the shared operators (built once), then one sum and one normal displacement: 1.63× per
frame, not 2×.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from gallery import grid  # noqa: E402  (the gallery's layer patch)


def _turned(k, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([c * k[0] - s * k[1], s * k[0] + c * k[1], 0.0])


def _wave(core, mesh, k, amp):
    V, E = mesh.V, mesh.E
    return core.cwf.CWF((V[E[:, 1]] - V[E[:, 0]]) @ k, np.full(len(V), amp),
                        np.exp(1j * (V @ k)))


def scene(core, bake, n, levels, n_frames):
    """(one-layer WrinkleSpec, two-layer WrinkleSpec) of the same scene."""
    from core.profiles import Profile
    V, F = grid(n, 2.0)
    mesh = core.TriMesh(V, F)
    last = n_frames - 1
    broad = np.array([2 * np.pi * 1.5 / 2.0, 0.0, 0.0])
    fine = _turned(4 * broad, 75.0)
    folds = bake.LayerSpec(
        "Folds", [(0, _wave(core, mesh, broad, 0.1)), (last, _wave(core, mesh, _turned(broad, 40),
                                                                     0.1))],
        scale=1.0, interp_options={}, profiles=[Profile("FOLD", 0.8)] * n_frames)
    fine_l = bake.LayerSpec(
        "Fine", [(last // 4, _wave(core, mesh, fine, 0.02)),
                 (last, _wave(core, mesh, _turned(fine, -30), 0.02))],
        scale=1.0, interp_options={}, profiles=[Profile("CREASE", 0.6)] * n_frames)
    frames = np.arange(n_frames, dtype=np.int64)

    def inp(layers):
        return bake.WrinkleSpec(name="Grid", V=V, F=F, frames=frames, levels=levels,
                                layers=tuple(layers))
    return inp([folds]), inp([folds, fine_l])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=24)
    ap.add_argument("--levels", type=int, default=3)
    ap.add_argument("--frames", type=int, default=21)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="cwf-bench-"))
    import bpy  # noqa: F401  (the add-on's modules import it lazily; the bpy module is here)
    import core
    from cwf_addon.bake import bake
    one, two = scene(core, bake, args.n, args.levels, args.frames)
    quiet = (lambda f, m="": None), (lambda: False)
    bake.compute(one, *quiet)                    # warm the upsampler cache
    best = {"one": None, "two": None}
    for _ in range(args.repeat):
        for name, inp in (("one", one), ("two", two)):
            t0 = time.perf_counter()
            res = bake.compute(inp, *quiet)
            total = time.perf_counter() - t0
            interp = res.timings.get("interpolate", 0.0)
            row = (total, interp, (total - interp) / res.frames.size, res.Vf.shape[0])
            if best[name] is None or row[0] < best[name][0]:
                best[name] = row
    base = best["one"]
    print(f"{args.frames} frames, {base[3]} fine vertices ({args.n}x{args.n} grid, "
          f"{args.levels} levels); best of {args.repeat}")
    print(f"{'bake':10s} {'total s':>8s} {'/one':>6s} {'interp s':>9s} {'/one':>6s} "
          f"{'ms/frame':>9s} {'/one':>6s}")
    for name in ("one", "two"):
        t, i, p, _ = best[name]
        print(f"{name + ' layer' + ('s' if name == 'two' else ''):10s} {t:8.2f} "
              f"{t / base[0]:6.2f} {i:9.2f} {i / base[1]:6.2f} {1e3 * p:9.1f} "
              f"{p / base[2]:6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
