"""The README's animated gallery items: wrinkles generated from the deformation with DEFAULT
settings, baked through the add-on's API, rendered with Cycles on the CPU.

* ``arm.gif``, ``arm.mp4``, ``arm_strip.png`` — a tube arm bent at the elbow by a two-bone
  armature (Subdivision Surface on top), elbow 0 → 110° over 70 frames;
* ``drape.gif``, ``drape.mp4``, ``drape_strip.png`` — a 49 × 49 sheet simulated with
  Blender's cloth falling onto a ball (point cache), 60 frames, starting at rest.

Each scene: ``api.keyframes_from_deformation(ob)`` then ``api.bake_object(ob)`` with every
setting at its default; the baked result object alone is rendered, with one camera fixed
for the whole animation (the drape's frames the cloth on the ball; the ball is shown). The
bake's quality report is printed per scene.

    .venv/bin/python tools/gallery_animated.py [--scenes arm,drape] [--size 960x720]
        [--every 2] [--samples 12] [--out docs/img] [--tiny] [--contact]

``--tiny`` is a seconds-long configuration (small scenes, 160 × 120, a few frames).
Every file is written to a temporary name and renamed.
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT, ROOT / "tools"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

from gallery_images import read_png, write_gif, write_png  # noqa: E402


def _scene(bpy, sa, name, tiny):
    """(ob, info, camera direction, framed) of one gallery scene, built with
    bench/scenes_animated; ``framed``: the fraction of the frames, from the end, the camera
    frames (the drape: the cloth on the ball, not the sheet falling from above)."""
    if name == "arm":
        kw = dict(n_around=16, n_up=13, frames=(1, 12)) if tiny else {}
        ob, info = sa.arm(bpy, **kw)
        return ob, info, (1.0, -0.9, 0.5), 1.0
    kw = dict(n=13, frames=(1, 10), onset=3) if tiny else {}
    ob, info = sa.sheet(bpy, cloth=not tiny, **kw)
    return ob, info, (0.9, -1.3, 1.1), 0.6


def _fixed_camera(bpy, scene, res, direction, frames, distance=3.8):
    """One camera for every frame: aimed at the centre of the result's bounding box over
    ``frames`` (a few samples), far enough to hold all of it."""
    from mathutils import Vector
    pts = []
    for f in frames:
        scene.frame_set(int(f))
        ev = res.evaluated_get(bpy.context.evaluated_depsgraph_get())
        V = np.empty(len(ev.data.vertices) * 3, np.float32)
        ev.data.vertices.foreach_get("co", V)
        M = np.array(res.matrix_world)
        V = V.reshape(-1, 3) @ M[:3, :3].T + M[:3, 3]
        pts += [V.min(0), V.max(0)]
    P = np.array(pts)
    lo, hi = P.min(0), P.max(0)
    centre, radius = (lo + hi) / 2, np.linalg.norm(hi - lo) / 2
    d = np.asarray(direction, float)
    d /= np.linalg.norm(d)
    loc = Vector(centre + d * radius * distance)
    cam = bpy.data.objects.new("GalleryCam", bpy.data.cameras.new("GalleryCam"))
    scene.collection.objects.link(cam)
    cam.location = loc
    cam.rotation_euler = (Vector(centre) - loc).to_track_quat("-Z", "Y").to_euler()
    cam.data.lens = 50
    scene.camera = cam


def _look(bpy, scene, res, size, samples):
    """Cycles CPU, grey studio world, a sun, a clay material on the result only."""
    for o in scene.objects:              # the result, and what it lies on (a collider)
        if o.type == 'MESH':
            o.hide_render = o is not res and not any(m.type == 'COLLISION'
                                                     for m in o.modifiers)
    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.cycles.samples = samples
    import _cycles
    if getattr(_cycles, "with_openimagedenoise", False):
        scene.cycles.use_denoising = True
        scene.cycles.denoiser = "OPENIMAGEDENOISE"
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = 'PNG'
    scene.world = scene.world or bpy.data.worlds.new("GalleryWorld")
    scene.world.use_nodes = True
    bg = scene.world.node_tree.nodes.get("Background")
    bg.inputs[0].default_value = (0.45, 0.47, 0.5, 1.0)
    bg.inputs[1].default_value = 0.6
    sun = bpy.data.objects.new("GallerySun", bpy.data.lights.new("GallerySun", 'SUN'))
    scene.collection.objects.link(sun)
    sun.data.energy = 3.0
    sun.rotation_euler = (math.radians(50), math.radians(10), math.radians(30))
    mat = bpy.data.materials.new("GalleryClay")
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes.get("Principled BSDF")
    bsdf.inputs["Base Color"].default_value = (0.75, 0.62, 0.55, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.55
    res.data.materials.clear()
    res.data.materials.append(mat)
    res.data.polygons.foreach_set("use_smooth", np.ones(len(res.data.polygons), bool))


def render_scene(bpy, ext, sa, name, out, work, size, every, samples, tiny, log):
    """Build, generate, bake (defaults), render; writes name.gif/.mp4/_strip.png in ``out``."""
    from gallery import _video
    bpy.ops.wm.read_homefile(use_empty=True)
    t0 = time.perf_counter()
    ob, info, direction, framed = _scene(bpy, sa, name, tiny)
    api = ext.cwf_addon.api
    done = api.keyframes_from_deformation(ob)
    res_ob, result = api.bake_object(ob)
    report = getattr(result, "report", None)
    log(f"{name}: {len(done.written)} keyframes, baked in {time.perf_counter() - t0:.1f} s"
        + (f"; {report.line()}" if report is not None and hasattr(report, "line") else ""))
    scene = bpy.context.scene
    frames = list(range(scene.frame_start, scene.frame_end + 1, every))
    _look(bpy, scene, res_ob, size, samples)
    late = frames[int(round((1.0 - framed) * (len(frames) - 1))):]
    _fixed_camera(bpy, scene, res_ob, direction, late[::max(1, len(late) // 6)],
                  distance=3.8 if framed >= 1 else 3.0)
    pngs = []
    for f in frames:
        scene.frame_set(f)
        scene.render.filepath = str(work / f"{name}_{f:04d}.png")
        bpy.ops.render.render(write_still=True)
        pngs.append(Path(scene.render.filepath))
    log(f"{name}: rendered {len(pngs)} frames {size[0]}x{size[1]} "
        f"({time.perf_counter() - t0:.1f} s)")
    imgs = [read_png(p) for p in pngs]
    write_gif(out / f"{name}.gif", [(255 * im + 0.5).astype(np.uint8) for im in imgs],
              delay_cs=max(4, 4 * every))
    pick = np.unique(np.linspace(0, len(imgs) - 1, 4).round().astype(int))
    strip = np.concatenate([imgs[j] for j in pick], axis=1)
    if strip.shape[0] >= 480:                  # the README's still: half size (2 × 2 mean)
        h, w, c = strip.shape
        strip = strip[:h // 2 * 2, :w // 2 * 2].reshape(h // 2, 2, w // 2, 2, c).mean((1, 3))
    write_png(out / f"{name}_strip.png", strip)
    _video(pngs, out / f"{name}.mp4", size, work)
    log(f"{name}: gif, mp4, strip (frames {', '.join(str(frames[j]) for j in pick)})")
    return pngs


def contact_sheet(imgs, cols=4, shrink=2):
    """Frames (h, w, c) float in [0, 1], every ``shrink``-th pixel, tiled ``cols`` wide."""
    small = [im[::shrink, ::shrink] for im in imgs]
    blank = np.ones_like(small[0])
    rows = [small[i:i + cols] + [blank] * (cols - len(small[i:i + cols]))
            for i in range(0, len(small), cols)]
    return np.concatenate([np.concatenate(r, axis=1) for r in rows], axis=0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default="arm,drape")
    ap.add_argument("--size", default="960x720")
    ap.add_argument("--every", type=int, default=2, help="render every Nth frame")
    ap.add_argument("--samples", type=int, default=12)
    ap.add_argument("--out", default=str(ROOT / "docs" / "img"))
    ap.add_argument("--tiny", action="store_true")
    ap.add_argument("--contact", action="store_true",
                    help="also write name_contact.png: every rendered frame, tiled small "
                         "(to look at each published frame)")
    a = ap.parse_args(argv)
    size = (160, 120) if a.tiny else tuple(int(v) for v in a.size.lower().split("x"))
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    import bench.scenes as scenes
    import bench.scenes_animated as sa
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        bpy, ext = scenes.enable_extension(work, repo="cwf_gallery")
        for name in a.scenes.split(","):
            pngs = render_scene(bpy, ext, sa, name, out, work, size, a.every, a.samples,
                                a.tiny, lambda m: print(m, flush=True))
            if a.contact:
                sheet = contact_sheet([read_png(p) for p in pngs])
                write_png(out / f"{name}_contact.png", sheet)
    return 0


if __name__ == "__main__":
    sys.exit(main())
