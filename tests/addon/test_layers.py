"""Wrinkle layers: data model, operators on the active layer, compatibility
properties, the summed bake, solo/mute, the migration of files made before layers, the CLI."""
import math
import shutil
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

from tests.addon.helpers import ctx, grid_object, markers, painted_group

FIXTURE = Path(__file__).parent / "data" / "prelayers.blend"
ROOT = Path(__file__).resolve().parents[2]


def _coords(res):
    """{shape key name: (n, 3) float32} of a bake result."""
    out = {}
    for kb in res.data.shape_keys.key_blocks:
        a = np.empty(3 * len(kb.data), np.float32)
        kb.data.foreach_get("co", a)
        out[kb.name] = a.reshape(-1, 3)
    return out


def _source_keyframes(ob, frames, direction, wavelength, amplitude, scale=1.0):
    """A source and Designed keyframes at ``frames`` on the active layer (operators)."""
    with ctx(ob):
        bpy.ops.cwf.source_add(location=(0.5, 0.5, 0.0), direction=direction,
                               wavelength=wavelength, amplitude=amplitude, radius=5.0)
        for f in frames:
            bpy.ops.cwf.keyframe_add(frame=f, kind='DESIGNED')
    ob.cwf.displacement_scale = scale


def _two_layers(ext):
    """A grid with layer "Folds" (broad, x, keyed at 1 and 5 with a rotated second design)
    and "Fine" (short wavelength along y, its own timing 2 and 6)."""
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 6
    ob = grid_object(ext, n=10)
    ob.cwf.levels = 1
    _source_keyframes(ob, [1], (1, 0, 0), 0.4, 0.05)
    ob.cwf.layer.name = "Folds"
    ob.cwf.sources[0].direction = (1, 1, 0)
    with ctx(ob):
        bpy.ops.cwf.keyframe_add(frame=5, kind='DESIGNED')
        assert bpy.ops.cwf.layer_add(name="Fine") == {'FINISHED'}
    _source_keyframes(ob, [2], (0, 1, 0), 0.15, 0.02, scale=1.5)
    ob.cwf.sources[0].wavelength = 0.2
    with ctx(ob):
        bpy.ops.cwf.keyframe_add(frame=6, kind='DESIGNED')
    return ob


# ------------------------------------------------------------------ data model
def test_plan_baked_follows_blenders_solo_and_mute_rule(ext):
    plan = ext.cwf_addon.data.layers.plan_baked
    assert plan([(False, False)] * 3) == [0, 1, 2]
    assert plan([(True, False), (False, False), (False, False)]) == [1, 2]
    assert plan([(False, False), (False, True), (False, False)]) == [1]
    assert plan([(False, True), (True, True), (False, False)]) == [0]   # muted beats solo
    assert plan([(True, False), (True, False)]) == []


