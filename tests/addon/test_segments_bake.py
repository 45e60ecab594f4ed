"""Issue 13 in the add-on: the bake solves by segments through the object's cache (range
bakes, one changed keyframe, save → reopen, corrupt entries), per-segment regions, Solve
Every N Frames, and the timeline scrub of the interpolated frames."""
import os
from pathlib import Path

import bpy
import numpy as np
import pytest

from tests.addon.helpers import ctx, plane_wave, positions, sphere_object

FRAMES = (1, 5, 9, 13)


@pytest.fixture(autouse=True)
def fresh_session_cache(ext, tmp_path, monkeypatch):
    """Each test starts with an empty session cache (entries are content-addressed, so an
    earlier test's identical scene would otherwise be read from the cache)."""
    monkeypatch.setitem(ext.cwf_addon.bake.cache_files._state, "session_root", tmp_path / "session")


def _scene(ext, angles=(0.0, 0.6, 1.2, 1.8)):
    """A sphere with four imported plane-wave keyframes (three segments), levels 1."""
    ob, mesh = sphere_object(ext, level=2)
    ob.cwf.levels = 1
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = FRAMES[0], FRAMES[-1]
    for f, a in zip(FRAMES, angles):
        k = 4.0 * np.array([np.cos(a), np.sin(a), 0.3])
        ext.cwf_addon.api.add_keyframe(ob, f, plane_wave(ext, mesh, k, amp=0.01), mesh=mesh)
    return ob, mesh


def _bake(ext, ob, **kw):
    res, _ = ext.cwf_addon.api.bake_object(ob, **kw)
    return res, ext.cwf_addon.bake.segments.last_stats(ob.name)


def _keys(res):
    out = {}
    for kb in res.data.shape_keys.key_blocks[1:]:
        b = np.empty(len(kb.data) * 3, dtype=np.float32)
        kb.data.foreach_get("co", b)
        out[kb.name] = b.reshape(-1, 3)
    return out


def _solved(stats):
    return [(tuple(s["keyframes"]), s["cached"]) for s in stats["segments"]]


def test_range_bake_solves_only_the_segments_it_overlaps(ext):
    ob, _ = _scene(ext)
    _, st = _bake(ext, ob, frames=(1, 5))
    assert _solved(st) == [((1, 5), False)]
    _, st = _bake(ext, ob, frames=(6, 8))
    assert _solved(st) == [((5, 9), False)]
    _, st = _bake(ext, ob)
    assert _solved(st) == [((1, 5), True), ((5, 9), True), ((9, 13), False)]
    assert st["solved"] == 1
    _, st = _bake(ext, ob, frames=(9, 9))        # a keyframe alone: nothing to solve
    assert st["segments"] == [] and st["solved"] == 0


def test_changing_the_last_keyframe_resolves_one_segment_and_undo_reads_the_cache(ext):
    ob, mesh = _scene(ext)
    first, st = _bake(ext, ob)
    assert st["solved"] == 3
    before = _keys(first)
    old_last = ext.cwf_addon.api.get_keyframe(ob, 3)
    k = 4.0 * np.array([0.0, -1.0, 0.5])
    ext.cwf_addon.api.set_keyframe_arrays(ob, 3, plane_wave(ext, mesh, k, amp=0.02), mesh=mesh)
    second, st = _bake(ext, ob)
    assert _solved(st) == [((1, 5), True), ((5, 9), True), ((9, 13), False)]
    after = _keys(second)
    for f in range(1, 10):                       # frames of the unchanged segments
        assert np.array_equal(after[f"frame_{f:04d}"], before[f"frame_{f:04d}"]), f
    assert np.abs(after["frame_0011"] - before["frame_0011"]).max() > 1e-4
    folder = ext.cwf_addon.bake.cache_files.cache_folder(ob)
    assert len([n for n in os.listdir(folder) if n.endswith(".npz")]) == 4   # old one kept
    ext.cwf_addon.api.set_keyframe_arrays(ob, 3, old_last, mesh=mesh)       # "undo"
    third, st = _bake(ext, ob)
    assert st["solved"] == 0 and st["cached"] == 3
    assert all(np.array_equal(v, before[k]) for k, v in _keys(third).items())


