"""Benchmark of the space-time interpolation (issue 3).

    python bench/interpolate.py [--skip-baseline] [--skip-scaling] [--baseline-iters N]

Prints, each case in its own subprocess (so peak memory is per case):
* bunny, 51 frames, fast solver: wall seconds (whole call and Newton solve), Newton and CG
  iterations, final objective and gradient norm;
* baseline in the same way on the same machine: the reference's literal Newton (A §2.8) with one
  full-size 49,196-unknown SuperLU factorisation per iteration, capped at N iterations; its
  per-iteration time is extrapolated to the 129 iterations that the literal solver needs to
  converge (ALGORITHMS.md A §2.8) and the ratio is printed;
* guide frames N' = 11 and 26: seconds and the max |z̃| difference to the 51-frame solve;
* scaling: the bunny Loop-subdivided once and twice (keyframes upsampled with CWF Loop, the
  edit region mapped by parent face), 51 frames: seconds, iterations, peak resident memory.

Figures measured on the shared 2-core machine (load 0.3–1.5, other jobs running), Python 3.13,
numpy 2.5, scipy 1.18 (final code; newton_pcg with step expansion 16/16 — before it, in
brackets, the same solver with expand=expand_exact=1):
  bunny 51 frames: 3.7–3.9 s wall [3.9–5.2 s; 4.05 → 3.74 s solve back to back], 54 Newton /
      408 CG iterations [64 / 450], E = 506.44045646 (‖∇E‖ 4.0e−6; frame 10 within 2e−8 of
      the stored file), peak 170 MB
  literal reference Newton + SuperLU: 15.5–16.8 s per iteration → 2000–2160 s for 129
      iterations (not re-run with the final code: ≈ 520–560× slower than 3.85 s; the
      authors' C++ with CHOLMOD: 276 s ≈ 72×), peak 2.46 GB
  guide frames N' = 11: 0.72 s, max |Δz̃| 1.94 (mean 0.099), E on 51 frames 600.5
               N' = 26: 1.6 s, max |Δz̃| 1.48 (mean 0.033), E on 51 frames 516.7
  Loop ×1 (2 002 v, 196 196 unknowns): 22.8 s wall [25.6 s; 24.7 → 20.8 s solve back to
      back], 68 Newton / 562 CG [84 / 641], E = 275.0851957 [same], peak 327 MB
  Loop ×2 (8 002 v, 784 196 unknowns): 262 s [316 s], 129 Newton / 1239 CG [177 / 1480],
      E = 134.6092059 [same], peak 1.28 GB
  Still super-linear (×1: 5.9× the bunny's time for 4× the unknowns, ×2: 68× for 16×): the
  exact-phase Newton count grows with refinement (bunny 33, ×1 41, ×2 88 iterations) and
  the per-frame SuperLU fill grows faster than the frame size (MMD: 55 k nonzeros at
  1 022 active unknowns, 377 k at 4 334).
"""
from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
BUNNY = ROOT.parent / "shared" / "data" / "bunny_localRotation"
REF_LITERAL_ITERS = 129


def _peak_mb():
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 1024.0 if sys.platform != "darwin" else r / 1024.0 ** 2


def _bunny_data(tmp):
    for name in ("data.json", "mesh.obj", "omega.txt", "zvals.txt", "amp.txt"):
        shutil.copy(BUNNY / name, tmp / name)
    shutil.copy(BUNNY / "refOmega" / "omega_50.txt", tmp / "omega_tar.txt")
    shutil.copy(BUNNY / "optZvals" / "zvals_50.txt", tmp / "zvals_tar.txt")
    shutil.copy(BUNNY / "refAmp" / "amp_50.txt", tmp / "amp_tar.txt")
    return tmp / "data.json"


def _bunny_problem():
    """(mesh, keyframes, labels, ratios) of the bunny example (target from the stored files)."""
    from core.interpolate import Keyframe
    from core.io import load_reference
    from core.mesh import TriMesh
    from core.regions import labels_from_reference
    with tempfile.TemporaryDirectory() as d:
        ref = load_reference(_bunny_data(Path(d)))
    mesh = TriMesh(ref.V, ref.F)
    labels, _ = labels_from_reference(mesh, ref.config)
    K = ref.config["num_frame"]
    return mesh, [Keyframe.from_full_z(0, ref.omega0, ref.z0),
                  Keyframe.from_full_z(K - 1, ref.omega1, ref.z1)], labels


def case_fast():
    from core.interpolate import interpolate_reference
    from core.io import read_zvals
    with tempfile.TemporaryDirectory() as d:
        data = _bunny_data(Path(d))
        t = time.perf_counter()
        mesh, seq, _ = interpolate_reference(data)
        wall = time.perf_counter() - t
    z10 = read_zvals(BUNNY / "optZvals" / "zvals_10.txt")
    st = seq.stats
    np.save(Path(tempfile.gettempdir()) / "cwf_bench_full_z.npy", seq.z)
    return {"wall_s": wall, "solve_s": st["solve_seconds"], "newton_iters": st["iterations"],
            "cg_iters": st["linear_iterations"], "energy": st["energy"],
            "grad_norm": st["grad_norm"], "unknowns": st["unknowns"],
            "frame10_rel_err": float(np.abs(seq.full_z()[10] - z10).max() / np.abs(z10).max()),
            "peak_mb": _peak_mb()}


