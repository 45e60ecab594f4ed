"""The add-on's structure, read from its source (no module is executed): no import cycle
(function-local imports count), no private name used across modules, no module above 400
lines, and no add-on code reading a layer through ``ob.cwf``'s forwarding properties."""
import ast
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ADDON = ("cwf_addon", "operators", "panels")
_spec = importlib.util.spec_from_file_location("import_graph", ROOT / "tools" / "import_graph.py")
graph = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(graph)


def _ours(name):
    return name.split(".")[0] in ADDON


def test_the_import_graph_sees_function_local_imports(tmp_path):
    for pkg in graph.PACKAGES:
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "cwf_addon" / "a.py").write_text("from . import b\n")
    (tmp_path / "cwf_addon" / "b.py").write_text("def f():\n    from .a import g\n")
    assert graph.cycles(graph.graph(tmp_path)) == [["cwf_addon.a", "cwf_addon.b"]]
    (tmp_path / "cwf_addon" / "b.py").write_text("def f():\n    return 1\n")
    (tmp_path / "cwf_addon" / "c.py").write_text("from .a import _hidden\n")
    assert graph.cycles(graph.graph(tmp_path)) == []
    assert graph.private_uses(tmp_path) == [("cwf_addon.c", 1, "cwf_addon.a._hidden")]


def test_no_import_cycle_in_the_add_on():
    # cwf_addon/__init__ registers Blender's ``cwf`` command (cli.cli_command); the CLI is
    # handed the registration of the property groups by python -m cwf_addon (__main__), so
    # it never imports the package back.
    assert [c for c in graph.cycles(graph.graph()) if any(_ours(m) for m in c)] == []


def test_no_private_name_used_across_add_on_modules():
    assert [u for u in graph.private_uses() if _ours(u[0])] == []


def test_no_add_on_module_above_400_lines():
    sizes = {str(p.relative_to(ROOT)): len(p.read_text(encoding="utf-8").splitlines())
             for pkg in ADDON for p in (ROOT / pkg).rglob("*.py")}
    assert {k: v for k, v in sizes.items() if v > 400} == {}


FORWARDED = ("wavelength", "amplitude", "displacement_scale", "solve_every",
             "use_resolution_ratios", "profile", "profile_sharpness", "profile_curve",
             "sources", "active_source", "regions", "active_region", "keyframes",
             "active_keyframe", "next_uid")


def _forwarded_reads(path):
    """[(line, attr)]: ``X.cwf.<forwarded>`` or ``s.<forwarded>`` with ``s = X.cwf`` or
    ``s = storage.settings(X)`` in the same function."""
    out = []
    for fn in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if not isinstance(fn, ast.FunctionDef):
            continue
        bound = set()
        for n in ast.walk(fn):
            if isinstance(n, ast.Assign) and len(n.targets) == 1 \
                    and isinstance(n.targets[0], ast.Name) and _settings(n.value):
                bound.add(n.targets[0].id)
        for n in ast.walk(fn):
            if isinstance(n, ast.Attribute) and n.attr in FORWARDED and (
                    _settings(n.value) or (isinstance(n.value, ast.Name)
                                           and n.value.id in bound)):
                out.append((n.lineno, n.attr))
    return out


def _settings(node):
    return ((isinstance(node, ast.Attribute) and node.attr == "cwf")
            or (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr == "settings"))


def test_forwarded_reads_are_found(tmp_path):
    p = tmp_path / "m.py"
    p.write_text("def f(ob):\n    s = ob.cwf\n    return s.keyframes, ob.cwf.layer.sources,"
                 " ob.cwf.regions\n")
    assert _forwarded_reads(p) == [(3, "keyframes"), (3, "regions")]


def test_no_add_on_module_reads_through_the_forwarding_properties():
    """They are for users' scripts (cwf_addon.data.props.LAYER_SETTINGS); the add-on passes
    the layer (test_layers checks the same at run time)."""
    bad = {str(p.relative_to(ROOT)): r for pkg in ADDON for p in (ROOT / pkg).rglob("*.py")
           if (r := _forwarded_reads(p))}
    assert bad == {}


