"""``cwf.bake_clear``: remove the bake result and show the base object again."""
import bpy

from ..cwf_addon import api
from ._base import CWFObjectOperator


class CWF_OT_bake_clear(CWFObjectOperator, bpy.types.Operator):
    """Remove the baked wrinkle object and show the original object again"""
    bl_idname = "cwf.bake_clear"
    bl_label = "Clear Bake"
    refresh_preview = False

    def run(self, context, ob):
        name = api.clear_bake(ob, context.view_layer)
        return f"Removed {name}" if name else "Nothing baked: the object is shown"


CLASSES = (CWF_OT_bake_clear,)
