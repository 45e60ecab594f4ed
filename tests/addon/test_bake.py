"""Bake: shape keys with CONSTANT switching, positions = core output, deforming base, re-bake,
PC2, and cancel / error leaving the scene and the files unchanged."""
import math
import os

import numpy as np
import pytest

import bpy

from tests.addon.helpers import data_snapshot, plane_wave, sphere_object  # noqa: E402


def _sequence(ext, mesh, n):
    """n different plane waves (direction turning, amplitude growing): one CWF per frame."""
    out = []
    for i in range(n):
        a = math.pi * i / (2 * max(n - 1, 1))
        out.append(plane_wave(ext, mesh, (12 * math.cos(a), 12 * math.sin(a), 3.0),
                              amp=0.01 * (1 + i)))
    return out


def _loop_counts(mesh, levels):
    nv, ne, nf = mesh.n_vertices, mesh.n_edges, mesh.n_faces
    for _ in range(levels):
        nv, ne, nf = nv + ne, 2 * ne + 3 * nf, 4 * nf
    return nv, nf


def _key_positions(ob, name):
    kb = ob.data.shape_keys.key_blocks[name]
    buf = np.empty(len(kb.data) * 3, dtype=np.float32)
    kb.data.foreach_get("co", buf)
    return buf.reshape(-1, 3)


def _evaluated(ob):
    dg = bpy.context.evaluated_depsgraph_get()
    ev = ob.evaluated_get(dg)
    me = ev.to_mesh()
    buf = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", buf)
    ev.to_mesh_clear()
    return buf.reshape(-1, 3)


def test_shape_keys_switch_and_positions_equal_the_core(ext):
    api, sk = ext.cwf_addon.api, ext.cwf_addon.bake.shapekeys
    ob, mesh = sphere_object(ext, level=1)
    ob.cwf.displacement_scale = 2.0
    n, levels = 5, 2
    seq = _sequence(ext, mesh, n)
    api.add_keyframe(ob, 3, seq[0])
    res_ob, res = api.bake_object(ob, frames=(3, 3 + n - 1), levels=levels, sequence=seq)
    assert res_ob.name == "Base_wrinkles" and ob.cwf.result == res_ob
    nv, nf = _loop_counts(mesh, levels)
    assert len(res_ob.data.vertices) == nv and len(res_ob.data.polygons) == nf
    blocks = res_ob.data.shape_keys.key_blocks
    assert [b.name for b in blocks] == ["Basis"] + [f"frame_{f:04d}" for f in range(3, 3 + n)]
    up = ext.core.subdivision.Upsampler(mesh, levels)
    for i in range(n):
        r = up(seq[i].omega, None, seq[i].amp * seq[i].z)
        want = r.wrinkled(2.0).astype(np.float32)
        assert np.array_equal(_key_positions(res_ob, f"frame_{3 + i:04d}"), want)
        assert np.array_equal(res.amp[i], r.amp.astype(np.float32))
    assert np.array_equal(_key_positions(res_ob, "Basis"), up.V.astype(np.float32))
    # Exactly one key at value 1 at every frame and half frame, including outside the range.
    key = res_ob.data.shape_keys
    fcs = {fc.data_path: fc for _, fc in ext.cwf_addon.bake.fcurves.id_fcurve_owners(key)}
    assert len(fcs) == n
    for t in np.arange(0.0, 3 + n + 2, 0.5):
        vals = np.array([fcs[f'key_blocks["frame_{f:04d}"].value'].evaluate(t)
                         for f in range(3, 3 + n)])
        assert np.sort(vals).tolist() == [0.0] * (n - 1) + [1.0], t
        assert int(np.argmax(vals)) == sk.active_key_index(range(3, 3 + n), t)
    # The evaluated mesh follows, at whole and half frames.
    for f, sub in ((3, 0.0), (4, 0.5), (7, 0.0), (6, 0.5)):
        bpy.context.scene.frame_set(f, subframe=sub)
        want = _key_positions(res_ob, f"frame_{f:04d}")
        assert np.max(np.abs(_evaluated(res_ob) - want)) < 1e-6
    # Amplitude and phase attributes for shading (frame of the bake's current frame).
    amp = ext.cwf_addon.mesh.bridge.get_point_attribute(res_ob.data, "cwf_amplitude")
    assert amp.shape == (nv,) and np.all(amp >= 0)
    assert "cwf_phase" in res_ob.data.attributes


