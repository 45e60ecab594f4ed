"""The speed issue's targets, this tree against a baseline tree (the previous main), one run.

    .venv/bin/python bench/speed.py [--base /tmp/main-base] [--cases sleeve,arm,bunny,workers]

``--base`` is a checkout of the baseline (made by ``git worktree add --detach /tmp/main-base
main`` when missing). Every bake runs in a fresh process as ``python -m cwf_addon bake`` from
the tree measured (its own code, the same interpreter), on a scene that the tree's own code
built; edits between bakes (a keyframe changed, changed back) run in their own processes too.
Cases (the issue's targets on a quiet 2-core machine):

* ``sleeve`` (bench/scenes.py, 48 × 33, 120 frames, levels 2): full ≤ 10 s; middle keyframe
  (80) changed ≤ 6 s; ``--frames 1:40`` (fresh cache) ≤ 4 s; last keyframe changed ≤ 4 s;
  unchanged ≤ 3 s;
* ``arm``: a tube bent by a two-bone armature over 70 frames, Subdivision Surface 1 last in
  the stack, keyframes from the deformation every 10 frames, levels 2: full ≤ 20 s; the
  bend at frame 40 changed and the keyframes regenerated ≤ 8 s; changed back ≤ 3 s;
* ``bunny``: ``python -m core interpolate`` on the bunny edit ≤ 1.38 s (200× the authors'
  C++ 276 s), E and the Newton count printed (unchanged: 506.44045…, 51);
* ``workers``: the sleeve's full bake with ``--workers 1`` and ``--workers 2`` (this tree
  only: the baseline has no ``--workers``): target 2 workers ≤ 1.3 × serial / 2 + start-up.

Prints one row per figure: baseline seconds, this tree's, the ratio, the target, and the
1-minute load average before each run (figures taken at a load above ≈ 0.3 are not the
quiet machine's); then the Bake panel's time estimate over the measured full bakes. An
existing ``--base`` is used as it is (``git -C /tmp/main-base checkout --detach main``
updates it).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUNNY = ROOT.parent / "shared" / "data" / "bunny_localRotation"
C_PLUS_PLUS_S = 276.0


# ------------------------------------------------------------------ children (scene edits)
def child(kind, tree, blend):
    """Build or edit a scene with ``tree``'s own add-on (run in a fresh process)."""
    sys.path.insert(0, str(tree))
    from bench import scenes
    work = tempfile.mkdtemp(prefix="cwf-speed-user-")
    bpy, ext = scenes.enable_extension(work)
    api = ext.cwf_addon.api
    if kind == "sleeve":
        bpy.ops.wm.read_homefile(use_empty=True)
        scenes.sleeve(bpy, 48, 33)
    elif kind == "arm":
        bpy.ops.wm.read_homefile(use_empty=True)
        ob = _arm(bpy)
        api.keyframes_from_deformation(ob, 1, 70, step=10)
    else:
        bpy.ops.wm.open_mainfile(filepath=str(blend))
        if kind in ("sleeve-mid", "sleeve-last"):
            import math
            r = bpy.data.objects["Sleeve"].cwf.regions[0]
            frame = 80 if kind == "sleeve-mid" else bpy.context.scene.frame_end
            r.rotate_angle = math.radians(100 if kind == "sleeve-mid" else 120)
            r.keyframe_insert("rotate_angle", frame=frame)
        elif kind in ("arm-change", "arm-undo"):
            # the change keys a deeper bend at frame 40; undoing it deletes that key (the
            # curve is then the original one exactly: keys at 1, 11, …, 61 only)
            pb = bpy.data.objects["ArmRig"].pose.bones["Lower"]
            if kind == "arm-change":
                pb.rotation_euler = (_bend(40) + 0.35, 0, 0)
                pb.keyframe_insert("rotation_euler", frame=40)
            else:
                pb.keyframe_delete("rotation_euler", frame=40)
            api.regenerate_deformation_keyframes(bpy.data.objects["Arm"])
        else:
            raise SystemExit(f"unknown child {kind}")
    if kind in ("sleeve", "arm"):
        ob = bpy.data.objects["Sleeve" if kind == "sleeve" else "Arm"]
        sc = bpy.context.scene
        est = api.estimate_bake(ob, list(range(sc.frame_start, sc.frame_end + 1)))
        Path(blend).with_suffix(".estimate.json").write_text(
            json.dumps({"seconds": float(est.seconds)}))
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    return 0


def _bend(frame):
    """The lower bone's bend (rad) keyed at ``frame``."""
    import math
    return 1.2 * math.sin(0.5 * math.pi * (frame - 1) / 69)