def test_compat_properties_forward_to_the_active_layer(ext):
    ob = grid_object(ext)
    assert len(ob.cwf.layers) == 0 and len(ob.cwf.sources) == 0   # reading adds nothing
    assert ob.cwf.displacement_scale == 1.0 and len(ob.cwf.layers) == 0
    ob.cwf.displacement_scale = 2.0                   # first write: the default layer
    assert [x.name for x in ob.cwf.layers] == ["Wrinkles"]
    assert ob.cwf.layers[0].displacement_scale == 2.0
    api = ext.cwf_addon.api
    assert api.add_layer(ob, "Fine") == 1 and ob.cwf.active_layer == 1
    ob.cwf.profile, ob.cwf.solve_every = 'CREASE', 3
    assert ob.cwf.displacement_scale == 1.0           # the new layer's own default
    assert (ob.cwf.layers[1].profile, ob.cwf.layers[1].solve_every) == ('CREASE', 3)
    assert (ob.cwf.layers[0].profile, ob.cwf.layers[0].solve_every) == ('SINE', 1)
    assert ob.cwf.sources == ob.cwf.layers[1].sources
    api.set_active_layer(ob, "Wrinkles")
    assert ob.cwf.displacement_scale == 2.0 and ob.cwf.keyframes == ob.cwf.layers[0].keyframes
    n_fine = len(ob.cwf.layers[1].sources)           # a function given another layer
    api.add_source(ob, (0.5, 0.5, 0), (1, 0, 0), wavelength=0.2, amplitude=0.01,
                   layer=ob.cwf.layers[1])
    assert len(ob.cwf.layers[1].sources) == n_fine + 1 and len(ob.cwf.layers[0].sources) == 0
    assert ob.cwf.profile == 'SINE' and ob.cwf.active_layer == 0
    assert [ob.cwf.layers[api.add_layer(ob, "Fine")].name for _ in range(2)] == \
        ["Fine.001", "Fine.002"]
    # API writers on an object without a layer give it one (never the read-only defaults)
    other = grid_object(ext, name="Other")
    api.add_source(other, (0.5, 0.5, 0), (1, 0, 0), wavelength=0.2, amplitude=0.01)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(other)
    api.add_keyframe(other, 3, ext.cwf_addon.authoring.keyframes.design_keyframe(other, mesh))
    assert [(len(x.sources), len(x.keyframes)) for x in other.cwf.layers] == [(1, 1)]
    assert len(other.cwf.no_layer.sources) == 0 and len(other.cwf.no_layer.keyframes) == 0


def test_operators_act_on_the_active_layer_and_markers_per_layer(ext):
    ob = _two_layers(ext)
    folds, fine = ob.cwf.layers
    assert [k.frame for k in folds.keyframes] == [1, 5]
    assert [k.frame for k in fine.keyframes] == [2, 6]
    assert len(folds.sources) == 1 and len(fine.sources) == 1
    assert tuple(fine.sources[0].direction)[:2] == pytest.approx((0.0, 1.0))
    # markers: the first layer keeps the pre-layer names, the others carry their uid
    assert markers() == sorted([("cwf:Grid:1", 1), ("cwf:Grid:2", 5),
                                (f"cwf:Grid#{fine.uid}:1", 2), (f"cwf:Grid#{fine.uid}:2", 6)])
    # a marker dragged in the timeline moves only its layer's keyframe
    bpy.context.scene.timeline_markers[f"cwf:Grid#{fine.uid}:1"].frame = 3
    ext.cwf_addon.authoring.markers.sync_all(bpy.context.scene)
    assert [k.frame for k in fine.keyframes] == [3, 6]
    assert [k.frame for k in folds.keyframes] == [1, 5]


def test_layer_add_remove_move_keep_data_and_animation(ext):
    ob = _two_layers(ext)
    painted_group(ob, "R")
    with ctx(ob):
        bpy.ops.cwf.region_add(vertex_group="R", operation='ROTATE', rotate_angle=0.0)
    r = ob.cwf.layers[1].regions[0]
    r.keyframe_insert("rotate_angle", frame=4)
    fcs = ext.cwf_addon.bake.fcurves
    paths = lambda: sorted(fc.data_path for _, fc in fcs.id_fcurve_owners(ob))  # noqa: E731
    assert paths() == ["cwf.layers[1].regions[0].rotate_angle"]
    assert ext.cwf_addon.authoring.regions.param_key_frames(ob) == [4]      # the active layer's keys
    assert ext.cwf_addon.authoring.regions.param_key_frames(ob, ob.cwf.layers[0]) == []
    with ctx(ob):
        assert bpy.ops.cwf.layer_move(direction='UP') == {'FINISHED'}
    assert [x.name for x in ob.cwf.layers] == ["Fine", "Folds"] and ob.cwf.active_layer == 0
    assert paths() == ["cwf.layers[0].regions[0].rotate_angle"]
    assert ob.cwf.layers[0].regions[0].vertex_group == "R"
    with ctx(ob):
        assert bpy.ops.cwf.layer_move(direction='UP') == {'FINISHED'}      # at the top: stays
    assert [x.name for x in ob.cwf.layers] == ["Fine", "Folds"]
    ob.cwf.active_layer = 1
    with ctx(ob):
        assert bpy.ops.cwf.layer_remove() == {'FINISHED'}                  # "Folds"
    assert [x.name for x in ob.cwf.layers] == ["Fine"]
    assert paths() == ["cwf.layers[0].regions[0].rotate_angle"]
    assert sorted(m for m, _ in markers()) == [f"cwf:Grid#{ob.cwf.layers[0].uid}:{k.uid}"
                                              for k in ob.cwf.layers[0].keyframes]
    with ctx(ob), pytest.raises(RuntimeError, match="layer: 'Fine' is the only layer of "
                                                     "'Grid'"):
        bpy.ops.cwf.layer_remove()                                         # the last one
    assert len(ob.cwf.layers) == 1
    with pytest.raises(ext.core.CWFError, match="layer: object 'Grid' has no layer 'Nope' "
                                                r"\(layers: 'Fine'\)"):
        ext.cwf_addon.api.find_layer(ob, "Nope")
    with pytest.raises(ext.core.CWFError, match="index: layer 3 out of range for 1 layers"):
        ext.cwf_addon.api.set_layer_mute(ob, 3)


