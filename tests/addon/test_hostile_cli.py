"""Issue 11's promise for ``python -m cwf_addon bake|bake-data`` on generated bad input,
each run a subprocess: exit 2 with one ``error:`` line naming the file or object and the
folder unchanged (hashed before/after), or exit 0 with finite results, only the outputs
named written, and no object the bake did not make deleted."""
import json
import shutil

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import bpy

from tests.addon.hostile_cli import (assert_finite_blend, assert_promise, run_cli,  # noqa: E402
                                     scene_blend, snapshot)
from tests.core.hostile import make_dataset  # noqa: E402

SETTINGS = settings(max_examples=8, deadline=None, derandomize=True,
                    phases=[Phase.explicit, Phase.generate],   # no shrinking: subprocesses
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])

ARRAY_KINDS = ["delete", "string", "ints", "short", "long", "1e308", "nan", "inf", "negative"]
SETTING_KINDS = ["scale_nan", "scale_inf", "scale_neg", "scale_huge", "levels_99",
                 "kf_frame_max", "scene_million", "fingerprint", "n_vertices",
                 "pc2_outside", "pc2_absolute", "pc2_inside", "foreign_result",
                 "foreign_named", "none"]


def _tamper_array(item, key, kind):
    x = np.array(item[key], dtype=np.float64)
    del item[key]              # assigning over an existing array keeps its type and length
    if kind == "delete":
        pass
    elif kind == "string":
        item[key] = "not an array"
    elif kind == "ints":
        item[key] = [1] * x.size
    elif kind == "short":
        item[key] = x[:-1]
    elif kind == "long":
        item[key] = np.concatenate([x, x])
    else:
        x[x.size // 2] = {"1e308": 1e308, "nan": np.nan, "inf": np.inf, "negative": -1.0}[kind]
        item[key] = x


def _tamper_setting(ob, kind, work):
    s = ob.cwf
    if kind.startswith("scale_"):
        s["displacement_scale"] = {"scale_nan": float("nan"), "scale_inf": float("inf"),
                                   "scale_neg": -1.0, "scale_huge": 1e300}[kind]
    elif kind == "levels_99":
        s["levels"] = 99
    elif kind == "kf_frame_max":
        s.keyframes[1].frame = 2 ** 31 - 1
    elif kind == "scene_million":
        bpy.context.scene.frame_end = 1_048_574
    elif kind == "fingerprint":
        s.keyframes[0].fingerprint = "0" * 40
    elif kind == "n_vertices":
        s.keyframes[0].n_vertices = 10 ** 9
    elif kind.startswith("pc2_"):
        s.use_pc2 = True
        s.pc2_path = {"pc2_outside": "//../outside/x.pc2",
                      "pc2_absolute": str(work.parent / "outside" / "y.pc2"),
                      "pc2_inside": "//cache.pc2"}[kind]
    elif kind.startswith("foreign_"):
        name = "Mine" if kind == "foreign_result" else "Base_wrinkles"
        mine = bpy.data.objects.new(name, bpy.data.meshes.new("user mesh"))
        bpy.context.scene.collection.objects.link(mine)
        s.result = mine


@pytest.fixture()
def work(tmp_path):
    w = tmp_path / "w"
    w.mkdir()
    (tmp_path / "outside").mkdir()
    return w


def _bake_tampered(ext, work, tamper, in_place):
    """Save a scene changed by ``tamper(ob)``, bake it from the command line; returns
    (CompletedProcess, the output .blend's name). The promise is asserted here."""
    for p in list(work.iterdir()) + list((work.parent / "outside").iterdir()):
        shutil.rmtree(p) if p.is_dir() else p.unlink()
    bpy.ops.wm.read_homefile(use_empty=True)
    ob = scene_blend(ext, None)
    tamper(ob)
    bpy.ops.wm.save_as_mainfile(filepath=str(work / "scene.blend"))
    before, outside = snapshot(work), snapshot(work.parent / "outside")
    argv = ["bake", "--blend", "scene.blend", "--object", "Base", "--quiet",
            "--max-memory", "2G"]
    argv += [] if in_place else ["--out", "out.blend"]
    r = run_cli(argv, work)
    outputs = ["scene.blend" if in_place else "out.blend", "cache.pc2"]
    assert_promise(r, work, before, outputs, ["scene.blend", "object 'Base'"])
    assert snapshot(work.parent / "outside") == outside
    if r.returncode == 0:
        assert_finite_blend(ext, work / outputs[0])
    return r, outputs[0]


@SETTINGS
@given(kf=st.integers(0, 1), key=st.sampled_from(["_omega", "_amp", "_z"]),
       kind=st.sampled_from(ARRAY_KINDS), in_place=st.booleans())
def test_tampered_stored_arrays(ext, work, kf, key, kind, in_place):
    r, _ = _bake_tampered(ext, work, lambda ob: _tamper_array(ob.cwf.keyframes[kf], key, kind),
                          in_place)
    # a negative ω or z component is valid, a negative amplitude is not
    assert (r.returncode == 0) == (kind == "negative" and key != "_amp"), r.stdout
    if r.returncode == 2:
        assert f"array {key}" in r.stderr and "keyframe at frame" in r.stderr, r.stderr


@pytest.mark.parametrize("setting", SETTING_KINDS)
def test_tampered_settings(ext, work, setting):
    r, out = _bake_tampered(ext, work, lambda ob: _tamper_setting(ob, setting, work),
                            in_place=setting == "pc2_inside")
    # n_vertices is descriptive only: the arrays are checked against the real mesh
    ok = ("none", "pc2_inside", "foreign_result", "foreign_named", "n_vertices")
    assert (r.returncode == 0) == (setting in ok), (r.stdout, r.stderr)
    if setting.startswith("foreign_"):
        # the user's object is kept, the result is made beside it, and the run says so
        name = "Mine" if setting == "foreign_result" else "Base_wrinkles"
        assert bpy.data.objects[name].data.name == "user mesh"
        assert bpy.data.objects["Base"].cwf.result.name != name
        assert "was not made by the bake and was left alone" in r.stdout
    if setting == "pc2_inside":
        res = bpy.data.objects["Base"].cwf.result
        assert res.modifiers[0].filepath == "//cache.pc2"
    if setting.startswith("pc2_o") or setting == "pc2_absolute":
        assert "outside the folders named on the command line" in r.stderr


# ------------------------------------------------------------------ bake-data inputs
BAD_TOKENS = st.sampled_from(["nan", "inf", "1e308", "x", "\xff", "", "9" * 30, "1e23"])
JSON_VALUES = (st.none() | st.booleans() | st.integers(-10 ** 30, 10 ** 30)
               | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=8)
               | st.lists(st.integers(), max_size=2))