def _arm(bpy):
    """A tube (radius 0.25, length 3, 24 × 40 quads) skinned to a two-bone armature whose
    lower bone bends 0 → 1.2 rad over frames 1 → 70, with Subdivision Surface 1 last."""
    import bmesh
    bpy.ops.mesh.primitive_cylinder_add(vertices=24, radius=0.25, depth=3.0,
                                        end_fill_type='NOTHING', location=(0, 0, 1.5))
    ob = bpy.context.active_object
    ob.name = "Arm"
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    bmesh.ops.subdivide_edges(bm, edges=[e for e in bm.edges if abs(e.verts[0].co.z
                                                                     - e.verts[1].co.z) > 1],
                              cuts=39, use_grid_fill=False)
    bm.to_mesh(ob.data)
    bm.free()
    bpy.ops.object.transform_apply(location=True)
    bpy.ops.object.armature_add(location=(0, 0, 0))
    rig = bpy.context.active_object
    rig.name = "ArmRig"
    bpy.ops.object.mode_set(mode='EDIT')
    upper = rig.data.edit_bones[0]
    upper.name, upper.head, upper.tail = "Upper", (0, 0, 0), (0, 0, 1.5)
    lower = rig.data.edit_bones.new("Lower")
    lower.head, lower.tail, lower.parent = (0, 0, 1.5), (0, 0, 3.0), upper
    bpy.ops.object.mode_set(mode='OBJECT')
    for name, lo, hi in (("Upper", -1, 1.5), ("Lower", 1.5, 4)):
        g = ob.vertex_groups.new(name=name)
        for v in ob.data.vertices:
            w = min(1.0, max(0.0, 0.5 + (v.co.z - 1.5) / 0.6 * (1 if name == "Lower" else -1)))
            if w > 0:
                g.add([v.index], w, 'REPLACE')
    mod = ob.modifiers.new("Armature", 'ARMATURE')
    mod.object = rig
    ob.modifiers.new("Subdivision", 'SUBSURF').levels = 1
    pb = rig.pose.bones["Lower"]
    pb.rotation_mode = 'XYZ'
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 70
    for f in range(1, 71, 10):
        pb.rotation_euler = (_bend(f), 0, 0)
        pb.keyframe_insert("rotation_euler", frame=f)
    ob.cwf.levels = 2
    return ob


# ------------------------------------------------------------------ the parent
def _load():
    try:
        return os.getloadavg()[0]
    except (AttributeError, OSError):
        return float("nan")


def _run(cmd, cwd, what):
    load = _load()
    t = time.perf_counter()
    p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    sec = time.perf_counter() - t
    if p.returncode:
        print(f"  {what}: failed ({p.returncode}): {p.stderr.strip()[-800:]}", flush=True)
        return None, load, p
    return sec, load, p


def _child(tree, kind, blend):
    return _run([sys.executable, str(Path(__file__).resolve()), "--child", kind,
                 "--tree", str(tree), str(blend)], tree, f"{kind} ({tree})")[0] is not None


def _bake(tree, blend, obj, *extra):
    out = blend.with_name("out.blend")
    return _run([sys.executable, "-m", "cwf_addon", "bake", "--blend", str(blend), "--object",
                 obj, "--out", str(out), "--quiet", *extra], tree, f"bake {obj} ({tree})")


def _estimate(blend):
    """The Bake panel's time estimate (seconds) written by the build child."""
    p = Path(blend).with_suffix(".estimate.json")
    return json.loads(p.read_text())["seconds"] if p.exists() else None


def sleeve_case(tree, work):
    d = work / "sleeve"
    d.mkdir()
    blend = d / "scene.blend"
    rows = {}
    if not _child(tree, "sleeve", blend):
        return rows
    clean = d.parent / "sleeve-clean.blend"
    shutil.copy2(blend, clean)
    rows["sleeve full"] = _bake(tree, blend, "Sleeve")[:2]
    rows["_est sleeve full"] = _estimate(blend)
    rows["sleeve unchanged"] = _bake(tree, blend, "Sleeve")[:2]
    if _child(tree, "sleeve-mid", blend):
        rows["sleeve middle keyframe changed"] = _bake(tree, blend, "Sleeve")[:2]
    if _child(tree, "sleeve-last", blend):
        rows["sleeve last keyframe changed"] = _bake(tree, blend, "Sleeve")[:2]
    r = work / "sleeve-range"
    r.mkdir()
    shutil.copy2(clean, r / "scene.blend")
    rows["sleeve --frames 1:40"] = _bake(tree, r / "scene.blend", "Sleeve", "--frames",
                                         "1:40")[:2]
    return rows


def arm_case(tree, work):
    d = work / "arm"
    d.mkdir()
    blend = d / "scene.blend"
    rows = {}
    if not _child(tree, "arm", blend):
        return rows
    rows["arm full"] = _bake(tree, blend, "Arm")[:2]
    rows["_est arm full"] = _estimate(blend)
    if _child(tree, "arm-change", blend):
        rows["arm one keyframe changed"] = _bake(tree, blend, "Arm")[:2]
    if _child(tree, "arm-undo", blend):
        rows["arm change undone"] = _bake(tree, blend, "Arm")[:2]
    return rows


