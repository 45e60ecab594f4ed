"""Bake benchmark: 100 frames on the bunny at 4 Loop levels (128 002 fine vertices).

Prints, for shape keys (double and single precision upsampling) and for PC2 (each run in its
own process, so peak memory is its own):
the core's time (interpolation input + 100 upsamplings; the baseline), the seconds spent in
Blender beyond it (gather + write), their ratio, the peak resident memory and the size of
the saved .blend (and of the PC2 file). Target (issue 5): ≤ 10 s beyond the core, ≤ 2 GB.

The per-frame CWFs are keyframe 0 of bunny_localRotation with its phase advanced by
2π·i/100 (a travelling wave, every frame different), passed as a precomputed sequence so
the figures isolate the Blender side; the interpolation itself is benchmarked by the core.

    .venv/bin/python bench/bake.py [--frames 100] [--levels 4]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
DATA = ROOT.parent / "shared" / "data" / "bunny_localRotation"


def run_one(mode, frames, levels, workdir):
    os.environ.setdefault("BLENDER_USER_RESOURCES", str(Path(workdir) / "user"))
    import numpy as np
    import bpy  # noqa: F401
    import cwf_addon
    from cwf_addon import api
    from cwf_addon.bake import bake, cache
    import core

    cwf_addon.register(cli=False)
    bpy.ops.wm.read_homefile(use_empty=True)
    t_import = time.perf_counter()
    ref = core.io.load_reference(DATA / "data.json")
    ob = api.object_from_arrays("bunny", ref.V, ref.F)
    mesh = cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    kf = core.cwf.CWF.from_full_z(mesh, ref.omega0, ref.z0)
    api.add_keyframe(ob, 1, kf, mesh=mesh)
    ob.cwf.displacement_scale = 1.0
    ob.cwf.use_single_precision = mode.endswith("-single")
    seq = [core.cwf.CWF(kf.omega, kf.amp, kf.z * np.exp(2j * np.pi * i / frames))
           for i in range(frames)]
    t_import = time.perf_counter() - t_import
    # Build the cached operators first: they are reused by every bake on this mesh.
    t0 = time.perf_counter()
    cache.upsampler(mesh, levels)
    t_ops = time.perf_counter() - t0
    pc2 = str(Path(workdir) / "bunny.pc2") if mode == "pc2" else None
    t0 = time.perf_counter()
    inp = bake.gather(ob, frames=(1, frames), levels=levels, pc2_path=pc2, sequence=seq)
    t_gather = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = bake.compute(inp, lambda f, m="": None, lambda: False)
    t_core = time.perf_counter() - t0
    t0 = time.perf_counter()
    bake.write(ob, inp, res)
    t_write = time.perf_counter() - t0
    blend = Path(workdir) / f"bunny_{mode}.blend"
    t0 = time.perf_counter()
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), compress=True)
    t_save = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10   # KiB -> MiB (Linux)
    return {"mode": mode, "frames": frames, "levels": levels, "fine_vertices": int(res.Vf.shape[0]),
            "operators_s": t_ops, "core_s": t_core, "gather_s": t_gather, "write_s": t_write,
            "save_s": t_save, "peak_mib": peak, "blend_mib": blend.stat().st_size / 2**20,
            "pc2_mib": (Path(pc2).stat().st_size / 2**20) if pc2 else 0.0,
            "import_s": t_import}


def run_pipeline(workdir):
    """bake-data on bunny_localRotation as the demo runs it: edit -> interpolate -> bake."""
    os.environ.setdefault("BLENDER_USER_RESOURCES", str(Path(workdir) / "user"))
    import bpy  # noqa: F401
    import cwf_addon
    from cwf_addon import api
    from cwf_addon.bake import bake

    cwf_addon.register(cli=False)
    bpy.ops.wm.read_homefile(use_empty=True)
    t0 = time.perf_counter()
    ob = api.import_reference(DATA / "data.json")
    opts = api.reference_interp_options(DATA / "data.json", ob)
    t_import = time.perf_counter() - t0
    t0 = time.perf_counter()
    inp = bake.gather(ob, interp_options=opts)
    t_gather = time.perf_counter() - t0
    res = bake.compute(inp, lambda f, m="": None, lambda: False)
    t0 = time.perf_counter()
    bake.write(ob, inp, res)
    blend = Path(workdir) / "bunny_data.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), compress=True)
    t_write = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10
    return {"import_edit_s": t_import, "gather_s": t_gather, "write_save_s": t_write,
            "peak_mib": peak, "frames": int(res.frames.size), "fine": int(res.Vf.shape[0]),
            **{f"{k}_s": v for k, v in res.timings.items()}}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--levels", type=int, default=4)
    ap.add_argument("--one", choices=("shapekeys", "shapekeys-single", "pc2", "pipeline"),
                    help=argparse.SUPPRESS)
    ap.add_argument("--workdir", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one == "pipeline":
        print("RESULT " + json.dumps(run_pipeline(args.workdir)))
        return 0
    if args.one:
        print("RESULT " + json.dumps(run_one(args.one, args.frames, args.levels, args.workdir)))
        return 0
    rows = []
    with tempfile.TemporaryDirectory(prefix="cwf-bench-") as tmp:
        for mode in ("shapekeys", "shapekeys-single", "pc2"):
            out = subprocess.run([sys.executable, __file__, "--one", mode, "--frames",
                                  str(args.frames), "--levels", str(args.levels),
                                  "--workdir", tmp], capture_output=True, text=True)
            if out.returncode != 0:
                print(out.stdout[-2000:], out.stderr[-4000:])
                return 1
            line = next(ln for ln in out.stdout.splitlines() if ln.startswith("RESULT "))
            rows.append(json.loads(line[7:]))
    print(f"bake benchmark: bunny, {rows[0]['frames']} frames, {rows[0]['levels']} levels, "
          f"{rows[0]['fine_vertices']} fine vertices (Python {sys.version.split()[0]})")
    print(f"{'mode':16s} {'ops s':>6s} {'core s':>7s} {'blender s':>9s} {'ratio':>6s} "
          f"{'(gather':>8s} {'write':>6s} {'save)':>6s} {'peak MiB':>9s} {'.blend MiB':>10s} "
          f"{'PC2 MiB':>8s}")
    for r in rows:
        blender = r["gather_s"] + r["write_s"] + r["save_s"]
        print(f"{r['mode']:16s} {r['operators_s']:6.2f} {r['core_s']:7.2f} {blender:9.2f} "
              f"{blender / r['core_s']:6.2f} {r['gather_s']:8.2f} {r['write_s']:6.2f} "
              f"{r['save_s']:6.2f} {r['peak_mib']:9.0f} {r['blend_mib']:10.1f} "
              f"{r['pc2_mib']:8.1f}")
    print(f"single precision (the Single Precision bake setting): core "
          f"{rows[1]['core_s']:.2f} s vs {rows[0]['core_s']:.2f} s double, ratio "
          f"{rows[0]['core_s'] / rows[1]['core_s']:.2f}x")
    with tempfile.TemporaryDirectory(prefix="cwf-bench-") as tmp:
        out = subprocess.run([sys.executable, __file__, "--one", "pipeline", "--workdir", tmp],
                             capture_output=True, text=True)
    if out.returncode == 0:
        p = json.loads(next(ln for ln in out.stdout.splitlines()
                            if ln.startswith("RESULT "))[7:])
        core_s = p["import_edit_s"] + p["interpolate_s"] + p["operators_s"] + p["upsample_s"]
        blender = p["gather_s"] + p["write_save_s"]
        print(f"end to end (bake-data bunny_localRotation, {p['frames']} frames, "
              f"{p['fine']} fine vertices): core {core_s:.2f} s (edit {p['import_edit_s']:.2f}, "
              f"interpolate {p['interpolate_s']:.2f}, upsample {p['operators_s'] + p['upsample_s']:.2f}),"
              f" Blender {blender:.2f} s, ratio {blender / core_s:.3f}, peak {p['peak_mib']:.0f} MiB")
    else:
        print("end to end: failed:", out.stderr.strip().splitlines()[-1:])
    ok = all(r["gather_s"] + r["write_s"] + r["save_s"] <= 10 and r["peak_mib"] <= 2048
             for r in rows)
    print("target (<= 10 s beyond the core, <= 2 GB):", "met" if ok else "NOT met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