# ------------------------------------------------------------------ the bake
def _bake(ext, ob, layers=None):
    res, result = ext.cwf_addon.api.bake_object(ob, layers=layers)
    return _coords(res), result


def test_two_layer_bake_is_the_sum_of_the_single_layer_bakes(ext):
    ob = _two_layers(ext)
    a, ra = _bake(ext, ob, ["Folds"])
    b, rb = _bake(ext, ob, ["Fine"])
    both, rboth = _bake(ext, ob)
    assert rboth.frames.tolist() == [1, 2, 3, 4, 5, 6]
    rest = ra.Vf.astype(np.float64)
    amp = 0.0
    for key in a:
        if key == "Basis":
            continue
        da, db = a[key] - rest, b[key] - rest
        amp = max(amp, float(np.abs(da).max()), float(np.abs(db).max()))
        err = float(np.abs(both[key] - rest - (da + db)).max())
        assert err <= 1e-6 * max(amp, 1e-12) + 4 * np.finfo(np.float32).eps * np.abs(rest).max()
    assert amp > 1e-3                                  # both layers really displace
    # the layers differ in timing: Fine is constant before frame 2, Folds moves from 1
    assert not np.array_equal(b["frame_0001"], b["frame_0003"])
    assert np.array_equal(b["frame_0001"], b["frame_0002"])


def test_muted_layer_contributes_exactly_nothing_and_solo_selects(ext):
    ob = _two_layers(ext)
    only, _ = _bake(ext, ob, ["Folds"])
    ob.cwf.layers[1].mute = True
    muted, _ = _bake(ext, ob)
    assert all(np.array_equal(only[k], muted[k]) for k in only)
    ob.cwf.layers[1].mute = False
    ext.cwf_addon.api.set_layer_solo(ob, 0)
    solo, _ = _bake(ext, ob)
    assert all(np.array_equal(only[k], solo[k]) for k in only)
    # three layers, one muted: the two-layer sum, bit for bit
    ext.cwf_addon.api.set_layer_solo(ob, 0, False)
    two, _ = _bake(ext, ob)
    ext.cwf_addon.api.add_layer(ob, "Off")
    _source_keyframes(ob, [1], (1, 0, 0), 0.3, 0.05)
    ob.cwf.layers[2].mute = True
    three, _ = _bake(ext, ob)
    assert all(np.array_equal(two[k], three[k]) for k in two)
    ob.cwf.layers[0].mute = ob.cwf.layers[1].mute = True
    with pytest.raises(ext.core.CWFError, match="every layer is muted"):
        ext.cwf_addon.api.bake_object(ob)


