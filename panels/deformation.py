"""The "From Deformation" sub-panel of Keyframes (issue 15). Drawing only."""
import bpy

from ..cwf_addon.authoring import deformation
from .base import WrinklesPanel


class CWF_PT_deformation(WrinklesPanel, bpy.types.Panel):
    bl_label = "From Deformation"
    bl_idname = "CWF_PT_deformation"
    bl_parent_id = "CWF_PT_keyframes"
    bl_options = {'DEFAULT_CLOSED'}

    @classmethod
    def poll(cls, context):
        ob = context.object
        return ob is not None and ob.type == 'MESH' and hasattr(ob, "cwf")

    def draw(self, context):
        layout, s = self.layout, context.object.cwf
        n = sum(1 for k in s.keyframes if k.kind == deformation.KIND)
        layout.label(text=f"{n} generated keyframes" if n else "Wrinkles where the animated "
                     "base compresses", icon='MOD_SIMPLEDEFORM')
        row = layout.row(align=True)
        row.operator("cwf.keyframes_from_deformation", text="Generate", icon='ANIM')
        row.operator("cwf.keyframes_regenerate", text="Regenerate", icon='FILE_REFRESH')


CLASSES = (CWF_PT_deformation,)
