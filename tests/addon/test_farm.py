"""Render-farm job bundles: ``farm-job`` writes an OpenJD bundle that the real
runner (``openjd check`` / ``openjd run`` of openjd-cli) accepts and runs locally; the
result is bit-identical to a single-process ``python -m cwf_addon bake``; Solve tasks are
idempotent; a killed run completes on re-run; a bad object fails only its own tasks."""
import importlib
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import bpy

from tests.addon.helpers import plane_wave, sphere_object  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
OPENJD = shutil.which("openjd", path=str(Path(sys.executable).parent)) or shutil.which("openjd")
needs_openjd = pytest.mark.skipif(OPENJD is None, reason="openjd-cli is not installed")
KEYS = {"A": (1, 4, 7), "B": (2, 4, 7)}       # two objects x two segments each
WAVES = {"A": [(8, 3, 0), (3, 8, 0), (-6, 5, 2)], "B": [(-6, 5, 2), (8, 3, 0), (3, 8, 0)]}


def _env(tmp_path):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["BLENDER_USER_RESOURCES"] = str(tmp_path / "cwf-user")
    return env


def _worker():
    return f"{shlex.quote(sys.executable)} -m cwf_addon"


def _run(args, tmp_path, **kw):
    return subprocess.run(args, cwd=tmp_path, env=_env(tmp_path), capture_output=True,
                          text=True, timeout=kw.pop("timeout", 300), **kw)


def _cwf(args, tmp_path):
    return _run([sys.executable, "-m", "cwf_addon", *args], tmp_path)


def _scene(ext, path, level=1):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 7
    for name, frames in KEYS.items():
        ob, mesh = sphere_object(ext, level=level, name=name)
        for f, k in zip(frames, WAVES[name]):
            ext.cwf_addon.api.add_keyframe(ob, f, plane_wave(ext, mesh, k))
        ob.cwf.levels = 1
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_homefile(use_empty=True)
    return path


def _keys(blend, name):
    """{shape key name: (n, 3) float32} of ``name``_wrinkles in ``blend``."""
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    res = bpy.data.objects[f"{name}_wrinkles"]
    out = {}
    for kb in res.data.shape_keys.key_blocks:
        b = np.empty(len(kb.data) * 3, dtype=np.float32)
        kb.data.foreach_get("co", b)
        out[kb.name] = b.reshape(-1, 3)
    bpy.ops.wm.read_homefile(use_empty=True)
    return out


def _reference(tmp_path, shot):
    """Single-process bakes of A and B (python -m cwf_addon bake), one .blend each."""
    ref = {}
    for name in KEYS:
        out = tmp_path / f"ref_{name}.blend"
        r = _cwf(["bake", "--blend", str(shot), "--object", name, "--out", str(out),
                  "--quiet"], tmp_path)
        assert r.returncode == 0, r.stderr[-2000:]
        ref[name] = _keys(out, name)
    return ref


def _make_bundle(tmp_path, shot, *extra):
    bundle = tmp_path / "bundle"
    r = _cwf(["farm-job", "--blend", str(shot), "--out", str(bundle), "--output",
              str(tmp_path / "out"), "--cache", str(tmp_path / "cache"),
              "--worker-command", _worker(), *extra], tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    return bundle, r.stdout


def _params(bundle):
    """``-p NAME=VALUE`` arguments from the bundle's parameter_values.yaml."""
    yaml = pytest.importorskip("yaml")
    doc = yaml.safe_load((bundle / "parameter_values.yaml").read_text())
    return [a for p in doc["parameterValues"] for a in ("-p", f"{p['name']}={p['value']}")]


def _openjd(tmp_path, bundle, *args, timeout=300):
    return _run([OPENJD, "run", str(bundle / "template.yaml"), *_params(bundle), *args],
                tmp_path, timeout=timeout)


def _log(r):
    """The runner's errors and the end of its log (assertion messages)."""
    errs = [ln for ln in r.stdout.splitlines() if "ERROR" in ln or "error:" in ln]
    return "\n".join(errs[:5]) + "\n...\n" + r.stdout[-2000:] + r.stderr[-1000:]


def _cache_state(folder):
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(folder.iterdir())}


