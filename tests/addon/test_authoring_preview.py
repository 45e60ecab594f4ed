"""Live preview: its geometry is the core's upsampled, displaced keyframe."""
import bpy
import numpy as np

from tests.addon.helpers import ctx, designed, positions, sphere_object


def _core_positions(ext, ob, cwf, levels, scale):
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    up = ext.core.subdivision.Upsampler(mesh, levels)
    r = up(cwf.omega, cwf.amp, cwf.z)
    return r.wrinkled(scale), up


def test_preview_equals_core_output_and_follows_changes(ext):
    ob, _ = sphere_object(ext, level=2)
    ob.cwf.levels = 2
    ob.cwf.displacement_scale = 3.0
    designed(ext, ob, frame=1, wavelength=0.3, location=(0, 0, 1), direction=(1, 0, 0),
             radius=0.8)
    with ctx(ob):
        assert bpy.ops.cwf.preview_toggle(show=True) == {'FINISHED'}
    pv = ext.cwf_addon.viewport.preview.find_preview(ob)
    cwf = ext.cwf_addon.data.storage.get_keyframe_arrays(ob, 0)
    want, up = _core_positions(ext, ob, cwf, 2, 3.0)
    assert len(pv.data.vertices) == up.V.shape[0] == 2562
    got_F = np.empty(3 * len(pv.data.polygons), dtype=np.int32)
    pv.data.polygons.foreach_get("vertices", got_F)
    np.testing.assert_array_equal(got_F.reshape(-1, 3), up.F)
    np.testing.assert_array_equal(positions(pv), want.astype(np.float32))
    assert np.max(np.linalg.norm(want - up.V, axis=1)) > 0.01     # it is displaced
    # editing the arrow re-designs the active designed keyframe, and the preview follows
    ob.cwf.sources[0].wavelength = 0.2
    with ctx(ob):
        bpy.ops.cwf.source_snap()
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    redesigned = ext.cwf_addon.data.storage.get_keyframe_arrays(ob, 0)
    live = ext.cwf_addon.authoring.keyframes.design_keyframe(ob, mesh)
    np.testing.assert_array_equal(redesigned.omega, live.omega)     # what you see is baked
    want2, _ = _core_positions(ext, ob, redesigned, 2, 3.0)
    np.testing.assert_array_equal(positions(pv), want2.astype(np.float32))
    assert not np.allclose(want2, want)
    with ctx(ob):
        bpy.ops.cwf.preview_toggle(show=False)
    assert ext.cwf_addon.viewport.preview.find_preview(ob) is None and not ob.cwf.show_preview


def test_preview_of_an_edit_keyframe_uses_its_recorded_values(ext):
    """The preview shows an Edit keyframe as the bake uses it: with the values recorded
    when it was added (a later region slider does not change it), edited on the keyframe."""
    ob, _ = sphere_object(ext, level=2)
    ob.cwf.levels = 1
    designed(ext, ob, frame=1, wavelength=0.3, location=(0, 0, 1), radius=6.0)
    with ctx(ob):
        bpy.ops.cwf.region_group_from_seed(name="R", seed_face=0, rings=2)
        bpy.ops.cwf.region_add(vertex_group="R", rotate_angle=0.5, interface_width=1)
        bpy.ops.cwf.keyframe_add(frame=20, kind='EDIT')
        bpy.ops.cwf.preview_toggle(show=True)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    base = ext.cwf_addon.data.storage.get_keyframe_arrays(ob, 0)
    kf = ext.cwf_addon.authoring.keyframes

    def expected(angle):
        vals = [{"rotate_angle": float(angle), "frequency_scale": 1.0, "amplitude_scale": 1.0}]
        live = kf.edit_keyframe(ob, mesh, base, 20, values=vals)
        return _core_positions(ext, ob, live, 1, ob.cwf.displacement_scale)[0]

    pv = ext.cwf_addon.viewport.preview.find_preview(ob)
    np.testing.assert_array_equal(positions(pv), expected(0.5).astype(np.float32))
    ob.cwf.regions[0].rotate_angle = 1.2           # slider moved: for keyframes added later
    with ctx(ob):
        bpy.ops.cwf.preview_update()
    np.testing.assert_array_equal(positions(pv), expected(0.5).astype(np.float32))
    rec = ob.cwf.keyframes[1].edit_values[0]
    rec.rotate_angle = 1.2                           # the keyframe's own value
    with ctx(ob):
        bpy.ops.cwf.preview_update()
    np.testing.assert_array_equal(positions(pv), expected(rec.rotate_angle).astype(np.float32))
    assert not np.allclose(expected(rec.rotate_angle), expected(0.5))


def test_arrow_edited_in_the_panel_redesigns_the_active_keyframe(ext):
    """What the UI's depsgraph handler does for an object update (called directly here:
    the handler's UI part is skipped in background mode)."""
    ob, _ = sphere_object(ext, level=2)
    designed(ext, ob, frame=1, wavelength=0.3, location=(0, 0, 1), radius=6.0)
    ui = ext.cwf_addon.data.ui_state
    ui.on_data_replaced()
    assert not ui.object_changed(ob)                  # first sight: remembered only
    before = ext.cwf_addon.data.storage.get_keyframe_arrays(ob, 0).omega
    assert not ui.object_changed(ob)                  # nothing edited
    ob.cwf.sources[0].wavelength = 0.5                # the panel's slider
    assert ui.object_changed(ob)
    after = ext.cwf_addon.data.storage.get_keyframe_arrays(ob, 0).omega
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    np.testing.assert_array_equal(after, ext.cwf_addon.authoring.keyframes.design_keyframe(ob, mesh).omega)
    assert np.abs(after).max() < np.abs(before).max()   # longer wavelength, smaller ω
    ui.on_data_replaced()                             # after undo: not an edit
    ob.cwf.sources[0].wavelength = 0.3
    assert not ui.object_changed(ob)