def test_save_reopen_rebake_reads_every_segment_bit_identical(ext, tmp_blend):
    ob, _ = _scene(ext)
    first, st = _bake(ext, ob)                    # unsaved: the session's folder
    assert st["solved"] == 3
    before = _keys(first)
    session = ext.cwf_addon.bake.cache_files.cache_folder(ob)
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_blend))
    saved = tmp_blend.parent / "cwf_cache" / tmp_blend.name / "Base"   # keyed by file
    assert len(list(saved.glob("*.npz"))) == 3    # moved beside the file on the first save
    assert not list(Path(session).glob("*.npz"))
    bpy.ops.wm.open_mainfile(filepath=str(tmp_blend))
    ob = bpy.data.objects["Base"]
    assert ext.cwf_addon.bake.cache_files.cache_folder(ob) == str(saved)
    second, st = _bake(ext, ob)
    assert st["solved"] == 0 and all(s["cached"] for s in st["segments"])
    after = _keys(second)
    assert after.keys() == before.keys()
    for name in before:
        assert np.array_equal(after[name], before[name]), name


def test_a_corrupt_cache_entry_is_resolved(ext):
    ob, _ = _scene(ext)
    first, _ = _bake(ext, ob)
    before = _keys(first)
    folder = Path(ext.cwf_addon.bake.cache_files.cache_folder(ob))
    entry = sorted(folder.glob("*.npz"))[0]
    data = entry.read_bytes()
    entry.write_bytes(data[: len(data) // 2])        # truncated
    second, st = _bake(ext, ob)
    assert st["solved"] == 1
    after = _keys(second)
    for name in before:
        assert np.array_equal(after[name], before[name]), name


def test_segments_get_their_own_regions(ext):
    """Each segment's edit region is the regions where its keyframes differ, not the union
    of all regions (the defect of the single-region bake)."""
    core = ext.core
    ob, mesh = _scene(ext)
    x = mesh.V[:, 0]
    ra = core.regions.region_from_weights(mesh, (x > 0.5).astype(float), 0.5, 1)
    rb = core.regions.region_from_weights(mesh, (x < -0.5).astype(float), 0.5, 1)
    base = plane_wave(ext, mesh, (4.0, 0.0, 1.0), amp=0.01)

    def edit(cwf, mask):
        CWF = core.cwf.CWF
        z = np.where(mask, cwf.z * np.exp(0.5j), cwf.z)
        return CWF(cwf.omega.copy(), np.where(mask, cwf.amp * 1.5, cwf.amp), z)
    va, vb = ra.vertices(mesh), rb.vertices(mesh)
    k1 = edit(base, va)
    k2 = edit(k1, vb)
    kfs = [core.cwf.Keyframe(f, c) for f, c in ((1, base), (5, k1), (9, k2))]
    labels = ext.cwf_addon.bake.segments.segment_regions(mesh, kfs, [ra, rb])
    assert np.array_equal(labels[0].face_labels,
                          core.regions.labels_from_regions(mesh, [ra]).face_labels)
    assert np.array_equal(labels[1].face_labels,
                          core.regions.labels_from_regions(mesh, [rb]).face_labels)
    assert ext.cwf_addon.bake.segments.segment_regions(mesh, kfs, []) == [None, None]


def test_solve_every_n_frames_is_the_cores_guide_frames(ext):
    seg = ext.cwf_addon.bake.segments
    assert seg.guide_count(4, 1) is None and seg.guide_count(4, 4) == 2
    assert seg.guide_count(12, 4) == 4 and seg.guide_count(2, 2) == 2
    assert seg.guide_count(3, 2) == 3 and seg.guide_count(1, 3) is None
    with pytest.raises(ext.core.errors.CWFError, match="solve_every: expected an integer >= 1"):
        seg.guide_count(4, 0)
    ob, _ = _scene(ext)
    ob.cwf.solve_every = 2
    _, st = _bake(ext, ob)
    assert [s["guide_frames"] for s in st["segments"]] == [3, 3, 3]
    assert st["solved"] == 3
    ob.cwf.solve_every = 1
    _, st = _bake(ext, ob)                         # exact is another key: solved again
    assert st["solved"] == 3 and all("guide_frames" not in s for s in st["segments"])


def test_resolution_ratios_default_on_and_off_for_reference_data(ext):
    ob, mesh = _scene(ext)
    assert ob.cwf.use_resolution_ratios
    factor = ext.core.interpolation.resolution_factor(mesh)
    _, st = _bake(ext, ob, frames=(1, 5))
    assert st["segments"][0]["ratios"][1] == pytest.approx(1000.0 * factor, rel=1e-12)
    ob.cwf.use_resolution_ratios = False
    _, st = _bake(ext, ob, frames=(1, 5))
    assert st["segments"][0]["ratios"] == [1000.0, 1000.0]


def _scrub_equals_bake(ext, ob, frames):
    """Bake ``ob``, turn on its animated preview, scrub to each of ``frames`` and assert the
    preview equals the bake's shape key of that frame (float32, 1e-6 relative); returns the
    preview object and its positions at the last frame."""
    keys = _keys(_bake(ext, ob)[0])
    ext.cwf_addon.api.show_preview(ob, True)
    ob.cwf.preview_animation = True
    prev = ext.cwf_addon.viewport.preview.find_preview(ob)
    first = None
    for f in frames:
        bpy.context.scene.frame_set(f)
        got = positions(prev)
        assert np.abs(got - keys[f"frame_{f:04d}"]).max() <= 1e-6 * max(
            1.0, float(np.abs(got).max())), f
        first = got.copy() if first is None else first
    return prev, first


def test_scrubbing_shows_the_bakes_frames(ext):
    ob, _ = _scene(ext)
    prev, _ = _scrub_equals_bake(ext, ob, (3, 7, 11, 13))
    scene = bpy.context.scene
    scene.frame_set(3)
    a = positions(prev).copy()
    with ext.cwf_addon.viewport.frame_guard.suspended():        # the bake's sampling of a deforming base
        scene.frame_set(11)
    assert np.array_equal(positions(prev), a)
    ob.cwf.preview_animation = False             # off: scrubbing leaves the preview alone
    scene.frame_set(11)
    assert np.array_equal(positions(prev), a)


def test_scrub_checks_and_budgets_levels_raised_after_a_solve(ext, monkeypatch):
    """Levels raised after the solve: a scrub frame refuses a value above the maximum and
    one over the memory budget with the preview's messages, before building an upsampler;
    the timeline handler stays quiet and the preview keeps its last frame."""
    ob, _ = _scene(ext)
    prev, _ = _scrub_equals_bake(ext, ob, (3,))
    scrub, cache = ext.cwf_addon.viewport.scrub, ext.cwf_addon.bake.cache
    a = positions(prev).copy()
    top = ext.core.budget.MAX_LEVELS
    ob.cwf.levels = top + 1
    n = cache.size()
    with pytest.raises(ext.core.CWFError, match=f"levels: expected an integer 0 .. {top}"):
        scrub.show_frame(ob, 7)
    ob.cwf.levels = 3
    monkeypatch.setattr(ext.cwf_addon.bake.cost, "max_memory", lambda: 1 << 20)
    with pytest.raises(ext.core.CWFError, match="more than the memory budget"):
        scrub.show_frame(ob, 7)
    assert cache.size() == n
    bpy.context.scene.frame_set(7)               # the handler: no exception, nothing changed
    assert np.array_equal(positions(prev), a)


def test_scrubbing_follows_a_deforming_base_and_the_profile(ext):
    """The scrubbed frame is the bake's on a base moved by an animated shape key, with a
    sharp profile: the same fine surface S·P_f, its normals and a·P(φ)."""
    ob, mesh = _scene(ext)
    ob.shape_key_add(name="Basis")
    kb = ob.shape_key_add(name="Stretch", from_mix=False)
    co = mesh.V * np.array([1.3, 1.0, 0.8])
    kb.data.foreach_set("co", co.astype(np.float32).ravel())
    for f, v in ((FRAMES[0], 0.0), (FRAMES[-1], 1.0)):
        kb.value = v
        kb.keyframe_insert("value", frame=f)
    ob.cwf.profile, ob.cwf.profile_sharpness = 'FOLD', 0.8
    prev, at3 = _scrub_equals_bake(ext, ob, (3, 7, 13))
    assert np.abs(positions(prev) - at3).max() > 0.05      # it moved with the shape key
    ob.cwf.deform = 'OFF'                                   # the rest surface, as the bake
    _scrub_equals_bake(ext, ob, (13,))


def test_preview_solve_operator_reuses_the_cache(ext):
    ob, _ = _scene(ext)
    with ctx(ob):
        assert bpy.ops.cwf.preview_solve(solve_every=4) == {'FINISHED'}
    st = ext.cwf_addon.bake.segments.last_stats(ob.name)
    assert st["solved"] == 3 and ob.cwf.show_preview and ob.cwf.preview_animation
    with ctx(ob):
        assert bpy.ops.cwf.preview_solve(solve_every=4) == {'FINISHED'}
    assert ext.cwf_addon.bake.segments.last_stats(ob.name)["solved"] == 0
    # the bake at the object's exact setting is a different solve; then everything is cached
    _bake(ext, ob)
    with ctx(ob):
        assert bpy.ops.cwf.preview_solve() == {'FINISHED'}
    assert ext.cwf_addon.bake.segments.last_stats(ob.name)["solved"] == 0


def test_a_failed_bake_leaves_the_cache_as_it_was(ext, tmp_blend, monkeypatch):
    # a refusal changes nothing: segments solved by a bake that then fails (here
    # its write step) are removed again, and so are the folders it created
    ob, _ = _scene(ext)
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_blend))
    root = tmp_blend.parent / "cwf_cache"
    assert not root.exists()
    CWFError = ext.core.errors.CWFError

    def fail(*a, **k):
        raise CWFError("the disk is full")
    monkeypatch.setattr(ext.cwf_addon.bake.bake, "write", fail)
    with pytest.raises(CWFError, match="disk is full"):
        ext.cwf_addon.api.bake_object(ob, frames=(FRAMES[0], FRAMES[1]))
    assert not root.exists()
    monkeypatch.undo()
    _bake(ext, ob, frames=(FRAMES[0], FRAMES[1]))          # succeeds: one segment kept
    kept = sorted(root.glob("*/*/*.npz"))
    assert len(kept) == 1
    monkeypatch.setattr(ext.cwf_addon.bake.bake, "write", fail)
    with pytest.raises(CWFError):
        ext.cwf_addon.api.bake_object(ob)                  # solves two more, then fails
    assert sorted(root.glob("*/*/*.npz")) == kept           # the earlier entry stays