def test_layer_errors_name_the_layer_and_the_cache_keeps_every_layer(ext):
    ob = _two_layers(ext)
    ext.cwf_addon.api.add_layer(ob, "Empty")
    with pytest.raises(ext.core.CWFError, match="object 'Grid': layer 'Empty': has no wrinkle "
                                                "keyframes"):
        ext.cwf_addon.api.bake_object(ob)
    ob.cwf.layers[2].mute = True
    ext.cwf_addon.api.bake_object(ob)
    seg = ext.cwf_addon.bake.segments
    folder = ext.cwf_addon.bake.cache_files.cache_folder(ob)
    keys = set(ext.core.interpolation.SegmentCache(folder).keys())
    assert len(keys) == 2                             # one segment per layer, both kept
    seg.forget()
    ext.cwf_addon.api.bake_object(ob)                # re-bake: both read from the cache
    assert set(ext.core.interpolation.SegmentCache(folder).keys()) == keys


def test_preview_and_scrub_sum_the_layers(ext):
    ob = _two_layers(ext)
    api = ext.cwf_addon.api
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    up = ext.core.subdivision.Upsampler(mesh, 1)
    want = np.array(up.V)
    for layer in ob.cwf.layers:
        k = layer.keyframes[layer.active_keyframe]
        c = ext.cwf_addon.data.storage.read_arrays(k, mesh)
        want = want + (up(c.omega, c.amp, c.z).wrinkled(layer.displacement_scale) - up.V)
    pv = api.show_preview(ob, True)
    got = np.empty(3 * len(pv.data.vertices), np.float32)
    pv.data.vertices.foreach_get("co", got)
    np.testing.assert_allclose(got.reshape(-1, 3), want, atol=1e-6)
    # the scrub after a bake: frame 4 equals the bake's shape key 4 to float32 precision
    res, _ = api.bake_object(ob)
    ob.cwf.preview_animation = True
    pv = ext.cwf_addon.viewport.scrub.show_frame(ob, 4)
    pv.data.vertices.foreach_get("co", got)
    np.testing.assert_allclose(got.reshape(-1, 3), _coords(res)["frame_0004"], atol=2e-6)


def test_the_add_on_reads_no_forwarding_property(ext, monkeypatch):
    """The forwarding properties on ``ob.cwf`` are for users' scripts: authoring, the
    preview, the preview solve and scrub, the estimate, the farm plan and a two-layer bake
    read each layer through the layer they are given (a read of ``ob.cwf.sources`` … fails)."""
    ob = _two_layers(ext)
    painted_group(ob, "R")
    cls = ext.cwf_addon.data.props.CWFObjectSettings
    used = []
    for name in ext.cwf_addon.data.props.LAYER_SETTINGS:
        fwd = getattr(cls, name)

        def get(self, fwd=fwd, name=name):
            used.append(name)
            return fwd.fget(self)
        monkeypatch.setattr(cls, name, property(get, fwd.fset))
    api = ext.cwf_addon.api
    fine = ob.cwf.layers[1]
    api.add_region(ob, "R", operation='ROTATE', rotate_angle=0.3)
    api.add_keyframe(ob, 4, kind='EDIT')
    api.add_source(ob, (0.2, 0.2, 0), (1, 0, 0), wavelength=0.3, amplitude=0.01,
                   layer=ob.cwf.layers[0])
    api.follow_sources(ob)
    api.show_preview(ob, True)
    api.estimate_bake(ob, np.arange(1, 7))
    job = ext.cwf_addon.viewport.scrub.solve_job(ext.cwf_addon.viewport.scrub.gather_solve(ob))
    job(lambda f, m="": None, lambda: False)
    ext.cwf_addon.viewport.scrub.show_frame(ob, 3)
    import importlib
    importlib.import_module(ext.__name__ + ".cwf_addon.farm.tasks").object_segments(ob)
    res, _ = api.bake_object(ob)
    assert len(fine.keyframes) == 3 and res is not None
    assert used == []