def test_template_yaml_round_trips_and_counts(ext, tmp_path):
    """The hand-written YAML reads back as the same data (PyYAML), and a 10-object,
    4-keyframe scene plans 30 Solve tasks and 10 Bake tasks."""
    yaml = pytest.importorskip("yaml")
    farm = importlib.import_module(ext.cwf_addon.__name__ + ".farm.bundle")
    objects = [(f"Obj {i}: 'x'", 3) for i in range(10)]
    t, values = farm.job_template(objects, tmp_path / "s.blend", tmp_path / "o",
                                  tmp_path / "c", frames=(1, 30),
                                  render=(1, 30), chunk=8)
    assert yaml.safe_load(farm.to_yaml(t)) == t
    assert yaml.safe_load(farm.parameter_values_yaml(values)) == \
        {"parameterValues": [{"name": k, "value": v} for k, v in values.items()]}
    assert farm.count_tasks(t) == {"Solve": 30, "Bake": 10, "Render": 40}
    flows = {p["name"]: p.get("dataFlow") for p in t["parameterDefinitions"]}
    assert flows == {"BlendFile": "IN", "OutputDir": "OUT", "CacheDir": "INOUT",
                     "WorkerCommand": None, "AddonPath": None}
    assert values["BlendFile"] == str((tmp_path / "s.blend").resolve())


@needs_openjd
def test_bundle_check_run_bit_identical_idempotent(ext, tmp_path):
    shot = _scene(ext, tmp_path / "shot.blend")
    bundle, text = _make_bundle(tmp_path, shot)
    assert "2 objects, Solve 4 tasks, Bake 2 tasks" in text
    assert sorted(os.listdir(bundle)) == [".cwf-output", "parameter_values.yaml",
                                          "template.yaml"]
    chk = _run([OPENJD, "check", str(bundle / "template.yaml")], tmp_path)
    assert chk.returncode == 0 and "passes validation" in chk.stdout, chk.stdout + chk.stderr
    t0 = time.perf_counter()
    r = _openjd(tmp_path, bundle, "--step", "Bake", "--run-dependencies")
    farm_s = time.perf_counter() - t0
    assert r.returncode == 0, _log(r)
    assert r.stdout.count("solved in") == 4 and r.stdout.count("from 2 cached segments") == 2
    t0 = time.perf_counter()
    ref = _reference(tmp_path, shot)
    print(f"openjd run {farm_s:.1f} s vs single-process bakes {time.perf_counter() - t0:.1f} s")
    for name in KEYS:
        got = _keys(tmp_path / "out" / f"{name}.blend", name)
        assert list(got) == list(ref[name]) == ["Basis"] + [f"frame_{f:04d}"
                                                            for f in range(1, 8)]
        for k in got:
            assert np.array_equal(got[k], ref[name][k]), (name, k)
    # Re-running a Solve task changes nothing (bytes and mtimes of the cache).
    cache = tmp_path / "cache"
    before = _cache_state(cache)
    assert len(before) == 4
    one = _openjd(tmp_path, bundle, "--step", "Solve", "-tp", "Object=B", "-tp", "Segment=1")
    assert one.returncode == 0 and "already in the cache, nothing to do" in one.stdout
    assert _cache_state(cache) == before
    # The Bake task never solves: without its segments it fails naming one, writes nothing.
    shutil.rmtree(cache)
    out_before = _cache_state(tmp_path / "out")
    bad = _openjd(tmp_path, bundle, "--step", "Bake", "-tp", "Object=A")
    assert bad.returncode != 0
    assert "segment 0 of object 'A'" in bad.stdout and "run its Solve task first" in bad.stdout
    assert _cache_state(tmp_path / "out") == out_before
    assert not cache.exists()


