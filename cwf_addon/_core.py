"""The one way Blender-side code reaches the core (STYLE.md 2.9): an import shim.

Inside the extension (``bl_ext.<repo>.complex_wrinkle_fields.cwf_addon``) the core is the
sibling package ``..core``; when ``cwf_addon`` is a top-level package (``python -m
cwf_addon`` from the repository root, or the bpy-free tests) it is the top-level ``core``.
The submodules the add-on uses are imported here, so a missing one fails on import.
"""
import sys as _sys
from importlib import import_module as _import_module
from pathlib import Path as _Path

if "." in (__package__ or ""):          # extension / package mode
    core = _import_module("..core", __package__)
else:                                   # top-level cwf_addon
    _root = str(_Path(__file__).resolve().parents[1])
    if _root not in _sys.path:          # python -m cwf_addon from another folder
        _sys.path.insert(0, _root)
    core = _import_module("core")

atomic = _import_module(".atomic", core.__name__)
budget = _import_module(".budget", core.__name__)
cwf = _import_module(".cwf", core.__name__)
deformation = _import_module(".deformation", core.__name__)
design = _import_module(".design", core.__name__)
edit = _import_module(".edit", core.__name__)
edit_reference = _import_module(".edit_reference", core.__name__)
errors = _import_module(".errors", core.__name__)
interpolation = _import_module(".interpolation", core.__name__)
polygons = _import_module(".polygons", core.__name__)
io = _import_module(".io", core.__name__)
reading = _import_module(".reading", core.__name__)
cli_common = _import_module(".cli._common", core.__name__)
regions = _import_module(".regions", core.__name__)
stripes = _import_module(".stripes", core.__name__)
subdivision = _import_module(".subdivision", core.__name__)

CWFError = errors.CWFError
TopologyMismatchError = errors.TopologyMismatchError
MeshError = errors.MeshError
Cancelled = errors.Cancelled
TriMesh = core.TriMesh
