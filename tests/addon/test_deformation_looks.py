"""Keyframes from the deformation with DEFAULT settings on animated scenes built as a user
would (bench/scenes_animated.py): bounded folds, coherent in time, zero keyframes at rest,
refusals that name the frame and change nothing."""
import dataclasses

import bpy
import numpy as np
import pytest

from bench import scenes_animated as scenes
from bench.looks import measure
from tests.addon.helpers import ctx, new_object
from tests.core.fixtures import flat_grid


def _state(ext, ob):
    st = ext.cwf_addon.data.storage
    return ([(k.frame, k.kind) for k in ob.cwf.keyframes],
            [np.concatenate([c.omega, c.amp]) for c in (st.read_arrays(k)
                                                      for k in ob.cwf.keyframes)])


def _same(a, b):
    assert a[0] == b[0] and all(np.array_equal(x, y) for x, y in zip(a[1], b[1], strict=True))


def _kf(ext, ob, frame):
    api = ext.cwf_addon.api
    return api.get_keyframe(ob, api.find_keyframe(ob, frame))


def test_armature_bent_tube_default_bake_is_bounded_and_coherent(ext):
    ob, info = scenes.arm(bpy, n_around=24, n_up=17, frames=(1, 30), subsurf=0, levels=1,
                          wavelength=0.25)
    api = ext.cwf_addon.api
    done = api.keyframes_from_deformation(ob)                  # every setting by default
    assert done.written[0] == 1 and done.written[-1] == 30
    assert done.zero == [1]                                      # the straight arm
    assert done.bounded                                          # the bound took effect
    gaps = np.diff(done.written)
    assert gaps.max() <= 5 and gaps.min() >= 1
    _, res = api.bake_object(ob)
    r = measure(ext, ob, res, info["wavelength"], bpy.context.scene)
    assert r["disp_over_lambda"] <= 0.25
    assert r["jump"] <= 0.5
    assert r["uncompressed"] <= 0.1
    report = ext.operators.deformation._report(done)
    assert "no wrinkles (nothing compressed) at frames 1" in report
    assert "Max Fold Height lowered the folds at frames" in report


def test_a_sheet_at_rest_gives_zero_keyframes_with_the_wrinkled_phase(ext):
    ob, _ = scenes.sheet(bpy, n=13, frames=(1, 24), cloth=False, onset=8)
    api = ext.cwf_addon.api
    done = api.keyframes_from_deformation(ob)
    assert done.zero and done.zero[0] == 1 and max(done.zero) <= 9
    first = next(f for f in done.written if f not in done.zero)
    wrinkled = _kf(ext, ob, first)
    assert wrinkled.amp.max() > 0
    for f in done.zero:
        c = _kf(ext, ob, f)
        assert np.all(c.amp == 0)
        np.testing.assert_array_equal(c.omega, wrinkled.omega)
        np.testing.assert_array_equal(c.z, wrinkled.z)
    _, res = api.bake_object(ob)                  # the bake takes them from frame 1
    rest = np.asarray(res.frames) <= done.zero[-1]
    assert np.all(res.amp[rest] == 0) and res.amp[~rest].max() > 0


def _rect(ext):
    V0, F = flat_grid(8, size=2.0)
    return new_object(ext, V0, F, "Rect"), V0, F


def _shape_key(ob, V, frame_to=11):
    if ob.data.shape_keys is None:
        ob.shape_key_add(name="Basis")
    kb = ob.shape_key_add(name="Target")
    kb.data.foreach_set("co", np.asarray(V, np.float32).ravel())
    kb.value = 0.0
    kb.keyframe_insert("value", frame=1)
    kb.value = 1.0
    kb.keyframe_insert("value", frame=frame_to)
    return kb


def test_refusals_name_the_frame_and_change_nothing(ext):
    ob, V0, F = _rect(ext)
    _shape_key(ob, V0 * [0.9, 1.0, 1.0])
    api = ext.cwf_addon.api
    CWFError = ext.core.errors.CWFError
    api.keyframes_from_deformation(ob, 1, 11, 5, 0.25)
    before = _state(ext, ob)
    cases = (
        (dict(wavelength=1e-9), r"keyframe at frame \d+: the wave turns by .* longer "
                                r"wavelength; nothing was stored"),
        (dict(amplitude_mode='CONSTANT', amplitude=1e30),
         r"amplitude: 1e\+30 is more than the largest amplitude a keyframe can store"),
        (dict(frame_end=1_000_000), r"1,000,000 frames to sample.*shorter frame range"))
    for kw, msg in cases:
        args = dict(frame_start=1, frame_end=11, step=5, wavelength=0.25) | kw
        with pytest.raises(CWFError, match=msg):
            api.keyframes_from_deformation(ob, **args)
        _same(before, _state(ext, ob))
    kb = ob.data.shape_keys.key_blocks["Target"]
    co = np.array([p.co[:] for p in kb.data])
    co[5] = (np.inf, 0.0, 0.0)
    kb.data.foreach_set("co", co.astype(np.float32).ravel())
    with pytest.raises(CWFError, match=r"frame \d+: the deformed base has an invalid "
                                       r"position at vertex 5"):
        api.keyframes_from_deformation(ob, 1, 11, 5, 0.25)
    _same(before, _state(ext, ob))


