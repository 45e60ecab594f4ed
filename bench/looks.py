"""Looks of wrinkles generated from the deformation, with DEFAULT settings, on three animated
scenes (bench/scenes_animated.py): an armature-bent tube arm, a sheet falling onto a ball,
a multi-island n-gon text mesh. Per scene, after ``keyframes_from_deformation(ob)`` and
``bake_object(ob)``:

* flipped fine triangles (max over frames; against the undisplaced Loop surface),
* largest displacement / wavelength,
* largest per-frame jump / largest amplitude (:func:`core.jump.largest_jump`),
* displacement where nothing compresses (fine vertices more than one wavelength from any
  face compressed by more than 1e-3, the generator's critical strain) / largest
  displacement (max over frames).

    .venv/bin/python bench/looks.py [--scenes arm,sheet,islands] [--small] [--no-cloth]
        [--tree DIR] [--baseline DIR] [--render DIR] [--json FILE] [--levels N]

``--tree DIR`` runs the add-on of another source tree (e.g. ``git worktree add /tmp/main-prev
<commit>``); ``--baseline DIR`` runs that tree in a subprocess first and prints both side
by side. The figures are computed by this tree's core in both cases.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core.jump import largest_jump  # noqa: E402
from core.strain import face_strain  # noqa: E402

FIGURES = ("flipped", "disp_over_lambda", "jump", "uncompressed")
COMPRESSED = 1e-3
"""A fine face counts as compressed beyond this 1 − s₁ (the generator's critical strain)."""


def _enable(tree, workdir):
    import bench.scenes as scenes
    scenes.ROOT = Path(tree).resolve()
    return scenes.enable_extension(workdir, repo="cwf_looks")


def _signed_area(X, F):
    return np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]])


def _dilate(mask, F, rings):
    """Vertex mask grown by ``rings`` face rings (vectorised: one face pass per ring)."""
    m = mask.copy()
    for _ in range(rings):
        hit = m[F].any(axis=1)
        grown = np.zeros_like(m)
        grown[F[hit].ravel()] = True
        if np.array_equal(grown | m, m):
            break
        m |= grown
    return m


def measure(ext, ob, res, wavelength, scene):
    """The four figures of a bake ``res`` (BakeResult) of ``ob``."""
    pkg = ext.cwf_addon
    bridge = pkg.mesh.bridge if hasattr(pkg, "mesh") else pkg.bridge      # either layout
    wm = bridge.wrinkle_mesh(ob)
    frames = np.asarray(res.frames)
    D = bridge.deformed_frames(ob, scene, frames, wm)
    up = ext.core.subdivision.Upsampler(wm.mesh, int(ob.cwf.levels))
    F = np.asarray(up.F)
    if res.Ff.shape != F.shape or not np.array_equal(res.Ff, F):
        raise RuntimeError("fine faces of the bake differ from the Loop faces")
    Xr = np.asarray(up.V)
    edge = np.median(np.linalg.norm(Xr[F[:, 1]] - Xr[F[:, 0]], axis=1))
    rings = int(np.ceil(wavelength / max(edge, 1e-12)))
    flips, heights, dmax, unc = [], [], [], []
    for i in range(frames.size):
        X = Xr if D is None else up.fine_positions(D[i])
        P = np.asarray(res.positions[i], np.float64)
        flips.append(int(np.count_nonzero(np.sum(_signed_area(P, F) * _signed_area(X, F), 1)
                                          <= 0)))
        N = up.fine_normals(X)
        d = P - X
        heights.append(np.sum(d * N, 1))
        mag = np.linalg.norm(d, axis=1)
        dmax.append(mag.max())
        st = face_strain(Xr, F, X)
        comp = np.zeros(Xr.shape[0], bool)
        comp[F[st.compression > COMPRESSED].ravel()] = True
        far = ~_dilate(comp, F, rings)
        unc.append(mag[far].max() if far.any() else 0.0)
    H = np.array(heights)
    s = float(getattr(ob.cwf, "displacement_scale", 1.0))
    A = np.asarray(res.amp, np.float64) * s
    top = max(dmax) if dmax else 0.0
    j = largest_jump(H, A)
    return {"flipped": max(flips), "flipped_frame": int(frames[int(np.argmax(flips))]),
            "disp_over_lambda": top / wavelength, "jump": j.ratio,
            "jump_frame": int(frames[j.step]) if j.step >= 0 else -1,
            "jump_steps_over": j.steps_over, "uncompressed": max(unc) / top if top else 0.0,
            "frames": int(frames.size), "fine_vertices": int(Xr.shape[0])}