def test_single_precision_bake_follows_the_single_upsampler(ext):
    """``use_single_precision`` (or precision='single') bakes exactly the single-precision
    Upsampler output, within 4e-7 of the wrinkle amplitude of the double bake."""
    api = ext.cwf_addon.api
    ob, mesh = sphere_object(ext, level=1)
    n, levels = 3, 2
    seq = _sequence(ext, mesh, n)
    api.add_keyframe(ob, 1, seq[0])
    up = ext.core.subdivision.Upsampler(mesh, levels)
    _, dbl = api.bake_object(ob, frames=(1, n), levels=levels, sequence=seq)
    ob.cwf.use_single_precision = True
    res_ob, sgl = api.bake_object(ob, frames=(1, n), levels=levels, sequence=seq)
    for i in range(n):
        r = up(seq[i].omega, None, seq[i].amp * seq[i].z, precision="single")
        assert np.array_equal(_key_positions(res_ob, f"frame_{1 + i:04d}"),
                              r.wrinkled(1.0).astype(np.float32))
        zmax = float(np.abs(r.z).max())
        assert np.abs(sgl.positions[i] - dbl.positions[i]).max() <= 4e-7 * zmax + 1e-7
    assert not np.array_equal(sgl.phase, dbl.phase)          # the option took effect
    _, again = api.bake_object(ob, frames=(1, n), levels=levels, sequence=seq,
                               precision="double")
    assert np.array_equal(again.positions, dbl.positions)
    with pytest.raises(ext.core.errors.CWFError, match="precision: expected"):
        api.bake_object(ob, frames=(1, n), levels=levels, sequence=seq, precision="half")


@pytest.mark.skipif("fcurves" not in bpy.types.Action.bl_rna.properties,
                    reason="this Blender has only layered Actions")
def test_legacy_action_fcurves_path(ext):
    sk = ext.cwf_addon.bake.shapekeys
    ob, mesh = sphere_object(ext, level=0)
    pos = np.stack([np.asarray(mesh.V) * (1 + 0.1 * i) for i in range(3)])
    sk.write_shape_keys(ob, [1, 2, 3], pos, layered=False)
    key = ob.data.shape_keys
    fcs = ext.cwf_addon.bake.fcurves.action_fcurves(key.animation_data.action, key)
    assert len(fcs) == 3
    for t in (0.5, 1, 1.5, 2, 2.5, 3, 9):
        vals = [fc.evaluate(t) for fc in fcs]
        assert sorted(vals) == [0.0, 0.0, 1.0]


def test_rebake_replaces_the_previous_result(ext):
    api = ext.cwf_addon.api
    ob, mesh = sphere_object(ext, level=1)
    api.add_keyframe(ob, 1, plane_wave(ext, mesh, (8, 0, 0)))
    first, _ = api.bake_object(ob, frames=(1, 4), levels=1)
    n_meshes, n_actions = len(bpy.data.meshes), len(bpy.data.actions)
    second, _ = api.bake_object(ob, frames=(1, 6), levels=2)
    assert [o.name for o in bpy.data.objects] == ["Base", "Base_wrinkles"]
    assert second.name == "Base_wrinkles" and second.parent == ob
    assert len(second.data.shape_keys.key_blocks) == 7
    assert (len(bpy.data.meshes), len(bpy.data.actions)) == (n_meshes, n_actions)
    assert sorted(m.name for m in bpy.data.meshes) == ["Base", "Base_wrinkles"]


