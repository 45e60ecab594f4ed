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
    .venv/bin/python bench/sleeve.py --stops     # exact vs artist Newton stops per segment
    .venv/bin/python bench/sleeve.py --schedules # exact vs candidate artist schedules

Each row also gives the segments solved and read from the cache (cwf_addon.bake.segments) and
the Newton iterations of the solved ones.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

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
    _ext.cwf_addon.bake.segments.PARALLEL = parallel
    steps = {}
    bake_mod = _ext.cwf_addon.bake.bake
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
        mesh = addon.mesh.bridge.mesh_to_trimesh(ob)
        union = addon.authoring.regions.edit_region_labels(ob, mesh)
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
    st = _ext.cwf_addon.bake.segments.last_stats("Sleeve") or {"segments": [], "solved": 0}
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
    # (with workers the solve's wall time is not the sum of the segments' seconds: the
    # interpolation is then reported whole, solve included, and the row says so)
    serial = set(out["modes"]) <= {"serial"}
    out["steps"] = {"gather": steps.get("gather", 0.0),
                    "interp_other": tm.get("interpolate", 0.0) - (out["solve_s"] if serial
                                                                  else 0.0),
                    "upsample": tm.get("operators", 0.0) + tm.get("upsample", 0.0),
                    "compute_other": steps.get("compute", 0.0) - sum(
                        tm.get(k, 0.0) for k in ("interpolate", "operators", "upsample")),
                    "write": steps.get("write", 0.0)}
    out["steps"]["rest"] = t - sum(out["steps"].values()) - (out["solve_s"] if serial else 0.0)
    return out


def run_stops(nu, nv, workdir):
    """Each sleeve segment solved with the exact stops (NewtonOptions()) and with the
    add-on's artist preset (cwf_addon.bake.segments.SOLVER_OPTIONS), in this process, in turn:
    Newton / CG counts, seconds, objective and |Δz̃| of the artist solve against the exact."""
    from bench import scenes

    bpy, _ext = scenes.enable_extension(workdir)
    core, addon = _ext.core, _ext.cwf_addon
    bpy.ops.wm.read_homefile(use_empty=True)
    ob = scenes.sleeve(bpy, nu, nv)
    mesh, tasks, _ = addon.bake.segments.segment_tasks_of(addon.bake.bake.gather(ob))
    tasks = [t.kwargs() for t in tasks]          # SegmentTask -> solve_segment's keywords
    print(f"sleeve {nu} x {nv}: exact stops vs the artist preset "
          f"{addon.bake.segments.SOLVER_OPTIONS}")
    print(f"{'segment':9s} {'Newton':>9s} {'CG':>11s} {'s exact':>8s} {'/ exact':>8s} "
          f"{'E exact':>14s} {'dE/E':>9s} {'max|dz|':>8s} {'mean|dz|':>9s}")
    tot = [0, 0, 0, 0, 0.0, 0.0]
    for t in tasks:
        runs = []
        for opts in (core.interpolation.NewtonOptions(), t["solver_options"]):
            t0 = time.perf_counter()
            r = core.interpolation.solve_segment(mesh, **{**t, "solver_options": opts})
            runs.append((r, time.perf_counter() - t0))
        (a, ta), (b, tb) = runs
        ea, eb = a.stats["energy"], b.stats["energy"]
        dz = abs(b.z - a.z)
        seg = f"{t['kf_a'].frame}-{t['kf_b'].frame}"
        print(f"{seg:9s} {a.stats['iterations']:4d}->{b.stats['iterations']:<4d} "
              f"{a.stats['linear_iterations']:5d}->{b.stats['linear_iterations']:<5d} "
              f"{ta:8.2f} {tb / ta:8.3f} {ea:14.7f} {(eb - ea) / ea:9.2e} {dz.max():8.4f} "
              f"{dz.mean():9.2e}")
        for i, v in enumerate((a.stats["iterations"], b.stats["iterations"],
                               a.stats["linear_iterations"], b.stats["linear_iterations"],
                               ta, tb)):
            tot[i] += v
    print(f"{'all':9s} {tot[0]:4d}->{tot[1]:<4d} {tot[2]:5d}->{tot[3]:<5d} {tot[4]:8.2f} "
          f"{tot[5] / tot[4]:8.3f}")
    return 0


SCHEDULES = {
    "artist": {},
    "switch3e-3": {"switch_tol": 3e-3},
    "exact-chains": {"exact_block": False},
    "both": {"switch_tol": 3e-3, "exact_block": False},
}
"""Artist schedules compared by ``--schedules`` (NewtonOptions fields over the add-on's
preset)."""
JUMP_TOL = 0.01
"""A schedule's largest per-frame step of z̃ may exceed the exact solve's by this fraction
(|Δz̃| ≤ 2: 1 % is 0.01–0.02, well below a visible change)."""


