"""Layers that sum well: a layer's strength keyframed or driven (read per baked frame), and a
layer that follows the amplitude of the layer below."""
import bpy
import numpy as np
import pytest

from tests.addon.helpers import new_object, plane_wave
from tests.core.fixtures import flat_grid


def _sheet(ext, frames=(1, 5)):
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = frames[0], frames[-1]
    ob = new_object(ext, *flat_grid(8), name="Sheet")
    ob.cwf.levels = 1
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    api = ext.cwf_addon.api
    api.ensure_layer(ob)
    for i, f in enumerate(frames):
        api.add_keyframe(ob, f, plane_wave(ext, mesh, (20.0, 2.0 * i, 0), amp=0.01))
    return ob, mesh


def _displacement(res):
    return res.positions.astype(np.float64) - res.Vf.astype(np.float64)[None]


def test_a_keyframed_strength_is_read_per_frame(ext):
    ob, _ = _sheet(ext)
    api = ext.cwf_addon.api
    _, ref = api.bake_object(ob)                                   # strength 1
    layer = ob.cwf.layers[0]
    layer.displacement_scale = 0.0
    ob.keyframe_insert('cwf.layers[0].displacement_scale', frame=1)
    layer.displacement_scale = 2.0
    ob.keyframe_insert('cwf.layers[0].displacement_scale', frame=5)
    fc = next(fc for fc in ext.cwf_addon.bake.fcurves.id_fcurve_owners(ob)
              if fc[1].data_path == 'cwf.layers[0].displacement_scale')[1]
    want = np.array([fc.evaluate(f) for f in range(1, 6)])
    assert want[0] == 0.0 and want[-1] == 2.0 and 0 < want[2] < 2
    _, res = api.bake_object(ob)
    got, base = _displacement(res), _displacement(ref)
    for i in range(5):
        np.testing.assert_allclose(got[i], want[i] * base[i], rtol=0, atol=2e-7)
    assert np.all(got[0] == 0.0)


def test_a_driven_strength_follows_a_custom_property_and_the_frame(ext):
    ob, _ = _sheet(ext)
    api = ext.cwf_addon.api
    _, ref = api.bake_object(ob)
    ob["strength"] = 0.5
    fcd = ob.cwf.layers[0].driver_add("displacement_scale")
    drv = fcd.driver
    drv.type = 'SCRIPTED'
    var = drv.variables.new()
    var.name = "s"
    var.type = 'SINGLE_PROP'
    var.targets[0].id = ob
    var.targets[0].data_path = '["strength"]'
    drv.expression = "s * frame"
    _, res = api.bake_object(ob)
    got, base = _displacement(res), _displacement(ref)
    for i, f in enumerate(range(1, 6)):
        np.testing.assert_allclose(got[i], 0.5 * f * base[i], rtol=0, atol=5e-7)
    assert bpy.context.scene.frame_current == 1                  # the frame is restored


def test_a_driven_strength_out_of_range_names_the_frame(ext):
    ob, _ = _sheet(ext)
    fcd = ob.cwf.layers[0].driver_add("displacement_scale")
    fcd.driver.type = 'SCRIPTED'
    fcd.driver.expression = "1e9 if frame > 3 else 1"
    with pytest.raises(ext.core.CWFError, match="at frame 4"):
        ext.cwf_addon.api.bake_object(ob)
    assert ob.cwf.result is None


def test_follow_layer_below_puts_the_fine_wrinkles_where_the_broad_ones_are(ext):
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 1
    ob = new_object(ext, *flat_grid(8), name="Sheet")
    ob.cwf.levels = 1
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    api = ext.cwf_addon.api
    api.ensure_layer(ob)
    broad = plane_wave(ext, mesh, (8.0, 0, 0), amp=0.01)
    ramp = ext.core.cwf.CWF(broad.omega, 0.02 * np.clip(mesh.V[:, 1] - 0.5, 0, None),
                            broad.z)                              # 0 on the lower half
    api.add_keyframe(ob, 1, ramp)
    api.add_layer(ob, "Fine")
    api.add_keyframe(ob, 1, plane_wave(ext, mesh, (0, 40.0, 0), amp=0.004))
    _, free = api.bake_object(ob)
    ob.cwf.layers[1].follow_below = True
    _, follow = api.bake_object(ob)
    d_free, d_follow = _displacement(free)[0], _displacement(follow)[0]
    low = follow.Vf[:, 1] < 0.45                                  # no broad wrinkle there
    assert np.abs(d_free[low]).max() > 0.003
    assert np.abs(d_follow[low]).max() == 0.0
    top = follow.Vf[:, 1] > 0.95
    assert np.abs(d_follow[top]).max() > 0.5 * np.abs(d_free[top]).max()


def test_the_preview_follows_the_layer_below_too(ext):
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 1
    ob = new_object(ext, *flat_grid(8), name="Sheet")
    ob.cwf.levels = 1
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    api = ext.cwf_addon.api
    api.ensure_layer(ob)
    broad = plane_wave(ext, mesh, (8.0, 0, 0), amp=0.01)
    api.add_keyframe(ob, 1, ext.core.cwf.CWF(
        broad.omega, 0.02 * np.clip(mesh.V[:, 1] - 0.5, 0, None), broad.z))
    api.add_layer(ob, "Fine")
    api.add_keyframe(ob, 1, plane_wave(ext, mesh, (0, 40.0, 0), amp=0.004))
    ob.cwf.layers[1].follow_below = True
    pv = api.update_preview(ob)
    P = np.empty(3 * len(pv.data.vertices), np.float32)
    pv.data.vertices.foreach_get("co", P)
    _, res = api.bake_object(ob)
    low = res.Vf[:, 1] < 0.45
    np.testing.assert_array_equal(P.reshape(-1, 3)[low], res.Vf[low])   # nothing moves there
    np.testing.assert_allclose(P.reshape(-1, 3), res.positions[0], atol=1e-6)