@needs_openjd
def test_killed_run_completes_and_bad_object_fails_alone(ext, tmp_path):
    shot = _scene(ext, tmp_path / "shot.blend", level=2)
    ref = _reference(tmp_path, shot)
    bundle, _ = _make_bundle(tmp_path, shot)
    cache = tmp_path / "cache"
    # Kill the runner (its whole process group) once the first segment is in the cache.
    p = subprocess.Popen([OPENJD, "run", str(bundle / "template.yaml"), *_params(bundle),
                          "--step", "Bake",
                          "--run-dependencies"], cwd=tmp_path, env=_env(tmp_path),
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and p.poll() is None:
            if cache.is_dir() and any(n.endswith(".npz") for n in os.listdir(cache)):
                break
            time.sleep(0.01)
        os.killpg(p.pid, signal.SIGKILL)
    finally:
        p.wait(timeout=60)
    n_done = len([n for n in os.listdir(cache) if n.endswith(".npz")])
    assert 1 <= n_done <= 4
    r = _openjd(tmp_path, bundle, "--step", "Bake", "--run-dependencies")
    assert r.returncode == 0, _log(r)
    assert r.stdout.count("nothing to do") >= n_done - 1   # at most one lost at the kill
    for name in KEYS:
        got = _keys(tmp_path / "out" / f"{name}.blend", name)
        assert all(np.array_equal(got[k], ref[name][k]) for k in ref[name]), name
    # Break B (its mesh loses a face: topology changed): only B's tasks fail.
    shutil.rmtree(cache)
    good = shot.read_bytes()
    bpy.ops.wm.open_mainfile(filepath=str(shot))
    me = bpy.data.objects["B"].data
    import bmesh
    bm = bmesh.new()
    bm.from_mesh(me)
    bm.faces.ensure_lookup_table()
    bmesh.ops.delete(bm, geom=[bm.faces[0]], context='FACES_ONLY')
    bm.to_mesh(me)
    bm.free()
    bpy.ops.wm.save_as_mainfile(filepath=str(shot))
    bpy.ops.wm.read_homefile(use_empty=True)
    r = _openjd(tmp_path, bundle, "--step", "Solve")       # A 0, A 1, then B fails
    assert r.returncode != 0 and r.stdout.count("solved in") == 2
    errs = [ln.split("\t", 1)[-1] for ln in r.stdout.splitlines() if "error: " in ln]
    assert len(errs) == 1 and "topology" in errs[0].lower(), errs
    a_entries = _cache_state(cache)
    assert len(a_entries) == 2
    # Fix the scene: the whole job now runs only B's solves, A's entries stay as they were.
    shot.write_bytes(good)
    r = _openjd(tmp_path, bundle, "--step", "Bake", "--run-dependencies")
    assert r.returncode == 0, _log(r)
    assert r.stdout.count("nothing to do") == 2 and r.stdout.count("solved in") == 2
    after = _cache_state(cache)
    assert {k: after[k] for k in a_entries} == a_entries


def test_farm_job_refusals(ext, tmp_path):
    shot = _scene(ext, tmp_path / "shot.blend")
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("user data")
    cli = ext.cwf_addon.cli
    assert cli.main(["farm-job", "--blend", str(shot), "--out", str(foreign)]) == 2
    assert sorted(os.listdir(foreign)) == ["keep.txt"]
    assert cli.main(["farm-job", "--blend", str(shot), "--object", "Nope",
                     "--out", str(tmp_path / "b")]) == 2
    assert not (tmp_path / "b").exists()
    assert cli.main(["farm-solve", "--blend", str(shot), "--cache", str(tmp_path / "c"),
                     "--object", "A", "--segment", "2"]) == 2
    assert not (tmp_path / "c").exists()


def test_render_task_writes_each_frame_atomically(ext, tmp_path):
    # the Render step's task on a baked file (Workbench, tiny): one image per frame, nothing
    # else left in the folder, a re-run replaces the images whole
    baked = tmp_path / "out"
    baked.mkdir()
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 2
    ob, mesh = sphere_object(ext, level=1, name="A")
    ext.cwf_addon.api.add_keyframe(ob, 1, plane_wave(ext, mesh, (8, 3, 0)))
    ext.cwf_addon.api.add_keyframe(ob, 2, plane_wave(ext, mesh, (3, 8, 0)))
    ext.cwf_addon.api.bake_object(ob, frames=(1, 2), levels=1)
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    scene.collection.objects.link(cam)
    cam.location = (0, -4, 0)
    cam.rotation_euler = (1.5708, 0, 0)
    scene.camera = cam
    scene.render.engine = 'BLENDER_WORKBENCH'
    scene.render.resolution_x, scene.render.resolution_y = 32, 24
    scene.render.image_settings.file_format = 'PNG'
    bpy.ops.wm.save_as_mainfile(filepath=str(baked / "A.blend"))
    bpy.ops.wm.read_homefile(use_empty=True)
    for _ in range(2):
        r = _cwf(["farm-render", "--baked", str(baked), "--file", "A", "--frames", "1:2"],
                 tmp_path)
        assert r.returncode == 0, r.stderr[-2000:]
        files = sorted(p.name for p in (baked / "render").iterdir())
        assert files == ["A_0001.png", "A_0002.png"], files
    for name in files:
        img = bpy.data.images.load(str(baked / "render" / name))
        assert tuple(img.size) == (32, 24)