def test_deforming_base_bakes_onto_the_deformed_surface(ext):
    """A shape key that rotates the base by 90° about z: the bake at that frame is the rest
    bake rotated (Loop subdivision and normals commute with rotations)."""
    api = ext.cwf_addon.api
    ob, mesh = sphere_object(ext, level=1)
    cwf = plane_wave(ext, mesh, (9, 2, 0))
    api.add_keyframe(ob, 1, cwf)
    rest_ob, rest = api.bake_object(ob, frames=(1, 3), levels=1, deform='OFF')
    rest_pos = rest.positions[0].astype(np.float64)
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    ob.shape_key_add(name="Basis")
    kb = ob.shape_key_add(name="Turn")
    kb.data.foreach_set("co", (np.asarray(mesh.V) @ R.T).astype(np.float32).ravel())
    kb.value = 0.0
    kb.keyframe_insert("value", frame=1)
    kb.value = 1.0
    kb.keyframe_insert("value", frame=3)
    bpy.context.scene.frame_set(2)
    res_ob, res = api.bake_object(ob, frames=(1, 3), levels=1)
    assert bpy.context.scene.frame_current == 2          # the gather restored the frame
    assert np.max(np.abs(res.positions[0] - rest_pos)) < 1e-6
    assert np.max(np.abs(res.positions[2] - rest_pos @ R.T)) < 1e-6
    mid = res.positions[1]                                # halfway: a shrunk, turned sphere
    assert np.max(np.abs(mid - rest_pos)) > 0.1
    # and the displacement is along the deformed normals: |y - x_fine| = s |Re z'|
    up = ext.core.subdivision.Upsampler(mesh, 1)
    r = up(cwf.omega, None, cwf.amp * cwf.z)
    Vdef = np.asarray(mesh.V) * 1.0
    Vdef = 0.5 * Vdef + 0.5 * (Vdef @ R.T)
    X = Vdef
    for S in up.S0:
        X = S @ X
    d = np.linalg.norm(mid - X, axis=1)
    assert np.max(np.abs(d - np.abs(r.z.real))) < 1e-6


def test_pc2_bake_round_trip_and_mesh_cache(ext, tmp_path):
    api, pc2 = ext.cwf_addon.api, ext.cwf_addon.bake.pc2
    ob, mesh = sphere_object(ext, level=1)
    seq = _sequence(ext, mesh, 4)
    api.add_keyframe(ob, 1, seq[0])
    path = tmp_path / "wr.pc2"
    res_ob, res = api.bake_object(ob, frames=(2, 5), levels=1, pc2_path=str(path), sequence=seq)
    assert res_ob.data.shape_keys is None
    pos, start, rate = pc2.read_pc2(path)
    assert (start, rate) == (2.0, 1.0)
    assert np.array_equal(pos, res.positions)
    assert sorted(os.listdir(tmp_path)) == ["wr.pc2"]          # no temporary left
    mod = res_ob.modifiers[0]
    assert (mod.type, mod.cache_format, bpy.path.abspath(mod.filepath)) == \
        ('MESH_CACHE', 'PC2', str(path))
    for f in (2, 3, 5):
        bpy.context.scene.frame_set(f)
        assert np.max(np.abs(_evaluated(res_ob) - res.positions[f - 2])) < 1e-6