def case_baseline(iters):
    from core.geodesic import kinetic_vertex_weights
    from core.newton import newton_reference
    from core.objective import SpaceTimeObjective
    from core.omega_interp import KeyframeTrack
    mesh, kfs, labels = _bunny_problem()
    t0 = time.perf_counter()
    track = KeyframeTrack(mesh, [k.frame for k in kfs], [k.omega for k in kfs],
                          [k.amp for k in kfs], [k.z for k in kfs])
    obj = SpaceTimeObjective(mesh, track, labels=labels,
                             vertex_weight=kinetic_vertex_weights(mesh, labels))
    hs = obj.hessian_structure()
    setup = time.perf_counter() - t0
    res = newton_reference(obj, track.linear_z(), hs, max_iter=iters)
    per = res.seconds / res.iterations
    return {"setup_s": setup, "iters_run": res.iterations, "s_per_iter": per,
            "extrapolated_s": setup + per * REF_LITERAL_ITERS, "energy_after": res.energy,
            "peak_mb": _peak_mb()}


def case_guides(n_guide):
    from core.interpolate import interpolate_keyframes
    mesh, kfs, labels = _bunny_problem()
    t = time.perf_counter()
    seq = interpolate_keyframes(mesh, kfs, region=labels, guide_frames=n_guide)
    wall = time.perf_counter() - t
    full = np.load(Path(tempfile.gettempdir()) / "cwf_bench_full_z.npy")
    return {"wall_s": wall, "newton_iters": seq.stats["iterations"],
            "max_abs_z_diff": float(np.abs(seq.z - full).max()),
            "mean_abs_z_diff": float(np.abs(seq.z - full).mean()),
            "energy_on_51_frames": seq.stats["energy_full_frames"], "peak_mb": _peak_mb()}


def case_scaling(levels):
    from core.interpolate import Keyframe, interpolate_keyframes
    from core.mesh import TriMesh
    from core.regions import RegionLabels
    from core.subdivision import Upsampler
    mesh, kfs, labels = _bunny_problem()
    up = Upsampler(mesh, levels)
    fine = TriMesh(up.V, up.F)
    perm = up.edge_permutation()
    fk = []
    for k in kfs:
        r = up(k.omega, None, k.amp * k.z)
        fk.append(Keyframe.from_full_z(k.frame, r.omega[perm], r.z))
    lab = RegionLabels(fine, np.repeat(labels.face_labels, 4 ** levels))   # parent face 4^L·f+j
    t = time.perf_counter()
    seq = interpolate_keyframes(fine, fk, region=lab)
    wall = time.perf_counter() - t
    st = seq.stats
    return {"vertices": fine.n_vertices, "frames": len(seq), "unknowns": st["unknowns"],
            "wall_s": wall, "newton_iters": st["iterations"], "cg_iters": st["linear_iterations"],
            "energy": st["energy"], "grad_norm": st["grad_norm"],
            "frozen": st["frozen_vertices"], "peak_mb": _peak_mb()}


def _run(case, *args):
    cmd = [sys.executable, __file__, "--worker", case, *map(str, args)]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        return {"error": out.stderr.strip().splitlines()[-1] if out.stderr else "failed"}
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--worker", nargs="+")
    ap.add_argument("--skip-baseline", action="store_true")
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--baseline-iters", type=int, default=2)
    a = ap.parse_args()
    if a.worker:
        case, *rest = a.worker
        fn = {"fast": case_fast, "baseline": case_baseline, "guides": case_guides,
              "scaling": case_scaling}[case]
        print(json.dumps(fn(*map(int, rest))))
        return
    fast = _run("fast")
    print(f"bunny 51 frames, fast solver: {fast}")
    if not a.skip_baseline:
        base = _run("baseline", a.baseline_iters)
        print(f"baseline (literal reference Newton, full SuperLU per iteration, "
              f"{a.baseline_iters} iterations run): {base}")
        if "error" not in base and "error" not in fast:
            print(f"  -> extrapolated literal solve {base['extrapolated_s']:.1f} s for "
                  f"{REF_LITERAL_ITERS} iterations; ratio {base['extrapolated_s'] / fast['wall_s']:.1f}x "
                  f"(reference C++ with CHOLMOD: 276 s, ratio {276 / fast['wall_s']:.1f}x)")
    for n in (11, 26):
        print(f"guide frames N'={n}: {_run('guides', n)}")
    if not a.skip_scaling:
        for lev in (1, 2):
            print(f"Loop level {lev}: {_run('scaling', lev)}")


if __name__ == "__main__":
    main()
