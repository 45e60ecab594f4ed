"""An artist's first hour and profiles in the add-on: recorded
edit keyframes, cost control before the work, the base after a bake, tooltips, profiles."""
import math

import numpy as np
import pytest

import bpy

from tests.addon.helpers import (ctx, data_snapshot, designed, grid_object,  # noqa: E402
                                 plane_wave, sphere_object)


def _edit_setup(ext):
    ob, _ = sphere_object(ext, level=2)
    designed(ext, ob, frame=1, wavelength=0.3, location=(0, 0, 1), radius=6.0)
    with ctx(ob):
        bpy.ops.cwf.region_group_from_seed(name="R", seed_face=0, rings=2)
        bpy.ops.cwf.region_add(vertex_group="R", rotate_angle=0.0, interface_width=1)
    return ob


def _edit(ext, ob, frame, angle):
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    base = ext.cwf_addon.data.storage.get_keyframe_arrays(ob, 0)
    vals = [{"rotate_angle": float(angle), "frequency_scale": 1.0, "amplitude_scale": 1.0}]
    return ext.cwf_addon.authoring.keyframes.edit_keyframe(ob, mesh, base, frame, values=vals)


# ---------------------------------------------------------------- keyframes keep their values
def test_slider_sequence_bakes_each_edit_keyframe_at_its_own_angle(ext):
    ob = _edit_setup(ext)
    r = ob.cwf.regions[0]
    with ctx(ob):
        r.rotate_angle = math.radians(45)
        bpy.ops.cwf.keyframe_add(frame=10, kind='EDIT')
        r.rotate_angle = math.radians(90)
        bpy.ops.cwf.keyframe_add(frame=20, kind='EDIT')
    a45 = np.float32(math.radians(45))
    a90 = np.float32(math.radians(90))
    got = dict(ext.cwf_addon.api.collect_wrinkle_keyframes(ob))
    assert sorted(got) == [1, 10, 20]
    for frame, angle in ((10, a45), (20, a90)):
        want = _edit(ext, ob, frame, angle)
        np.testing.assert_array_equal(got[frame].omega, want.omega)
        np.testing.assert_array_equal(got[frame].z, want.z)
    assert not np.allclose(got[10].omega, got[20].omega)
    # a slider moved later does not touch either keyframe
    r.rotate_angle = math.radians(10)
    again = dict(ext.cwf_addon.api.collect_wrinkle_keyframes(ob))
    np.testing.assert_array_equal(again[10].omega, got[10].omega)
    # "Update Edit Keyframe from Regions" re-records the active (frame 20) one only
    with ctx(ob):
        ob.cwf.active_keyframe = 2
        assert bpy.ops.cwf.keyframe_record() == {'FINISHED'}
    rec = dict(ext.cwf_addon.api.collect_wrinkle_keyframes(ob))
    np.testing.assert_array_equal(rec[20].omega, _edit(ext, ob, 20, r.rotate_angle).omega)
    np.testing.assert_array_equal(rec[10].omega, got[10].omega)


def test_keyed_parameter_still_wins_over_the_recorded_value(ext):
    ob = _edit_setup(ext)
    r = ob.cwf.regions[0]
    r.rotate_angle = math.radians(30)
    with ctx(ob):
        bpy.ops.cwf.keyframe_add(frame=10, kind='EDIT')
    for frame, deg in ((1, 0), (10, 60)):          # the artist keys the angle afterwards
        r.rotate_angle = math.radians(deg)
        r.keyframe_insert("rotate_angle", frame=frame)
    got = dict(ext.cwf_addon.api.collect_wrinkle_keyframes(ob))
    fc_value = np.float32(math.radians(60))
    np.testing.assert_allclose(got[10].omega, _edit(ext, ob, 10, fc_value).omega, atol=1e-12)


def test_duplicated_edit_keyframe_keeps_its_values(ext):
    ob = _edit_setup(ext)
    ob.cwf.regions[0].rotate_angle = math.radians(45)
    with ctx(ob):
        bpy.ops.cwf.keyframe_add(frame=10, kind='EDIT')
        bpy.ops.cwf.keyframe_duplicate(index=1, frame=15)
    ob.cwf.regions[0].rotate_angle = 0.0
    item = ob.cwf.keyframes[2]
    assert item.frame == 15 and item.has_edit_values
    assert item.edit_values[0].rotate_angle == pytest.approx(math.radians(45), abs=1e-6)


