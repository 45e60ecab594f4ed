"""The "From Deformation" sub-panel of Keyframes. Drawing only."""
import bpy

from ..cwf_addon.authoring import deformation
from .base import WrinklesPanel


class CWF_PT_deformation(WrinklesPanel, bpy.types.Panel):
    bl_label = "From Deformation"
    bl_parent_id = "CWF_PT_keyframes"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout, s = self.layout, context.object.cwf
        n = sum(1 for k in s.keyframes if k.kind == deformation.KIND)
        layout.label(text=f"{n} generated keyframes" if n else "Wrinkles where the animated "
                     "base compresses", icon='MOD_SIMPLEDEFORM')
        runs = deformation.stored_runs(context.object) if n else []
        fold = runs[-1].max_fold_height if runs else deformation.MAX_FOLD_HEIGHT
        col = layout.column(align=True)
        col.label(text=(f"Max Fold Height: {fold:g} × wavelength" if fold > 0
                        else "Max Fold Height: no limit"), icon='MOD_WAVE')
        row = layout.row(align=True)
        op = row.operator("cwf.keyframes_from_deformation", text="Generate", icon='ANIM')
        op.max_fold_height = fold
        if runs:
            op.adaptive = runs[-1].adaptive
        row.operator("cwf.keyframes_regenerate", text="Regenerate", icon='FILE_REFRESH')


CLASSES = (CWF_PT_deformation,)
