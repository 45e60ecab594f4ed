"""The Wrinkle Mesh panel: which mesh the wrinkles go on (vertex and face counts, the
modifiers it is made with), the last mesh problem, Select Problem Elements and Clean Mesh."""
import bpy

from ..cwf_addon.mesh import bridge, modifiers
from .base import WrinklesPanel


def mesh_summary(context, ob):
    """'153 vertices, 128 faces, after modifiers: Mirror, Subdivision' from the evaluated
    object (cheap: no triangulation, no validation; fit for drawing)."""
    n, p, mods = modifiers.wrinkle_counts(ob, context.evaluated_depsgraph_get())
    text = f"{n} vertices, {p} faces"
    return text + (f", after modifiers: {', '.join(mods)}" if mods else ", no modifiers")


class CWF_PT_wrinkle_mesh(WrinklesPanel, bpy.types.Panel):
    bl_label = "Wrinkle Mesh"
    bl_order = 7              # below Layers (5), above Keyframes (10)
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout, ob = self.layout, context.object
        col = layout.column(align=True)
        col.label(text=mesh_summary(context, ob), icon='MESH_DATA')
        problem = bridge.last_problem(ob)
        if problem is not None:
            box = layout.box()
            box.label(text=problem.message[:120], icon='ERROR')
            row = box.row(align=True)
            row.operator("cwf.select_problems", icon='RESTRICT_SELECT_OFF')
            row.operator("cwf.mesh_clean", icon='BRUSH_DATA')
        else:
            layout.operator("cwf.mesh_clean", icon='BRUSH_DATA')


CLASSES = (CWF_PT_wrinkle_mesh,)
