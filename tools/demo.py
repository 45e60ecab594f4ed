"""The main job (``make demo``): bake the bunny example end to end and render three frames.

1. ``python -m cwf_addon bake-data ../shared/data/bunny_localRotation/data.json`` in this
   process (the bpy module): import the mesh and keyframe 0, build the target keyframe from
   data.json's region edit (core.edit), interpolate all 51 frames (core.interpolation, one
   space-time solve), bake one shape key per frame on our Loop mesh (core.subdivision).
2. Add a camera, a light and a clay material; save ``out/bunny.blend``.
3. Render frames 1, 26 and 51 with Cycles on the CPU (320×240, 16 samples) to
   ``out/bunny_0001.png`` … and print where everything is.

Paths are relative to the repository root (the clone lives beside ``shared/``).
Options: ``--levels N`` (default: data.json's upsampled_times), ``--frames A:B``,
``--no-render``.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
DATA = ROOT.parent / "shared" / "data" / "bunny_localRotation" / "data.json"
OUT = ROOT / "out"
RENDER_FRAMES = (1, 26, 51)


def _rel(p):
    try:
        return os.path.relpath(p, Path.cwd())
    except ValueError:
        return str(p)


def _use_nodes(idblock):
    """``use_nodes = True`` (deprecated in 5.x, where node trees are always on)."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        idblock.use_nodes = True


def setup_render(scene, base, result, samples=16, size=(320, 240)):
    """Camera, sun, world and a clay material for the baked result; Cycles on the CPU."""
    import bpy
    from mathutils import Vector
    base.hide_render = True
    base.hide_set(True)
    mat = bpy.data.materials.new("CWF clay")
    _use_nodes(mat)
    bsdf = mat.node_tree.nodes.get("Principled BSDF")
    if bsdf is not None:
        bsdf.inputs["Base Color"].default_value = (0.8, 0.62, 0.5, 1.0)
        bsdf.inputs["Roughness"].default_value = 0.45
    result.data.materials.append(mat)
    # Frame the object: bounding box of the result in world space.
    bpy.context.view_layer.update()
    pts = [result.matrix_world @ Vector(c) for c in result.bound_box]
    lo = Vector([min(p[i] for p in pts) for i in range(3)])
    hi = Vector([max(p[i] for p in pts) for i in range(3)])
    centre, radius = (lo + hi) / 2, (hi - lo).length / 2
    cam_data = bpy.data.cameras.new("Camera")
    cam_data.lens = 50
    cam = bpy.data.objects.new("Camera", cam_data)
    scene.collection.objects.link(cam)
    direction = Vector((0.15, -1.0, 0.35)).normalized()
    cam.location = centre + direction * radius * 3.4
    cam.rotation_euler = (centre - cam.location).to_track_quat('-Z', 'Y').to_euler()
    scene.camera = cam
    sun_data = bpy.data.lights.new("Sun", 'SUN')
    sun_data.energy = 3.0
    sun = bpy.data.objects.new("Sun", sun_data)
    sun.rotation_euler = (math.radians(50), math.radians(10), math.radians(30))
    scene.collection.objects.link(sun)
    if scene.world is None:
        scene.world = bpy.data.worlds.new("World")
    _use_nodes(scene.world)
    bg = scene.world.node_tree.nodes.get("Background")
    if bg is not None:
        bg.inputs["Color"].default_value = (0.2, 0.22, 0.25, 1.0)
    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.cycles.samples = samples
    if hasattr(scene.cycles, "use_denoising"):
        scene.cycles.use_denoising = False
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = 'PNG'


def render_frames(scene, frames, out_dir, stem):
    import bpy
    paths = []
    for f in frames:
        scene.frame_set(f)
        path = out_dir / f"{stem}_{f:04d}.png"
        scene.render.filepath = str(path)
        t0 = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        print(f"rendered frame {f} -> {_rel(path)} ({time.perf_counter() - t0:.1f} s)",
              flush=True)
        paths.append(path)
    return paths


def main(argv=None):
    ap = argparse.ArgumentParser(description="Bake and render the bunny example.")
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--out", type=Path, default=OUT / "bunny.blend")
    ap.add_argument("--levels", type=int)
    ap.add_argument("--frames")
    ap.add_argument("--no-render", action="store_true")
    args = ap.parse_args(argv)
    os.environ.setdefault("BLENDER_USER_RESOURCES",
                          tempfile.mkdtemp(prefix="cwf-demo-user-"))
    import bpy
    from cwf_addon import cli
    from cwf_addon.blendfile import save_blend

    args.out.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    cmd = ["bake-data", str(args.data), "--out", str(args.out)]
    if args.levels is not None:
        cmd += ["--levels", str(args.levels)]
    if args.frames:
        cmd += ["--frames", args.frames]
    print("python -m cwf_addon " + " ".join(_rel(c) if "/" in c else c for c in cmd), flush=True)
    rc = cli.main(cmd, standalone=True)
    if rc != 0:
        return rc
    bpy.ops.wm.open_mainfile(filepath=str(args.out))
    scene = bpy.context.scene
    base = next(o for o in bpy.data.objects if o.type == 'MESH' and o.cwf.keyframes)
    result = base.cwf.result
    base.rotation_euler = (math.radians(90), 0.0, 0.0)   # the OBJ is y-up
    setup_render(scene, base, result)
    save_blend(args.out)
    print(f"saved {_rel(args.out)} ({time.perf_counter() - t0:.1f} s)", flush=True)
    if args.no_render:
        return 0
    first, last = scene.frame_start, scene.frame_end
    frames = [f for f in RENDER_FRAMES if first <= f <= last] or [first]
    paths = render_frames(scene, frames, args.out.parent, args.out.stem)
    print("pictures: " + ", ".join(str(Path(p).resolve()) for p in paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