def _folder_listing(root):
    return sorted(str(p.relative_to(root)) for p in Path(root).rglob("*")) \
        if Path(root).exists() else []


def test_auto_parallel_picks_processes_for_big_segments_only(ext, monkeypatch):
    """segments.PARALLEL = 'auto' (the default): worker processes only when at least two
    segments to solve have AUTO_MIN_WORK vertex-frames and workers > 1 (whatever the load);
    the result is bit-identical either way."""
    segs, par = ext.cwf_addon.bake.segments, ext.core.interpolation.parallel
    assert segs.PARALLEL == "auto"
    monkeypatch.setattr(par.os, "getloadavg", lambda: (50.0,) * 3, raising=False)
    ob, mesh = _scene(ext)
    inp = ext.cwf_addon.bake.bake.gather(ob)
    _, tasks, _ = segs.segment_tasks_of(inp)
    tasks = [t.kwargs() for t in tasks]                         # the core's keyword dicts
    work = mesh.n_vertices * (FRAMES[1] - FRAMES[0] + 1)        # 5 frames per segment
    assert work < par.AUTO_MIN_WORK
    assert par.auto_mode(mesh, tasks, 2) == "serial"            # too small to repay start-up
    monkeypatch.setattr(par, "AUTO_MIN_WORK", work)
    assert par.auto_mode(mesh, tasks, 2) == "process"
    assert par.auto_mode(mesh, tasks, 1) == "serial"            # one worker
    assert par.auto_mode(mesh, tasks[:1], 2) == "serial"        # one segment to solve
    res, st = _bake(ext, ob, workers=2)
    assert st["solved"] == 3 and {(s["parallel"], s["workers"]) for s in st["segments"]} \
        == {("process", 2)}
    parallel_keys = _keys(res)
    files = ext.cwf_addon.bake.cache_files
    monkeypatch.setitem(files._state, "session_root", Path(str(files.session_root()) + "-b"))
    res, st = _bake(ext, ob, workers=1)
    assert st["solved"] == 3 and {s["parallel"] for s in st["segments"]} == {"serial"}
    serial_keys = _keys(res)
    assert serial_keys.keys() == parallel_keys.keys()
    assert all(np.array_equal(serial_keys[k], parallel_keys[k]) for k in serial_keys)
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ext.core.errors.CWFError, match="workers: expected an integer"):
            ext.cwf_addon.api.bake_object(ob, workers=bad)