def test_collapsed_faces_have_no_wrinkle_and_the_panel_shows_the_bound(ext):
    ob, V0, F = _rect(ext)
    V = V0 * [0.85, 1.0, 1.0]
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    tri = mesh.F[40]
    V[tri] = V[tri].mean(axis=0)                               # one face to a point
    _shape_key(ob, V)
    with ctx(ob):
        assert bpy.ops.cwf.keyframes_from_deformation(
            frame_start=11, frame_end=11, wavelength=0.25) == {'FINISHED'}
    c = _kf(ext, ob, 11)
    assert np.all(np.isfinite(c.amp)) and np.all(c.amp[tri] == 0)
    assert 0 < c.amp.max() < 0.2 * 0.25
    from tests.addon.test_authoring_panels import Layout
    log = []
    bpy.context.view_layer.objects.active = ob
    bpy.types.CWF_PT_deformation.draw(type("P", (), {"layout": Layout(log)})(), bpy.context)
    assert ("label", "Max Fold Height: 0.2 × wavelength") in log


def test_interpolated_frames_of_generated_keyframes_are_rate_limited(ext):
    """Between two generated keyframes the space-time solve may slide crests fast; the bake
    lowers a there (never ω, z̃ or a keyframe), segment by segment, so a partial range gives
    the frames of the full one (core.temporal_filter, cwf_addon.bake.segments)."""
    ob, _ = scenes.arm(bpy, n_around=24, n_up=17, frames=(1, 30), subsurf=0, levels=1,
                       wavelength=0.25)
    api, seg = ext.cwf_addon.api, ext.cwf_addon.bake.segments
    api.keyframes_from_deformation(ob)
    spec = ext.cwf_addon.bake.spec.gather(ob)
    opts = spec.layers[0].interp_options
    assert opts.rate == ext.core.temporal_filter.AMPLITUDE_RATE
    mesh = ext.core.TriMesh(spec.V, spec.F)
    kfs = list(spec.layers[0].keyframes)
    frames = np.arange(1, 31)

    def run(frames, **over):
        return seg.interpolate_range(mesh, kfs, frames, None, lambda: False,
                                     dataclasses.replace(opts, name=None, **over))
    limited, free = run(frames), run(frames, rate=None)
    keys = {f for f, _ in kfs}
    for f, a, b in zip(frames, limited, free, strict=True):
        np.testing.assert_array_equal(a.omega, b.omega)
        np.testing.assert_array_equal(a.z, b.z)
        assert np.all(a.amp <= b.amp)
        if f in keys:
            np.testing.assert_array_equal(a.amp, b.amp)

    def steps(seq):                  # |Δ(a·z̃)| per frame step, × the largest amplitude
        A = max(float(c.amp.max()) for _, c in kfs)
        return np.array([np.abs(x.amp * x.z - y.amp * y.z).max() / A
                         for x, y in zip(seq[1:], seq[:-1])])
    r = ext.core.temporal_filter.AMPLITUDE_RATE
    got, before = steps(limited), steps(free)
    assert before.max() > r and got.max() < before.max()        # a slide, now slower
    both_free = np.array([f not in keys and f - 1 not in keys for f in frames[1:]])
    assert both_free.any() and np.all(got[both_free] <= r * (1 + 1e-6))
    part = run(np.arange(12, 21))                                # a partial bake: same frames
    for a, b in zip(part, limited[11:20], strict=True):
        np.testing.assert_array_equal(a.amp, b.amp)
    # hand-made layers are not limited
    ob.cwf.layer.keyframes[0].kind = 'IMPORTED'
    for k in ob.cwf.layer.keyframes:
        k.kind = 'IMPORTED'
    assert ext.cwf_addon.bake.spec.gather(ob).layers[0].interp_options.rate is None
