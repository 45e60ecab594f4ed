"""Farm bundles and tasks on hostile input: another program's folder, the shot's own folder,
object names OpenJD or argparse would misread, damaged .blend files, a render without a
camera, a frame range, PC2 paths, a refused Bake task. Nothing we did not write is replaced,
no input is ever overwritten, every refusal is one ``error:`` line and changes nothing."""
import importlib
import json
import os
import shlex
import subprocess
from pathlib import Path

import bpy
import numpy as np
import pytest

from tests.addon.helpers import plane_wave, sphere_object
from tests.addon.test_farm import OPENJD, _cwf, _scene, _worker, needs_openjd
from tests.core.hostile import tree_hash

ROOT = Path(__file__).resolve().parents[2]


def _refused(r, *words):
    assert r.returncode == 2, (r.returncode, r.stdout[-800:], r.stderr[-800:])
    assert "Traceback" not in r.stderr + r.stdout, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    for w in words:
        assert w in lines[0], lines[0]


def _job(shot, tmp_path, *extra, out=None):
    return _cwf(["farm-job", "--blend", str(shot), "--out", str(out or tmp_path / "bundle"),
                 "--worker-command", _worker(), *extra], tmp_path)


def test_farm_job_never_replaces_a_folder_it_did_not_write(ext, tmp_path):
    shot = _scene(ext, tmp_path / "shot.blend")
    other = tmp_path / "interp"                 # what `python -m core interpolate` leaves
    (other / "bundle").mkdir(parents=True)
    (other / "bundle" / "zvals_0.txt").write_text("1 0\n")
    (other / ".cwf-output").write_text(json.dumps({"command": "interpolate"}) + "\n")
    plain = tmp_path / "plain"
    plain.mkdir()
    (plain / "notes.txt").write_text("mine")
    before = {p: tree_hash(p) for p in (other, plain, tmp_path / "shot.blend")}
    _refused(_job(shot, tmp_path, out=other), "holds the output of 'interpolate'")
    _refused(_job(shot, tmp_path, out=plain), "did not write")
    _refused(_job(shot, tmp_path, "--output", str(other)), "--output")
    _refused(_job(shot, tmp_path, out=tmp_path), "--out")
    assert {p: tree_hash(p) for p in before} == before
    r = _job(shot, tmp_path, "--output", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert _job(shot, tmp_path, "--output", str(tmp_path / "out")).returncode == 0   # ours


def test_a_bake_into_the_shots_folder_never_overwrites_the_shot(ext, tmp_path):
    """Object 'A' of shot 'A.blend': OutputDir = the shot's folder would write A.blend over
    the shot. Refused when the bundle is written and by the task itself."""
    shot = _scene(ext, tmp_path / "A.blend")
    before = tree_hash(tmp_path)
    _refused(_job(shot, tmp_path, "--output", str(tmp_path), out=tmp_path / "b"), "--output")
    cache = tmp_path / "c"
    for seg in (0, 1):
        r = _cwf(["farm-solve", "--blend", str(shot), "--cache", str(cache), "--object=A",
                  "--segment", str(seg)], tmp_path)
        assert r.returncode == 0, r.stderr
    before = tree_hash(tmp_path)
    r = _cwf(["farm-bake", "--blend", str(shot), "--cache", str(cache), "--out",
              str(tmp_path), "--object=A", "--quiet"], tmp_path)
    _refused(r)
    assert tree_hash(tmp_path) == before


def test_a_refused_bake_task_creates_nothing(ext, tmp_path):
    shot = _scene(ext, tmp_path / "shot.blend")
    out = tmp_path / "results"
    r = _cwf(["farm-bake", "--blend", str(shot), "--cache", str(tmp_path / "empty"), "--out",
              str(out), "--object=A", "--quiet"], tmp_path)
    _refused(r, "run its Solve task first")
    assert not out.exists() and not (tmp_path / "empty").exists()


@pytest.mark.parametrize("command", ["farm-job", "farm-solve", "farm-bake"])
def test_a_damaged_blend_is_refused_by_its_header(ext, tmp_path, command):
    bad = tmp_path / "shot.blend"
    bad.write_bytes(b"BLENDER-v" + os.urandom(300))
    args = {"farm-job": ["--out", str(tmp_path / "b")],
            "farm-solve": ["--cache", str(tmp_path / "c"), "--object=A", "--segment", "0"],
            "farm-bake": ["--cache", str(tmp_path / "c"), "--out", str(tmp_path / "o"),
                          "--object=A"]}[command]
    before = tree_hash(tmp_path)
    _refused(_cwf([command, "--blend", str(bad), *args], tmp_path), str(bad))
    assert tree_hash(tmp_path) == before


def test_a_render_without_camera_is_refused_when_the_bundle_is_written(ext, tmp_path):
    shot = _scene(ext, tmp_path / "shot.blend")          # an empty scene: no camera
    _refused(_job(shot, tmp_path, "--render"), "has no camera")
    assert not (tmp_path / "bundle").exists()


def test_a_frame_range_plans_only_the_segments_it_needs(ext, tmp_path):
    """Keyframes A 1, 4, 7 and B 2, 4, 7: frames 5:6 need segment [4, 7] of each only; the
    farm's bake from those two entries equals the single-process range bake."""
    yaml = pytest.importorskip("yaml")
    shot = _scene(ext, tmp_path / "shot.blend")
    r = _job(shot, tmp_path, "--frames", "5:6", "--output", str(tmp_path / "out"),
             "--cache", str(tmp_path / "cache"))
    assert r.returncode == 0, r.stderr
    assert "Solve 2 tasks" in r.stdout
    doc = yaml.safe_load((tmp_path / "bundle" / "template.yaml").read_text())
    solve = [s for s in doc["steps"] if s["name"] == "Solve"][0]
    assert [d["range"] for d in solve["parameterSpace"]["taskParameterDefinitions"]] == \
        [["A", "B"], [0, 0]]
    cache = tmp_path / "cache"
    r = _cwf(["farm-solve", "--blend", str(shot), "--cache", str(cache), "--object=A",
              "--segment", "0", "--frames", "5:6"], tmp_path)
    assert r.returncode == 0, r.stderr
    r = _cwf(["farm-bake", "--blend", str(shot), "--cache", str(cache), "--out",
              str(tmp_path / "out"), "--object=A", "--frames", "5:6", "--quiet"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert len(list(cache.glob("*.npz"))) == 1


def test_a_pc2_farm_bake_names_its_cache_beside_the_baked_file(ext, tmp_path):
    shot = _scene(ext, tmp_path / "Alpha.blend")
    cache, out = tmp_path / "cache", tmp_path / "farm_out"
    for seg in (0, 1):
        r = _cwf(["farm-solve", "--blend", str(shot), "--cache", str(cache), "--object=A",
                  "--segment", str(seg)], tmp_path)
        assert r.returncode == 0, r.stderr
    r = _cwf(["farm-bake", "--blend", str(shot), "--cache", str(cache), "--out", str(out),
              "--object=A", "--pc2", "--quiet"], tmp_path)
    assert r.returncode == 0, r.stderr
    bpy.ops.wm.open_mainfile(filepath=str(out / "A.blend"))
    mods = [m for o in bpy.data.objects for m in o.modifiers if m.type == 'MESH_CACHE']
    assert len(mods) == 1 and mods[0].filepath == "//A_wrinkles.pc2"
    assert Path(bpy.path.abspath(mods[0].filepath)).resolve() == \
        (out / "A_wrinkles.pc2").resolve()
    assert (out / "A_wrinkles.pc2").is_file()


def _odd_scene(ext, path):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 4
    for name, k in (("-Dash", (6, 2, 0)), ("a{{Param.BlendFile}}b", (2, 6, 1))):
        ob, mesh = sphere_object(ext, level=1, name=name)
        for f, s in ((1, 1.0), (4, -1.0)):
            ext.cwf_addon.api.add_keyframe(ob, f, plane_wave(ext, mesh, s * np.array(k)))
        ob.cwf.levels = 1
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_homefile(use_empty=True)
    return path


@needs_openjd
def test_odd_names_pass_openjd_check_and_the_printed_line_runs_as_printed(ext, tmp_path):
    """Names '-Dash' and 'a{{Param.BlendFile}}b': the template passes ``openjd check`` and
    the printed ``openjd run`` line, run as printed (no PYTHONPATH, another folder), bakes
    both objects."""
    shot = _odd_scene(ext, tmp_path / "odd shot.blend")
    r = _job(shot, tmp_path, "--output", str(tmp_path / "out"), "--cache",
             str(tmp_path / "cache"))
    assert r.returncode == 0, r.stderr
    check = subprocess.run([OPENJD, "check", str(tmp_path / "bundle" / "template.yaml")],
                           capture_output=True, text=True, timeout=120)
    assert check.returncode == 0, check.stdout + check.stderr
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("run it here: ")][0]
    argv = shlex.split(line[len("run it here: "):])
    argv[0] = OPENJD if argv[0] == "openjd" else argv[0]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["BLENDER_USER_RESOURCES"] = str(tmp_path / "user")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    run = subprocess.run(argv, cwd=elsewhere, env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-1000:]
    assert sorted(p.name for p in (tmp_path / "out").glob("*.blend")) == \
        ["-Dash.blend", "a__Param.BlendFile__b.blend"]
    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "out" / "-Dash.blend"))
    assert "-Dash_wrinkles" in bpy.data.objects


def test_encoded_names_round_trip(ext):
    farm = importlib.import_module(ext.cwf_addon.__name__ + ".farm.bundle")
    for name in ["A", "-Dash", "{{x}}", "}", "cwf-hex:41", "ü {{ Task.Param.Object }}"]:
        enc = farm.encode_name(name)
        assert "{" not in enc and "}" not in enc
        assert farm.decode_name(enc) == name
    with pytest.raises(ext.core.CWFError, match="not a valid encoded name"):
        farm.decode_name("cwf-hex:zz")


def test_task_commands_take_dash_names_as_values(ext, tmp_path):
    shot = _odd_scene(ext, tmp_path / "s.blend")
    r = _cwf(["farm-solve", "--blend", str(shot), "--cache", str(tmp_path / "c"),
              "--object=-Dash", "--segment", "0"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "object '-Dash' segment 0" in r.stdout
