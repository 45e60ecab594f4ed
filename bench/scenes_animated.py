"""Animated scenes for wrinkles generated from the deformation, built with bpy as a user
would (mesh, armature, cloth, text), sizes as parameters so that tests and the gallery can
build small versions.

* :func:`arm`     an open tube bent at the elbow by a two-bone armature (hand-painted smooth
                  weights, or Blender's automatic weights), Subdivision Surface on top;
* :func:`sheet`   a square sheet falling onto a sphere: Blender cloth (point cache, baked
                  headless) or, ``cloth=False``, an animated shape key with a contact-like
                  onset (at rest for the first frames, then gathered around the sphere);
* :func:`islands` a text converted to mesh (n-gons) joined with primitives, simply
                  subdivided, the right half squashed by an animated 3-point lattice (the
                  left half never compresses).

Each returns (object, info dict): ``wavelength`` set on the object, ``frames`` (start, end).
"""
from __future__ import annotations

import math

import numpy as np

from .scenes import mesh_object


def tube_arrays(n_around=32, n_up=31, radius=0.35, length=2.8):
    """Open tube along +z from 0 to ``length``: V (n_around·n_up, 3), quads."""
    th = 2 * np.pi * np.arange(n_around) / n_around
    zz = np.linspace(0.0, length, n_up)
    T, Z = np.meshgrid(th, zz, indexing="xy")
    V = np.stack([radius * np.cos(T), radius * np.sin(T), Z], -1).reshape(-1, 3)
    i = np.arange(n_around)
    j = np.arange(n_up - 1)[:, None]
    a = j * n_around + i
    b = j * n_around + (i + 1) % n_around
    return V, np.stack([a, b, b + n_around, a + n_around], -1).reshape(-1, 4).astype(np.int64)


def _keyed_rotation(rig, bone, frames_angles):
    pb = rig.pose.bones[bone]
    pb.rotation_mode = 'XYZ'
    for f, a in frames_angles:
        pb.rotation_euler = (a, 0.0, 0.0)
        pb.keyframe_insert("rotation_euler", frame=f)
    for fc in _fcurves(rig):
        for kp in fc.keyframe_points:
            kp.interpolation = 'BEZIER'


def _fcurves(ob):
    ad = ob.animation_data
    act = ad.action if ad else None
    if act is None:
        return []
    if hasattr(act, "fcurves"):
        return list(act.fcurves)
    out = []                                           # layered actions (Blender 4.4+)
    for layer in act.layers:
        for strip in layer.strips:
            for bag in strip.channelbags:
                out += list(bag.fcurves)
    return out


def arm(bpy, n_around=32, n_up=31, radius=0.35, length=2.8, frames=(1, 70), angle=110.0,
        weights='HAND', subsurf=1, wavelength=0.2, levels=1):
    """Tube arm bent at its middle from 0° to ``angle`` over ``frames`` (returns ob, info)."""
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = frames
    V, Q = tube_arrays(n_around, n_up, radius, length)
    ob = mesh_object(bpy, "Arm", V, Q)
    amt = bpy.data.armatures.new("ArmRig")
    rig = bpy.data.objects.new("ArmRig", amt)
    scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode='EDIT')
    lower = amt.edit_bones.new("upper_arm")
    lower.head, lower.tail = (0, 0, 0), (0, 0, length / 2)
    fore = amt.edit_bones.new("forearm")
    fore.head, fore.tail = (0, 0, length / 2), (0, 0, length)
    fore.parent, fore.use_connect = lower, True
    bpy.ops.object.mode_set(mode='OBJECT')
    done = False
    if weights == 'AUTO':
        for o in bpy.context.view_layer.objects:
            o.select_set(False)
        ob.select_set(True)
        rig.select_set(True)
        bpy.context.view_layer.objects.active = rig
        try:
            bpy.ops.object.parent_set(type='ARMATURE_AUTO')
            done = len(ob.vertex_groups) == 2
        except RuntimeError:
            done = False
    if not done:
        w = np.clip((V[:, 2] - (length / 2 - 0.35)) / 0.7, 0, 1)
        w = w * w * (3 - 2 * w)
        for name, ww in (("upper_arm", 1 - w), ("forearm", w)):
            vg = ob.vertex_groups.get(name) or ob.vertex_groups.new(name=name)
            for value in np.unique(ww[ww > 0]):
                vg.add(np.flatnonzero(ww == value).tolist(), float(value), 'REPLACE')
        if not any(m.type == 'ARMATURE' for m in ob.modifiers):
            ob.modifiers.new("Armature", 'ARMATURE').object = rig
    if subsurf:
        sub = ob.modifiers.new("Subdivision", 'SUBSURF')
        sub.levels = sub.render_levels = subsurf
    _keyed_rotation(rig, "forearm", ((frames[0], 0.0), (frames[1], math.radians(angle))))
    bpy.context.view_layer.objects.active = ob
    ob.cwf.wavelength = wavelength
    ob.cwf.levels = levels
    return ob, {"wavelength": wavelength, "frames": frames, "weights": 'AUTO' if done else 'HAND'}


def _grid(n, size):
    x = np.linspace(-size / 2, size / 2, n)
    X, Y = np.meshgrid(x, x, indexing="xy")
    V = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], 1)
    idx = np.arange(n * n).reshape(n, n)
    Q = np.stack([idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]], -1).reshape(-1, 4)
    return V, Q


