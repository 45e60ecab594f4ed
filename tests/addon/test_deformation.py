"""Keyframes from the deformation in Blender: real shape keys, lattices, Simple
Deform and a two-bone armature sampled per frame, analytic expectations, and the
regenerate / atomic-write rules."""
import math

import bpy
import numpy as np
import pytest

from tests.addon.helpers import ctx, markers, new_object, plane_wave
from tests.core.fixtures import cylinder, flat_grid

LAM = 0.25


def _deform(ext):
    return ext.cwf_addon.authoring.deformation


def _keys(ob):
    return [(k.frame, k.kind) for k in ob.cwf.keyframes]


def _state(ext, ob):
    """Everything a refused run must leave alone: keyframes with arrays, markers."""
    st = ext.cwf_addon.data.storage
    return (_keys(ob), [k.uid for k in ob.cwf.keyframes], markers(),
            [np.concatenate([c.omega, c.amp, c.z.real, c.z.imag])
             for c in (st.read_arrays(k) for k in ob.cwf.keyframes)])


def _same_state(a, b):
    assert a[:3] == b[:3]
    assert all(np.array_equal(x, y) for x, y in zip(a[3], b[3], strict=True))


def _evaluated(ext, ob, frame):
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    return _deform(ext).sample_positions(ob, bpy.context.scene, [frame], mesh)[0]


def _shape_key(ob, V, frame_from=1, frame_to=11):
    """A shape key to positions V, its value keyed 0 at ``frame_from`` and 1 at ``frame_to``."""
    if ob.data.shape_keys is None:
        ob.shape_key_add(name="Basis")
    kb = ob.shape_key_add(name="Target")
    kb.data.foreach_set("co", np.asarray(V, np.float32).ravel())
    kb.value = 0.0
    kb.keyframe_insert("value", frame=frame_from)
    kb.value = 1.0
    kb.keyframe_insert("value", frame=frame_to)
    return kb


def _rectangle(ext):
    V0, F = flat_grid(14, size=2.0, jitter=0.25, seed=4)
    return new_object(ext, V0, F, "Rect"), V0, F


def _lattice_squash(ob, factor):
    """A 2×2×2 linear lattice around ``ob`` whose points are scaled by ``factor`` (x, y, z)
    about its centre: an exactly affine deformation."""
    lat = bpy.data.lattices.new("Cage")
    for ax in "uvw":
        setattr(lat, f"points_{ax}", 2)
        setattr(lat, f"interpolation_type_{ax}", 'KEY_LINEAR')
    cage = bpy.data.objects.new("Cage", lat)
    cage.location, cage.scale = (1.0, 1.0, 0.0), (2.4, 2.4, 1.0)
    bpy.context.scene.collection.objects.link(cage)
    for p in lat.points:
        p.co_deform = [c * f for c, f in zip(p.co, factor)]
    mod = ob.modifiers.new("Lattice", 'LATTICE')
    mod.object = cage
    return cage


def _bounded(ext, stretch, lam=LAM):
    """The default amplitude of a uniform stretch of a flat mesh (core.amplitude_bound)."""
    b = ext.core.amplitude_bound
    a = ext.core.wrinkle_amplitude.length_preserving_amplitude(
        b.saturate_stretch(np.array([stretch])), lam, ext.core.deformation.CRITICAL_STRAIN)
    return float(b.soft_min(a, b.MAX_FOLD_HEIGHT * lam)[0])


def _kf(ext, ob, frame):
    api = ext.cwf_addon.api
    return api.get_keyframe(ob, api.find_keyframe(ob, frame))


# ------------------------------------------------------------------ flat rectangle
@pytest.mark.parametrize("how", ["shape_key", "lattice"])
def test_uniform_compression_gives_the_analytic_keyframe(ext, how):
    ob, V0, F = _rectangle(ext)
    if how == "shape_key":
        _shape_key(ob, V0 * [0.9, 1.0, 1.0])
    else:
        _lattice_squash(ob, (0.9, 1.0, 1.0))
    Vd = _evaluated(ext, ob, 11)
    centre = 1.0 if how == "lattice" else 0.0               # lattice scales about its centre
    np.testing.assert_allclose(Vd[:, 0], centre + 0.9 * (V0[:, 0] - centre), atol=1e-6)
    applied = ext.cwf_addon.api.keyframes_from_deformation(ob, 11, 11, 5, LAM)
    assert applied.written == [11] and _keys(ob) == [(11, 'DEFORMATION')]
    c = _kf(ext, ob, 11)
    K = ext.core.fields.vectors_from_omega(ext.core.TriMesh(Vd, F), c.omega)  # deformed
    k = np.linalg.norm(K, axis=1)
    assert np.degrees(np.arccos(np.minimum(np.abs(K[:, 0]) / k, 1.0))).max() < 2.0
    np.testing.assert_allclose(2 * np.pi / k, LAM, rtol=1e-2)
    np.testing.assert_allclose(c.amp, _bounded(ext, 0.9), rtol=2e-2)
    assert markers() == [(f"cwf:Rect:{ob.cwf.keyframes[0].uid}", 11)]


