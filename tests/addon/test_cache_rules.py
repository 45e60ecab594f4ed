"""Where the segment cache goes and what it keeps: keyed by .blend file, other layers' and
files' entries never deleted, an undone change or an un-soloed layer read back from the cache,
a size budget (least recently used first); the CLI's cache beside its output (``--cache``,
``--no-cache``), said on stdout, tampered entries re-solved bit-identically."""
import os
from pathlib import Path

import bpy
import numpy as np
import pytest

from tests.addon.helpers import plane_wave, sphere_object
from tests.addon.hostile_cli import run_cli, scene_blend, snapshot


@pytest.fixture(autouse=True)
def fresh_session_cache(ext, tmp_path, monkeypatch):
    monkeypatch.setitem(ext.cwf_addon.bake.cache_files._state, "session_root", tmp_path / "session")


def _stats(ext, ob, layer=None):
    name = ext.cwf_addon.data.layers.layer_name(ob, layer)
    return ext.cwf_addon.bake.segments.last_stats(name)


def _shape(res):
    out = {}
    for kb in res.data.shape_keys.key_blocks:
        b = np.empty(3 * len(kb.data), np.float32)
        kb.data.foreach_get("co", b)
        out[kb.name] = b
    return out


def _entries(folder):
    return sorted(p.name for p in Path(folder).glob("*.npz")) if folder else []


def test_two_files_in_one_folder_keep_their_own_entries(ext, tmp_path):
    """a.blend and b.blend beside each other, each with an object 'Base' (other keyframes):
    baking one never deletes the other's entries; each re-bakes from its cache."""
    folders = {}
    for name, k in (("a", (8, 3, 0)), ("b", (3, 8, 0))):
        bpy.ops.wm.read_homefile(use_empty=True)
        scene_blend(ext, tmp_path / f"{name}.blend", keyframes=((1, k), (3, (-6, 5, 2))))
        ob = bpy.data.objects["Base"]
        ext.cwf_addon.api.bake_object(ob)
        folders[name] = ext.cwf_addon.bake.cache_files.cache_folder(ob)
        assert _stats(ext, ob)["solved"] == 1
    assert folders["a"] != folders["b"]
    assert Path(folders["a"]) == tmp_path / "cwf_cache" / "a.blend" / "Base"
    assert len(_entries(folders["a"])) == 1 and len(_entries(folders["b"])) == 1
    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "a.blend"))
    ext.cwf_addon.api.bake_object(bpy.data.objects["Base"])
    assert _stats(ext, bpy.data.objects["Base"])["solved"] == 0


def _two_layers(ext):
    bpy.ops.wm.read_homefile(use_empty=True)
    ob, mesh = sphere_object(ext, level=1)
    ob.cwf.levels = 1
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, 5
    api = ext.cwf_addon.api
    for f, k in ((1, (8, 3, 0)), (5, (3, 8, 0))):
        api.add_keyframe(ob, f, plane_wave(ext, mesh, k), mesh=mesh)
    api.add_layer(ob, "Fine")
    for f, k in ((1, (0, 9, 4)), (5, (9, 0, 4))):
        api.add_keyframe(ob, f, plane_wave(ext, mesh, k, amp=0.004), mesh=mesh)
    return ob, mesh


def test_a_solo_or_named_layer_bake_keeps_the_other_layers_entries(ext):
    ob, _ = _two_layers(ext)
    api = ext.cwf_addon.api
    full, _ = api.bake_object(ob)
    before = _shape(full)
    folder = ext.cwf_addon.bake.cache_files.cache_folder(ob)
    both = _entries(folder)
    assert len(both) == 2
    api.set_layer_solo(ob, 1, True)
    api.bake_object(ob)
    assert _entries(folder) == both
    api.bake_object(ob, layers=["Wrinkles"])
    assert _entries(folder) == both
    api.set_layer_solo(ob, 1, False)                 # un-solo: everything from the cache
    again, _ = api.bake_object(ob)
    assert [_stats(ext, ob, x)["solved"] for x in ob.cwf.layers] == [0, 0]
    assert all(np.array_equal(v, before[k]) for k, v in _shape(again).items())