def test_pc2_path_is_blend_relative_and_survives_moving_the_folder(ext, tmp_path):
    # a PC2 bake in a saved file stores //wr.pc2, so the folder can move
    import shutil
    api = ext.cwf_addon.api
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    ob, mesh = sphere_object(ext, level=1)
    seq = _sequence(ext, mesh, 3)
    api.add_keyframe(ob, 1, seq[0])
    bpy.ops.wm.save_as_mainfile(filepath=str(a / "shot.blend"))
    res_ob, res = api.bake_object(ob, frames=(1, 3), levels=1, pc2_path=str(a / "wr.pc2"),
                                  sequence=seq)
    assert res_ob.modifiers[0].filepath == "//wr.pc2"
    bpy.ops.wm.save_as_mainfile(filepath=str(a / "shot.blend"))
    name = res_ob.name
    shutil.copytree(a, b)
    shutil.rmtree(a)
    bpy.ops.wm.open_mainfile(filepath=str(b / "shot.blend"))
    res_ob = bpy.data.objects[name]
    assert bpy.path.abspath(res_ob.modifiers[0].filepath) == str(b / "wr.pc2")
    bpy.context.scene.frame_set(2)
    assert np.max(np.abs(_evaluated(res_ob) - res.positions[1])) < 1e-6


def test_pc2_file_round_trip_and_errors(ext, tmp_path):
    pc2 = ext.cwf_addon.bake.pc2
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(3, 7, 3)).astype(np.float32)
    p = pc2.write_pc2(tmp_path / "a.pc2", pos, start_frame=4.0, sample_rate=0.5)
    got, start, rate = pc2.read_pc2(p)
    assert np.array_equal(got, pos) and (start, rate) == (4.0, 0.5)
    assert p.stat().st_size == 32 + pos.nbytes
    (tmp_path / "bad.pc2").write_bytes(b"NOTACACHE" * 4)
    with pytest.raises(ext.core.CWFError, match="not a PC2 file"):
        pc2.read_pc2(tmp_path / "bad.pc2")
    (tmp_path / "short.pc2").write_bytes(p.read_bytes()[:-4])
    with pytest.raises(ext.core.CWFError, match="expected 3 samples of 7 points"):
        pc2.read_pc2(tmp_path / "short.pc2")
    with pytest.raises(ext.core.CWFError, match=r"positions: expected shape \(k, n, 3\)"):
        pc2.write_pc2(tmp_path / "c.pc2", pos[:, :, :2])
    assert not (tmp_path / "c.pc2").exists()


def _prepare_with_result(ext):
    api = ext.cwf_addon.api
    ob, mesh = sphere_object(ext, level=1)
    seq = _sequence(ext, mesh, 3)
    api.add_keyframe(ob, 1, seq[0])
    api.bake_object(ob, frames=(1, 3), levels=1, sequence=seq)
    return ob, seq


def test_cancel_leaves_scene_and_files_unchanged(ext, tmp_path):
    api, jobs = ext.cwf_addon.api, ext.cwf_addon.bake.jobs
    ob, seq = _prepare_with_result(ext)
    before = data_snapshot()
    old_key = _key_positions(ob.cwf.result, "frame_0002").copy()
    calls = {"n": 0}

    def cancel_after_two():
        calls["n"] += 1
        return calls["n"] > 2
    with pytest.raises(ext.core.Cancelled):
        api.bake_object(ob, frames=(1, 3), levels=2, sequence=seq,
                        pc2_path=str(tmp_path / "c.pc2"), should_cancel=cancel_after_two)
    assert data_snapshot() == before
    assert np.array_equal(_key_positions(ob.cwf.result, "frame_0002"), old_key)
    assert os.listdir(tmp_path) == []
    # The same through the worker thread the modal operator uses.
    inp = ext.cwf_addon.bake.bake.gather(ob, frames=(1, 3), levels=2, sequence=seq)
    runner = jobs.JobRunner(lambda p, c: ext.cwf_addon.bake.bake.compute(inp, p, c))
    runner.cancel()
    runner.start()
    assert runner.wait(60) == jobs.CANCELLED and runner.result is None
    assert data_snapshot() == before