def _add_on_imports(path):
    """[(line, what)] of the imports in operator module ``path`` (any depth) that reach the
    add-on elsewhere than ``cwf_addon.api``, ``operators._base`` and, in
    ``operators/__init__``, the registration helper and the operator modules."""
    init = path.name == "__init__.py"
    ours = ("core", "cwf_addon", "operators", "panels")
    out = []
    for n in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(n, ast.Import):
            out += [(n.lineno, a.name) for a in n.names if a.name.split(".")[0] in ours]
        elif isinstance(n, ast.ImportFrom):
            names = {a.name for a in n.names}
            if n.level == 0:
                if (n.module or "").split(".")[0] in ours and not (
                        n.module == "cwf_addon" and names == {"api"}):
                    out.append((n.lineno, n.module))
            elif n.level == 1:           # operators.<module>
                if n.module not in ("_base", None) or (n.module is None and not init):
                    out.append((n.lineno, f".{n.module or ''}"))
            elif n.module == "cwf_addon":
                allowed = {"api", "class_registrar"} if init else {"api"}
                out += [(n.lineno, f"cwf_addon.{a}") for a in sorted(names - allowed)]
            else:                        # ``from .. import core``, ``..cwf_addon.bake``, ...
                out.append((n.lineno, f"{'.' * n.level}{n.module or ''}:{sorted(names)}"))
    return out


def test_add_on_imports_of_an_operator_are_found(tmp_path):
    p = tmp_path / "m.py"
    p.write_text("import bpy\nfrom ..cwf_addon import api\nfrom ._base import pick\n"
                 "def f():\n    from ..cwf_addon.bake import jobs\n    from .. import core\n"
                 "    from ..cwf_addon import api, props\n")
    assert _add_on_imports(p) == [(5, "..cwf_addon.bake:['jobs']"), (6, "..:['core']"),
                                  (7, "cwf_addon.props")]


def test_operators_reach_the_add_on_only_through_its_api():
    """Operators translate: they call cwf_addon.api (which also re-exports CWFError and the
    shared property declarations) and nothing else of the add-on, function-local imports
    included."""
    bad = {p.name: r for p in sorted((ROOT / "operators").glob("*.py"))
           if (r := _add_on_imports(p))}
    assert bad == {}


SHARED = {"source_add": ("CWFSource", ("location", "direction", "wavelength", "amplitude",
                                       "radius")),
          "region_add": ("CWFRegion", ("vertex_group", "operation", "rotate_angle",
                                       "frequency_scale", "amplitude_scale",
                                       "interface_width", "threshold")),
          "stroke_add": ("CWFStroke", ("role", "wavelength", "amplitude", "width"))}


def _declared(prop):
    """What a property declaration fixes, but its description."""
    out = {"name": prop.name, "type": prop.type, "subtype": prop.subtype, "unit": prop.unit}
    for a in ("hard_min", "hard_max", "soft_min", "soft_max", "array_length"):
        if hasattr(prop, a):
            out[a] = getattr(prop, a)
    if getattr(prop, "is_array", False):
        out["default"] = tuple(prop.default_array)
    elif hasattr(prop, "default"):
        out["default"] = prop.default
    if prop.type == 'ENUM':
        out["items"] = [(i.identifier, i.name, i.description) for i in prop.enum_items]
    return out


def test_operator_properties_match_their_property_group(ext):
    """cwf.source_add / region_add / stroke_add declare the properties they share with
    CWFSource / CWFRegion / CWFStroke once (api.source_property, ...): same names, types,
    defaults and limits; only the descriptions may be the operator's."""
    import bpy
    for op_name, (group, names) in SHARED.items():
        op = getattr(bpy.ops.cwf, op_name).get_rna_type().properties
        own = getattr(ext.cwf_addon.data.props, group).bl_rna.properties
        for name in names:
            assert _declared(op[name]) == _declared(own[name]), (op_name, name)
    assert bpy.ops.cwf.region_add.get_rna_type().properties["threshold"].hard_min == 0.0


def test_panels_take_their_header_from_the_mixin_and_keep_distinct_places(ext):
    """Every panel of the tab gets space, region, tab, poll and bl_idname (its class name)
    from panels.base.WrinklesPanel; the top-level ones have distinct bl_order values."""
    from_mixin = ("bl_space_type", "bl_region_type", "bl_category", "poll")
    panels = [c for c in ext.panels.CLASSES if issubclass(c, ext.panels.base.WrinklesPanel)]
    assert {c.__name__: [a for a in from_mixin if a in vars(c)] for c in panels} == \
        {c.__name__: [] for c in panels}
    assert all(c.bl_idname == c.__name__ for c in panels)
    orders = [c.bl_order for c in panels if not getattr(c, "bl_parent_id", "")]
    assert len(orders) == len(set(orders))