@pytest.mark.parametrize("how", ["stretch", "rigid"])
def test_stretch_or_rigid_motion_gives_no_wrinkles(ext, how):
    ob, V0, F = _rectangle(ext)
    if how == "stretch":
        V = V0 * [1.1, 1.0, 1.0]
    else:
        a = 0.7
        R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
        V = V0 @ R.T + [0.3, -2.0, 1.0]
    _shape_key(ob, V)
    assert np.abs(_evaluated(ext, ob, 11) - V).max() < 1e-5
    # frames 1 and 11 only: the shape key's blend halfway is no rigid motion
    ext.cwf_addon.api.keyframes_from_deformation(ob, 1, 11, 10, LAM, amplitude_mode='CONSTANT',
                                                 amplitude=0.01, adaptive=False)
    assert [f for f, _ in _keys(ob)] == [1, 11]
    for f in (1, 11):
        assert np.all(_kf(ext, ob, f).amp == 0.0)


# ------------------------------------------------------------------ cylinder: twist
def _tube(ext, n_around=32, n_up=20, name="Tube"):
    V0, F = cylinder(n_around, n_up, height=2.0, radius=0.5)
    return new_object(ext, V0, F, name), V0, F


def _twist_hand(ext, angle):
    ob, V0, F = _tube(ext)
    mod = ob.modifiers.new("Twist", 'SIMPLE_DEFORM')
    mod.deform_method, mod.deform_axis, mod.angle = 'TWIST', 'Z', angle
    Vd = _evaluated(ext, ob, 1)
    top = V0[:, 2] > 1.99
    turn = np.angle(np.sum((Vd[top, 0] + 1j * Vd[top, 1]) * (V0[top, 0] - 1j * V0[top, 1])))
    assert abs(abs(turn) - abs(angle)) < 1e-3                 # the modifier twists the tube
    ext.cwf_addon.api.keyframes_from_deformation(ob, 1, 1, 1, 0.2)
    c = _kf(ext, ob, 1)
    K = ext.core.fields.vectors_from_omega(ext.core.TriMesh(V0, F), c.omega)
    k = np.linalg.norm(K, axis=1)
    assert np.all(c.amp > 0) and np.all(k > 0)
    assert np.abs(np.degrees(np.arccos(np.abs(K[:, 2]) / k)) - 45.0).max() < 5.0
    e_theta = np.stack([-V0[:, 1], V0[:, 0], 0 * V0[:, 0]], 1) / 0.5
    return np.sign(np.sum(K * e_theta, 1) * K[:, 2]), np.sign(turn)


def test_simple_deform_twist_gives_45_degree_wrinkles_of_its_handedness(ext):
    hand, turn = _twist_hand(ext, 0.2)
    # the material helix along e_θ + e_z stretches for a positive turn, so the wave vector
    # (across the crests) is along ±(e_θ − e_z); the reversed twist mirrors every vertex
    assert np.all(hand == -turn)
    bpy.ops.wm.read_homefile(use_empty=True)
    mirrored, turn2 = _twist_hand(ext, -0.2)
    assert turn2 == -turn and np.all(mirrored == -hand)