def test_errors_leave_scene_and_files_unchanged(ext, tmp_path, monkeypatch):
    api, bake = ext.cwf_addon.api, ext.cwf_addon.bake.bake
    ob, seq = _prepare_with_result(ext)
    before = data_snapshot()
    # An error inside the job (wrong sequence length).
    with pytest.raises(ext.core.CWFError, match="sequence: expected 3 frames, got 2"):
        api.bake_object(ob, frames=(1, 3), levels=1, sequence=seq[:2],
                        pc2_path=str(tmp_path / "x.pc2"))
    # An error while writing to Blender, after the PC2 temporary was written.
    def boom(*a, **k):
        raise ext.core.CWFError("simulated failure while adding the modifier")
    monkeypatch.setattr(ext.cwf_addon.bake.pc2, "add_mesh_cache", boom)
    with pytest.raises(ext.core.CWFError, match="simulated failure"):
        api.bake_object(ob, frames=(1, 3), levels=1, sequence=seq,
                        pc2_path=str(tmp_path / "x.pc2"))
    monkeypatch.undo()
    # An error while writing shape keys (half of them written).
    real = ext.cwf_addon.bake.shapekeys.new_action_fcurves

    def late_boom(*a, **k):
        raise RuntimeError("simulated Blender failure")
    monkeypatch.setattr(ext.cwf_addon.bake.shapekeys, "new_action_fcurves", late_boom)
    with pytest.raises(RuntimeError, match="simulated Blender failure"):
        api.bake_object(ob, frames=(1, 3), levels=1, sequence=seq)
    monkeypatch.setattr(ext.cwf_addon.bake.shapekeys, "new_action_fcurves", real)
    # Bad inputs found while gathering.
    with pytest.raises(ext.core.CWFError, match="pc2_path: folder .* does not exist"):
        api.bake_object(ob, frames=(1, 3), pc2_path=str(tmp_path / "no" / "x.pc2"))
    with pytest.raises(ext.core.CWFError, match="frames: end 1 is before start 3"):
        api.bake_object(ob, frames=(3, 1))
    assert data_snapshot() == before
    assert os.listdir(tmp_path) == []
    empty, _ = sphere_object(ext, level=0, name="Empty")
    with pytest.raises(ext.core.CWFError, match="'Empty': has no wrinkle keyframes"):
        bake.bake_object(empty, frames=(1, 2))


def test_bake_operator_in_background(ext):
    api = ext.cwf_addon.api
    ob, mesh = sphere_object(ext, level=1)
    bpy.context.view_layer.objects.active = ob
    assert bpy.ops.cwf.bake.poll()
    with bpy.context.temp_override(object=ob, active_object=ob):
        with pytest.raises(RuntimeError, match="has no wrinkle keyframes"):
            bpy.ops.cwf.bake('INVOKE_DEFAULT')
    assert "Base_wrinkles" not in bpy.data.objects
    api.add_keyframe(ob, 1, plane_wave(ext, mesh, (8, 0, 0)))
    ob.cwf.levels, ob.cwf.use_frame_range, ob.cwf.frame_start, ob.cwf.frame_end = 1, True, 1, 3
    with bpy.context.temp_override(object=ob, active_object=ob):
        assert bpy.ops.cwf.bake('INVOKE_DEFAULT') == {'FINISHED'}
    res = bpy.data.objects["Base_wrinkles"]
    assert len(res.data.shape_keys.key_blocks) == 4


def test_job_runner_done_error_and_progress(ext):
    jobs = ext.cwf_addon.bake.jobs
    seen = []

    def job(progress, should_cancel):
        for i in range(3):
            progress((i + 1) / 3, f"step {i}")
            seen.append(should_cancel())
        return 42
    r = jobs.JobRunner(job).start()
    assert r.wait(30) == jobs.DONE and r.result == 42 and r.done
    assert (r.fraction, r.message, seen) == (1.0, "step 2", [False] * 3)

    def bad(progress, should_cancel):
        raise ext.core.CWFError("omega: expected shape (3,), got (2,)")
    r = jobs.JobRunner(bad).start()
    assert r.wait(30) == jobs.ERROR and "omega: expected shape" in str(r.error)


