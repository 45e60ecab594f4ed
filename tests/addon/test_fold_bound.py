"""Max Fold Height protects hand-made keyframes: a designed or edited keyframe whose amplitude
is too large for its wavelength is bounded (a ≤ c·λ), a sensible one is kept bit for bit, the
operator says so, and the bake's quality report counts the bounded regions."""
import bpy
import numpy as np

from tests.addon.helpers import ctx, grid_object, painted_group

LAM = 0.2


def _api(ext):
    return ext.cwf_addon.api


def _sheet(ext, amplitude, name="Sheet"):
    """A 24 × 24 unit grid with one source of wavelength LAM and ``amplitude``."""
    ob = grid_object(ext, n=24, name=name)
    _api(ext).add_source(ob, (0.5, 0.5, 0.0), (1, 0, 0), wavelength=LAM, amplitude=amplitude,
                         radius=5.0)
    return ob


def _ratio(ext, ob, cwf):
    """Largest a_v / (c·λ_v) over the vertices, λ_v = 2π/|ω_v| (core.amplitude_bound)."""
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    lam = ext.core.amplitude_bound.wavelength_from_omega(mesh, cwf.omega)
    c = ob.cwf.layer.max_fold_height
    return float(np.max(cwf.amp / (c * lam)))


def _stored(ext, ob, i=0):
    return ext.cwf_addon.data.storage.get_keyframe_arrays(ob, ob.cwf.layer.keyframes[i])


def test_a_too_tall_designed_keyframe_is_bounded_and_the_operator_says_so(ext):
    ob = _sheet(ext, amplitude=LAM)                         # a fold as tall as its wavelength
    assert abs(ob.cwf.layer.max_fold_height - ext.core.amplitude_bound.MAX_FOLD_HEIGHT) < 1e-7
    with ctx(ob):
        assert bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED') == {'FINISHED'}
    item = ob.cwf.layer.keyframes[0]
    cwf = _stored(ext, ob)
    assert _ratio(ext, ob, cwf) < 1.0 + 1e-6                # a ≤ c·λ everywhere
    assert cwf.amp.max() > 0.5 * ob.cwf.layer.max_fold_height * LAM   # still a wrinkle
    assert item.bound_vertices > 0 and item.bound_regions >= 1
    text = _api(ext).bound_text(item)
    assert "Max Fold Height lowered" in text and str(item.bound_vertices) in text

    ob.cwf.layer.max_fold_height = 0.0                      # 0: no limit
    _api(ext).add_keyframe(ob, 2, kind='DESIGNED')
    free = _stored(ext, ob, 1)
    assert ob.cwf.layer.keyframes[1].bound_vertices == 0
    assert free.amp.max() > 2.0 * cwf.amp.max()
    np.testing.assert_array_equal(free.omega, cwf.omega)    # only the amplitude changes
    np.testing.assert_array_equal(free.z, cwf.z)


def test_a_sensible_amplitude_is_kept_bit_for_bit(ext):
    ob = _sheet(ext, amplitude=0.004)                       # 0.02 λ: far below the bound
    api = _api(ext)
    api.add_keyframe(ob, 1, kind='DESIGNED')
    ob.cwf.layer.max_fold_height = 0.0
    api.add_keyframe(ob, 2, kind='DESIGNED')
    a, b = _stored(ext, ob, 0), _stored(ext, ob, 1)
    np.testing.assert_array_equal(a.amp, b.amp)
    assert ob.cwf.layer.keyframes[0].bound_vertices == 0
    assert api.bound_text(ob.cwf.layer.keyframes[0]) == ""


def test_an_edit_that_scales_the_amplitude_too_far_is_bounded_in_the_bake(ext):
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 3
    ob = _sheet(ext, amplitude=0.008)                       # 0.04 λ; × 10 in the region: 0.4 λ
    ob.cwf.levels = 1
    api = _api(ext)
    api.add_keyframe(ob, 1, kind='DESIGNED')
    painted_group(ob, "Left")
    ext.cwf_addon.authoring.regions.add_region(ob, "Left", operation='NONE',
                                               amplitude_scale=10.0, interface_width=1)
    api.add_keyframe(ob, 3, kind='EDIT')
    item = ob.cwf.layer.keyframes[1]
    assert item.kind == 'EDIT' and item.bound_vertices > 0
    edited = dict(ext.cwf_addon.authoring.keyframes.collect_wrinkle_keyframes(ob))[3]
    assert _ratio(ext, ob, edited) < 1.0 + 1e-6             # the bake's edit is bounded too
    q = api.bake_object(ob).report.quality
    assert q.bound_keyframes == 1 and q.bound_frame == 3
    assert (q.bound_regions, q.bound_vertices) == (item.bound_regions, item.bound_vertices)
    assert "fold-height bound in 1 keyframe(s)" in q.line()
    assert q.amplitude_wavelength <= ob.cwf.layer.max_fold_height * 1.05

    ob.cwf.layer.max_fold_height = 0.0                      # unbounded: taller, not reported
    api.record_edit_values(ob, 1)
    q = api.bake_object(ob).report.quality
    assert q.bound_keyframes == 0 and "fold-height" not in q.line()
    assert q.amplitude_wavelength > 1.5 * 0.2
