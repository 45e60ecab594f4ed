"""Panels: drawing only (STYLE.md 2.7). The sidebar tab is "Wrinkles"."""
from ..cwf_addon import ui_state
from . import bake, wrinkles

# ui_state first: the panels read WindowManager.cwf_ui
CLASSES = (*ui_state.CLASSES, *wrinkles.CLASSES, *bake.CLASSES)


def register():
    import bpy
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister():
    import bpy
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
