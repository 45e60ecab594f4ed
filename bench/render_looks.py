"""Small Cycles (CPU) renders of a baked scene of bench/looks.py: the wrinkled result object
alone, a camera framing it, a sun and a grey studio world, a few frames as PNGs."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def _frame_camera(bpy, scene, ob, direction, distance=3.4):
    dg = bpy.context.evaluated_depsgraph_get()
    ev = ob.evaluated_get(dg)
    V = np.array([ev.matrix_world @ v.co for v in ev.data.vertices])
    c, r = V.mean(0), np.linalg.norm(V - V.mean(0), axis=1).max()
    cam = bpy.data.objects.get("LooksCam") or bpy.data.objects.new(
        "LooksCam", bpy.data.cameras.new("LooksCam"))
    if cam.name not in scene.collection.objects:
        scene.collection.objects.link(cam)
    d = np.asarray(direction, float)
    d /= np.linalg.norm(d)
    cam.location = tuple(c + d * r * distance)
    look = -d
    cam.rotation_euler = (math.atan2(math.hypot(look[0], look[1]), -look[2]), 0.0,
                          math.atan2(look[1], look[0]) - math.pi / 2)
    cam.data.lens = 50
    scene.camera = cam


def render_frames(bpy, ob, folder, name, frames=None, size=(480, 360), samples=16,
                  direction=(1.0, -1.4, 0.8)):
    """Render ``frames`` (default: first, middle, last of the scene) of ``ob``'s baked result
    into ``folder``/``name``_NNN.png; returns the paths."""
    scene = bpy.context.scene
    res = getattr(ob.cwf, "result", None) or ob
    for o in scene.objects:
        if o.type == 'MESH':
            o.hide_render = o is not res
    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.cycles.samples = samples
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = 'PNG'
    if scene.world is None:
        scene.world = bpy.data.worlds.new("LooksWorld")
    scene.world.use_nodes = True
    bg = scene.world.node_tree.nodes.get("Background")
    if bg is not None:
        bg.inputs[0].default_value = (0.45, 0.47, 0.5, 1.0)
        bg.inputs[1].default_value = 0.6
    sun = bpy.data.objects.get("LooksSun") or bpy.data.objects.new(
        "LooksSun", bpy.data.lights.new("LooksSun", 'SUN'))
    if sun.name not in scene.collection.objects:
        scene.collection.objects.link(sun)
    sun.data.energy = 3.0
    sun.rotation_euler = (math.radians(50), math.radians(10), math.radians(30))
    mat = bpy.data.materials.get("LooksClay") or bpy.data.materials.new("LooksClay")
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes.get("Principled BSDF")
    if bsdf is not None:
        bsdf.inputs["Base Color"].default_value = (0.75, 0.62, 0.55, 1.0)
        bsdf.inputs["Roughness"].default_value = 0.55
    res.data.materials.clear()
    res.data.materials.append(mat)
    for p in res.data.polygons:
        p.use_smooth = True
    if frames is None:
        a, b = scene.frame_start, scene.frame_end
        frames = (a, (a + b) // 2, b)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for f in frames:
        scene.frame_set(int(f))
        _frame_camera(bpy, scene, res, direction)
        path = folder / f"{name}_{int(f):03d}.png"
        scene.render.filepath = str(path)
        bpy.ops.render.render(write_still=True)
        out.append(path)
    return out