def _drape(V, t, r=0.5, contact=0.45):
    """Shape-key drape at time t in [0, 1]: inside ``contact``·r of the centre the sheet
    rests (the top of the ball); beyond, material at distance u past it turns down by an
    angle t·min(u/r, π/2) and its radial distance shrinks by up to 25 %, so the rim gathers
    (hoop compression) while the top stays unstrained."""
    d = np.linalg.norm(V[:, :2], axis=1)
    c = contact * r
    u = np.clip(d - c, 0.0, None)
    ang = t * np.minimum(u / r, np.pi / 2)
    gather = 1.0 - 0.25 * t * u / max(u.max(), 1e-12)
    rr = c + u * gather * np.cos(ang)
    z = -u * gather * np.sin(ang)
    rad = np.where(d > 0, d, 1.0)
    return np.stack([np.where(d > c, V[:, 0] / rad * rr, V[:, 0]),
                     np.where(d > c, V[:, 1] / rad * rr, V[:, 1]), z], 1)


def sheet(bpy, n=49, size=2.0, frames=(1, 60), cloth=True, wavelength=0.2, levels=1,
          sphere_radius=0.5, drop=0.4, onset=10):
    """A square n × n sheet above a sphere; cloth falling onto it (baked point cache), or an
    animated shape key (rest until ``onset``, then draped). Returns (ob, info)."""
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = frames
    V, Q = _grid(n, size)
    ob = mesh_object(bpy, "Sheet", V, Q)
    info = {"wavelength": wavelength, "frames": frames, "cloth": bool(cloth)}
    if cloth:
        ob.location = (0, 0, sphere_radius + drop)
        bpy.ops.mesh.primitive_uv_sphere_add(radius=sphere_radius, segments=32, ring_count=16,
                                             location=(0, 0, 0))
        ball = bpy.context.object
        ball.name = "Ball"
        ball.modifiers.new("Collision", 'COLLISION')
        cm = ob.modifiers.new("Cloth", 'CLOTH')
        cm.settings.quality = 5
        cm.collision_settings.distance_min = 0.01
        cm.point_cache.frame_start, cm.point_cache.frame_end = frames
        bpy.context.view_layer.objects.active = ob
        for f in range(frames[0], frames[1] + 1):    # fill the point cache in order
            scene.frame_set(f)
        scene.frame_set(frames[0])
    else:
        ob.shape_key_add(name="Basis")
        kb = ob.shape_key_add(name="Drape")
        kb.data.foreach_set("co", _drape(V, 1.0, sphere_radius).astype(np.float32).ravel())
        kb.value = 0.0
        kb.keyframe_insert("value", frame=frames[0] + onset)
        kb.value = 1.0
        kb.keyframe_insert("value", frame=frames[1])
    bpy.context.view_layer.objects.active = ob
    ob.cwf.wavelength = wavelength
    ob.cwf.levels = levels
    return ob, info


def islands(bpy, text="WRINKLE", frames=(1, 40), squash=0.75, wavelength=0.25, levels=1,
            primitives=6, subdivide=2):
    """Text converted to mesh joined with primitives; a 3-point lattice squashes the right
    half (of the bounding box) along x from 1 to ``squash`` over ``frames``. Returns
    (ob, info)."""
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = frames
    bpy.ops.object.text_add(location=(-2.0, 0, 0))
    txt = bpy.context.object
    txt.data.body = text
    txt.data.size = 1.0
    bpy.ops.object.convert(target='MESH')
    parts = [bpy.context.object]
    for i in range(primitives):
        x = -2.0 + 0.9 * i
        if i % 3 == 0:
            bpy.ops.mesh.primitive_circle_add(vertices=12 + 6 * i, radius=0.3, fill_type='NGON',
                                              location=(x, -0.8, 0))
        elif i % 3 == 1:
            bpy.ops.mesh.primitive_cylinder_add(vertices=16, radius=0.25, depth=0.2,
                                                location=(x, -0.8, 0))
        else:
            bpy.ops.mesh.primitive_plane_add(size=0.5, location=(x, -0.8, 0))
        parts.append(bpy.context.object)
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    for o in parts:
        o.select_set(True)
    bpy.context.view_layer.objects.active = parts[0]
    bpy.ops.object.join()
    ob = bpy.context.object
    ob.name = "Islands"
    bpy.ops.object.transform_apply(location=True, rotation=True, scale=True)
    lat = bpy.data.lattices.new("Squash")
    lat.points_u, lat.points_v, lat.points_w = 3, 2, 2
    for ax in "uvw":
        setattr(lat, f"interpolation_type_{ax}", 'KEY_LINEAR')
    cage = bpy.data.objects.new("Squash", lat)
    V = np.array([v.co[:] for v in ob.data.vertices])
    lo, hi = V.min(0) - 0.05, V.max(0) + 0.05
    cage.location = ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0)
    cage.scale = (hi[0] - lo[0], hi[1] - lo[1], 1.0)
    scene.collection.objects.link(cage)
    if subdivide:            # the letters' n-gons have edges as long as a stroke
        sub = ob.modifiers.new("Subdivision", 'SUBSURF')
        sub.subdivision_type = 'SIMPLE'
        sub.levels = sub.render_levels = subdivide
    ob.modifiers.new("Lattice", 'LATTICE').object = cage
    # the right-hand lattice points move inward: u ∈ [0, 0.5] (cage space) squashes
    right = [p for p in lat.points if p.co[0] > 0.25]
    cage.shape_key_add(name="Basis")
    kb = cage.shape_key_add(name="Squash")
    for i, p in enumerate(lat.points):
        if p in right:
            kb.data[i].co = (p.co[0] * squash, p.co[1], p.co[2])
    kb.value = 0.0
    kb.keyframe_insert("value", frame=frames[0])
    kb.value = 1.0
    kb.keyframe_insert("value", frame=frames[1])
    bpy.context.view_layer.objects.active = ob
    ob.cwf.wavelength = wavelength
    ob.cwf.levels = levels
    return ob, {"wavelength": wavelength, "frames": frames, "islands": None}
