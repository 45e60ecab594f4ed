"""Blender glue of Complex Wrinkle Fields: properties, storage, mesh bridge, bake, CLI.

Use as a library from Python inside Blender (or with the ``bpy`` module)::

    from <extension>.cwf_addon import api
    api.add_keyframe(obj, 1, cwf)        # core.cwf.CWF on obj's rest mesh
    api.bake_object(obj, frames=(1, 50), levels=2)

``register()`` here registers only the property groups, the load_post handler (cache reset,
settings migration) and the ``cwf`` command-line command; operators and panels are
registered by the extension root with :func:`class_registrar`.
"""
from __future__ import annotations

_state = {"cli": None}


def class_registrar(classes):
    """(register, unregister) functions for a tuple of bpy classes (unregistered in reverse
    order): the one registration loop of the add-on's packages."""
    import bpy
    return bpy.utils.register_classes_factory(tuple(classes))


def is_registered():
    import bpy
    return hasattr(bpy.types.Object, "cwf") and "cwf" in bpy.types.Object.bl_rna.properties


def register(cli=True):
    import bpy
    from . import api, cache, migrate, preferences, props  # noqa: F401  (api imports the rest)
    class_registrar(props.CLASSES + preferences.CLASSES)[0]()
    bpy.types.Object.cwf = bpy.props.PointerProperty(type=props.CWFObjectSettings)
    bpy.types.Scene.cwf = bpy.props.PointerProperty(type=props.CWFSceneSettings)
    bpy.app.handlers.load_post.append(_on_load_post)
    from . import scrub, segments
    segments.register()
    scrub.register()
    cache.clear()
    migrate.migrate_objects(bpy.data.objects)     # a file opened before the add-on was enabled
    if cli and hasattr(bpy.utils, "register_cli_command"):
        from . import cli as _cli
        _state["cli"] = bpy.utils.register_cli_command("cwf", _cli.cli_command)


def unregister():
    import bpy
    from . import cache, preferences, props
    if _state["cli"] is not None:
        bpy.utils.unregister_cli_command(_state["cli"])
        _state["cli"] = None
    if _on_load_post in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_on_load_post)
    from . import scrub, segments
    scrub.unregister()
    segments.unregister()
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
        from . import cache, migrate, segments
        cache.clear()
        segments.forget()            # scrub data of the previous file
        segments.new_session()       # an unsaved file's cache never follows another file
        migrate.migrate_objects(_bpy.data.objects)
    return cwf_load_post


try:  # the handler must be one stable object for append/remove
    _on_load_post = _make_load_post()
except ImportError:  # pragma: no cover - imported without bpy (python -m cwf_addon --help)
    _on_load_post = None
