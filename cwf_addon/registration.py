"""Registration of the add-on's data: property groups, the load_post handler (cache reset,
settings migration), the cache-file and scrub hooks. :func:`cwf_addon.register` calls
:func:`register_data` and registers the ``cwf`` command-line command; ``python -m
cwf_addon`` (:mod:`cwf_addon.cli`) calls :func:`register_data` alone.
"""
from __future__ import annotations


def class_registrar(classes):
    """(register, unregister) functions for a tuple of bpy classes (unregistered in reverse
    order): the one registration loop of the add-on's packages."""
    import bpy
    return bpy.utils.register_classes_factory(tuple(classes))


def is_registered():
    import bpy
    return hasattr(bpy.types.Object, "cwf") and "cwf" in bpy.types.Object.bl_rna.properties


def register_data():
    """Register the property groups, the load_post handler and the cache-file and scrub
    hooks, and migrate the open file's objects (:func:`cwf_addon.register` without the
    ``cwf`` command; ``python -m cwf_addon`` registers only this)."""
    import bpy
    from . import api, preferences  # noqa: F401  (api imports the rest)
    from .bake import cache, cache_files
    from .data import migrate, props
    from .viewport import scrub
    class_registrar(props.CLASSES + preferences.CLASSES)[0]()
    bpy.types.Object.cwf = bpy.props.PointerProperty(type=props.CWFObjectSettings)
    bpy.types.Scene.cwf = bpy.props.PointerProperty(type=props.CWFSceneSettings)
    bpy.app.handlers.load_post.append(on_load_post)
    cache_files.register()
    scrub.register()
    cache.clear()
    migrate.migrate_objects(bpy.data.objects)     # a file opened before the add-on was enabled


def unregister_data():
    """Undo :func:`register_data`."""
    import bpy
    from . import preferences
    from .bake import cache, cache_files, segments
    from .data import props
    from .viewport import scrub
    if on_load_post in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(on_load_post)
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
    on_load_post = _make_load_post()
except ImportError:  # pragma: no cover - imported without bpy (python -m cwf_addon --help)
    on_load_post = None