def test_per_frame_attributes(ext):
    api, bridge = ext.cwf_addon.api, ext.cwf_addon.mesh.bridge
    ob, mesh = sphere_object(ext, level=1)
    seq = _sequence(ext, mesh, 3)
    api.add_keyframe(ob, 1, seq[0])
    ob.cwf.store_frame_attributes = True
    bpy.context.scene.frame_set(2)
    res_ob, res = api.bake_object(ob, frames=(1, 3), levels=1, sequence=seq)
    up = ext.core.subdivision.Upsampler(mesh, 1)
    for i, f in enumerate((1, 2, 3)):
        r = up(seq[i].omega, None, seq[i].amp * seq[i].z)
        amp = bridge.get_point_attribute(res_ob.data, f"cwf_amplitude_{f:04d}")
        ph = bridge.get_point_attribute(res_ob.data, f"cwf_phase_{f:04d}")
        assert np.array_equal(amp, r.amp.astype(np.float32).astype(np.float64))
        assert np.array_equal(ph, np.angle(r.z).astype(np.float32).astype(np.float64))
    # The unsuffixed pair is the frame that was current when baking (frame 2).
    assert np.array_equal(bridge.get_point_attribute(res_ob.data, "cwf_amplitude"),
                          bridge.get_point_attribute(res_ob.data, "cwf_amplitude_0002"))


def _two_keyframes(ext):
    api = ext.cwf_addon.api
    ob, mesh = sphere_object(ext, level=1)
    a = plane_wave(ext, mesh, (6, 0, 0), amp=0.02)
    b = plane_wave(ext, mesh, (0, 6, 0), amp=0.02)
    api.add_keyframe(ob, 3, a)
    api.add_keyframe(ob, 7, b)
    return ob, mesh, a, b


def test_interpolated_bake_holds_keyframes_and_range_ends(ext):
    api = ext.cwf_addon.api
    ob, mesh, a, b = _two_keyframes(ext)
    seen = []
    res_ob, res = api.bake_object(ob, frames=(1, 9), levels=1,
                                  progress=lambda f, m="": seen.append(f))
    assert len(res_ob.data.shape_keys.key_blocks) == 1 + 9
    up = ext.core.subdivision.Upsampler(mesh, 1)
    pa = up(a.omega, None, a.amp * a.z).wrinkled(1.0).astype(np.float32)
    pb = up(b.omega, None, b.amp * b.z).wrinkled(1.0).astype(np.float32)
    for f in (1, 2, 3):                                  # before / at the first keyframe
        assert np.max(np.abs(res.positions[f - 1] - pa)) < 1e-6
    for f in (7, 8, 9):                                  # at / after the last keyframe
        assert np.max(np.abs(res.positions[f - 1] - pb)) < 1e-6
    assert np.max(np.abs(res.positions[4] - pa)) > 1e-3  # frame 5 is in between
    assert seen == sorted(seen) and seen[-1] == 1.0


def test_cancel_during_interpolation_leaves_scene_unchanged(ext):
    api = ext.cwf_addon.api
    ob, _, _, _ = _two_keyframes(ext)
    before = data_snapshot()
    with pytest.raises(ext.core.Cancelled):
        api.bake_object(ob, frames=(1, 9), levels=1, should_cancel=lambda: True)
    assert data_snapshot() == before


def test_user_object_with_the_result_name_is_kept(ext):
    api = ext.cwf_addon.api
    ob, mesh = sphere_object(ext, level=0)
    api.add_keyframe(ob, 1, plane_wave(ext, mesh, (4, 0, 0)))
    mine = bpy.data.objects.new("Base_wrinkles", bpy.data.meshes.new("user mesh"))
    bpy.context.scene.collection.objects.link(mine)
    res, _ = api.bake_object(ob, frames=(1, 2), levels=1)
    assert mine.name == "Base_wrinkles" and res.name == "Base_wrinkles.001"
    again, _ = api.bake_object(ob, frames=(1, 2), levels=1)   # replaces its own result only
    assert sorted(o.name for o in bpy.data.objects) == ["Base", "Base_wrinkles",
                                                        "Base_wrinkles.001"]
    assert ob.cwf.result == again