def test_cancel_during_a_process_bake_leaves_no_worker_and_no_cache_entry(ext, monkeypatch):
    """Esc while worker processes solve: the bake raises Cancelled, every worker is gone,
    the cache folder is unchanged (no entry, no temporary file) and no result was made."""
    segs, par = ext.cwf_addon.bake.segments, ext.core.interpolation.parallel
    monkeypatch.setattr(par, "AUTO_MIN_WORK", 1)
    monkeypatch.setattr(par, "default_workers", lambda: 2)
    ob, _ = _scene(ext)
    _bake(ext, ob, frames=(FRAMES[0], FRAMES[1]))               # one entry already there
    root = ext.cwf_addon.bake.cache_files.session_root()
    before = _folder_listing(root)
    assert len([p for p in before if p.endswith(".npz")]) == 1
    seen = []

    def progress(f, msg=""):
        if "Newton iteration" in msg:                            # a worker is mid-solve
            seen.append(msg)

    with pytest.raises(ext.core.errors.Cancelled):
        ext.cwf_addon.api.bake_object(ob, progress=progress, should_cancel=lambda: bool(seen))
    assert seen and ext.core.interpolation.processes.live_workers() == []
    assert _folder_listing(root) == before
    assert "Base_wrinkles" in bpy.data.objects                  # the first bake's result
    res, st = _bake(ext, ob)                                    # then it bakes as usual
    assert st["solved"] == 2 and {s["parallel"] for s in st["segments"]
                                  if not s["cached"]} == {"process"}
