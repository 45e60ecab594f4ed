"""Blender glue of Complex Wrinkle Fields: properties, storage, mesh bridge, bake, CLI.

Use as a library from Python inside Blender (or with the ``bpy`` module)::

    from <extension>.cwf_addon import api
    api.add_keyframe(obj, 1, cwf)        # core.cwf.CWF on obj's rest mesh
    api.bake_object(obj, frames=(1, 50), levels=2)

``register()`` here registers only the property groups, the load_post cache reset and the
``cwf`` command-line command; operators and panels are registered by the extension root.
"""
from __future__ import annotations

_state = {"cli": None}


def _classes():
    from . import props
    return props.CLASSES


def is_registered():
    import bpy
    return hasattr(bpy.types.Object, "cwf") and "cwf" in bpy.types.Object.bl_rna.properties


def register(cli=True):
    import bpy
    from . import api, bake, bridge, cache, jobs, pc2, props, shapekeys, storage  # noqa: F401
    for cls in _classes():
        bpy.utils.register_class(cls)
    bpy.types.Object.cwf = bpy.props.PointerProperty(type=props.CWFObjectSettings)
    bpy.types.Scene.cwf = bpy.props.PointerProperty(type=props.CWFSceneSettings)
    bpy.app.handlers.load_post.append(_on_load_post)
    cache.clear()
    if cli and hasattr(bpy.utils, "register_cli_command"):
        from . import cli as _cli
        _state["cli"] = bpy.utils.register_cli_command("cwf", _cli.cli_command)


def unregister():
    import bpy
    from . import cache
    if _state["cli"] is not None:
        bpy.utils.unregister_cli_command(_state["cli"])
        _state["cli"] = None
    if _on_load_post in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_on_load_post)
    del bpy.types.Scene.cwf
    del bpy.types.Object.cwf
    for cls in reversed(_classes()):
        bpy.utils.unregister_class(cls)
    cache.clear()


def _make_load_post():
    import bpy

    @bpy.app.handlers.persistent
    def cwf_load_post(*_args):
        from . import cache
        cache.clear()
    return cwf_load_post


try:  # the handler must be one stable object for append/remove
    _on_load_post = _make_load_post()
except ImportError:  # pragma: no cover - imported without bpy (python -m cwf_addon --help)
    _on_load_post = None