def test_the_budget_evicts_least_recently_used_entries_first(ext, monkeypatch):
    """Versions v1, v2, v3 of the last keyframe baked in turn, room for two and a half
    entries: v3's bake evicts v1 (least recently used), v2 is still read from the cache,
    v1 is re-solved and then v3 goes (v2 was used more recently)."""
    ob, mesh = sphere_object(ext, level=1)
    ob.cwf.levels = 1
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, 3
    api = ext.cwf_addon.api
    api.add_keyframe(ob, 1, plane_wave(ext, mesh, (8, 3, 0)), mesh=mesh)
    api.add_keyframe(ob, 3, plane_wave(ext, mesh, (3, 8, 0)), mesh=mesh)
    folder = ext.cwf_addon.bake.cache_files.cache_folder(ob)
    waves = {"v1": (3, 8, 0), "v2": (-6, 5, 2), "v3": (5, -6, 1)}
    entry = {}

    def bake(v):
        api.set_keyframe_arrays(ob, 1, plane_wave(ext, mesh, waves[v]), mesh=mesh)
        had = set(_entries(folder))
        api.bake_object(ob)
        entry.setdefault(v, (set(_entries(folder)) - had or {None}).pop())
        return _stats(ext, ob)["solved"]

    assert bake("v1") == 1 and bake("v2") == 1
    size = max(p.stat().st_size for p in Path(folder).glob("*.npz"))
    monkeypatch.setattr(ext.cwf_addon.bake.cache_rules, "BUDGET", 2 * size + size // 2)
    assert bake("v3") == 1
    assert set(_entries(folder)) == {entry["v2"], entry["v3"]}
    assert bake("v2") == 0
    assert bake("v1") == 1
    assert set(_entries(folder)) == {entry["v1"], entry["v2"]}


# ------------------------------------------------------------------ the command line
def _notes(r):
    return [ln for ln in r.stdout.splitlines() if ln.startswith("note: segment cache")]


def test_cli_cache_goes_beside_the_output_and_says_so(ext, tmp_path):
    shot_dir, out_dir = tmp_path / "shot", tmp_path / "elsewhere"
    shot_dir.mkdir()
    out_dir.mkdir()
    scene_blend(ext, shot_dir / "shot.blend")
    before = snapshot(shot_dir)
    argv = ["bake", "--blend", shot_dir / "shot.blend", "--object", "Base", "--quiet",
            "--out", out_dir / "out.blend"]
    r = run_cli(argv, tmp_path)
    assert r.returncode == 0, r.stderr
    assert snapshot(shot_dir) == before                 # nothing beside the input
    folder = out_dir / "cwf_cache" / "out.blend" / "Base"
    assert len(_entries(folder)) == 1
    assert _notes(r) == [f"note: segment cache: {folder} (1 segment(s) solved, "
                         f"0 read from the cache)"]
    r = run_cli(argv, tmp_path)
    assert r.returncode == 0 and "0 segment(s) solved, 1 read" in _notes(r)[0]
    # an entry altered after the fact: ignored, re-solved, the same bake
    bpy.ops.wm.open_mainfile(filepath=str(out_dir / "out.blend"))
    a = _shape(bpy.data.objects["Base_wrinkles"])
    entry = folder / _entries(folder)[0]
    with np.load(entry) as d:
        arrays = {k: np.array(d[k]) for k in d.files}
    arrays["z"] = arrays["z"] * 1e6
    with open(entry, "wb") as fh:
        np.savez(fh, **arrays)
    r = run_cli(argv, tmp_path)
    assert r.returncode == 0, r.stderr
    notes = "\n".join(_notes(r))
    assert "1 segment(s) solved" in notes and "ignored and re-solved: checksum" in notes
    bpy.ops.wm.open_mainfile(filepath=str(out_dir / "out.blend"))
    b = _shape(bpy.data.objects["Base_wrinkles"])
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def test_cli_cache_options_and_a_cache_that_cannot_be_written(ext, tmp_path):
    scene_blend(ext, tmp_path / "shot.blend")
    base = ["bake", "--blend", tmp_path / "shot.blend", "--object", "Base", "--quiet"]
    r = run_cli(base + ["--out", tmp_path / "a.blend", "--no-cache"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert _notes(r) == ["note: segment cache: none (--no-cache)"]
    assert not list(tmp_path.rglob("*.npz"))
    r = run_cli(base + ["--out", tmp_path / "b.blend", "--cache", tmp_path / "mine"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert len(_entries(tmp_path / "mine" / "Base")) == 1
    (tmp_path / "file").write_text("in the way")      # as a read-only folder: writes fail
    r = run_cli(base + ["--out", tmp_path / "c.blend", "--cache", tmp_path / "file" / "x"],
                tmp_path)
    assert r.returncode == 0, r.stderr
    assert "could not be written" in _notes(r)[0] and "baked without it" in _notes(r)[0]
    assert (tmp_path / "c.blend").is_file()
    r = run_cli(base + ["--out", tmp_path / "d.blend", "--cache", tmp_path / "file"],
                tmp_path)
    assert r.returncode == 2 and "--cache exists and is not a folder" in r.stderr
    h = run_cli(["bake", "--help"], tmp_path)
    assert "cwf_cache/<output file name>/" in " ".join(h.stdout.split())
    assert "--no-cache" in h.stdout


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="needs POSIX permissions (not root)")
def test_cli_bakes_from_a_read_only_shot_folder(ext, tmp_path):
    shot = tmp_path / "ro"
    shot.mkdir()
    scene_blend(ext, shot / "shot.blend")
    shot.chmod(0o555)
    try:
        r = run_cli(["bake", "--blend", shot / "shot.blend", "--object", "Base", "--quiet",
                     "--out", tmp_path / "out.blend"], tmp_path)
        assert r.returncode == 0, r.stderr
        assert not (shot / "cwf_cache").exists()
    finally:
        shot.chmod(0o755)