def _max_jump(z):
    """Largest per-frame step max_v |z̃(t+1) − z̃(t)| over the frames, (K, n) -> float."""
    return float(abs(np.diff(z, axis=0)).max()) if len(z) > 1 else 0.0


def run_schedules(nu, nv, workdir, blend=None, obj="Sleeve", segments=None, names=None):
    """Each sleeve segment solved with the exact stops and each of :data:`SCHEDULES`, in
    this process: Newton / CG, CPU and wall seconds, energy against the exact solve's
    (accepted within 0.5 %) and the largest per-frame step of z̃ (accepted when at most
    :data:`JUMP_TOL` above the exact solve's)."""
    from bench import scenes

    bpy, _ext = scenes.enable_extension(workdir)
    core, addon = _ext.core, _ext.cwf_addon
    if blend is None:
        bpy.ops.wm.read_homefile(use_empty=True)
        ob = scenes.sleeve(bpy, nu, nv)
    else:
        bpy.ops.wm.open_mainfile(filepath=str(blend))
        ob = bpy.data.objects[obj]
    mesh, tasks, _ = addon.bake.segments.segment_tasks_of(addon.bake.bake.gather(ob))
    tasks = [t.kwargs() for t in tasks]          # SegmentTask -> solve_segment's keywords
    tasks = tasks[:segments]
    print(f"{blend or f'sleeve {nu} x {nv}'}: {mesh.n_vertices} vertices, load "
          f"{os.getloadavg()[0]:.2f}; preset "
          f"{addon.bake.segments.SOLVER_OPTIONS}")
    print(f"{'segment':9s} {'schedule':13s} {'Newton':>6s} {'CG':>5s} {'CPU s':>7s} "
          f"{'/exact':>7s} {'wall s':>7s} "
          f"{'E':>13s} {'dE/E':>9s} {'max jump':>9s} {'ok':>3s}")
    total = {}
    for t in tasks:
        seg = f"{t['kf_a'].frame}-{t['kf_b'].frame}"
        base = None
        for name, extra in [("exact", None)] + [(k, v) for k, v in SCHEDULES.items()
                                                 if names is None or k in names]:
            opts = (core.interpolation.NewtonOptions() if extra is None
                    else dataclasses.replace(t["solver_options"], **extra))
            t0, c0 = time.perf_counter(), time.process_time()
            r = core.interpolation.solve_segment(mesh, **{**t, "solver_options": opts})
            wall, sec = time.perf_counter() - t0, time.process_time() - c0
            e, jump = r.stats["energy"], _max_jump(r.z)
            if base is None:
                base = (e, jump, sec)
            ok = (e - base[0]) / base[0] <= 5e-3 and jump <= base[1] * (1 + JUMP_TOL)
            total.setdefault(name, [0.0, True])
            total[name][0] += sec
            total[name][1] = total[name][1] and ok
            print(f"{seg:9s} {name:13s} {r.stats['iterations']:6d} "
                  f"{r.stats['linear_iterations']:5d} {sec:7.2f} {sec / base[2]:7.3f} {wall:7.2f} "
                  f"{e:13.6f} {(e - base[0]) / base[0]:9.2e} {jump:9.4f} "
                  f"{'yes' if ok else 'no':>3s}", flush=True)
    ex = total["exact"][0]
    for name, (sec, ok) in total.items():
        print(f"all       {name:13s} {sec:7.2f} CPU s, {sec / ex:.3f} of exact, "
              f"{'accepted' if ok else 'rejected'} on every segment" if ok else
              f"all       {name:13s} {sec:7.2f} s, {sec / ex:.3f} of exact, rejected")
    return 0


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
    ap.add_argument("--stops", action="store_true",
                    help="per segment: the exact Newton stops vs the add-on's artist preset")
    ap.add_argument("--schedules", action="store_true",
                    help="per segment: the exact stops vs the artist schedules (SCHEDULES)")
    ap.add_argument("--blend", help="--schedules on this .blend's --object instead")
    ap.add_argument("--object", default="Sleeve")
    ap.add_argument("--segments", type=int, help="--schedules: only the first N segments")
    ap.add_argument("--names", help="--schedules: only these schedules (comma-separated)")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    ap.add_argument("--workdir", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.stops or args.schedules:
        with tempfile.TemporaryDirectory(prefix="cwf-sleeve-") as wd:
            if args.stops:
                return run_stops(args.nu, args.nv, wd)
            return run_schedules(args.nu, args.nv, wd, args.blend, args.object, args.segments,
                                 args.names.split(",") if args.names else None)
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
        note = "" if set(r.get("modes", [])) <= {"serial"} else "  (interp_other: with the solve)"
        print(f"{r['case']:8s} " + " ".join(f"{st[n]:13.3f}" for n in names)
              + f" {sum(st.values()):8.3f}{note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