def test_farm_tasks_are_object_by_layer_by_segment(ext):
    ob = _two_layers(ext)
    import importlib
    farm_tasks = importlib.import_module(ext.__name__ + ".cwf_addon.farm.tasks")
    inp, mesh, tasks, keys = farm_tasks.object_segments(ob)
    assert len(tasks) == 2 and len(set(keys)) == 2
    seg = ext.cwf_addon.bake.segments
    want = set()
    for x in inp.layers:
        want |= seg.layer_keys(mesh, x.keyframes, x.interp_options)
    assert set(keys) == want


# ------------------------------------------------------------------ migration (fixture)
def test_fixture_opens_as_one_layer_with_nothing_lost(ext, tmp_path):
    mig = ext.cwf_addon.data.migrate
    fixture = tmp_path / "prelayers.blend"        # a copy: nothing is ever written beside
    shutil.copy(FIXTURE, fixture)                 # the repository's file
    handlers = bpy.app.handlers.load_post
    ours = ext.cwf_addon.on_load_post
    handlers.remove(ours)
    try:
        bpy.ops.wm.open_mainfile(filepath=str(fixture))
    finally:
        handlers.append(ours)
    ob = bpy.data.objects["Base"]
    raw = ob.cwf
    assert len(raw.layers) == 0 and "keyframes" in raw.keys()
    old = [{k: np.array(item[k]) for k in ("_omega", "_amp", "_z")} for item in raw["keyframes"]]
    old_sources = [tuple(src["direction"]) for src in raw["sources"]]
    fc_before = [fc for _, fc in ext.cwf_addon.bake.fcurves.id_fcurve_owners(ob)]
    assert [fc.data_path for fc in fc_before] == ["cwf.regions[0].rotate_angle"]
    moved = mig.migrate_objects(bpy.data.objects)
    assert "keyframes" in moved["Base"] and "animation" in moved["Base"]
    _check_migrated(ext, ob, old, old_sources)
    assert mig.migrate_objects(bpy.data.objects) == {}             # idempotent
    # the load handler does the same; saving and reopening changes nothing
    bpy.ops.wm.open_mainfile(filepath=str(fixture))
    ob = bpy.data.objects["Base"]
    _check_migrated(ext, ob, old, old_sources)
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "migrated.blend"))
    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "migrated.blend"))
    assert mig.migrate_objects(bpy.data.objects) == {}
    _check_migrated(ext, bpy.data.objects["Base"], old, old_sources)


def _check_migrated(ext, ob, old, old_sources):
    s = ob.cwf
    assert [x.name for x in s.layers] == ["Wrinkles"] and s.layers[0].uid == 0
    layer = s.layers[0]
    assert not set(s.keys()) & set(ext.cwf_addon.data.props.LAYER_SETTINGS)
    assert [tuple(x.direction) for x in layer.sources] == old_sources
    assert [(k.frame, k.kind) for k in layer.keyframes] == [(1, 'DESIGNED'), (4, 'EDIT')]
    for item, arrays in zip(layer.keyframes, old):
        for key, a in arrays.items():
            assert np.array_equal(np.array(item[key]), a)
    assert layer.keyframes[1].has_edit_values and len(layer.keyframes[1].edit_values) == 1
    assert layer.displacement_scale == 1.5 and layer.profile == 'FOLD'
    assert layer.profile_sharpness == pytest.approx(0.7)
    assert (layer.regions[0].vertex_group, s.levels) == ("R", 1)
    paths = [fc.data_path for _, fc in ext.cwf_addon.bake.fcurves.id_fcurve_owners(ob)]
    assert paths == ["cwf.layers[0].regions[0].rotate_angle"]
    bpy.context.scene.frame_set(6)
    assert layer.regions[0].rotate_angle == pytest.approx(math.radians(60), abs=1e-6)
    bpy.context.scene.frame_set(1)
    assert layer.regions[0].rotate_angle == pytest.approx(0.0, abs=1e-6)
    assert sorted(dict(ext.cwf_addon.api.collect_wrinkle_keyframes(ob))) == [1, 4, 6]
    assert markers() == [("cwf:Base:1", 1), ("cwf:Base:2", 4)]
    ext.cwf_addon.authoring.markers.sync_all(bpy.context.scene)
    assert markers() == [("cwf:Base:1", 1), ("cwf:Base:2", 4)]


