"""Preview operators: show/hide and refresh the live wrinkle preview."""
import bpy
from bpy.props import BoolProperty

from ..cwf_addon import api
from ._base import CWFObjectOperator


class CWF_OT_preview_toggle(CWFObjectOperator, bpy.types.Operator):
    """Show or hide the live wrinkle preview of the active keyframe"""
    bl_idname = "cwf.preview_toggle"
    bl_label = "Toggle Wrinkle Preview"
    show: BoolProperty(name="Show", default=True,
                       description="Show the preview (off: hide it)")
    refresh_preview = False

    def run(self, context, ob):
        api.show_preview(ob, self.show)
        if self.show:
            t, _ = api.preview_seconds()
            return f"Preview updated in {t:.3f} s"


class CWF_OT_preview_update(CWFObjectOperator, bpy.types.Operator):
    """Recompute the live wrinkle preview"""
    bl_idname = "cwf.preview_update"
    bl_label = "Update Wrinkle Preview"
    refresh_preview = False

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.object.cwf.show_preview

    def run(self, context, ob):
        api.update_preview(ob)


CLASSES = (CWF_OT_preview_toggle, CWF_OT_preview_update)
