"""Keyframed edit parameters (I over the property) become wrinkle keyframes."""
import math

import bpy
import numpy as np
import pytest

from tests.addon.helpers import ctx, designed, grid_object, painted_group


def _setup(ext):
    ob = grid_object(ext, n=10)
    designed(ext, ob, frame=1, wavelength=0.2, radius=5.0)
    with ctx(ob):
        bpy.ops.cwf.region_group_from_seed(name="R", seed_face=97, rings=2)
        bpy.ops.cwf.region_add(vertex_group="R", operation='ROTATE', rotate_angle=0.0,
                               interface_width=2)
    return ob


def _core_edit(ext, ob, base, deg, amp_scale=1.0):
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    w = ext.cwf_addon.mesh.bridge.vertex_group_weights(ob, "R")
    region = ext.core.regions.region_from_weights(mesh, w, 0.5, 2)
    return ext.core.edit.edit_keyframe(
        mesh, base.omega, base.amp, base.z,
        [ext.core.edit.RegionEdit(region=region, rotate_deg=deg, amp_scale=amp_scale)])


def _same(got, want):
    np.testing.assert_allclose(got.omega, want.omega, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.amp, want.amp, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.z, want.z, rtol=0, atol=1e-10)


def test_fcurve_keys_are_wrinkle_keyframes(ext):
    ob = _setup(ext)
    r = ob.cwf.regions[0]
    for frame, deg in ((1, 0.0), (40, 90.0), (70, 45.0)):
        r.rotate_angle = math.radians(deg)
        assert r.keyframe_insert("rotate_angle", frame=frame)
    r.amplitude_scale = 0.5
    assert r.keyframe_insert("amplitude_scale", frame=70)
    assert ext.cwf_addon.authoring.regions.param_key_frames(ob) == [1, 40, 70]
    got = ext.cwf_addon.api.collect_wrinkle_keyframes(ob)
    assert [f for f, _ in got] == [1, 40, 70]
    base = ext.cwf_addon.data.storage.get_keyframe_arrays(ob, 0)
    _same(got[0][1], base)                         # the base keyframe keeps its arrays
    # a one-key F-curve is constant: amplitude_scale is 0.5 at every frame
    _same(got[1][1], _core_edit(ext, ob, base, math.degrees(np.float32(math.radians(90))), 0.5))
    _same(got[2][1], _core_edit(ext, ob, base, math.degrees(np.float32(math.radians(45))), 0.5))


def test_stored_edit_keyframe_uses_the_animated_value_at_its_frame(ext):
    ob = _setup(ext)
    r = ob.cwf.regions[0]
    r.rotate_angle = 0.0
    r.keyframe_insert("rotate_angle", frame=1)
    r.rotate_angle = math.radians(80)
    r.keyframe_insert("rotate_angle", frame=60)
    bpy.context.scene.frame_set(1)
    with ctx(ob):
        bpy.ops.cwf.keyframe_add(frame=30, kind='EDIT')
    fc = ext.cwf_addon.authoring.regions.edit_param_fcurves(ob)[(0, "rotate_angle")]
    deg30 = math.degrees(fc.evaluate(30))
    assert 0.0 < deg30 < 80.0                       # Bézier in between
    got = dict(ext.cwf_addon.api.collect_wrinkle_keyframes(ob))
    assert sorted(got) == [1, 30, 60]
    base = ext.cwf_addon.data.storage.get_keyframe_arrays(ob, 0)
    _same(got[30], _core_edit(ext, ob, base, deg30))
    _same(ext.cwf_addon.data.storage.get_keyframe_arrays(ob, 1), got[30])   # stored = collected


def test_without_a_base_keyframe_the_keys_are_ignored_and_edits_refused(ext):
    ob = grid_object(ext)
    painted_group(ob, "R")
    ext.cwf_addon.api.add_region(ob, "R")
    ob.cwf.regions[0].keyframe_insert("rotate_angle", frame=10)
    assert ext.cwf_addon.api.collect_wrinkle_keyframes(ob) == []
    with ctx(ob), pytest.raises(RuntimeError, match="needs a designed or imported keyframe"):
        bpy.ops.cwf.keyframe_add(frame=10, kind='EDIT')


def test_removing_a_region_keeps_its_neighbours_animation(ext):
    ob = _setup(ext)
    auth = ext.cwf_addon.authoring.regions
    painted_group(ob, "S")
    auth.add_region(ob, "S")
    r0, r1 = ob.cwf.regions
    r0.keyframe_insert("rotate_angle", frame=10)
    r1.rotate_angle = 0.7
    r1.keyframe_insert("rotate_angle", frame=20)
    r1.keyframe_insert("amplitude_scale", frame=30)
    assert auth.param_key_frames(ob) == [10, 20, 30]
    with bpy.context.temp_override(object=ob, active_object=ob):
        bpy.ops.cwf.region_remove(index=0)
    assert [r.vertex_group for r in ob.cwf.regions] == ["S"]
    curves = auth.edit_param_fcurves(ob)
    assert sorted(curves) == [(0, "amplitude_scale"), (0, "rotate_angle")]
    assert auth.param_key_frames(ob) == [20, 30]
    assert curves[(0, "rotate_angle")].evaluate(20) == pytest.approx(0.7)


def test_bake_uses_the_fcurve_keys(ext):
    ob = _setup(ext)
    ob.cwf.levels = 1
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 6
    r = ob.cwf.regions[0]
    r.rotate_angle = 0.0
    r.keyframe_insert("rotate_angle", frame=1)
    r.rotate_angle = math.radians(90)
    r.keyframe_insert("rotate_angle", frame=6)
    with bpy.context.temp_override(object=ob, active_object=ob):
        assert bpy.ops.cwf.bake() == {'FINISHED'}
    res = ob.cwf.result
    blocks = res.data.shape_keys.key_blocks
    assert len(blocks) - 1 == 6
    # the last frame is the F-curve key's wrinkle keyframe: the edit at 90°
    got = dict(ext.cwf_addon.api.collect_wrinkle_keyframes(ob))
    assert sorted(got) == [1, 6]
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    up = ext.core.subdivision.Upsampler(mesh, 1)
    want = up(got[6].omega, got[6].amp, got[6].z).wrinkled(ob.cwf.displacement_scale)
    key6 = blocks[ext.cwf_addon.bake.shapekeys.key_name(6)]
    co = np.empty(3 * len(key6.data), dtype=np.float32)
    key6.data.foreach_get("co", co)
    np.testing.assert_allclose(co.reshape(-1, 3), want, atol=1e-6)
