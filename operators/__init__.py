"""Operators (``bpy.ops.cwf.*``): thin wrappers over the ``cwf_addon`` API (STYLE.md 2.7)."""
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
