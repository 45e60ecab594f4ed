"""One name for one thing: the add-on's one add_keyframe, index check, layer F-curve path
builder/parser, object-name -> file-name rule and profile enum (derived from the core)."""
import ast
import re
from pathlib import Path

import numpy as np
import pytest

from core import profiles
from core.errors import CWFError
from cwf_addon.data import layers, names, profile
from tests.addon.helpers import grid_object

ROOT = Path(__file__).resolve().parents[2]
ADDON = ROOT / "cwf_addon"


def _defs(name):
    """[(module path, line)] of every top-level ``def name`` in cwf_addon."""
    out = []
    for p in sorted(ADDON.rglob("*.py")):
        for node in ast.parse(p.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.FunctionDef) and node.name == name:
                out.append((str(p.relative_to(ROOT)), node.lineno))
    return out


def test_one_definition_each():
    assert [p for p, _ in _defs("add_keyframe")] == ["cwf_addon/authoring/keyframes.py"]
    assert [p for p, _ in _defs("check_index")] == ["cwf_addon/data/layers.py"]
    assert _defs("_check_index") == []
    assert [p for p, _ in _defs("file_stem")] == ["cwf_addon/data/names.py"]
    assert _defs("safe_name") == []


def test_layer_paths_are_built_in_one_place():
    """No module but cwf_addon.data.layers spells the ``cwf.layers[`` prefix in code."""
    hits = []
    for p in sorted(ADDON.rglob("*.py")):
        if p == ADDON / "data" / "layers.py":
            continue
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                    and "layers[" in node.value and not _is_docstring(node, p):
                hits.append((str(p.relative_to(ROOT)), node.lineno, node.value))
    assert hits == []


def _is_docstring(node, path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for owner in ast.walk(tree):
        if isinstance(owner, (ast.Module, ast.FunctionDef, ast.ClassDef)) and owner.body:
            first = owner.body[0]
            if isinstance(first, ast.Expr) and first.value.lineno == node.lineno \
                    and first.value.col_offset == node.col_offset:
                return True
    return False


@pytest.mark.parametrize("index, rest", [(0, ""), (3, ".profile_sharpness"),
                                         (12, ".regions[4].rotate_angle"),
                                         (1, ".keyframes[0]")])
def test_layer_path_round_trip(index, rest):
    path = layers.layer_path(index, rest)
    assert path == f"cwf.layers[{index}]{rest}"
    assert layers.parse_layer_path(path) == (index, rest)


@pytest.mark.parametrize("path", ["cwf.regions[0].rotate_angle", "cwf.layers[x].mute",
                                  "cwf.layers[1", "cwf.layers[].mute", "location",
                                  "layers[0].mute", 'key_blocks["frame_0001"].value'])
def test_parse_layer_path_refuses_other_paths(path):
    assert layers.parse_layer_path(path) is None


def test_sharpness_path_is_a_layer_path():
    assert profile.sharpness_path(2) == layers.layer_path(2, ".profile_sharpness")
    assert layers.parse_layer_path(profile.sharpness_path(5)) == (5, ".profile_sharpness")


def test_check_index():
    assert layers.check_index([10, 20], 1, "source") == 1
    with pytest.raises(CWFError, match=r"^index: region 2 out of range for 2 regions$"):
        layers.check_index(["a", "b"], 2, "region")
    with pytest.raises(CWFError, match="index: stroke -1 out of range for 0 strokes"):
        layers.check_index([], -1, "stroke")


@pytest.mark.parametrize("name, stem", [("Cube", "Cube"), ("Cube.001", "Cube.001"),
                                        ("My Cube", "My_Cube"), ("a/b\\c", "a_b_c"),
                                        ("..", "_"), (".hidden.", "hidden"),
                                        ("Würfel", "Würfel"), ("", "_")])
def test_file_stem(name, stem):
    assert names.file_stem(name) == stem
    unique = names.file_stem(name, unique=True)
    assert unique == stem if stem == name else re.fullmatch(re.escape(stem) + "-[0-9a-f]{8}",
                                                            unique)


def test_file_stem_unique_keeps_names_apart():
    assert names.file_stem("A B") == names.file_stem("A_B")
    assert names.file_stem("A B", unique=True) != names.file_stem("A_B", unique=True)


def test_profile_enum_is_derived_from_the_core_presets():
    ids = [item[0] for item in profile.ENUM_ITEMS]
    assert ids == list(profiles.PRESETS)                 # every preset, in the core's order
    assert ids == ["SINE", "FOLD", "CREASE", "RIDGE", "CUSTOM"]   # what users see
    assert all(len(item) == 3 and item[1] and item[2] for item in profile.ENUM_ITEMS)


def test_the_addon_uses_the_one_of_each(ext):
    a = ext.cwf_addon
    assert a.api.add_keyframe is a.authoring.keyframes.add_keyframe
    assert a.api.make_cwf is a.data.storage.make_cwf
    assert a.data.props.PROFILES is a.data.profile.ENUM_ITEMS
    enum = a.data.props.CWFLayer.bl_rna.properties["profile"].enum_items
    assert [e.identifier for e in enum] == list(ext.core.profiles.PRESETS)
    assert a.bake.cache_files.folder_name("A B") == a.data.names.file_stem("A B", unique=True)
    farm_tasks = __import__(a.__name__ + ".farm.tasks", fromlist=["output_paths"])
    assert farm_tasks.output_paths("/o", "A B", pc2=True)[1].name == "A_B_wrinkles.pc2"


def test_api_add_keyframe_takes_arrays(ext):
    ob = grid_object(ext)
    api = ext.cwf_addon.api
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    n, e = mesh.n_vertices, mesh.n_edges
    i = api.add_keyframe(ob, 3, omega=np.zeros(e), amp=np.zeros(n), z=np.ones(n))
    assert ob.cwf.keyframes[i].frame == 3 and ob.cwf.keyframes[i].kind == 'IMPORTED'
    with pytest.raises(ext.core.CWFError, match="give a CWF or all of omega, amp, z"):
        api.add_keyframe(ob, 4, omega=np.zeros(e))
    with pytest.raises(ext.core.CWFError, match="index: keyframe 5 out of range for 1 "
                                                "keyframes on 'Grid'"):
        api.remove_keyframe(ob, 5)
