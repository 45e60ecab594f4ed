"""Blender glue of Complex Wrinkle Fields: properties, storage, mesh bridge, bake, CLI.

Use as a library from Python inside Blender (or with the ``bpy`` module)::

    from <extension>.cwf_addon import api
    api.add_keyframe(obj, 1, cwf)        # core.cwf.CWF on obj's rest mesh
    api.bake_object(obj, frames=(1, 50), levels=2)

``register()`` here installs only the add-on's part (property groups, pointers, handlers,
the ``cwf`` command: :mod:`cwf_addon.install`); the extension root installs it with the
operators, the panels and the UI state, in one table.

Layout: ``data/`` (property groups, storage, migration, layers, profile settings, UI state),
``authoring/`` (sources, regions, keyframes, markers, planners, deformation keyframes,
reference import), ``bake/`` (gather/compute/write, checks, segments, caches, shape keys,
PC2, result, cost, jobs), ``viewport/`` (preview, scrub, overlay, picking), ``mesh/``
(bridge, modifiers, mesh fixes), ``farm/`` (bundle, tasks, CLI); ``api``, ``cli``,
``preferences`` at the top. Every module reaches the core as the extension's sibling
package (``from ... import core``).

Imported as a top-level package (``python -m cwf_addon``, scripts with the repository root
on ``sys.path``), this module loads the repository root as the package
``complex_wrinkle_fields`` (the extension's id) and stands in for its ``cwf_addon``, so the
relative imports resolve as in Blender. That package's ``core`` is the top-level ``core``
(the one ``python -m core``, the solver's worker processes and such scripts import): one
core per process. :class:`_TopLevelAlias` keeps each module under one object.
"""
from __future__ import annotations

import sys as _sys

EXTENSION_ID = "complex_wrinkle_fields"


def _as_extension_package():
    """The ``cwf_addon`` of the repository root loaded as package :data:`EXTENSION_ID`."""
    import importlib
    import importlib.util
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    if EXTENSION_ID not in _sys.modules:
        spec = importlib.util.spec_from_file_location(
            EXTENSION_ID, root / "__init__.py", submodule_search_locations=[str(root)])
        pkg = importlib.util.module_from_spec(spec)
        _sys.modules[EXTENSION_ID] = pkg
        spec.loader.exec_module(pkg)
        if str(root) not in _sys.path:
            _sys.path.insert(0, str(root))
        pkg.core = _sys.modules[EXTENSION_ID + ".core"] = importlib.import_module("core")
    return importlib.import_module(EXTENSION_ID + ".cwf_addon")


class _TopLevelAlias:
    """Meta-path finder of the top-level mode: ``cwf_addon.X`` is the module
    ``complex_wrinkle_fields.cwf_addon.X`` and ``complex_wrinkle_fields.core.X`` is ``core.X``
    (one module object under two names, its own ``__spec__`` kept)."""
    PREFIXES = {"cwf_addon.": EXTENSION_ID + ".cwf_addon.", EXTENSION_ID + ".core.": "core."}
    _specs = {}

    @classmethod
    def find_spec(cls, name, path=None, target=None):
        if name != "cwf_addon.__main__" and any(name.startswith(p) for p in cls.PREFIXES):
            import importlib.util
            return importlib.util.spec_from_loader(name, cls)
        return None

    @classmethod
    def create_module(cls, spec):
        import importlib
        alias, real = next((a, r) for a, r in cls.PREFIXES.items() if spec.name.startswith(a))
        mod = importlib.import_module(real + spec.name[len(alias):])
        cls._specs[mod.__name__] = mod.__spec__
        return mod

    @classmethod
    def exec_module(cls, module):
        module.__spec__ = cls._specs.pop(module.__name__)


if "." not in __name__:   # top-level cwf_addon: become the extension's (see the docstring)
    _sys.meta_path.insert(0, _TopLevelAlias)
    _sys.modules[__name__] = _as_extension_package()


def class_registrar(classes):
    """(register, unregister) of a tuple of bpy classes
    (:func:`cwf_addon.install.class_registrar`)."""
    from .install import class_registrar as make
    return make(classes)


def is_registered():
    import bpy
    return hasattr(bpy.types.Object, "cwf") and "cwf" in bpy.types.Object.bl_rna.properties


def ensure_registered():
    """Register the property groups once, without Blender's ``cwf`` command (``python -m
    cwf_addon`` with the bpy module hands this to :func:`cwf_addon.cli.main`)."""
    if not is_registered():
        register(cli=False)


def register(cli=True):
    """Install the add-on's part (:func:`cwf_addon.install.data_steps`): property groups,
    pointers, handlers, Blender's ``cwf`` command (``cli``)."""
    from . import install
    install.install(install.data_steps(on_load_post, cli))


def unregister():
    """Undo everything :func:`register` (or the extension root) installed, last first."""
    from . import install
    install.uninstall()


def _make_load_post():
    import bpy

    @bpy.app.handlers.persistent
    def cwf_load_post(*_args):
        # bpy is imported here, not taken from the enclosing scope: a handler whose closure
        # holds the bpy module keeps bpy 4.5's Python alive at exit (the process hangs).
        import bpy as _bpy
        from .bake import cache, cache_files, segments
        from .data import migrate
        cache.clear()
        segments.forget()            # scrub data of the previous file
        cache_files.new_session()    # an unsaved file's cache never follows another file
        migrate.migrate_objects(_bpy.data.objects)
    return cwf_load_post


try:  # the handler must be one stable object for append/remove
    on_load_post = _make_load_post()
except ImportError:  # pragma: no cover - imported without bpy (python -m cwf_addon --help)
    on_load_post = None
