"""The package structure of core/ (tools/import_graph.py's analysis): no import cycle among
core modules (function-local imports counted), no private name of one core module used in
another, and the names made public for that are the ones their modules export."""
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("import_graph", ROOT / "tools" / "import_graph.py")
graph = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(graph)


def _core(name):
    return name == "core" or name.startswith("core.")


def test_no_import_cycle_inside_core():
    cyc = [c for c in graph.cycles(graph.graph()) if any(_core(m) for m in c)]
    assert cyc == []


def test_the_former_cycles_are_one_way():
    g = graph.graph()
    assert "core.deformation" not in g["core.deformation_sequence"]
    assert "core.deformation" not in g["core.deformation_keyframer"]
    assert "core.interpolation.processes" not in g["core.interpolation.worker"]
    assert "core.interpolation.processes" not in g["core.interpolation.wire"]
    assert "core.interpolation.worker" not in g["core.interpolation.wire"]


def test_no_private_name_used_across_core_modules():
    assert [u for u in graph.private_uses() if _core(u[0])] == []


def test_the_analysis_sees_a_cycle_and_a_private_use(tmp_path):
    pkg = tmp_path / "core"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from .b import _g\n    return _g\n")
    (pkg / "b.py").write_text("from . import a\n\n\ndef _g():\n    return a\n")
    assert graph.cycles(graph.graph(tmp_path)) == [["core.a", "core.b"]]
    assert [u[2] for u in graph.private_uses(tmp_path)] == ["core.b._g"]


@pytest.mark.parametrize("module, name", [
    ("core.edit", "run_edit"), ("core.mesh", "readonly_array"),
    ("core.interpolation.segments", "as_region_labels"),
    ("core.interpolation.segments", "as_newton_options"), ("core.linalg", "dot"),
    ("core.linalg", "norm"), ("core.interpolation.objective", "check_ratios"),
    ("core.zstep", "index_dtype")])
def test_the_shared_helpers_are_public(module, name):
    mod = importlib.import_module(module)
    assert name in mod.__all__
    assert getattr(mod, name).__doc__


def test_core_deformation_keeps_its_names():
    import core.deformation as d
    import core.deformation_keyframer as k
    import core.deformation_sequence as s
    assert [n for n in d.__all__ if not hasattr(d, n)] == []
    assert d.DeformationKeyframer is k.DeformationKeyframer
    assert d.keyframes_from_deformation is s.keyframes_from_deformation
