"""Complex Wrinkle Fields: the Blender extension's entry point (register/unregister only).

The sub-packages are imported inside register(), so ``import core`` from the repository
root (the library use) never pulls in bpy (STYLE.md 2.9).
"""


def _modules():
    from . import cwf_addon, operators, panels
    return (cwf_addon, operators, panels)


def register():
    for mod in _modules():
        mod.register()


def unregister():
    for mod in reversed(_modules()):
        mod.unregister()