# ------------------------------------------------------------------ cylinder: elbow
def _elbow(ext, ob, V0, angles, width=0.3):
    """A real two-bone armature (lower 0→1, upper 1→2 along z) skinning ``ob`` with explicit
    smooth weights over |z − 1| < width; the upper bone's x rotation keyed per frame
    ``angles = {frame: radians}``."""
    arm = bpy.data.armatures.new("Rig")
    rig = bpy.data.objects.new("Rig", arm)
    bpy.context.scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode='EDIT')
    lower = arm.edit_bones.new("lower")
    lower.head, lower.tail = (0, 0, 0), (0, 0, 1)
    upper = arm.edit_bones.new("upper")
    upper.head, upper.tail = (0, 0, 1), (0, 0, 2)
    upper.parent, upper.use_connect = lower, True
    bpy.ops.object.mode_set(mode='OBJECT')
    w = np.clip((V0[:, 2] - (1 - width)) / (2 * width), 0, 1)
    w = w * w * (3 - 2 * w)
    for name, weights in (("lower", 1 - w), ("upper", w)):
        vg = ob.vertex_groups.new(name=name)
        for value in np.unique(weights[weights > 0]):
            vg.add(np.flatnonzero(weights == value).tolist(), float(value), 'REPLACE')
    ob.modifiers.new("Armature", 'ARMATURE').object = rig
    pb = rig.pose.bones["upper"]
    pb.rotation_mode = 'XYZ'
    for frame, a in angles.items():
        pb.rotation_euler = (a, 0, 0)
        pb.keyframe_insert("rotation_euler", frame=frame)
    return rig


def test_armature_elbow_wrinkles_the_inner_side_only(ext):
    ob, V0, F = _tube(ext)
    _elbow(ext, ob, V0, {1: 0.0, 11: 0.6})
    Vd = _evaluated(ext, ob, 11)
    side = np.sign(Vd[V0[:, 2] > 1.99, 1].mean())            # where the forearm went
    assert side != 0 and np.abs(Vd[V0[:, 2] < 0.6] - V0[V0[:, 2] < 0.6]).max() < 1e-6
    ext.cwf_addon.api.keyframes_from_deformation(ob, 1, 11, 10, 0.2)
    assert np.all(_kf(ext, ob, 1).amp == 0)                   # straight arm: no wrinkles
    a = _kf(ext, ob, 11).amp
    y, band = side * V0[:, 1], np.abs(V0[:, 2] - 1) < 0.2
    assert np.all(a[band & (y > 0.3)] > 0)
    assert np.all(a[band & (y < -1e-9)] == 0)                  # (the neutral line y = 0 aside)
    assert np.all(a[np.abs(V0[:, 2] - 1) > 0.5] == 0)         # rigid parts: none


def test_generated_keyframes_bake_without_jumps(ext):
    """The bending sleeve, a keyframe every 5 frames, baked at Loop ×1: between
    consecutive frames no fine vertex's displacement a·Re z̃ changes by more than the
    amplitude."""
    ob, V0, F = _tube(ext, 24, 16)
    _elbow(ext, ob, V0, {1: 0.15, 21: 0.8})
    for _, fc in ext.cwf_addon.bake.fcurves.id_fcurve_owners(bpy.data.objects["Rig"]):
        for kp in fc.keyframe_points:
            kp.interpolation = 'LINEAR'
    api = ext.cwf_addon.api
    api.keyframes_from_deformation(ob, 1, 21, 5, 0.2, adaptive=False)
    assert _keys(ob) == [(f, 'DEFORMATION') for f in (1, 6, 11, 16, 21)]
    _, res = api.bake_object(ob, frames=(1, 21), levels=1)
    D = res.amp.astype(np.float64) * np.cos(res.phase)
    A = res.amp.max(axis=1)
    assert A.min() > 0
    jump = np.abs(np.diff(D, axis=0)).max(axis=1)
    assert np.all(jump <= np.maximum(A[1:], A[:-1])), (jump / np.maximum(A[1:], A[:-1])).max()


# ------------------------------------------------------------------ editing, re-running
def test_edit_keyframe_after_a_deformation_keyframe_edits_it(ext):
    ob, V0, F = _rectangle(ext)
    _shape_key(ob, V0 * [0.9, 1.0, 1.0])
    api = ext.cwf_addon.api
    api.keyframes_from_deformation(ob, 1, 11, 10, LAM, adaptive=False)
    ext.cwf_addon.mesh.bridge.set_vertex_group(ob, "Left", (V0[:, 0] < 1.0).astype(float))
    api.add_region(ob, "Left", 'ROTATE', math.pi / 2)
    api.add_keyframe(ob, 14, kind='EDIT')
    kfs = api.collect_wrinkle_keyframes(ob)
    assert [f for f, _ in kfs] == [1, 11, 14]
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    base, edit = (ext.core.fields.vectors_from_omega(mesh, c.omega) for c in (kfs[1][1], kfs[2][1]))
    left, right = V0[:, 0] < 0.5, V0[:, 0] > 1.6

    def angle_to(K, axis):
        return np.degrees(np.arccos(np.minimum(np.abs(K[:, axis]) / np.linalg.norm(K, axis=1), 1)))
    assert angle_to(base[left], 0).max() < 2.0
    assert angle_to(edit[left], 1).max() < 5.0                # rotated by 90° in the region
    assert angle_to(edit[right], 0).max() < 5.0               # outside: the deformation's


