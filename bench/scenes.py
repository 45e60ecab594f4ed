"""Artist scenes built through ``bpy.ops.cwf.*`` only, as a user would (issues 12, 13).

``sleeve(bpy, nu=48, nv=33)`` makes the fast-iteration issue's scene: an open cylinder of
nu × nv vertices (quads, 1,584 vertices at 48 × 33), twisted by an animated Simple Deform,
two sources, two soft-painted regions, wrinkle keyframes at frames 1 (designed), 40, 80 and
120 (region edits with keyed angle / frequency / amplitude), 120 frames, levels 2.

Only the README's operators and the region item's documented properties are used, so the
scene stays valid across refactors of the add-on's internals.
"""
from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
EXT_ID = "complex_wrinkle_fields"


def enable_extension(workdir, repo="cwf_bench"):
    """Import bpy with user resources in ``workdir`` and enable this source tree as the
    extension ``bl_ext.<repo>.complex_wrinkle_fields`` (the recipe of tests/addon); returns
    (bpy, the extension's root module)."""
    os.environ.setdefault("BLENDER_USER_RESOURCES", str(Path(workdir) / "user"))
    import bpy
    import addon_utils   # importable only after bpy
    repo_dir = Path(workdir) / "repo"
    repo_dir.mkdir(parents=True, exist_ok=True)
    link = repo_dir / EXT_ID
    if not link.exists():
        link.symlink_to(ROOT, target_is_directory=True)
    repos = bpy.context.preferences.extensions.repos
    if repo not in [r.module for r in repos]:
        repos.new(name=repo, module=repo, custom_directory=str(repo_dir), source='USER')
    module = f"bl_ext.{repo}.{EXT_ID}"
    addon_utils.enable(module, default_set=True, handle_error=_raise)
    return bpy, sys.modules[module]


def _raise(err):
    raise err


def cylinder_arrays(nu=48, nv=33, radius=1.0, height=3.0):
    """Open cylinder: V (nu·nv, 3) float64, quads (nu·(nv−1), 4) int64 around the z axis."""
    th = 2 * np.pi * np.arange(nu) / nu
    zz = np.linspace(-height / 2, height / 2, nv)
    T, Z = np.meshgrid(th, zz, indexing="xy")                    # (nv, nu)
    V = np.stack([radius * np.cos(T), radius * np.sin(T), Z], -1).reshape(-1, 3)
    i = np.arange(nu)
    j = np.arange(nv - 1)[:, None]
    a = j * nu + i
    b = j * nu + (i + 1) % nu
    Q = np.stack([a, b, b + nu, a + nu], -1).reshape(-1, 4)
    return V, Q.astype(np.int64)


def mesh_object(bpy, name, V, P):
    """A mesh object from vertices (n, 3) and polygons (m, k), linked to the scene."""
    me = bpy.data.meshes.new(name)
    me.from_pydata([tuple(map(float, v)) for v in V], [], [tuple(map(int, p)) for p in P])
    me.update()
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    return ob


def soft_group(ob, name, center, radius):
    """Vertex group with a smooth fall-off weight 1 − (d / radius)² around ``center``."""
    V = np.array([v.co[:] for v in ob.data.vertices])
    d = np.linalg.norm(V - np.asarray(center, dtype=np.float64), axis=1)
    w = np.clip(1.0 - (d / radius) ** 2, 0.0, 1.0)
    vg = ob.vertex_groups.new(name=name)
    for i in np.flatnonzero(w > 0):
        vg.add([int(i)], float(min(1.0, 1.6 * w[i])), 'REPLACE')
    return vg


def sleeve(bpy, nu=48, nv=33, frame_end=120, levels=2, twist=True):
    """Build the sleeve scene in the current (empty) file and return its object."""
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, frame_end
    V, Q = cylinder_arrays(nu, nv)
    ob = mesh_object(bpy, "Sleeve", V, Q)
    ob.cwf.levels = levels
    if twist:
        mod = ob.modifiers.new("Twist", 'SIMPLE_DEFORM')
        mod.deform_method = 'TWIST'
        mod.deform_axis = 'Z'
        for f, ang in ((1, 0.0), (frame_end, math.radians(60))):
            mod.angle = ang
            mod.keyframe_insert("angle", frame=f)
    k = [frame_end * i // 3 for i in range(1, 4)]                # 40, 80, 120
    with bpy.context.temp_override(object=ob, active_object=ob):
        bpy.ops.cwf.source_add(location=(1, 0, -0.6), direction=(0, 0, 1), wavelength=0.3,
                               amplitude=0.03, radius=3.0)
        bpy.ops.cwf.source_add(location=(-1, 0, 0.6), direction=(0, 1, 1), wavelength=0.25,
                               amplitude=0.02, radius=3.0)
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
        soft_group(ob, "Elbow", (1, 0, 0.3), 1.0)
        soft_group(ob, "Cuff", (-0.3, -1, -1.0), 0.9)
        bpy.ops.cwf.region_add(vertex_group="Elbow", operation='ROTATE',
                               rotate_angle=math.radians(45), interface_width=2)
        bpy.ops.cwf.region_add(vertex_group="Cuff", operation='ENLARGE',
                               frequency_scale=1.0, interface_width=2)
    elbow, cuff = ob.cwf.regions[0], ob.cwf.regions[1]
    for f, ang, fs, am in ((k[0], 45, 1.0, 1.0), (k[1], 90, 1.5, 1.3), (k[2], 90, 2.0, 0.6)):
        elbow.rotate_angle = math.radians(ang)
        elbow.keyframe_insert("rotate_angle", frame=f)
        cuff.frequency_scale = fs
        cuff.keyframe_insert("frequency_scale", frame=f)
        cuff.amplitude_scale = am
        cuff.keyframe_insert("amplitude_scale", frame=f)
    with bpy.context.temp_override(object=ob, active_object=ob):
        for f in k:
            bpy.ops.cwf.keyframe_add(frame=f, kind='EDIT')
    return ob
