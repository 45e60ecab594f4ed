"""The fast-iteration issue's sleeve scene (bench/scenes.py): bake timings through ``bpy.ops``.

Each case runs in its own process (peak memory is its own):
* ``full``: the whole 120-frame bake at exact settings;
* ``range``: ``frames 1:40`` only;
* ``tweak``: a full bake, then a change of the last keyframe's region values, then a re-bake
  (the second time is reported);
* ``reopen``: a full bake, save, reopen, re-bake without changes (the second time reported);
* ``legacy``: the full bake as before issue 13 (the union of all regions on every segment,
  literal ratios, no cache), through ``api.bake_object``.
Ratios are against ``full`` of the same run.

    .venv/bin/python bench/sleeve.py [--nu 48 --nv 33] [--cases full,range,tweak,reopen]
        [--parallel serial|auto|process|thread] [--every N]

Each row also gives the segments solved and read from the cache (cwf_addon.segments) and
the Newton iterations of the solved ones.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _bake(bpy, ob, **kw):
    t0 = time.perf_counter()
    with bpy.context.temp_override(object=ob, active_object=ob):
        bpy.ops.cwf.bake(**kw)
    return time.perf_counter() - t0


def _timed(module, name, into):
    """Wrap ``module.name`` to add its wall time to ``into[name]`` (the bake's three steps,
    called through the module's globals by bake_object)."""
    fn = getattr(module, name)

    def wrapper(*a, **k):
        t0 = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            into[name] = into.get(name, 0.0) + time.perf_counter() - t0
    setattr(module, name, wrapper)


def run_case(case, nu, nv, workdir, parallel="serial", every=1, literal=False):
    from bench import scenes

    bpy, _ext = scenes.enable_extension(workdir)
    _ext.cwf_addon.segments.PARALLEL = parallel
    steps = {}
    bake_mod = _ext.cwf_addon.bake
    for name in ("gather", "compute", "write"):
        _timed(bake_mod, name, steps)
    results = []
    _compute = bake_mod.compute

    def compute(*a, **k):
        r = _compute(*a, **k)
        results.append(r)
        return r
    bake_mod.compute = compute
    bpy.ops.wm.read_homefile(use_empty=True)
    t0 = time.perf_counter()
    ob = scenes.sleeve(bpy, nu, nv)
    t_build = time.perf_counter() - t0
    ob.cwf.solve_every = every
    ob.cwf.use_resolution_ratios = not literal
    out = {"case": case, "vertices": len(ob.data.vertices), "build_s": t_build}
    if case == "range":
        ob.cwf.use_frame_range, ob.cwf.frame_start, ob.cwf.frame_end = True, 1, 40
    if case == "legacy":
        # the bake before issue 13: the union of all regions on every segment, the literal
        # ratios, no cache (every segment solved)
        core, addon = _ext.core, _ext.cwf_addon
        mesh = addon.bridge.mesh_to_trimesh(ob)
        union = addon.regions.edit_region_labels(ob, mesh)
        t0 = time.perf_counter()
        addon.api.bake_object(ob, interp_options={"region": union, "resolution": False,
                                                  "cache": None})
        t = time.perf_counter() - t0
    else:
        t = _bake(bpy, ob)
    if case == "tweak":
        r = ob.cwf.regions[0]
        r.rotate_angle = math.radians(120)
        r.keyframe_insert("rotate_angle", frame=bpy.context.scene.frame_end)
        out["first_s"] = t
        steps.clear()
        t = _bake(bpy, ob)
    elif case == "reopen":
        blend = Path(workdir) / "sleeve.blend"
        bpy.ops.wm.save_as_mainfile(filepath=str(blend))
        bpy.ops.wm.open_mainfile(filepath=str(blend))
        out["first_s"] = t
        steps.clear()
        t = _bake(bpy, bpy.data.objects["Sleeve"])
    out["bake_s"] = t
    st = _ext.cwf_addon.segments.last_stats("Sleeve") or {"segments": [], "solved": 0}
    out["solved"] = st["solved"]
    out["cached"] = sum(bool(x.get("cached")) for x in st["segments"])
    out["newton"] = sum(int(x.get("iterations", 0)) for x in st["segments"]
                        if not x.get("cached"))
    out["solve_s"] = sum(float(x.get("seconds", 0.0)) for x in st["segments"]
                         if not x.get("cached"))
    out["peak_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10
    out["modes"] = sorted({str(x.get("parallel")) for x in st["segments"]
                           if not x.get("cached")})
    # the time outside the solve, by step (the last bake): gather (scene, keyframes, the
    # deforming base per frame), the interpolation minus the solves (cache reads, ω(t)),
    # the per-frame upsampling and displacement, write (check, mesh, shape keys)
    tm = results[-1].timings if results else {}
    out["steps"] = {"gather": steps.get("gather", 0.0),
                    "interp_other": tm.get("interpolate", 0.0) - out["solve_s"],
                    "upsample": tm.get("operators", 0.0) + tm.get("upsample", 0.0),
                    "compute_other": steps.get("compute", 0.0) - sum(
                        tm.get(k, 0.0) for k in ("interpolate", "operators", "upsample")),
                    "write": steps.get("write", 0.0)}
    out["steps"]["rest"] = t - sum(out["steps"].values()) - out["solve_s"]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--nu", type=int, default=48)
    ap.add_argument("--nv", type=int, default=33)
    ap.add_argument("--cases", default="full,range,tweak,reopen")
    ap.add_argument("--parallel", default="serial", help="segment solves: serial | auto | "
                    "thread | process (core.interpolation.solve_segments)")
    ap.add_argument("--every", type=int, default=1, help="Solve Every N Frames")
    ap.add_argument("--literal", action="store_true",
                    help="resolution-independent ratios off (the paper's literal objective)")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    ap.add_argument("--workdir", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print("RESULT " + json.dumps(run_case(args.one, args.nu, args.nv, args.workdir,
                                              args.parallel, args.every, args.literal)))
        return 0
    rows = []
    for case in args.cases.split(","):
        with tempfile.TemporaryDirectory(prefix="cwf-sleeve-") as wd:
            p = subprocess.run([sys.executable, __file__, "--one", case, "--nu", str(args.nu),
                                "--nv", str(args.nv), "--workdir", wd, "--parallel",
                                args.parallel, "--every", str(args.every)]
                               + (["--literal"] if args.literal else []),
                               capture_output=True, text=True, cwd=ROOT)
            line = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
            if p.returncode or not line:
                print(f"{case}: failed\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
                continue
            rows.append(json.loads(line[-1][7:]))
    base = next((r["bake_s"] for r in rows if r["case"] == "full"), None)
    print(f"sleeve {args.nu} x {args.nv}, parallel {args.parallel}, every {args.every}, "
          f"{'literal' if args.literal else 'resolution-independent'} ratios")
    print(f"{'case':8s} {'bake s':>8s} {'/ full':>7s} {'first s':>8s} {'solved':>6s} "
          f"{'cached':>6s} {'Newton':>6s} {'solve s':>8s} {'peak MiB':>9s}  mode")
    for r in rows:
        ratio = f"{r['bake_s'] / base:7.3f}" if base else "      -"
        first = f"{r['first_s']:8.2f}" if "first_s" in r else "       -"
        print(f"{r['case']:8s} {r['bake_s']:8.2f} {ratio} {first} {r['solved']:6d} "
              f"{r['cached']:6d} {r['newton']:6d} {r['solve_s']:8.2f} {r['peak_mib']:9.0f}"
              f"  {','.join(r.get('modes', [])) or '-'}")
    print("outside the solve, seconds (last bake of each case):")
    names = list(rows[0]["steps"]) if rows else []
    print(f"{'case':8s} " + " ".join(f"{n:>13s}" for n in names) + f" {'total':>8s}")
    for r in rows:
        st = r["steps"]
        print(f"{r['case']:8s} " + " ".join(f"{st[n]:13.3f}" for n in names)
              + f" {sum(st.values()):8.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