# ---------------------------------------------------------------- cost control
def _big_grid(ext):
    ob = grid_object(ext, n=100)                    # 101 × 101 = 10 201 vertices
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    api = ext.cwf_addon.api
    api.add_keyframe(ob, 1, plane_wave(ext, mesh, (20, 0, 0)))
    api.add_keyframe(ob, 120, plane_wave(ext, mesh, (0, 20, 0)))
    sc = bpy.context.scene
    sc.frame_start, sc.frame_end = 1, 120
    ob.cwf.levels = 4
    return ob


def _prefs(ext):
    return bpy.context.preferences.addons[ext.__name__].preferences


def test_big_bake_is_refused_within_a_second_with_the_estimate(ext, monkeypatch):
    # "within a second" as a structural check, not a clock: nothing heavy may run before the
    # refusal (no upsampler is built, no interpolation starts)
    def heavy(*a, **k):
        raise AssertionError("heavy work ran before the budget check")
    monkeypatch.setattr(ext.core.subdivision.Upsampler, "__init__", heavy)
    monkeypatch.setattr(ext.core.interpolation, "interpolate_keyframes", heavy)
    ob = _big_grid(ext)
    assert len(ob.data.vertices) == 10201
    prefs = _prefs(ext)
    old = prefs.max_memory
    prefs.max_memory = 8.0
    try:
        before = data_snapshot()
        with ctx(ob), pytest.raises(RuntimeError) as err:
            bpy.ops.cwf.bake()
        msg = str(err.value)
        assert "10201 vertices × 120 frames at 4 levels" in msg
        assert "needs about" in msg and "GB" in msg and "8.0 GB" in msg
        assert "fewer Levels" in msg and "Solve Every N Frames" in msg
        assert "Traceback" not in msg
        assert data_snapshot() == before
        est = ext.cwf_addon.api.estimate_bake(ob, np.arange(1, 121), 4)
        assert est.bytes > 8 * 2**30 and est.n_solved == 120 and est.n_frames == 120
        # each input to the estimate counts: fewer levels and solving every 8th frame fit
        small = ext.cwf_addon.api.estimate_bake(ob, np.arange(1, 121), 2)
        assert small.bytes < est.bytes / 4
        ob.cwf.solve_every = 8
        assert ext.cwf_addon.api.estimate_bake(ob, np.arange(1, 121), 4).n_solved == 16
    finally:
        prefs.max_memory = old


def test_estimate_in_the_panel_and_max_memory_on_the_cli(ext, tmp_path):
    ob = _big_grid(ext)
    text, fits = ext.panels.bake.estimate_text(ob, bpy.context.scene)
    assert text.startswith("Estimate: about ") and "budget" in text
    path = tmp_path / "big.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    before = path.stat().st_mtime_ns
    code = ext.cwf_addon.cli.cli_command(["bake", "--object", "Grid", "--max-memory", "1G"])
    assert code == 2 and path.stat().st_mtime_ns == before
    assert ext.cwf_addon.cli.cli_command(["bake", "--object", "Grid", "--max-memory",
                                          "lots"]) == 2


def test_levels_above_the_maximum_are_refused_not_clamped(ext):
    ob, mesh = sphere_object(ext, level=0)
    ext.cwf_addon.api.add_keyframe(ob, 1, plane_wave(ext, mesh, (3, 0, 0)))
    top = ext.core.budget.MAX_LEVELS
    ob.cwf.levels = top + 2
    assert ob.cwf.levels == top + 2                  # stored as typed, not clamped
    with pytest.raises(ext.core.CWFError, match=f"levels: expected an integer 0 .. {top}, got "
                                                f"{top + 2} .*lower Levels"):
        ext.cwf_addon.api.bake_object(ob, frames=(1, 1))
    with pytest.raises(ext.core.CWFError, match=f"0 .. {top}, got {top + 2}"):
        ext.cwf_addon.api.update_preview(ob)
    assert ob.cwf.result is None and ext.cwf_addon.viewport.preview.find_preview(ob) is None