def test_armature_deformed_base(ext):
    """A one-bone rig turning the whole mesh by 90° about z at frame 5, before a Subdivision
    Surface modifier: the wrinkle mesh is the subdivided base, and the bake there is the
    rest bake turned the same way (the whole stack is sampled per frame)."""
    api = ext.cwf_addon.api
    ob, base = sphere_object(ext, level=1)
    sub = ob.modifiers.new("Subdivision", 'SUBSURF')    # part of the wrinkle mesh
    sub.levels = 1
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    assert mesh.n_vertices > base.n_vertices
    api.add_keyframe(ob, 1, plane_wave(ext, mesh, (7, 1, 2)))
    _, rest = api.bake_object(ob, frames=(1, 5), levels=1, deform='OFF')
    arm_data = bpy.data.armatures.new("Rig")
    rig = bpy.data.objects.new("Rig", arm_data)
    bpy.context.scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode='EDIT')
    bone = arm_data.edit_bones.new("root")
    bone.head, bone.tail = (0, 0, 0), (0, 0, 1)
    bpy.ops.object.mode_set(mode='OBJECT')
    vg = ob.vertex_groups.new(name="root")
    vg.add(list(range(base.n_vertices)), 1.0, 'REPLACE')
    mod = ob.modifiers.new("Armature", 'ARMATURE')
    mod.object = rig
    ob.modifiers.move(1, 0)                             # armature first, then subdivision
    pb = rig.pose.bones["root"]
    pb.rotation_mode = 'XYZ'
    pb.rotation_euler = (0, 0, 0)
    pb.keyframe_insert("rotation_euler", frame=1)
    pb.rotation_euler = (0, math.pi / 2, 0)          # bone y axis = world z here
    pb.keyframe_insert("rotation_euler", frame=5)
    bpy.context.scene.frame_set(3)
    _, res = api.bake_object(ob, frames=(1, 5), levels=1)
    assert sub.show_viewport and ob.modifiers[:] == [mod, sub]
    assert bpy.context.scene.frame_current == 3
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    p0, p5 = rest.positions[0].astype(np.float64), res.positions[4].astype(np.float64)
    assert np.max(np.abs(res.positions[0] - p0)) < 1e-6
    assert np.max(np.abs(p5 - p0 @ R.T)) < 1e-6            # measured 6e-8
    assert np.max(np.abs(res.positions[2] - p0)) > 0.1


def test_check_result_refuses_non_finite_and_float32_overflow_naming_the_first(ext):
    """check_result (the min/max fast path, then the exact search): finite float32-range
    arrays pass; a NaN, an inf or a value beyond float32 is refused naming frame and vertex."""
    bake = ext.cwf_addon.bake.bake
    k, nf = 3, 5
    ok = dict(frames=np.array([4, 5, 6]), Vf=np.zeros((nf, 3), np.float32),
              Ff=np.zeros((1, 3), np.int32), positions=np.ones((k, nf, 3), np.float32),
              amp=np.ones((k, nf), np.float32), phase=np.zeros((k, nf), np.float32))
    bake.check_result("Base", bake.BakeResult(**ok))
    for bad in (np.nan, np.inf, -np.inf, 1e39):
        pos = np.ones((k, nf, 3), np.float64)
        pos[1, 3, 2] = bad
        with pytest.raises(ext.core.errors.CWFError,
                           match=r"object 'Base': the bake's positions .* at frame 5, vertex 3"):
            bake.check_result("Base", bake.BakeResult(**{**ok, "positions": pos}))
    amp = np.ones((k, nf), np.float32)
    amp[2, 0] = np.nan
    with pytest.raises(ext.core.errors.CWFError, match=r"amplitude .* frame 6, vertex 0"):
        bake.check_result("Base", bake.BakeResult(**{**ok, "amp": amp}))