def test_regenerate_follows_the_animation_and_keeps_other_keyframes(ext):
    ob, V0, F = _rectangle(ext)
    kb = _shape_key(ob, V0 * [0.9, 1.0, 1.0])
    api, st = ext.cwf_addon.api, ext.cwf_addon.data.storage
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    api.add_keyframe(ob, 6, plane_wave(ext, mesh, (0, 9, 0)))          # the artist's
    api.add_keyframe(ob, 30, plane_wave(ext, mesh, (9, 0, 0)))
    applied = api.keyframes_from_deformation(ob, 1, 11, 5, LAM, adaptive=False)
    assert (applied.written, applied.skipped) == ([1, 11], [6])
    assert _keys(ob) == [(1, 'DEFORMATION'), (6, 'IMPORTED'), (11, 'DEFORMATION'),
                         (30, 'IMPORTED')]
    uids = [k.uid for k in ob.cwf.keyframes]
    kept = [st.read_arrays(ob.cwf.keyframes[i]) for i in (1, 3)]
    # the animation changes: 20 % instead of 10 %
    kb.data.foreach_set("co", (V0 * [0.8, 1.0, 1.0]).astype(np.float32).ravel())
    # the analytic amplitude at 11: without the rate limit, which trims the rectangle's
    # ends, where the crests of the sampled frame 6 (10 %) and of 11 are far apart
    applied = api.regenerate_deformation_keyframes(ob, amplitude_rate=0)
    assert applied.written == [1, 11] and applied.removed == []
    assert [k.uid for k in ob.cwf.keyframes] == uids and len(markers()) == 4
    np.testing.assert_allclose(_kf(ext, ob, 11).amp, _bounded(ext, 0.8), rtol=2e-2)
    for i, c in zip((1, 3), kept):
        got = st.read_arrays(ob.cwf.keyframes[i])
        assert np.array_equal(got.omega, c.omega) and np.array_equal(got.z, c.z)
    # a re-run with another step replaces only the DEFORMATION keyframes of its range
    api.keyframes_from_deformation(ob, 1, 11, 2, LAM, adaptive=False)
    assert [f for f, k in _keys(ob) if k == 'DEFORMATION'] == [1, 3, 5, 7, 9, 11]
    applied = api.keyframes_from_deformation(ob, 3, 11, 8, LAM, adaptive=False)
    assert applied.written == [3, 11] and applied.removed == [5, 7, 9]
    assert [f for f, _ in _keys(ob)] == [1, 3, 6, 11, 30]
    assert sorted(f for _, f in markers()) == [1, 3, 6, 11, 30]
    assert len(_deform(ext).stored_runs(ob)) == 2


def test_refusals_change_nothing(ext):
    ob, V0, F = _rectangle(ext)
    _shape_key(ob, V0 * [0.9, 1.0, 1.0])
    api = ext.cwf_addon.api
    CWFError, Cancelled = ext.core.errors.CWFError, ext.core.errors.Cancelled
    with pytest.raises(CWFError, match="has no keyframes generated from the deformation"):
        api.regenerate_deformation_keyframes(ob)
    api.keyframes_from_deformation(ob, 1, 11, 5, LAM)
    before = _state(ext, ob)
    with pytest.raises(Cancelled):
        api.keyframes_from_deformation(ob, 1, 11, 2, LAM, should_cancel=lambda: True)
    _same_state(before, _state(ext, ob))

    def fail_late(fraction, message=""):
        if fraction > 0.5:
            raise CWFError("disk full")
    with pytest.raises(CWFError, match="disk full"):
        api.regenerate_deformation_keyframes(ob, progress=fail_late)
    _same_state(before, _state(ext, ob))
    for kwargs, msg in (
            (dict(vertex_group="nope"), "vertex_group: object 'Rect' has no vertex group "
                                        "named 'nope'"),
            (dict(step=0), "step: expected an integer >= 1, got 0"),
            (dict(frame_end=0), "frame_end: expected >= frame_start 1, got 0"),
            (dict(amplitude_mode='AREA'), "amplitude_mode: expected one of LENGTH, CONSTANT, "
                                          "got 'AREA'"),
            (dict(wavelength=-1.0), r"wavelength: expected a finite number > 0, got -1.0")):
        args = dict(frame_start=1, frame_end=11, step=5, wavelength=LAM) | kwargs
        with pytest.raises(CWFError, match=msg):
            api.keyframes_from_deformation(ob, **args)
        _same_state(before, _state(ext, ob))
    assert bpy.context.scene.frame_current == 1


