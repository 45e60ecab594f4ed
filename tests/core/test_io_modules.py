"""core.io split into small format modules: every public name still read as core.io.<name>
(the same object as in its module), no import cycle between core.io and core.io_reference,
and the folder writers call the file writers through core.io (so patching them there holds)."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

import core.io
from core import io_bounds, io_reference, obj_file, sequence_file, value_files
from core.atomic import atomic_write

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("import_graph", ROOT / "tools" / "import_graph.py")
graph = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(graph)

PUBLIC = """atomic_write check_output_values drop_unreferenced FLOAT32_MAX load_reference
load_sequence MAX_AMPLITUDE MAX_COORDINATE MAX_OMEGA read_amp read_data_json read_json_object
read_obj read_omega read_zvals ReferenceData save_sequence write_amp write_interpolation_folder
write_keyframe_folder write_obj write_omega write_values_csv write_wrinkled write_zvals""".split()


def test_every_public_name_is_importable_from_core_io():
    assert sorted(core.io.__all__) == sorted(PUBLIC)
    for name in PUBLIC:
        assert hasattr(core.io, name), name


@pytest.mark.parametrize("module", [io_bounds, obj_file, value_files, sequence_file,
                                    io_reference])
def test_core_io_reexports_the_format_modules(module):
    names = [n for n in module.__all__ if n in PUBLIC]
    assert names
    for name in names:
        assert getattr(core.io, name) is getattr(module, name), name
    assert core.io.atomic_write is atomic_write


def test_no_import_cycle_through_core_io():
    cyc = [c for c in graph.cycles(graph.graph()) if any(m.startswith("core.io") for m in c)]
    assert cyc == []
    g = graph.graph()
    assert "core.io" not in g["core.io_reference"]


def test_no_core_module_above_400_lines():
    """The Loop stencil tables (data) excepted."""
    sizes = {str(p.relative_to(ROOT)): p.read_text(encoding="utf-8").count("\n")
             for p in (ROOT / "core").rglob("*.py") if p.name != "loop_stencils.py"}
    assert {k: v for k, v in sizes.items() if v > 400} == {}


def test_folder_writer_uses_core_io_names(tmp_path, monkeypatch):
    calls = []
    orig = core.io.write_zvals

    def spy(*a, **k):
        calls.append(a[0].name)
        return orig(*a, **k)
    monkeypatch.setattr(core.io, "write_zvals", spy)
    core.io.write_keyframe_folder(tmp_path / "kf", np.zeros(3), np.ones(2), np.ones(2) + 0j)
    assert calls == ["zvals.txt"]
    assert np.array_equal(core.io.read_zvals(tmp_path / "kf" / "zvals.txt"), np.ones(2) + 0j)