# ---------------------------------------------------------------- after the bake
def test_bake_hides_the_base_and_clear_bake_restores_it(ext):
    ob, mesh = sphere_object(ext, level=1)
    ext.cwf_addon.api.add_keyframe(ob, 1, plane_wave(ext, mesh, (6, 0, 0)))
    res, _ = ext.cwf_addon.api.bake_object(ob, frames=(1, 2), levels=1)
    assert ob.hide_get() and ob.hide_render and not res.hide_get() and not res.hide_render
    assert ext.cwf_addon.api.is_our_result(res)
    with ctx(ob):
        assert bpy.ops.cwf.bake_clear() == {'FINISHED'}
    assert "Base_wrinkles" not in bpy.data.objects and ob.cwf.result is None
    assert not ob.hide_get() and not ob.hide_render
    # Keep Base Visible; and what the artist hid stays hidden after Clear Bake
    ob.cwf.keep_base_visible = True
    ext.cwf_addon.api.bake_object(ob, frames=(1, 2), levels=1)
    assert not ob.hide_get() and not ob.hide_render
    ob.cwf.keep_base_visible = False
    ob.hide_render = True                            # the artist's own choice
    ext.cwf_addon.api.bake_object(ob, frames=(1, 2), levels=1)
    assert ob.hide_get()
    ext.cwf_addon.api.clear_bake(ob)
    assert not ob.hide_get() and ob.hide_render


def test_clear_bake_never_removes_an_object_that_is_not_ours(ext):
    ob, _ = sphere_object(ext, level=1)
    other, _ = sphere_object(ext, level=0, name="Mine")
    ob.cwf.result = other
    before = data_snapshot()
    with ctx(ob), pytest.raises(RuntimeError, match="'Mine' was not made by a bake"):
        bpy.ops.cwf.bake_clear()
    assert data_snapshot() == before
    assert not ext.cwf_addon.api.is_our_result(other)


# ---------------------------------------------------------------- words
def _rna_props(rna):
    return [p for p in rna.properties if p.identifier not in ("rna_type",)]


def test_every_cwf_property_and_operator_has_a_tooltip(ext):
    missing = []
    groups = [bpy.types.Object.bl_rna.properties["cwf"].fixed_type,
              bpy.types.Scene.bl_rna.properties["cwf"].fixed_type,
              bpy.types.WindowManager.bl_rna.properties["cwf_ui"].fixed_type,
              type(_prefs(ext)).bl_rna]
    seen = set()
    while groups:
        rna = groups.pop()
        if rna.identifier in seen:
            continue
        seen.add(rna.identifier)
        for p in _rna_props(rna):
            if p.identifier in ("name", "bl_idname"):
                continue                                # Blender's own item name / add-on id
            if not p.description.strip():
                missing.append(f"{rna.identifier}.{p.identifier}")
            if p.type in ('POINTER', 'COLLECTION') and p.fixed_type.identifier.startswith("CWF"):
                groups.append(p.fixed_type)
            if p.type == 'ENUM':
                missing += [f"{rna.identifier}.{p.identifier}:{i.identifier}"
                            for i in p.enum_items if not i.description.strip()]
    assert {"CWFObjectSettings", "CWFLayer", "CWFKeyframe", "CWFRegion", "CWFSource",
            "CWFEditValue"} <= seen
    ops = [name for name in dir(bpy.ops.cwf) if not name.startswith("_")]
    assert {"bake", "bake_clear", "keyframe_record", "profile_curve_reset", "layer_add",
            "layer_remove", "layer_move"} <= set(ops)
    for name in ops:
        rna = getattr(bpy.ops.cwf, name).get_rna_type()
        if not rna.description.strip():
            missing.append(f"cwf.{name}")
        missing += [f"cwf.{name}({p.identifier})" for p in _rna_props(rna)
                    if not p.description.strip()]
    assert missing == []
    seed = bpy.ops.cwf.region_group_from_seed.get_rna_type()
    assert "reference" not in seed.description.lower()
    region = ext.cwf_addon.data.props.CWFLayer.bl_rna.properties["regions"]
    assert "reference" not in region.fixed_type.properties["seed_face"].description


# ---------------------------------------------------------------- profiles
def _profile_bake(ext, ob, frames=(1, 3)):
    _, res = ext.cwf_addon.api.bake_object(ob, frames=frames, levels=1)
    return res


def _profile_object(ext):
    ob, mesh = sphere_object(ext, level=1)
    c = plane_wave(ext, mesh, (5, 2, 0), amp=0.03)
    ext.cwf_addon.api.add_keyframe(ob, 1, c)
    ob.cwf.displacement_scale = 1.5
    return ob, mesh, c


