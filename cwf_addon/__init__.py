"""Blender glue of Complex Wrinkle Fields: properties, storage, mesh bridge, bake, CLI.

Use as a library from Python inside Blender (or with the ``bpy`` module)::

    from <extension>.cwf_addon import api
    api.add_keyframe(obj, 1, cwf)        # core.cwf.CWF on obj's rest mesh
    api.bake_object(obj, frames=(1, 50), levels=2)

``register()`` here registers only the property groups, the load_post handler (cache reset,
settings migration) and the ``cwf`` command-line command; operators and panels are
registered by the extension root with :func:`class_registrar`.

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

_state = {"cli": None}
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
    """(register, unregister) functions for a tuple of bpy classes (unregistered in reverse
    order): the one registration loop of the add-on's packages."""
    import bpy
    return bpy.utils.register_classes_factory(tuple(classes))


def is_registered():
    import bpy
    return hasattr(bpy.types.Object, "cwf") and "cwf" in bpy.types.Object.bl_rna.properties


def ensure_registered():
    """Register the property groups once, without Blender's ``cwf`` command (``python -m
    cwf_addon`` with the bpy module hands this to :func:`cwf_addon.cli.main`)."""
    if not is_registered():
        register(cli=False)


def register(cli=True):
    import bpy
    from . import api, preferences
    from .bake import cache
    from .data import migrate, props  # noqa: F401  (api imports the rest)
    class_registrar(props.CLASSES + preferences.CLASSES)[0]()
    bpy.types.Object.cwf = bpy.props.PointerProperty(type=props.CWFObjectSettings)
    bpy.types.Scene.cwf = bpy.props.PointerProperty(type=props.CWFSceneSettings)
    bpy.app.handlers.load_post.append(_on_load_post)
    from .bake import cache_files
    from .viewport import scrub
    cache_files.register()
    scrub.register()
    cache.clear()
    migrate.migrate_objects(bpy.data.objects)     # a file opened before the add-on was enabled
    if cli and hasattr(bpy.utils, "register_cli_command"):
        from . import cli as _cli
        _state["cli"] = bpy.utils.register_cli_command("cwf", _cli.cli_command)


def unregister():
    import bpy
    from .bake import cache
    from . import preferences
    from .data import props
    if _state["cli"] is not None:
        bpy.utils.unregister_cli_command(_state["cli"])
        _state["cli"] = None
    if _on_load_post in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_on_load_post)
    from .bake import cache_files, segments
    from .viewport import scrub
    scrub.unregister()
    cache_files.unregister()
    segments.forget()
    del bpy.types.Scene.cwf
    del bpy.types.Object.cwf
    class_registrar(props.CLASSES + preferences.CLASSES)[1]()
    cache.clear()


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
    _on_load_post = _make_load_post()
except ImportError:  # pragma: no cover - imported without bpy (python -m cwf_addon --help)
    _on_load_post = None
