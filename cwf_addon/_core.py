"""The one way Blender-side code reaches the core (STYLE.md 2.9).

Inside the extension (``bl_ext.<repo>.complex_wrinkle_fields.cwf_addon``) the core is the
sibling package ``..core``; when ``cwf_addon`` runs as a top-level package
(``python -m cwf_addon`` from the repository root) it is the top-level ``core``.
"""
try:
    from .. import core  # noqa: F401  (extension / package mode)
except ImportError:  # "attempted relative import beyond top-level package"
    import sys as _sys
    from pathlib import Path as _Path
    _root = str(_Path(__file__).resolve().parents[1])
    if _root not in _sys.path:  # python -m cwf_addon from another folder
        _sys.path.insert(0, _root)
    import core  # noqa: F401

from importlib import import_module as _import_module


def submodule(name):
    """``core.<name>`` (imported on first use), or None if that module is not there yet."""
    try:
        return _import_module(f"{core.__name__}.{name}")
    except ModuleNotFoundError as err:
        if err.name == f"{core.__name__}.{name}":
            return None
        raise


# Import the submodules the add-on uses, so ``core.<name>`` works as an attribute.
for _name in ("cwf", "io", "stripes", "regions", "edit", "subdivision", "interpolation"):
    submodule(_name)

errors = core.errors
CWFError = core.errors.CWFError
TopologyMismatchError = core.errors.TopologyMismatchError
Cancelled = core.errors.Cancelled
TriMesh = core.TriMesh
