"""Scaling table of the space-time solve (issue 13): 500, 2k and 8k vertices × 51, 120, 240 frames.

    python bench/scaling.py [--shapes bunny,sleeve] [--frames 51,120,240] [--sizes 0,1,2]
        [--preconditioner spacetime|amg|auto] [--timeout 900]

Each case runs in its own process (peak memory is its own) and prints: vertices, frames,
unknowns, wall and CPU seconds of the solve (CPU time is less inflated by the other
sessions' load than wall time), Newton and CG iterations, CG per Newton, peak resident
memory, seconds per vertex-frame (µs) and its ratio to the 500-vertex case of the same shape
and frame count (the goal: ≤ 2 at 8k), the same ratio in CPU time, and the 1-minute load
average when the case ended (the machine is shared: seconds at load > 2 are inflated).
Cases past ``--timeout`` are killed and marked.

* bunny: the bunny edit (bench/interpolate.py) and its Loop ×1 / ×2 refinements (502, 2,002,
  8,002 vertices; keyframes upsampled with CWF Loop, region mapped by parent face), keyframes
  at 0 and F − 1, literal ratios with R_kn × 4^L (the bunny's spatial balance, the
  "diagnostic" cases of bench/interpolate.py) — or ``--balance resolution``: the add-on's
  ratios (core/interpolation/resolution.py).
* sleeve: one segment (frames 40 → 80, the 45° → 90° rotation) of the issue's sleeve scene
  (bench/scenes.py, built through bpy) at 24 × 17, 48 × 33 and 96 × 65 vertices, dumped
  once to ``--dump-dir`` (``.npz``: mesh, both keyframes, region labels) by a bpy worker;
  its keyframes are then re-timed to span F frames and solved in the core with the add-on's
  settings (resolution-independent ratios).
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

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
SLEEVES = {0: (24, 17), 1: (48, 33), 2: (96, 65)}
DUMP_DIR = Path(tempfile.gettempdir()) / "cwf_scaling"


def _peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _cpu_s():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def dump_sleeve(nu, nv, out, workdir):
    """Build the sleeve scene through bpy and save the 40 → 80 segment's problem to ``out``
    (the arguments the add-on's bake passes to core.interpolation.interpolate_keyframes)."""
    from bench import scenes
    bpy, ext = scenes.enable_extension(workdir)
    bpy.ops.wm.read_homefile(use_empty=True)
    ob = scenes.sleeve(bpy, nu, nv)
    interp = ext.core.interpolation
    seen = {}

    class _Stop(Exception):
        pass

    def capture(mesh, keyframes, **kw):
        seen.update(mesh=mesh, keyframes=keyframes, **kw)
        raise _Stop

    real = interp.interpolate_keyframes
    interp.interpolate_keyframes = capture
    try:
        ext.cwf_addon.api.bake_object(ob)
    except _Stop:
        pass
    except Exception as err:                        # the operator wraps errors: look inside
        if not seen:
            raise
        del err
    finally:
        interp.interpolate_keyframes = real
    kfs, regions = seen["keyframes"], seen["region"]
    s = [k.frame for k in kfs].index(40)
    a, b, reg = kfs[s], kfs[s + 1], regions[s]
    mesh = seen["mesh"]
    np.savez(out, V=mesh.V, F=mesh.F, frames=np.array([a.frame, b.frame]),
             omega=np.stack([a.cwf.omega, b.cwf.omega]), amp=np.stack([a.cwf.amp, b.cwf.amp]),
             z=np.stack([a.cwf.z, b.cwf.z]),
             labels=(np.full(mesh.n_faces, -1) if reg is None else reg.face_labels),
             ratios=np.array(seen.get("ratios", (1000.0, 1000.0)), dtype=np.float64),
             resolution=bool(seen.get("resolution", False)))
    return {"dumped": str(out), "vertices": int(mesh.n_vertices)}


def _sleeve_problem(size, dump_dir):
    from core.cwf import CWF, Keyframe
    from core.mesh import TriMesh
    from core.regions import RegionLabels
    path = Path(dump_dir) / f"sleeve_{SLEEVES[size][0]}x{SLEEVES[size][1]}.npz"
    d = np.load(path)
    mesh = TriMesh(d["V"], d["F"])
    kfs = [Keyframe(int(d["frames"][i]), CWF(d["omega"][i], d["amp"][i], d["z"][i]))
           for i in (0, 1)]
    lab = d["labels"]
    region = None if lab[0] < 0 else RegionLabels(mesh, lab)
    return mesh, kfs, region, tuple(d["ratios"]), bool(d["resolution"])


def run_case(shape, size, frames, preconditioner, balance, dump_dir):
    from dataclasses import replace
    from core.interpolation import interpolate_keyframes
    if shape == "bunny":
        from bench.interpolate import _refined
        mesh, kfs, region = _refined(size)
        if balance == "resolution":
            ratios, resolution = (1000.0, 1000.0), True
        else:
            ratios, resolution = (1000.0, 1000.0 * 4.0 ** size), False
    else:
        mesh, kfs, region, ratios, resolution = _sleeve_problem(size, dump_dir)
    kfs = [replace(kfs[0], frame=0), replace(kfs[1], frame=frames - 1)]
    opts = {} if preconditioner is None else {"preconditioner": preconditioner}
    t, c = time.perf_counter(), _cpu_s()
    seq = interpolate_keyframes(mesh, kfs, region=region, ratios=ratios, resolution=resolution,
                                solver_options=opts)
    wall, cpu = time.perf_counter() - t, _cpu_s() - c
    st = seq.stats
    return {"shape": shape, "size": size, "vertices": int(mesh.n_vertices), "frames": frames,
            "unknowns": int(st["unknowns"]), "wall_s": wall, "cpu_s": cpu,
            "newton": int(st["iterations"]),
            "cg": int(st["linear_iterations"]), "energy": float(st["energy"]),
            "peak_mb": _peak_mb(), "load": os.getloadavg()[0]}


def _spawn(args, timeout):
    cmd = [sys.executable, __file__, *map(str, args)]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"error": f"timeout {timeout:.0f} s"}
    line = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
    if p.returncode or not line:
        tail = (p.stderr or p.stdout).strip().splitlines()
        return {"error": tail[-1] if tail else f"exit {p.returncode}"}
    return json.loads(line[-1][7:])


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--shapes", default="bunny,sleeve")
    ap.add_argument("--sizes", default="0,1,2", help="0 = 500, 1 = 2k, 2 = 8k vertices")
    ap.add_argument("--frames", default="51,120,240")
    ap.add_argument("--preconditioner", default=None,
                    help="NewtonOptions.preconditioner (default: the solver's default)")
    ap.add_argument("--balance", default="kn4L", choices=("kn4L", "resolution"),
                    help="bunny ratios: R_kn × 4^L (literal) or the add-on's resolution ratios")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per case")
    ap.add_argument("--dump-dir", default=str(DUMP_DIR))
    ap.add_argument("--worker", nargs="+", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.worker:
        kind, *rest = a.worker
        if kind == "dump":
            nu, nv, out, wd = int(rest[0]), int(rest[1]), rest[2], rest[3]
            res = dump_sleeve(nu, nv, out, wd)
        else:
            shape, size, frames = rest[0], int(rest[1]), int(rest[2])
            res = run_case(shape, size, frames, a.preconditioner, a.balance, a.dump_dir)
        print("RESULT " + json.dumps(res), flush=True)
        return 0
    shapes, sizes = a.shapes.split(","), [int(s) for s in a.sizes.split(",")]
    frames = [int(f) for f in a.frames.split(",")]
    if "sleeve" in shapes:
        Path(a.dump_dir).mkdir(parents=True, exist_ok=True)
        for s in sizes:
            out = Path(a.dump_dir) / f"sleeve_{SLEEVES[s][0]}x{SLEEVES[s][1]}.npz"
            if not out.exists():
                with tempfile.TemporaryDirectory(prefix="cwf-scaling-") as wd:
                    r = _spawn(["--worker", "dump", *SLEEVES[s], out, wd], a.timeout)
                print(f"sleeve {SLEEVES[s][0]} x {SLEEVES[s][1]}: {r}", flush=True)
    print(f"preconditioner {a.preconditioner or 'default'}, bunny balance {a.balance}; "
          f"{sys.executable} {' '.join(sys.argv)}")
    print(f"{'shape':6s} {'verts':>6s} {'frames':>6s} {'unknowns':>9s} {'s':>8s} {'cpu s':>8s} "
          f"{'Newton':>6s} {'CG':>6s} {'CG/N':>5s} {'peak MB':>8s} {'us/vf':>7s} {'/500':>6s} "
          f"{'cpu /500':>8s} "
          f"{'load':>5s}")
    for shape in shapes:
        for f in frames:
            base = cbase = None
            for s in sizes:
                extra = ["--balance", a.balance, "--dump-dir", a.dump_dir]
                if a.preconditioner:
                    extra += ["--preconditioner", a.preconditioner]
                r = _spawn([*extra, "--worker", "case", shape, s, f], a.timeout)
                if "error" in r:
                    print(f"{shape:6s} size {s} frames {f}: {r['error']}", flush=True)
                    continue
                per = r["wall_s"] / (r["vertices"] * r["frames"]) * 1e6
                cper = r["cpu_s"] / (r["vertices"] * r["frames"]) * 1e6
                base, cbase = (per, cper) if s == 0 else (base, cbase)
                ratio = f"{per / base:6.2f}" if base else "     -"
                cratio = f"{cper / cbase:8.2f}" if cbase else "       -"
                print(f"{shape:6s} {r['vertices']:6d} {r['frames']:6d} {r['unknowns']:9d} "
                      f"{r['wall_s']:8.1f} {r['cpu_s']:8.1f} {r['newton']:6d} {r['cg']:6d} "
                      f"{r['cg'] / max(r['newton'], 1):5.1f} {r['peak_mb']:8.0f} {per:7.2f} "
                      f"{ratio} {cratio} {r['load']:5.1f}  E={r['energy']:.6f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
