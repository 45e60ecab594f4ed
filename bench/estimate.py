"""The Bake panel's time estimate against the measured bake, in CPU seconds, per scene.

    .venv/bin/python bench/estimate.py [--scenes arm,sheet,islands,sleeve] [--small]

Each scene is built and baked in its own process (bench/scenes_animated.py, bench/scenes.py;
keyframes from the deformation every 10 frames for the animated ones), serially
(``workers=1``) so that the process's ``time.process_time`` is the whole bake's CPU time
(the machine may be shared: CPU seconds, not wall seconds, are compared). Prints per scene
the estimate, the measured CPU seconds, their ratio, and per solved segment its frames,
unknowns, Newton and CG counts and the model's features (one JSON line each with --json).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def build(bpy, api, kind, small):
    from bench import scenes, scenes_animated as sa
    bpy.ops.wm.read_homefile(use_empty=True)
    if kind == "sleeve":
        return scenes.sleeve(bpy, 24, 17, 60, 1) if small else scenes.sleeve(bpy, 48, 33)
    if kind == "arm":
        ob, info = sa.arm(bpy, 24, 21, frames=(1, 40), levels=1) if small \
            else sa.arm(bpy, frames=(1, 70), levels=2)
    elif kind == "sheet":
        ob, info = sa.sheet(bpy, 25, frames=(1, 40), cloth=False) if small \
            else sa.sheet(bpy, 49, frames=(1, 60), cloth=True)
    elif kind == "islands":
        ob, info = sa.islands(bpy, frames=(1, 30)) if small else sa.islands(bpy)
    else:
        raise SystemExit(f"unknown scene {kind}")
    api.keyframes_from_deformation(ob, info["frames"][0], info["frames"][1], step=10)
    return ob


def child(kind, small):
    sys.path.insert(0, str(ROOT))
    from bench import scenes
    bpy, ext = scenes.enable_extension(tempfile.mkdtemp(prefix="cwf-est-"))
    api, cost = ext.cwf_addon.api, ext.cwf_addon.bake.cost
    ob = build(bpy, api, kind, small)
    sc = bpy.context.scene
    frames = list(range(sc.frame_start, sc.frame_end + 1))
    t = time.process_time()
    est = api.estimate_bake(ob, frames)
    t_est = time.process_time() - t
    cm = ext.cwf_addon.bake.cost_model
    feats = [vars(x) for x in ext.cwf_addon.bake.cost_segments.layer_segments(
        ob, ob.cwf.layer, frames)]
    probes = {"cg": cm.cg_step_seconds(), "up": cm.upsample_seconds()}
    t, w = time.process_time(), time.perf_counter()
    _, res = api.bake_object(ob, workers=1)
    cpu, wall = time.process_time() - t, time.perf_counter() - w
    stats = ext.cwf_addon.bake.segments.last_stats(ob.name)
    segs = [{k: s.get(k) for k in ("frames", "keyframes", "unknowns", "iterations",
                                   "linear_iterations", "solve_seconds", "seconds",
                                   "frozen_vertices", "cached", "guide_frames")}
            for s in (stats or {}).get("segments", [])]
    print(json.dumps({"scene": kind, "estimate": est.seconds, "estimate_cpu": t_est,
                      "cpu": cpu, "wall": wall, "n": est.n_vertices, "n_fine": est.n_fine,
                      "frames": len(frames), "timings": res.timings,
                      "model": est.parts, "probes": probes, "features": feats,
                      "segments": segs}))
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default="arm,sheet,islands,sleeve")
    ap.add_argument("--small", action="store_true", help="small versions (quick)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        return child(args.child, args.small)
    print(f"{'scene':8s} {'estimate s':>10s} {'CPU s':>8s} {'est/CPU':>7s} {'wall s':>7s}")
    for kind in args.scenes.split(","):
        cmd = [sys.executable, str(Path(__file__).resolve()), "--child", kind] \
            + (["--small"] if args.small else [])
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        line = [x for x in p.stdout.splitlines() if x.startswith("{")]
        if p.returncode or not line:
            print(f"{kind}: failed: {p.stderr.strip()[-600:]}")
            continue
        r = json.loads(line[-1])
        print(f"{kind:8s} {r['estimate']:10.2f} {r['cpu']:8.2f} "
              f"{r['estimate'] / r['cpu']:7.2f} {r['wall']:7.2f}", flush=True)
        if args.json:
            print(line[-1], flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
