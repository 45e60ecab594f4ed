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
  edit region mapped by parent face), 51 frames: seconds, iterations, peak resident memory;
  the same with the Knöppel ratio × 4^L (diagnostic, see below); without an edit region
  (bunny and Loop ×2: all vertices active); the bunny over 101 frames.
  Each is followed by its time, CG count and time per CG iteration relative to the bunny's,
  per unknown (1.00x = linear).

Figures of the last full run (2026-12-14, shared 2-core machine, Python 3.13, numpy 2.5,
scipy 1.18; `.venv/bin/python bench/interpolate.py`; previous session's figures in brackets;
iteration counts move by ±10 % with round-off-level changes, the problem is non-convex):
  bunny 51 frames: 1.92 s wall [3.7–3.9], 51 Newton / 629 CG [54 / 408], E = 506.44045646
      (‖∇E‖ 4.0e−6; frame 10 within 1.9e−7 of the stored file), peak 126 MB
  literal reference Newton + SuperLU: 13.1 s per iteration → 1684 s for 129 iterations:
      877× slower (the authors' C++ with CHOLMOD, 276 s: 144×), peak 2.46 GB
  guide frames N' = 11: 0.49 s, max |Δz̃| 1.94 (mean 0.099), E on 51 frames 600.5
               N' = 26: 1.17 s, max |Δz̃| 1.48 (mean 0.033), E on 51 frames 516.7
  Loop ×1 (2 002 v, 196 196 unknowns): 11.6 s [22.8], 75 / 832 [68 / 562], E = 275.0851957,
      peak 280 MB — 6.1× the bunny's time for 4.0× the unknowns (1.52× per unknown)
  Loop ×2 (8 002 v, 784 196 unknowns): 116 s [262], 131 / 1639 [129 / 1239], E = 134.6092059,
      peak 1.06 GB [1.28] — 60× for 15.9× (3.8× per unknown: 2.6× the CG iterations,
      1.45× the time per CG iteration and unknown)
  Loop ×1, R_kn × 4 (diagnostic): 10.8 s, 39 / 1186 — 5.6× (exact phase on time chains);
      Loop ×2, R_kn × 16: 72 s, 31 / 554 — 38× (Knöppel / kinetic ratio ≈ 10: the exact
      phase keeps the block preconditioner, whose per-CG cost grows faster than the frame)
  no edit region: bunny 2.8 s, 47 / 602, E 561.7057; Loop ×2 94 s, 123 / 1515, 0.91 GB
      (time chains everywhere: the block factors would need ≈ 1.2 GB)
  bunny, 101 frames: 4.0 s, 49 / 609 — 2.1× for 2.0× (1.03× per unknown)
  Why: A §2.6 weighs the Knöppel term by edge areas (β_e = R_kn·A_e·dt), so on a refined mesh
  it shrinks ≈ 4× per level against the unit term (initial guess Knöppel / unit: bunny
  924 / 262, ×1 599 / 268, ×2 255 / 248); the refined problems are less spatially coupled,
  more non-convex ones and take more Newton iterations (51 → 75 → 131). Holding the bunny's
  balance (R_kn × 4^L), the same solver needs 51 → 39 → 31 iterations.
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
    from core.cwf import CWF, Keyframe
    from core.io import load_reference
    from core.mesh import TriMesh
    from core.regions import labels_from_reference
    with tempfile.TemporaryDirectory() as d:
        ref = load_reference(_bunny_data(Path(d)))
    mesh = TriMesh(ref.V, ref.F)
    labels, _ = labels_from_reference(mesh, ref.config)
    K = ref.config["num_frame"]
    return mesh, [Keyframe(0, CWF.from_full_z(mesh, ref.omega0, ref.z0)),
                  Keyframe(K - 1, CWF.from_full_z(mesh, ref.omega1, ref.z1))], labels


def case_fast():
    from core.interpolation import interpolate_reference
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
    from core.interpolation import (KeyframeTrack, NewtonOptions, SpaceTimeObjective,
                                    kinetic_vertex_weights, newton_reference)
    mesh, kfs, labels = _bunny_problem()
    t0 = time.perf_counter()
    track = KeyframeTrack(mesh, [k.frame for k in kfs], [k.cwf.omega for k in kfs],
                          [k.cwf.amp for k in kfs], [k.cwf.z for k in kfs])
    obj = SpaceTimeObjective(mesh, track, labels=labels,
                             vertex_weight=kinetic_vertex_weights(mesh, labels))
    hs = obj.hessian_structure()
    setup = time.perf_counter() - t0
    res = newton_reference(obj, track.linear_z(), hs, NewtonOptions(max_iter=iters))
    per = res.seconds / res.iterations
    return {"setup_s": setup, "iters_run": res.iterations, "s_per_iter": per,
            "extrapolated_s": setup + per * REF_LITERAL_ITERS, "energy_after": res.energy,
            "peak_mb": _peak_mb()}


def case_guides(n_guide):
    from core.interpolation import interpolate_keyframes
    mesh, kfs, labels = _bunny_problem()
    t = time.perf_counter()
    seq = interpolate_keyframes(mesh, kfs, region=labels, guide_frames=n_guide)
    wall = time.perf_counter() - t
    full = np.load(Path(tempfile.gettempdir()) / "cwf_bench_full_z.npy")
    return {"wall_s": wall, "newton_iters": seq.stats["iterations"],
            "max_abs_z_diff": float(np.abs(seq.z - full).max()),
            "mean_abs_z_diff": float(np.abs(seq.z - full).mean()),
            "energy_on_51_frames": seq.stats["energy_full_frames"], "peak_mb": _peak_mb()}


def _refined(levels):
    """(mesh, keyframes, labels) of the bunny edit Loop-subdivided ``levels`` times: keyframes
    upsampled with CWF Loop, the edit region mapped by parent face (4^L·f + j)."""
    from core.cwf import CWF, Keyframe
    from core.mesh import TriMesh
    from core.regions import RegionLabels
    from core.subdivision import Upsampler
    mesh, kfs, labels = _bunny_problem()
    if not levels:
        return mesh, kfs, labels
    up = Upsampler(mesh, levels)
    fine = TriMesh(up.V, up.F)
    perm = up.edge_permutation()
    fk = []
    for k in kfs:
        r = up(k.cwf.omega, None, k.cwf.full_z())
        fk.append(Keyframe(k.frame, CWF.from_full_z(fine, r.omega[perm], r.z)))
    return fine, fk, RegionLabels(fine, np.repeat(labels.face_labels, 4 ** levels))


def _timed(mesh, kfs, **kw):
    """Interpolate and report seconds, iterations, objective and peak memory."""
    from core.interpolation import interpolate_keyframes
    t = time.perf_counter()
    seq = interpolate_keyframes(mesh, kfs, **kw)
    wall = time.perf_counter() - t
    st = seq.stats
    return {"vertices": mesh.n_vertices, "frames": len(seq), "unknowns": st["unknowns"],
            "wall_s": wall, "newton_iters": st["iterations"], "cg_iters": st["linear_iterations"],
            "energy": st["energy"], "grad_norm": st["grad_norm"],
            "frozen": st.get("frozen_vertices"), "peak_mb": _peak_mb()}


def case_global(levels):
    """The bunny keyframes (Loop-subdivided ``levels`` times) interpolated without an edit
    region (w ≡ 1, every vertex active): the memory-budget rule of the preconditioner."""
    mesh, kfs, _ = _refined(levels)
    return _timed(mesh, kfs, region=None)


def case_scaling(levels, compensate=0):
    """The bunny Loop-subdivided ``levels`` times, same edit; with ``compensate`` the Knöppel
    ratio is multiplied by 4^levels (diagnostic: A §2.6 weighs the Knöppel term by edge
    areas, so on a refined mesh it shrinks ≈ 4× per level against the unit term and the
    refined problem is a different, less spatially coupled one; compensating keeps the
    bunny's balance and shows how the solver itself scales)."""
    mesh, kfs, labels = _refined(levels)
    ratios = (1000.0, 1000.0 * 4.0 ** levels if compensate else 1000.0)
    return {"knoppel_ratio": ratios[1], **_timed(mesh, kfs, region=labels, ratios=ratios)}


def case_frames(n_frames):
    """The bunny edit over n_frames frames (keyframes at 0 and n_frames − 1)."""
    from dataclasses import replace
    mesh, kfs, labels = _bunny_problem()
    return _timed(mesh, [kfs[0], replace(kfs[1], frame=n_frames - 1)], region=labels)


def _linearity(case, base):
    """Seconds per unknown relative to the bunny's, overall and per CG iteration."""
    if "error" in case or "error" in base:
        return ""
    scale = case["unknowns"] / base["unknowns"]
    t = case["wall_s"] / base["wall_s"]
    per_cg = (case["wall_s"] / case["cg_iters"]) / (base["wall_s"] / base["cg_iters"])
    return (f"  -> {scale:.1f}x the unknowns: {t:.1f}x the time (linear = {scale:.1f}x; "
            f"{t / scale:.2f}x per unknown), {case['cg_iters'] / base['cg_iters']:.2f}x the CG "
            f"iterations, {per_cg / scale:.2f}x the time per CG iteration and unknown")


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
              "scaling": case_scaling, "frames": case_frames, "global": case_global}[case]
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
            r = _run("scaling", lev)
            print(f"Loop level {lev}: {r}")
            print(_linearity(r, fast))
        for lev in (1, 2):
            r = _run("scaling", lev, 1)
            print(f"Loop level {lev}, Knoppel ratio x{4 ** lev} (bunny's spatial balance; "
                  f"diagnostic): {r}")
            print(_linearity(r, fast))
        for lev in (0, 2):
            print(f"no edit region (global), Loop level {lev}: {_run('global', lev)}")
        r = _run("frames", 101)
        print(f"bunny, 101 frames: {r}")
        print(_linearity(r, fast))


if __name__ == "__main__":
    main()
