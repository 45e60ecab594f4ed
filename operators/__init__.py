"""Operators (``bpy.ops.cwf.*``): thin wrappers over the ``cwf_addon`` API (STYLE.md 2.7)."""
from . import bake, keyframes, preview, regions, sources

CLASSES = (*bake.CLASSES, *keyframes.CLASSES, *sources.CLASSES, *regions.CLASSES,
           *preview.CLASSES)


def register():
    import bpy
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister():
    import bpy
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