def test_fixture_rebakes_bit_for_bit(ext, tmp_path):
    """A one-layer object bakes exactly as before layers: the re-bake of the migrated fixture
    with the solver settings of that code (the objective without the energy scale and the
    exact Newton stops, both added in the same session as layers) equals the bake stored in
    it by the pre-layer code (bpy 4.5), in bpy 4.5 and 5.3; with the current defaults (the
    artist stop, resolution_scale) it stays within 1e-3 of the wrinkle displacement
    (measured 3.9e-7 at most)."""
    copy = tmp_path / "prelayers.blend"          # the bake's cache goes beside the copy
    shutil.copy(FIXTURE, copy)
    bpy.ops.wm.open_mainfile(filepath=str(copy))
    ob = bpy.data.objects["Base"]
    stored = _coords(ob.cwf.result)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    before = {"resolution": False, "solver_options": None,
              "ratios": ext.core.interpolation.resolution_ratios(mesh, (1000.0, 1000.0))}
    res, _ = ext.cwf_addon.api.bake_object(ob, interp_options=before)
    again = _coords(res)
    assert (tmp_path / "cwf_cache").is_dir() and not (FIXTURE.parent / "cwf_cache").exists()
    assert list(again) == list(stored) and len(stored) == 7
    for key in stored:
        assert np.array_equal(again[key], stored[key]), key
    res, _ = ext.cwf_addon.api.bake_object(ob)
    now = _coords(res)
    basis = next(iter(stored))                   # the rest fine surface
    for key in stored:
        if key.startswith("frame_"):
            wrinkle = float(np.abs(stored[key] - stored[basis]).max())
            assert np.abs(now[key] - stored[key]).max() <= 1e-3 * max(wrinkle, 1e-9), key


def test_a_raw_object_setting_in_a_layered_file_wins_over_the_first_layer(ext, tmp_path):
    """This version never writes ``ob.cwf["displacement_scale"]``; a value written there by
    a script (or a damaged file) is the newest one: on load it becomes layer 0's, and a bad
    one is refused by the bake. A stray collection never replaces the layer's."""
    ob = _two_layers(ext)
    name, n_keys = ob.name, len(ob.cwf.layers[0].keyframes)
    ob.cwf.layers[0].displacement_scale = 1.5
    ob.cwf["displacement_scale"] = 2.5
    ob.cwf["keyframes"] = []
    path = tmp_path / "raw.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    ob = bpy.data.objects[name]
    assert ob.cwf.layers[0].displacement_scale == 2.5
    assert "displacement_scale" not in ob.cwf.keys() and "keyframes" not in ob.cwf.keys()
    assert len(ob.cwf.layers[0].keyframes) == n_keys
    ob.cwf["displacement_scale"] = float("nan")
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    ob = bpy.data.objects[name]
    with pytest.raises(ext.core.CWFError, match="displacement scale"):
        ext.cwf_addon.api.bake_object(ob)


def test_a_damaged_keyframe_names_its_layer(ext):
    ob = _two_layers(ext)
    item = ob.cwf.layers[1].keyframes[0]
    a = np.array(item["_omega"])
    a[3] = np.nan
    del item["_omega"]
    item["_omega"] = a
    with pytest.raises(ext.core.CWFError,
                       match=r"layer 'Fine' keyframe at frame 2: array _omega: value nan at "
                             r"index 3"):
        ext.cwf_addon.api.bake_object(ob)
    assert ob.cwf.result is None


