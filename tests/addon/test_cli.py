"""Headless CLI: ``blender -c cwf …`` handler in process, ``python -m cwf_addon …`` as a
subprocess; exit codes 0 / 2, one-line errors, nothing written on failure."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bpy

from tests.addon.helpers import icosphere, plane_wave, sphere_object  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def _scene_with_keyframe(ext, path=None):
    ob, mesh = sphere_object(ext, level=1)
    ext.cwf_addon.api.add_keyframe(ob, 1, plane_wave(ext, mesh, (8, 3, 0)))
    if path is not None:
        bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return ob, mesh


def _one_line_error(capsys, pattern):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("error: ")
    import re
    assert re.search(pattern, err[0]), err[0]


@pytest.mark.parametrize("argv, pattern", [
    (["bake"], "the following arguments are required: --object"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
    (["bake", "--object", "Nope", "--out", "OUT"], r"--object: no object named 'Nope' "
                                                   r"\(mesh objects: Base\)"),
    (["bake", "--object", "Base", "--frames", "5:1", "--out", "OUT"],
     "--frames: expected A:B with A <= B, got '5:1'"),
    (["bake", "--object", "Base", "--frames", "x", "--out", "OUT"], "--frames: expected A:B"),
    (["bake", "--object", "Base", "--out", "out.txt"], "--out: expected a .blend path"),
    (["bake", "--object", "Base", "--out", "no/such/dir/o.blend"], "--out: folder .* does not"),
    (["bake", "--object", "Base", "--levels", "-1", "--out", "OUT"], "object 'Base': levels: "
                                                                     "expected an integer "
                                                                     "0 .. 7, got -1"),
    (["bake", "--object", "Base"], "no file is open to save in place"),
    (["bake", "--object", "Base", "--blend", "missing.blend"], "--blend: no such file"),
    (["bake-data", "missing.json", "--out", "OUT"], "DATA.json: no such file"),
])
def test_bad_input_exits_2_with_one_line(ext, tmp_path, capsys, argv, pattern, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _scene_with_keyframe(ext)
    argv = [str(tmp_path / "out.blend") if a == "OUT" else a for a in argv]
    assert ext.cwf_addon.cli.cli_command(argv) == 2
    _one_line_error(capsys, pattern)
    assert sorted(os.listdir(tmp_path)) == []


def test_help_and_no_arguments(ext, capsys):
    assert ext.cwf_addon.cli.main(["--help"]) == 0
    assert "bake-data" in capsys.readouterr().out
    assert ext.cwf_addon.cli.main(["bake", "--help"]) == 0
    assert "--pc2" in capsys.readouterr().out
    assert ext.cwf_addon.cli.main([]) == 2


def test_bake_in_process_saves_out_and_in_place(ext, tmp_path, capsys):
    scene = tmp_path / "scene.blend"
    _scene_with_keyframe(ext, scene)
    out = tmp_path / "out.blend"
    assert ext.cwf_addon.cli.cli_command(["bake", "--object", "Base", "--frames", "2:4",
                                          "--levels", "1", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "[100%]" in text and "baked Base_wrinkles: 3 frames 2..4" in text
    # one keyframe: nothing to solve, so no segment cache beside the file (and none carried
    # over from other files of the session)
    assert sorted(os.listdir(tmp_path)) == ["out.blend", "scene.blend"]
    bpy.ops.wm.open_mainfile(filepath=str(out))
    res = bpy.data.objects["Base_wrinkles"]
    assert [k.name for k in res.data.shape_keys.key_blocks] == \
        ["Basis", "frame_0002", "frame_0003", "frame_0004"]
    # In place, with a PC2 cache and the object's levels.
    bpy.ops.wm.open_mainfile(filepath=str(scene))
    pc2 = tmp_path / "w.pc2"
    assert ext.cwf_addon.cli.cli_command(["bake", "--object", "Base", "--frames", "1:2",
                                          "--pc2", str(pc2), "--quiet"]) == 0
    bpy.ops.wm.open_mainfile(filepath=str(scene))
    res = bpy.data.objects["Base_wrinkles"]
    assert res.modifiers[0].type == 'MESH_CACHE' and res.data.shape_keys is None
    pos, start, _ = ext.cwf_addon.bake.pc2.read_pc2(pc2)
    assert pos.shape == (2, len(res.data.vertices), 3) and start == 1.0


def test_bake_single_flag(ext, tmp_path, monkeypatch):
    """--single reaches the bake as precision='single' (default: the object's setting)."""
    scene = tmp_path / "scene.blend"
    _scene_with_keyframe(ext, scene)
    bake = ext.cwf_addon.bake.bake
    seen = []
    orig = bake.bake_object

    def spy(*a, **k):
        seen.append(k.get("precision"))
        return orig(*a, **k)
    monkeypatch.setattr(bake, "bake_object", spy)
    for extra in ([], ["--single"]):
        assert ext.cwf_addon.cli.cli_command(["bake", "--object", "Base", "--frames", "2:3",
                                              "--levels", "1", "--quiet", *extra,
                                              "--out", str(tmp_path / "o.blend")]) == 0
        bpy.ops.wm.open_mainfile(filepath=str(scene))
    assert seen == [None, "single"]


def _run_module(args, cwd=ROOT, timeout=300):
    env = dict(os.environ)
    env["BLENDER_USER_RESOURCES"] = str(Path(cwd if cwd != ROOT else "/tmp") / "cwf-cli-user")
    return subprocess.run([sys.executable, "-m", "cwf_addon", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_python_m_cwf_addon_bake(ext, tmp_path):
    scene = tmp_path / "scene.blend"
    _scene_with_keyframe(ext, scene)
    out = tmp_path / "baked.blend"
    r = _run_module(["bake", "--blend", str(scene), "--object", "Base", "--frames", "1:3",
                     "--levels", "2", "--out", str(out)])
    assert r.returncode == 0, r.stderr[-2000:]
    assert "[100%]" in r.stdout and "baked Base_wrinkles: 3 frames 1..3" in r.stdout
    assert out.is_file()
    bad = _run_module(["bake", "--blend", str(scene), "--object", "Missing",
                       "--out", str(tmp_path / "never.blend")])
    assert bad.returncode == 2
    err = [ln for ln in bad.stderr.splitlines() if ln.startswith("error:")]
    assert err == ["error: --object: no object named 'Missing' (mesh objects: Base)"]
    assert not (tmp_path / "never.blend").exists()
    bpy.ops.wm.open_mainfile(filepath=str(out))
    res = bpy.data.objects["Base_wrinkles"]
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(bpy.data.objects["Base"])
    up = ext.core.subdivision.Upsampler(mesh, 2)
    c = ext.cwf_addon.api.get_keyframe(bpy.data.objects["Base"], 0)
    want = up(c.omega, None, c.amp * c.z).wrinkled(1.0).astype(np.float32)
    kb = res.data.shape_keys.key_blocks["frame_0002"]
    got = np.empty(len(kb.data) * 3, dtype=np.float32)
    kb.data.foreach_get("co", got)
    assert np.array_equal(got.reshape(-1, 3), want)


def _tiny_data_set(folder, core, num_frame=5):
    """A reference-format data set on an icosphere with target files (no edit needed)."""
    V, F = icosphere(1)
    mesh = core.TriMesh(V.astype(np.float32).astype(np.float64), F)
    folder.mkdir()
    core.io.write_obj(folder / "mesh.obj", mesh.V, mesh.F)
    k0, k1 = np.array([6.0, 0, 0]), np.array([0, 6.0, 0])
    for name, k in (("omega.txt", k0), ("omega_tar.txt", k1)):
        core.io.write_omega(folder / name, (mesh.V[mesh.E[:, 1]] - mesh.V[mesh.E[:, 0]]) @ k)
    core.io.write_zvals(folder / "zvals.txt", 0.02 * np.exp(1j * mesh.V @ k0))
    core.io.write_zvals(folder / "zvals_tar.txt", 0.02 * np.exp(1j * mesh.V @ k1))
    (folder / "data.json").write_text(
        '{"mesh_name": "mesh.obj", "num_frame": %d, "upsampled_times": 1, '
        '"init_omega": "omega.txt", "init_amp": "amp.txt", "region_local_details": []}'
        % num_frame)
    return folder / "data.json"


def test_python_m_cwf_addon_bake_data(ext, tmp_path):
    data = _tiny_data_set(tmp_path / "tiny", ext.core)
    out = tmp_path / "tiny.blend"
    r = _run_module(["bake-data", str(data), "--out", str(out)])
    assert r.returncode == 0, r.stderr[-2000:]
    assert "baked tiny_wrinkles: 5 frames 1..5" in r.stdout
    bpy.ops.wm.open_mainfile(filepath=str(out))
    ob = bpy.data.objects["tiny"]
    assert (bpy.context.scene.frame_start, bpy.context.scene.frame_end) == (1, 5)
    assert [k.frame for k in ob.cwf.keyframes] == [1, 5]
    assert len(bpy.data.objects["tiny_wrinkles"].data.shape_keys.key_blocks) == 6


def test_bake_data_bunny_frame_mapping(ext, tmp_path, capsys):
    """Scene frame 11 is data frame 10: its shape key equals the upsampled reference solution
    (optOmega/omega_10, optZvals/zvals_10) to float32 precision; frame 10 does not."""
    from tests.core.fixtures import BUNNY
    out = tmp_path / "bunny.blend"
    assert ext.cwf_addon.cli.main(["bake-data", str(BUNNY / "data.json"), "--out", str(out),
                                   "--frames", "10:11"], standalone=True) == 0
    assert "baked bunny_localRotation_wrinkles: 2 frames 10..11" in capsys.readouterr().out
    bpy.ops.wm.open_mainfile(filepath=str(out))
    base = bpy.data.objects["bunny_localRotation"]
    res = bpy.data.objects["bunny_localRotation_wrinkles"]
    io = ext.core.io
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(base)
    up = ext.core.subdivision.Upsampler(mesh, 2)
    want = up(io.read_omega(BUNNY / "optOmega" / "omega_10.txt"), None,
              io.read_zvals(BUNNY / "optZvals" / "zvals_10.txt")).wrinkled(1.0)

    def key(name):
        kb = res.data.shape_keys.key_blocks[name]
        b = np.empty(len(kb.data) * 3, dtype=np.float32)
        kb.data.foreach_get("co", b)
        return b.reshape(-1, 3)
    assert np.max(np.abs(key("frame_0011") - want)) < 5e-7       # measured 4.0e-8
    assert np.max(np.abs(key("frame_0010") - want)) > 1e-5


def test_a_script_calling_main_standalone_gets_the_property_groups(tmp_path):
    """``cli.main(argv, standalone=True)`` from a script (tools/demo.py's way) registers the
    property groups itself, as ``python -m cwf_addon`` does."""
    from tests.core.fixtures import BUNNY
    out = tmp_path / "bunny.blend"
    code = ("import sys\nimport cwf_addon.cli as cli\n"
            f"sys.exit(cli.main(['bake-data', {str(BUNNY / 'data.json')!r}, '--out', "
            f"{str(out)!r}, '--frames', '1:2', '--levels', '0', '--quiet'], "
            "standalone=True))\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert out.exists()
