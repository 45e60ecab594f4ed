"""Panels: drawing only (STYLE.md 2.7). The sidebar tab is "Wrinkles"."""
from . import bake

CLASSES = (*bake.CLASSES,)


def register():
    import bpy
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister():
    import bpy
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
