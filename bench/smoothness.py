"""Temporal smoothness of the sleeve's 45° → 90° segment (issue 13 item 7).

Builds the sleeve (bench/scenes.py, through ``bpy.ops.cwf``), takes its wrinkle keyframes at
frames 40 and 80 and solves that one segment (core.interpolation.solve_segment) with

* its own edit region (``changed_region_labels``, what the add-on's bake uses now),
* the union of all regions (what the bake passed to every segment before),
* no region (a global edit: w ≡ 1, every vertex active),

each at the scene's 41 frames and with the frames doubled (the same keyframes 80 frames
apart). Per frame step, on the fine mesh (Loop level 2) it measures Δ = |Re z_f(t+1) −
Re z_f(t)| against the local amplitude a_f(t): the largest Δ/a_max, the number of
vertices whose step exceeds their amplitude (crest → trough in one frame), and how many
distinct vertices ever do. If the jumps are inherent to the objective at that frame rate,
doubling the frames halves Δ; a defect (a wrong region, the solver's minimum) does not.

    .venv/bin/python bench/smoothness.py [--nu 48 --nv 33] [--levels 2]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def jumps(up, omega, zfull):
    """(max Δ/a_max per step, vertices per step with Δ > a, distinct such vertices)."""
    re, amp = [], []
    for w, z in zip(omega, zfull):
        r = up(w, None, z)
        re.append(r.z.real)
        amp.append(r.amp)
    re, amp = np.array(re), np.array(amp)
    d = np.abs(np.diff(re, axis=0))
    a = np.maximum(amp[:-1], amp[1:])
    big = d > np.maximum(a, 1e-12)
    return d.max(axis=1) / amp.max(), big.sum(axis=1), int(big.any(axis=0).sum())


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--nu", type=int, default=48)
    ap.add_argument("--nv", type=int, default=33)
    ap.add_argument("--levels", type=int, default=2)
    args = ap.parse_args(argv)
    from bench import scenes
    bpy, ext = scenes.enable_extension(tempfile.mkdtemp(prefix="cwf-smooth-"))
    bpy.ops.wm.read_homefile(use_empty=True)
    ob = scenes.sleeve(bpy, args.nu, args.nv)
    core, addon = ext.core, ext.cwf_addon
    mesh = addon.mesh.bridge.mesh_to_trimesh(ob)
    kfs = dict(addon.authoring.keyframes.collect_wrinkle_keyframes(ob, mesh=mesh))
    regs = [addon.authoring.regions.region_of(ob, r, mesh) for r in ob.cwf.regions]
    interp = core.interpolation
    a = core.cwf.Keyframe(40, kfs[40])
    b = core.cwf.Keyframe(80, kfs[80])
    own = interp.changed_region_labels(mesh, a, b, regs)
    union = core.regions.labels_from_regions(mesh, regs)
    up = core.subdivision.Upsampler(mesh, args.levels)
    print(f"sleeve {args.nu} x {args.nv} ({mesh.n_vertices} vertices), segment 40 -> 80, "
          f"Loop x{args.levels} ({up.V.shape[0]} fine vertices); resolution ratios on")
    same = own is not None and np.array_equal(own.face_labels, union.face_labels)
    print(f"  own region == union of regions: {same}")
    print(f"{'region':8s} {'frames':>6s} {'s':>7s} {'Newton':>6s} {'max d/a':>8s} "
          f"{'mean/step':>9s} {'max/step':>8s} {'distinct':>8s}")
    for label, lab in (("own", own), ("union", union), ("none", None)):
        if label == "union" and same:
            continue
        for span in (40, 80):
            kb = core.cwf.Keyframe(40 + span, b.cwf)
            t0 = time.perf_counter()
            sol = interp.solve_segment(mesh, a, kb, region=lab, resolution=True)
            t = time.perf_counter() - t0
            track = interp.KeyframeTrack(mesh, [a.frame, kb.frame], [a.cwf.omega, b.cwf.omega],
                                         [a.cwf.amp, b.cwf.amp], [a.cwf.z, b.cwf.z])
            omega = track.opt_omega(track.knoppel_omega())
            zfull = track.amplitudes() * sol.z
            mx, per, distinct = jumps(up, omega, zfull)
            print(f"{label:8s} {span + 1:6d} {t:7.1f} {sol.stats['iterations']:6d} "
                  f"{mx.max():8.3f} {per.mean():9.1f} {per.max():8d} {distinct:8d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