def run_scene(bpy, ext, name, small, cloth, levels=None):
    import bench.scenes_animated as sa
    bpy.ops.wm.read_homefile(use_empty=True)
    t0 = time.perf_counter()
    if name == "arm":
        ob, info = sa.arm(bpy, **(dict(n_around=16, n_up=13, frames=(1, 30)) if small else {}))
    elif name == "sheet":
        ob, info = sa.sheet(bpy, cloth=cloth, **(dict(n=17, frames=(1, 30)) if small else {}))
    else:
        ob, info = sa.islands(bpy, **(dict(text="WR", primitives=2) if small else {}))
    if levels is not None:
        ob.cwf.levels = int(levels)
    api = ext.cwf_addon.api
    out = {"scene": name, **{k: v for k, v in info.items() if k != "frames"}}
    try:
        done = api.keyframes_from_deformation(ob)
        out["keyframes"] = list(done.written)
        _, res = api.bake_object(ob)
    except Exception as err:         # the figures say why the scene has none
        out["refused"] = f"{type(err).__name__}: {err}"
        return out, None
    out.update(measure(ext, ob, res, info["wavelength"], bpy.context.scene))
    out["seconds"] = time.perf_counter() - t0
    return out, ob


def _line(r):
    if "refused" in r:
        return f"{r['scene']:>8}: refused — {r['refused'][:160]}"
    return (f"{r['scene']:>8}: flipped {r['flipped']:5d} (frame {r['flipped_frame']}), "
            f"max disp / λ {r['disp_over_lambda']:.3f}, jump / max a {r['jump']:.2f} "
            f"(frame {r['jump_frame']}, {r['jump_steps_over']} steps > 0.5), "
            f"uncompressed / max disp {r['uncompressed']:.3f}; {len(r['keyframes'])} keyframes, "
            f"{r['frames']} frames, {r['fine_vertices']} fine vertices")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default="arm,sheet,islands")
    ap.add_argument("--small", action="store_true", help="small sizes (a quick check)")
    ap.add_argument("--no-cloth", action="store_true", help="shape-key drape, not cloth")
    ap.add_argument("--tree", default=str(ROOT), help="source tree of the add-on to run")
    ap.add_argument("--baseline", help="another tree, run first in a subprocess")
    ap.add_argument("--render", help="folder for PNG renders of a few frames")
    ap.add_argument("--json", help="write the figures here")
    ap.add_argument("--levels", type=int, help="Loop levels of the bake (default: the scene's)")
    a = ap.parse_args(argv)
    base = None
    if a.baseline:
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, __file__, "--scenes", a.scenes, "--tree", a.baseline,
                   "--json", str(Path(tmp) / "base.json")]
            cmd += ["--small"] * a.small + ["--no-cloth"] * a.no_cloth
            cmd += [] if a.levels is None else ["--levels", str(a.levels)]
            subprocess.run(cmd, check=True)
            base = json.loads((Path(tmp) / "base.json").read_text())
    with tempfile.TemporaryDirectory() as work:
        bpy, ext = _enable(a.tree, work)
        rows = []
        for name in a.scenes.split(","):
            r, ob = run_scene(bpy, ext, name, a.small, not a.no_cloth, a.levels)
            rows.append(r)
            print(_line(r), flush=True)
            if a.render and ob is not None:
                from bench.render_looks import render_frames
                render_frames(bpy, ob, Path(a.render), name)
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))
    if base:
        print("\nbefore → after (" + a.baseline + " → " + a.tree + ")")
        for b, r in zip(base, rows):
            if "refused" in b or "refused" in r:
                print(f"{r['scene']:>8}: {'refused' if 'refused' in b else 'ok'} → "
                      f"{'refused' if 'refused' in r else 'ok'}")
            if "refused" in b or "refused" in r:
                continue
            print(f"{r['scene']:>8}: " + ", ".join(f"{k} {b[k]:.3g} → {r[k]:.3g}"
                                                    for k in FIGURES))


if __name__ == "__main__":
    main()