def test_vertex_group_masks_the_amplitude_or_scales_the_wavelength(ext):
    ob, V0, F = _rectangle(ext)
    _shape_key(ob, V0 * [0.9, 1.0, 1.0])
    w = np.clip(V0[:, 1] / 2.0, 0.0, 1.0)
    ext.cwf_addon.mesh.bridge.set_vertex_group(ob, "W", w)
    w = ext.cwf_addon.mesh.bridge.vertex_group_weights(ob, "W")       # as stored (float32)
    api = ext.cwf_addon.api
    with ctx(ob):
        assert bpy.ops.cwf.keyframes_from_deformation(
            frame_start=11, frame_end=11, wavelength=LAM, vertex_group="W",
            amplitude_mode='CONSTANT', amplitude=0.01) == {'FINISHED'}
    bound = ext.core.amplitude_bound
    np.testing.assert_allclose(_kf(ext, ob, 11).amp,
                               bound.soft_min(0.01 * w, bound.MAX_FOLD_HEIGHT * LAM),
                               rtol=1e-6, atol=1e-12)
    api.keyframes_from_deformation(ob, 11, 11, 1, LAM, "W", vertex_group_mode='WAVELENGTH',
                                   wavelength_factor=2.0)
    Vd = _evaluated(ext, ob, 11)
    K = ext.core.fields.vectors_from_omega(ext.core.TriMesh(Vd, F), _kf(ext, ob, 11).omega)
    lam = 2 * np.pi / np.linalg.norm(K, axis=1)
    for sel in (V0[:, 1] < 0.15, V0[:, 1] > 1.85):
        np.testing.assert_allclose(lam[sel], LAM * (1 + w[sel]), rtol=3e-2)


def test_operators_panel_and_modal_job_pieces(ext):
    from tests.addon.test_authoring_panels import Layout
    ob, V0, F = _rectangle(ext)
    _shape_key(ob, V0 * [0.9, 1.0, 1.0])
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, 11
    with ctx(ob):
        assert bpy.ops.cwf.keyframes_from_deformation(step=5, wavelength=LAM,
                                                      adaptive=False) == {'FINISHED'}
        assert _keys(ob) == [(1, 'DEFORMATION'), (6, 'DEFORMATION'), (11, 'DEFORMATION')]
        assert bpy.ops.cwf.keyframes_regenerate() == {'FINISHED'}
        with pytest.raises(RuntimeError, match="no vertex group named 'nope'"):
            bpy.ops.cwf.keyframes_from_deformation(vertex_group="nope")
    assert len(markers()) == 3
    log = []
    bpy.context.view_layer.objects.active = ob
    assert bpy.types.CWF_PT_deformation.poll(bpy.context)
    bpy.types.CWF_PT_deformation.draw(type("P", (), {"layout": Layout(log)})(), bpy.context)
    assert {x for k, x in log if k == "operator"} == {"cwf.keyframes_from_deformation",
                                                       "cwf.keyframes_regenerate"}
    assert ("label", "3 generated keyframes") in log
    # the modal operator's job: gather on the main thread, compute in a JobRunner, apply
    d, jobs = _deform(ext), ext.cwf_addon.bake.jobs
    inputs = [d.gather(ob, s) for s in d.stored_runs(ob)]
    r = jobs.JobRunner(lambda p, c: d.compute(inputs, p, c)).start()
    assert r.wait(120) == jobs.DONE and r.fraction == 1.0
    assert d.apply(ob, inputs, r.result).written == [1, 6, 11]


def test_authoring_doc_sleeve_script_runs(ext, capsys):
    import re
    from pathlib import Path
    doc = (Path(__file__).resolve().parents[2] / "docs" / "authoring.md").read_text()
    code = next(b for b in re.findall(r"```python\n(.*?)```", doc, re.S)
                if "keyframes_from_deformation" in b)
    ob, V0, F = _tube(ext, 24, 16, name="Sleeve")
    _elbow(ext, ob, V0, {1: 0.15, 21: 0.6})
    exec(compile(code.replace("bl_ext.user_default.complex_wrinkle_fields", ext.__name__),
                 "authoring.md", "exec"), {})
    out = capsys.readouterr().out.strip().splitlines()
    assert out[-2:] == ["[1, 6, 11, 16, 21]"] * 2
    assert ob.cwf.result is not None and len(markers()) == 5
