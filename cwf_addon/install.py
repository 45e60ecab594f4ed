"""What enabling the extension installs, in one table, installed in order and undone in
reverse.

:func:`data_steps` is the add-on's part (what ``python -m cwf_addon`` needs with the bpy
module): the property groups and preferences, the ``Object.cwf`` / ``Scene.cwf`` pointers,
the load_post handler (cache reset, settings migration), the save handlers (the segment cache
follows the file), the frame-change handler (the timeline scrub), a fresh cache with the open
file's settings migrated, and Blender's ``cwf`` command. The extension root adds the operators,
the panels and the UI state (``WindowManager.cwf_ui`` with the authoring handlers, the timer
and the overlay: :func:`cwf_addon.data.ui_state.install_hooks`) and installs the whole list
with :func:`install`; :func:`uninstall` undoes every installed step, last first. A step that
fails undoes the steps before it, so a failed enable leaves nothing behind.

The handler functions stay in their modules (a handler defined elsewhere, or whose closure holds
the bpy module, kept bpy 4.5's process alive at exit); the steps are plain module functions.
"""
from __future__ import annotations

__all__ = ["class_registrar", "data_steps", "install", "uninstall", "installed", "state"]

_done: list = []            # (name, undo) of the installed steps, in order
state = {"cli": None}       # Blender's handle of the registered ``cwf`` command


def class_registrar(classes):
    """(register, unregister) functions for a tuple of bpy classes (unregistered in reverse
    order): the one registration loop of the add-on's packages."""
    import bpy
    return bpy.utils.register_classes_factory(tuple(classes))


def data_steps(load_post, cli=True):
    """[(name, do, undo)] of the add-on's part. ``load_post``: the package's handler
    (``cwf_addon.on_load_post``); ``cli``: also Blender's ``cwf`` command."""
    from .bake import cache_files
    from .data import props
    from .preferences import CLASSES as PREFERENCE_CLASSES
    from .viewport import scrub
    classes = class_registrar(props.CLASSES + PREFERENCE_CLASSES)

    def add_load_post():
        import bpy
        if load_post not in bpy.app.handlers.load_post:
            bpy.app.handlers.load_post.append(load_post)

    def remove_load_post():
        import bpy
        if load_post in bpy.app.handlers.load_post:
            bpy.app.handlers.load_post.remove(load_post)
    out = [("property groups", *classes),
           ("Object.cwf and Scene.cwf", _add_pointers, _remove_pointers),
           ("load_post handler", add_load_post, remove_load_post),
           ("save handlers", cache_files.register, cache_files.unregister),
           ("frame-change handler", scrub.register, scrub.unregister),
           ("caches and migration", _fresh_caches, _clear_caches)]
    if cli:
        out.append(("cwf command", _add_cli_command, _remove_cli_command))
    return out


def install(steps):
    """Run each step's ``do`` in order (module docstring); on an error undo what was done
    (last first) and re-raise."""
    mark = len(_done)
    try:
        for name, do, undo in steps:
            do()
            _done.append((name, undo))
    except BaseException:
        while len(_done) > mark:
            _done.pop()[1]()
        raise


def uninstall():
    """Undo every installed step, last first."""
    while _done:
        _done.pop()[1]()


def installed():
    """Names of the installed steps, in order."""
    return [name for name, _ in _done]


# ------------------------------------------------------------------ the steps
def _add_pointers():
    import bpy
    from .data import props
    bpy.types.Object.cwf = bpy.props.PointerProperty(type=props.CWFObjectSettings)
    bpy.types.Scene.cwf = bpy.props.PointerProperty(type=props.CWFSceneSettings)


def _remove_pointers():
    import bpy
    del bpy.types.Scene.cwf
    del bpy.types.Object.cwf


def _fresh_caches():
    import bpy
    from .bake import cache
    from .data import migrate
    cache.clear()
    migrate.migrate_objects(bpy.data.objects)     # a file opened before the add-on was enabled


def _clear_caches():
    from .bake import cache, segments
    segments.forget()
    cache.clear()


def _add_cli_command():
    import bpy
    from .cli import cli_command
    if hasattr(bpy.utils, "register_cli_command"):
        state["cli"] = bpy.utils.register_cli_command("cwf", cli_command)


def _remove_cli_command():
    import bpy
    if state["cli"] is not None:
        bpy.utils.unregister_cli_command(state["cli"])
        state["cli"] = None
