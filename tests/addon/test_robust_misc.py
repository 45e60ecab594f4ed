"""Smaller robustness rules: layer names unique per object (an ambiguous ``--layer`` of an
older file refused), Ctrl-C while a file is saved, the CLI without a command, a source
location far from the surface, ``set_keyframe_arrays`` by index."""
import warnings

import bpy
import numpy as np
import pytest

from tests.addon.helpers import grid_object, plane_wave, sphere_object
from tests.addon.hostile_cli import ROOT, run_cli, snapshot
from tests.core.hostile import make_dataset


def test_layer_names_stay_unique_on_add_and_rename(ext):
    ob, _ = sphere_object(ext)
    api = ext.cwf_addon.api
    api.ensure_layer(ob)
    assert api.add_layer(ob, "Wrinkles") == 1
    layers = ob.cwf.layers
    assert [x.name for x in layers] == ["Wrinkles", "Wrinkles.001"]
    layers[1].name = "Fine"
    layers[0].name = "Fine"                     # a rename onto another layer's name
    assert [x.name for x in layers] == ["Fine.001", "Fine"]
    layers[0].name = "Fine.001"                 # its own name again: unchanged
    assert layers[0].name == "Fine.001"


def _duplicate_layers(ext, path=None):
    """An object with two layers called 'Wrinkles' (as a file from before the rule has):
    ``layers.add()`` bypasses the name update."""
    ob, mesh = sphere_object(ext, level=1)
    ob.cwf.levels = 1
    api = ext.cwf_addon.api
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, 3
    for f, k in ((1, (8, 3, 0)), (3, (3, 8, 0))):
        api.add_keyframe(ob, f, plane_wave(ext, mesh, k), mesh=mesh)
    item = ob.cwf.layers.add()
    item.uid = 7
    assert [x.name for x in ob.cwf.layers] == ["Wrinkles", "Wrinkles"]
    if path is not None:
        bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return ob


def test_an_ambiguous_layer_name_is_refused(ext, tmp_path):
    ob = _duplicate_layers(ext, tmp_path / "dup.blend")
    with pytest.raises(ext.core.CWFError, match="has 2 layers named 'Wrinkles'"):
        ext.cwf_addon.api.bake_object(ob, layers=["Wrinkles"])
    before = snapshot(tmp_path)
    r = run_cli(["bake", "--blend", tmp_path / "dup.blend", "--object", "Base", "--layer",
                 "Wrinkles", "--out", tmp_path / "out.blend"], tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "has 2 layers named 'Wrinkles'; rename all but one" in r.stderr
    assert snapshot(tmp_path) == before


CTRL_C = r"""
import os, runpy, signal, sys
sys.path.insert(0, sys.argv[1])
import bpy
def interrupt(*_):
    os.kill(os.getpid(), signal.SIGINT)      # Ctrl-C while Blender runs the save handlers
bpy.app.handlers.save_post.append(bpy.app.handlers.persistent(interrupt))
sys.argv = ["cwf_addon"] + sys.argv[2:]
runpy.run_module("cwf_addon", run_name="__main__", alter_sys=True)   # python -m cwf_addon
"""


def test_ctrl_c_while_saving_is_a_clean_cancel(ext, tmp_path):
    data = make_dataset(tmp_path / "ds", num_frame=3)
    out = tmp_path / "out.blend"
    r = run_cli([ROOT, "bake-data", data, "--out", out, "--quiet"], tmp_path,
                script=CTRL_C)
    assert r.returncode == 130, (r.returncode, r.stderr[-2000:])
    assert "Traceback" not in r.stderr + r.stdout
    assert r.stderr.strip().splitlines() == ["error: cancelled"]
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if ".cwf-tmp." in p.name]


def test_no_command_prints_usage_on_stderr(tmp_path):
    r = run_cli([], tmp_path)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.startswith("usage: python -m cwf_addon")
    assert "error: python -m cwf_addon: expected a command" in r.stderr


def test_a_source_far_from_the_surface_is_refused_naming_the_distance(ext):
    ob = grid_object(ext, n=8, size=1.0)
    ob.location = (0, 0, 2.0)
    api = ext.cwf_addon.api
    api.ensure_layer(ob)
    bpy.context.view_layer.update()
    world = np.array(ob.matrix_world) @ np.array([0.3, 0.2, 0.0, 1.0])
    with pytest.raises(ext.core.CWFError, match=r"is 2 from the surface of 'Grid' .*object "
                                                r"space"):
        api.add_source(ob, world[:3], (1, 0, 0), wavelength=0.1)
    assert len(ob.cwf.sources) == 0
    i = api.add_source(ob, (0.3, 0.2, 0.05), (1, 0, 0), wavelength=0.1)   # near: snapped
    assert np.allclose(ob.cwf.sources[i].location, (0.3, 0.2, 0.0), atol=1e-6)
    with pytest.raises(ext.core.CWFError, match="from the surface"):
        api.set_source(ob, i, location=(0.3, 0.2, -3.0))
    assert np.allclose(ob.cwf.sources[i].location, (0.3, 0.2, 0.0), atol=1e-6)


def test_set_keyframe_arrays_takes_an_index(ext):
    ob, mesh = sphere_object(ext, level=1)
    api = ext.cwf_addon.api
    api.add_keyframe(ob, 1, plane_wave(ext, mesh, (8, 3, 0)), mesh=mesh)
    new = plane_wave(ext, mesh, (3, 8, 0), amp=0.02)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        api.set_keyframe_arrays(ob, 0, new, mesh=mesh)
    assert np.array_equal(api.get_keyframe(ob, 0).amp, new.amp)
    with pytest.warns(DeprecationWarning, match="pass the keyframe's index"):
        api.set_keyframe_arrays(ob, ob.cwf.keyframes[0], plane_wave(ext, mesh, (1, 1, 0)),
                                mesh=mesh)
    assert np.allclose(api.get_keyframe(ob, 0).amp, 0.01)
    with pytest.raises(ext.core.CWFError, match="expected a keyframe index, got str"):
        api.set_keyframe_arrays(ob, "0", new, mesh=mesh)