def test_sine_and_sharpness_zero_bake_bit_for_bit_as_before(ext):
    ob, mesh, c = _profile_object(ext)
    up = ext.core.subdivision.Upsampler(mesh, 1)
    r = up(c.omega, None, c.amp * c.z)
    before = (r.V + (1.5 * r.z.real)[:, None] * r.N).astype(np.float32)   # Sine: s·Re(z')·n
    sine = _profile_bake(ext, ob)
    assert all(np.array_equal(p, before) for p in sine.positions)
    ob.cwf.profile, ob.cwf.profile_sharpness = 'CREASE', 0.0
    assert np.array_equal(_profile_bake(ext, ob).positions, sine.positions)


def test_preset_and_animated_sharpness_bake_a_times_profile(ext):
    ob, mesh, c = _profile_object(ext)
    Profile = ext.core.profiles.Profile
    up = ext.core.subdivision.Upsampler(mesh, 1)
    r = up(c.omega, None, c.amp * c.z)
    ob.cwf.profile = 'FOLD'
    for frame, k in ((1, 0.0), (3, 1.0)):
        ob.cwf.profile_sharpness = k
        ob.keyframe_insert('cwf.layers[0].profile_sharpness', frame=frame)
    res = _profile_bake(ext, ob)
    a, phi = np.abs(r.z), np.angle(r.z)
    for i, frame in enumerate((1, 2, 3)):
        k = ext.cwf_addon.data.profile.sharpness_at(ob, [frame])[0]
        h = a * Profile("FOLD", float(k))(phi)
        want = r.V + (1.5 * h)[:, None] * r.N
        assert np.max(np.abs(res.positions[i] - want)) < 2e-7, frame
    assert np.array_equal(res.positions[0], r.wrinkled(1.5).astype(np.float32))  # k = 0
    assert not np.allclose(res.positions[2], res.positions[0], atol=1e-4)
    ob.cwf.profile = 'CUSTOM'
    assert ob.cwf.profile_curve is not None and ob.cwf.profile_curve.use_fake_user
    y = ext.cwf_addon.data.profile.custom_samples(ob.cwf)
    assert y.shape == (64,) and y[0] == pytest.approx(1.0) and y[32] == pytest.approx(-1.0)
    assert np.max(np.abs(y - np.cos(2 * np.pi * np.arange(64) / 64))) < 0.1
    res = _profile_bake(ext, ob, frames=(1, 1))
    want = r.wrinkled(1.5, Profile.custom(y)).astype(np.float32)
    assert np.max(np.abs(res.positions[0] - want)) < 1e-7


def test_under_resolved_sharp_profile_warns_in_the_panel(ext):
    ob, mesh = sphere_object(ext, level=1)
    ext.cwf_addon.api.add_keyframe(ob, 1, plane_wave(ext, mesh, (25, 0, 0), amp=0.03))
    ob.cwf.profile, ob.cwf.profile_sharpness = 'CREASE', 1.0
    ext.cwf_addon.api.bake_object(ob, frames=(1, 1), levels=0)
    assert "wavelength" in (ext.cwf_addon.data.profile.last_warning(ob) or "")
    ob.cwf.profile = 'SINE'
    ext.cwf_addon.api.bake_object(ob, frames=(1, 1), levels=0)
    assert ext.cwf_addon.data.profile.last_warning(ob) is None


def test_rebake_of_a_hidden_deforming_base_follows_its_animation(ext):
    """The base hidden by the first bake is still evaluated per frame by the second."""
    ob, mesh = sphere_object(ext, level=1)
    ext.cwf_addon.api.add_keyframe(ob, 1, plane_wave(ext, mesh, (6, 0, 0)))
    ob.shape_key_add(name="Basis")
    sk = ob.shape_key_add(name="Squash", from_mix=False)
    co = np.asarray(mesh.V) * np.array([1.0, 1.0, 0.5])
    sk.data.foreach_set("co", co.astype(np.float32).ravel())
    for frame, v in ((1, 0.0), (3, 1.0)):
        sk.value = v
        sk.keyframe_insert("value", frame=frame)
    _, first = ext.cwf_addon.api.bake_object(ob, frames=(1, 3), levels=1)
    assert ob.hide_get()
    _, second = ext.cwf_addon.api.bake_object(ob, frames=(1, 3), levels=1)
    assert np.array_equal(first.positions, second.positions)
    assert np.max(np.abs(first.positions[2] - first.positions[0])) > 0.1