# ------------------------------------------------------------------ CLI
def test_cli_bakes_all_or_the_named_layers(ext, tmp_path):
    ob = _two_layers(ext)
    blend = tmp_path / "two.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    only_fine, _ = _bake(ext, ob, ["Fine"])
    both, _ = _bake(ext, ob)

    def run(*extra, out):
        return subprocess.run([sys.executable, "-m", "cwf_addon", "bake", "--blend",
                               str(blend), "--object", "Grid", "--quiet", "--out", str(out),
                               *extra], cwd=ROOT, capture_output=True, text=True, timeout=600)

    p = run("--layer", "Fine", out=tmp_path / "fine.blend")
    assert p.returncode == 0, p.stderr
    p2 = run(out=tmp_path / "both.blend")
    assert p2.returncode == 0, p2.stderr
    p3 = run("--layer", "Nope", out=tmp_path / "bad.blend")
    assert p3.returncode == 2
    assert "layer: object 'Grid' has no layer 'Nope' (layers: 'Folds', 'Fine')" in p3.stderr
    assert not (tmp_path / "bad.blend").exists()
    for path, want in ((tmp_path / "fine.blend", only_fine), (tmp_path / "both.blend", both)):
        bpy.ops.wm.open_mainfile(filepath=str(path))
        got = _coords(bpy.data.objects["Grid_wrinkles"])
        assert all(np.array_equal(got[k], want[k]) for k in want)


def test_layers_share_the_deforming_base(ext):
    """With a deforming base the layers' heights are summed along the normals of the one
    evaluated fine surface per frame (cwf_addon.bake.bake.compute, numpy only)."""
    from tests.core.fixtures import flat_grid
    bake, core = ext.cwf_addon.bake.bake, ext.core
    V, F = flat_grid(6, 1.0)
    mesh = core.TriMesh(V, F)

    def wave(k, amp):
        k = np.asarray(k, float)
        return core.cwf.CWF((V[mesh.E[:, 1]] - V[mesh.E[:, 0]]) @ k, np.full(len(V), amp),
                            np.exp(1j * (V @ k)))
    frames = np.arange(1, 5)
    deformed = np.stack([V + np.c_[0 * V[:, :2], 0.3 * t * (V[:, 0] - 0.5) ** 2]
                         for t in range(4)])
    A = bake.LayerSpec("A", ((1, wave((9, 0, 0), 0.05)), (4, wave((6, 6, 0), 0.05))))
    B = bake.LayerSpec("B", ((2, wave((0, 20, 0), 0.02)),), scale=2.0)

    def run(layers):
        inp = bake.WrinkleSpec(name="G", V=V, F=F, frames=frames, levels=1,
                               layers=tuple(layers), deformed=deformed)
        return bake.compute(inp, lambda f, m="": None, lambda: False).positions
    pa, pb, pab = run([A]), run([B]), run([A, B])
    up = ext.cwf_addon.bake.cache.upsampler(mesh, 1)
    for i in range(frames.size):
        X = up.fine_positions(deformed[i])
        da, db = pa[i] - X, pb[i] - X
        amp = max(np.abs(da).max(), np.abs(db).max())
        assert amp > 1e-3
        err = np.abs(pab[i] - X - (da + db)).max()
        assert err <= 1e-6 * amp + 4 * np.finfo(np.float32).eps * np.abs(X).max()


def test_switching_layers_re_designs_nothing(ext):
    """The UI re-designs the active designed keyframe when its layer's sources change, never
    because another layer (with other sources) became active."""
    ui = ext.cwf_addon.data.ui_state
    ob = _two_layers(ext)
    assert ui.object_changed(ob) is False            # first look at layer "Fine"
    ob.cwf.active_layer = 0
    assert ui.object_changed(ob) is False            # other sources, but another layer
    ob.cwf.active_layer = 1
    assert ui.object_changed(ob) is False
    ob.cwf.sources[0].wavelength = 0.3               # an edit in the panel
    assert ui.object_changed(ob) is True
