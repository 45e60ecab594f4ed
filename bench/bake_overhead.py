"""The bake's time outside the solve on the issue-13 sleeve (bench/scenes.py), before/after.

One process: the sleeve is built through bpy.ops.cwf and baked once (every segment solved
and cached), saved and reopened; then the all-cached re-bake (the ``reopen`` case of
bench/sleeve.py: no solve) is timed ``--repeat`` times alternately with this tree's code
("after") and with the previous implementations of what was changed patched back in
("before": row gathers by fancy indexing in the normals, the full isfinite scan of
check_result, the eager refOmega of every interpolated frame). Prints the per-step
breakdown (median seconds) and the after/before ratios.

    .venv/bin/python bench/bake_overhead.py [--nu 48 --nv 33] [--repeat 3] [--profile OUT]
    .venv/bin/python bench/bake_overhead.py --micro     # the changed pieces alone, no bpy
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.sleeve import _bake, _timed  # noqa: E402


def _old_vertex_normals(V, F, incidence=None):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    b -= a
    c -= a
    cr = np.empty_like(a)
    cr[:, 0] = b[:, 1] * c[:, 2] - b[:, 2] * c[:, 1]
    cr[:, 1] = b[:, 2] * c[:, 0] - b[:, 0] * c[:, 2]
    cr[:, 2] = b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0]
    acc = incidence @ cr
    return acc / np.linalg.norm(acc, axis=1, keepdims=True)


def _old_check_result(name, result):
    fmax = float(np.finfo(np.float32).max)
    for arr in (result.Vf, result.positions, result.amp, result.phase):
        a = np.asarray(arr)
        with np.errstate(invalid="ignore", over="ignore"):
            bad = ~np.isfinite(a) | (np.abs(a) > fmax)
        if bad.any():
            raise RuntimeError(name)


def micro(nu, nv, repeat):
    """The three changed pieces alone (no bpy), alternately old/new in this process, on the
    sleeve's cylinder at levels 2 and 120 frames: per-frame fine normals, check_result of a
    (120, nf, 3) result, refOmega of the 4-keyframe track (now not computed by the bake)."""
    from bench.scenes import cylinder_arrays
    from core.interpolation.omega_interp import KeyframeTrack
    from core.mesh import TriMesh
    from core.subdivision import Upsampler, vertex_normals
    from cwf_addon.bake.bake import BakeResult, check_result
    V, Q = cylinder_arrays(nu, nv)
    mesh = TriMesh(V, np.concatenate([Q[:, [0, 1, 2]], Q[:, [0, 2, 3]]]))
    up = Upsampler(mesh, 2)
    X, F, VF = np.array(up.V), up.F, up._VF
    k, nf = 120, X.shape[0]
    res = BakeResult(frames=np.arange(k), Vf=X.astype(np.float32), Ff=F.astype(np.int32),
                     positions=np.repeat(X[None].astype(np.float32), k, 0),
                     amp=np.ones((k, nf), np.float32), phase=np.zeros((k, nf), np.float32))
    rng = np.random.default_rng(0)
    w = [mesh.d0 @ (V @ rng.standard_normal(3) * 20) for _ in range(4)]
    a = [np.full(mesh.n_vertices, 0.02) for _ in range(4)]
    z = [np.exp(1j * rng.standard_normal(mesh.n_vertices)) for _ in range(4)]
    track = KeyframeTrack(mesh, [1, 40, 80, 120], w, a, z)
    pieces = {
        "normals, 120 frames": (lambda: [_old_vertex_normals(X, F, VF) for _ in range(k)],
                                lambda: [vertex_normals(X, F, VF) for _ in range(k)]),
        "check_result": (lambda: _old_check_result("S", res), lambda: check_result("S", res)),
        "refOmega (bake: not any more)": (track.ref_omega, lambda: None),
    }
    print(f"pieces alone, median of {repeat} alternating runs ({nf} fine vertices, {k} frames)")
    print(f"{'piece':30s} {'before s':>9s} {'after s':>9s} {'ratio':>7s}")
    for name, (old, new) in pieces.items():
        tb, ta = [], []
        for _ in range(repeat):
            for fn, acc in ((old, tb), (new, ta)):
                t0 = time.perf_counter()
                fn()
                acc.append(time.perf_counter() - t0)
        b, a_ = statistics.median(tb), statistics.median(ta)
        print(f"{name:30s} {b:9.3f} {a_:9.3f} {a_ / b:7.3f}")
    assert np.array_equal(_old_vertex_normals(X, F, VF), vertex_normals(X, F, VF))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--nu", type=int, default=48)
    ap.add_argument("--nv", type=int, default=33)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", help="write a cProfile of one 'after' re-bake here")
    ap.add_argument("--micro", action="store_true", help="only the changed pieces, no bpy")
    args = ap.parse_args(argv)
    if args.micro:
        micro(args.nu, args.nv, max(args.repeat, 5))
        return 0
    from bench import scenes
    wd = tempfile.mkdtemp(prefix="cwf-overhead-")
    bpy, ext = scenes.enable_extension(wd)
    core, addon = ext.core, ext.cwf_addon
    bpy.ops.wm.read_homefile(use_empty=True)
    ob = scenes.sleeve(bpy, args.nu, args.nv)
    t_first = _bake(bpy, ob)
    blend = Path(wd) / "sleeve.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    steps = {}
    for name in ("gather", "compute", "write"):
        _timed(addon.bake.bake, name, steps)
    results = []
    compute = addon.bake.bake.compute
    addon.bake.bake.compute = lambda *a, **k: results.append(compute(*a, **k)) or results[-1]
    sub, interp_mod = core.subdivision, core.interpolation.interpolate
    new = {"normals": sub.vertex_normals, "check": addon.bake.bake.check_result,
           "interp": interp_mod.interpolate_keyframes}

    def eager(*a, **k):
        seq = new["interp"](*a, **k)
        seq.ref_omega                               # noqa: B018  (computed at once)
        return seq

    def use(before):
        sub.vertex_normals = _old_vertex_normals if before else new["normals"]
        addon.bake.bake.check_result = _old_check_result if before else new["check"]
        interp_mod.interpolate_keyframes = eager if before else new["interp"]
        core.interpolation.interpolate_keyframes = interp_mod.interpolate_keyframes

    rows = {"before": [], "after": []}
    for _ in range(args.repeat):
        for label in ("before", "after"):
            use(label == "before")
            steps.clear()
            t = _bake(bpy, bpy.data.objects["Sleeve"])
            st = addon.bake.segments.last_stats("Sleeve")
            assert st["solved"] == 0, "the re-bake solved a segment"
            tm = results[-1].timings
            rows[label].append({
                "gather": steps["gather"],
                "interp (cache, omega)": tm["interpolate"],
                "upsample+normals": tm["operators"] + tm["upsample"],
                "write (check, keys)": steps["write"],
                "total": t})
    if args.profile:
        import cProfile
        use(False)
        pr = cProfile.Profile()
        pr.enable()
        _bake(bpy, bpy.data.objects["Sleeve"])
        pr.disable()
        pr.dump_stats(args.profile)
    print(f"sleeve {args.nu} x {args.nv}: first bake (3 segments solved) {t_first:.2f} s; "
          f"re-bake with every segment cached, median of {args.repeat}:")
    names = list(rows["after"][0])
    print(f"{'step':24s} {'before s':>9s} {'after s':>9s} {'ratio':>7s}")
    for n in names:
        b = statistics.median(r[n] for r in rows["before"])
        a = statistics.median(r[n] for r in rows["after"])
        print(f"{n:24s} {b:9.3f} {a:9.3f} {a / b:7.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
