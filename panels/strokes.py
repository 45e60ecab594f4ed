"""The Strokes panel of the "Wrinkles" tab: the active layer's drawn strokes. Drawing only."""
import bpy

from .base import WrinklesPanel, list_buttons


class CWF_UL_strokes(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_prop, index=0,
                  flt_flag=0):
        row = layout.row(align=True)
        row.prop(item, "name", text="", emboss=False,
                 icon='LINKED' if item.source_object is not None else 'GREASEPENCIL')
        row.label(text=item.role.title())
        row.prop(item, "wavelength", text="λ", emboss=False)


class CWF_PT_strokes(WrinklesPanel, bpy.types.Panel):
    bl_label = "Strokes"
    bl_order = 25

    def draw(self, context):
        layout, s = self.layout, context.object.cwf.layer
        ui = context.window_manager.cwf_ui
        row = layout.row(align=True)
        row.prop(ui, "stroke_object", text="")
        op = row.operator("cwf.stroke_add", text="Add", icon='ADD')
        op.source_object = ui.stroke_object.name if ui.stroke_object is not None else ""
        row = layout.row()
        row.template_list("CWF_UL_strokes", "", s, "strokes", s, "active_stroke", rows=3)
        list_buttons(row.column(align=True), "cwf.stroke_add", "cwf.stroke_remove",
                      (("cwf.strokes_refresh", 'FILE_REFRESH'),))
        if 0 <= s.active_stroke < len(s.strokes):
            item = s.strokes[s.active_stroke]
            col = layout.column(align=True)
            col.use_property_split = True
            for name in ("role", "wavelength", "amplitude", "width", "closed",
                         "source_object"):
                col.prop(item, name)
        layout.label(text="Empty object field: the annotation strokes of this frame")


CLASSES = (CWF_UL_strokes, CWF_PT_strokes)