def bunny_case(tree, work):
    d = work / "bunny"
    d.mkdir()
    for name in ("data.json", "mesh.obj", "omega.txt", "zvals.txt", "amp.txt"):
        shutil.copy(BUNNY / name, d / name)
    shutil.copy(BUNNY / "refOmega" / "omega_50.txt", d / "omega_tar.txt")
    shutil.copy(BUNNY / "optZvals" / "zvals_50.txt", d / "zvals_tar.txt")
    shutil.copy(BUNNY / "refAmp" / "amp_50.txt", d / "amp_tar.txt")
    sec, load, p = _run([sys.executable, "-m", "core", "interpolate", str(d / "data.json"),
                         "--out", str(d / "out"), "--quiet"], tree, "bunny")
    if sec is None:
        return {}
    s = json.loads((d / "out" / "summary.json").read_text())
    return {"bunny interpolate": (sec, load),
            "bunny solve (summary)": (s.get("solve_seconds"), load),
            "_bunny": (s.get("final_objective"), s.get("iterations"))}


def workers_case(tree, work):
    rows = {}
    for n in (1, 2):
        d = work / f"workers{n}"
        d.mkdir()
        if _child(tree, "sleeve", d / "scene.blend"):
            rows[f"sleeve full, --workers {n}"] = _bake(tree, d / "scene.blend", "Sleeve",
                                                        "--workers", str(n))[:2]
    return rows


TARGETS = {"sleeve full": 10, "sleeve middle keyframe changed": 6, "sleeve --frames 1:40": 4,
           "sleeve last keyframe changed": 4, "sleeve unchanged": 3, "arm full": 20,
           "arm one keyframe changed": 8, "arm change undone": 3,
           "bunny interpolate": C_PLUS_PLUS_S / 200}
CASES = {"sleeve": sleeve_case, "arm": arm_case, "bunny": bunny_case,
         "workers": workers_case}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="/tmp/main-base", help="baseline checkout (made from "
                    "branch main with 'git worktree add --detach' when missing)")
    ap.add_argument("--cases", default="sleeve,arm,bunny,workers")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--tree", help=argparse.SUPPRESS)
    ap.add_argument("blend", nargs="?", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        return child(args.child, Path(args.tree), Path(args.blend))
    base = Path(args.base)
    if not base.exists():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(base),
                        "main"], check=True)
    base_head = subprocess.run(["git", "-C", str(base), "rev-parse", "--short", "HEAD"],
                               capture_output=True, text=True).stdout.strip()
    print(f"baseline {base} ({base_head}), this tree {ROOT}; load {_load():.2f}", flush=True)
    got = {"base": {}, "this": {}}
    for case in args.cases.split(","):
        for label, tree in (("base", base), ("this", ROOT)):
            if case == "workers" and label == "base":
                continue
            with tempfile.TemporaryDirectory(prefix=f"cwf-speed-{label}-") as w:
                got[label].update(CASES[case](tree, Path(w)))
    print(f"\n{'figure':34s} {'base s':>8s} {'load':>5s} {'this s':>8s} {'load':>5s} "
          f"{'this/base':>9s} {'target':>7s}  met")
    names = [k for k in {**got["base"], **got["this"]} if not k.startswith("_")]
    for k in names:
        b, t = got["base"].get(k, (None, None)), got["this"].get(k, (None, None))
        fmt = (lambda x: f"{x:8.2f}" if isinstance(x, (int, float)) else "       -")
        ld = (lambda x: f"{x:5.2f}" if isinstance(x, (int, float)) else "    -")
        ratio = (f"{t[0] / b[0]:9.3f}" if isinstance(t[0], float) and isinstance(b[0], float)
                 and b[0] else "        -")
        tgt = TARGETS.get(k)
        met = "" if tgt is None or t[0] is None else ("yes" if t[0] <= tgt else "no")
        print(f"{k:34s} {fmt(b[0])} {ld(b[1])} {fmt(t[0])} {ld(t[1])} {ratio} "
              f"{tgt if tgt is not None else '-':>7}  {met}")
    for label in ("base", "this"):
        if "_bunny" in got[label]:
            e, n = got[label]["_bunny"]
            print(f"bunny ({label}): E = {e!r}, {n} Newton")
    for label in ("base", "this"):
        for k in ("sleeve full", "arm full"):
            est, meas = got[label].get("_est " + k), got[label].get(k, (None,))[0]
            if est and meas:
                print(f"estimate / measured ({label}, {k}): {est:.1f} / {meas:.1f} s = "
                      f"{est / meas:.2f} (target 1/1.5 .. 1.5)")
    w1 = got["this"].get("sleeve full, --workers 1", (None,))[0]
    w2 = got["this"].get("sleeve full, --workers 2", (None,))[0]
    if w1 and w2:
        print(f"workers: 2 / 1 = {w2 / w1:.3f} (target ≤ 1.3 / 2 = 0.65 plus start-up)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