KEYS = ["mesh_name", "init_omega", "init_zvals", "num_frame", "upsampled_times",
        "wrinkle_amp_ratio", "spatial_ratio", "region_global_details"]


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("pristine") / "ds").parent


@SETTINGS
@given(which=st.sampled_from(["mesh.obj", "omega.txt", "zvals.txt", "data.json"]),
       kind=st.sampled_from(["token", "bytes", "truncate", "field"]),
       line=st.integers(0, 200), token=BAD_TOKENS, raw=st.binary(min_size=1, max_size=20),
       key=st.sampled_from(KEYS), value=JSON_VALUES)
def test_corrupted_data_set(work, pristine, which, kind, line, token, raw, key, value):
    shutil.rmtree(work)
    shutil.copytree(pristine, work / "ds")
    p = work / "ds" / ("data.json" if kind == "field" else which)
    if kind == "field":
        cfg = json.loads(p.read_text())
        cfg[key] = value
        p.write_text(json.dumps(cfg))
    else:
        lines = p.read_bytes().split(b"\n")
        i = line % max(1, len(lines) - 1)
        if kind == "token":
            parts = lines[i].split(b" ")
            parts[-1] = b"\xff" if token == "\xff" else token.encode()
            lines[i] = b" ".join(parts)
        elif kind == "bytes":
            lines[i] = raw
        else:
            lines = lines[:i]
        p.write_bytes(b"\n".join(lines))
    before = snapshot(work)
    r = run_cli(["bake-data", "ds/data.json", "--out", "out.blend", "--quiet"], work)
    assert_promise(r, work, before, ["out.blend"], ["ds/"])
    if r.returncode == 0:
        assert_finite_blend(ext_module(), work / "out.blend")


def ext_module():
    import sys
    return sys.modules["bl_ext.cwf_test.complex_wrinkle_fields"]


# ------------------------------------------------------------------ paths and sizes
@pytest.mark.parametrize("extra, named", [
    (["--pc2", "ds/omega.txt"], "would replace the input"),
    (["--pc2", "out.blend"], "name the same file"),
    (["--pc2", "."], "--pc2 is a folder"),
    (["--out", "ds"], "--out is a folder"),
    (["--out", "ds/data.json"], "expected a .blend path"),
    (["--max-memory", "1M"], "more than the memory budget"),
    (["--frames", "1:100000000"], "outside Blender's frame range"),
    (["--levels", "12"], "levels: expected an integer 0 .. 7, got 12"),
])
def test_bake_data_paths_and_sizes(ext, work, pristine, extra, named):
    shutil.rmtree(work)
    shutil.copytree(pristine, work / "ds")
    argv = ["bake-data", "ds/data.json", "--quiet"]
    argv += [] if "--out" in extra else ["--out", "out.blend"]
    before = snapshot(work)
    r = run_cli(argv + extra, work)
    line = assert_promise(r, work, before, [], ["ds", "out.blend", "."])
    assert r.returncode == 2 and named in line, line


def test_not_a_blend_is_refused_before_blender_opens_it(ext, work):
    scene_blend(ext, work / "good.blend")
    good = (work / "good.blend").read_bytes()
    cases = {"empty.blend": b"", "text.blend": b"hello\n", "trunc.blend": good[:3000],
             "zeros.blend": b"\0" * 100}
    for name, data in cases.items():
        (work / name).write_bytes(data)
    (work / "folder.blend").mkdir()
    before = snapshot(work)
    for name in list(cases) + ["folder.blend"]:
        r = run_cli(["bake", "--blend", name, "--object", "Base", "--out", "o.blend"], work)
        assert_promise(r, work, before, [], [name])
        assert r.returncode == 2
    r = run_cli(["bake", "--blend", "good.blend", "--object", "Base", "--out", "good.blend"],
                work)
    assert "would replace the input good.blend" in assert_promise(r, work, before, [],
                                                                  ["good.blend"])
