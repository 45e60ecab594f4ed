"""The "Wrinkles" sidebar tab: layers, keyframes, sources, regions, preview. Drawing only.

The keyframes, sources and regions panels show the active layer (``ob.cwf.layer``)."""
import bpy

from .base import WrinklesPanel, list_buttons


class CWF_UL_layers(bpy.types.UIList):
    """Wrinkle layers like Blender's other layer lists: name, solo and mute per row."""
    def draw_item(self, context, layout, data, item, icon, active_data, active_prop, index=0,
                  flt_flag=0):
        row = layout.row(align=True)
        row.prop(item, "name", text="", emboss=False, icon='MOD_SMOOTH')
        row.prop(item, "solo", text="", emboss=False,
                 icon='SOLO_ON' if item.solo else 'SOLO_OFF')
        row.prop(item, "mute", text="", emboss=False,
                 icon='HIDE_ON' if item.mute else 'HIDE_OFF')


class CWF_UL_keyframes(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_prop, index=0,
                  flt_flag=0):
        row = layout.row(align=True)
        row.prop(item, "frame", text="", emboss=False)
        row.label(text=item.kind.title(), icon='KEYFRAME_HLT' if item.kind != 'EDIT'
                  else 'MOD_SMOOTH')
        row.operator("cwf.keyframe_jump", text="", icon='TIME', emboss=False).index = index


class CWF_UL_sources(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_prop, index=0,
                  flt_flag=0):
        row = layout.row(align=True)
        row.prop(item, "name", text="", emboss=False, icon='FORWARD')
        row.prop(item, "wavelength", text="λ", emboss=False)


class CWF_UL_regions(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_prop, index=0,
                  flt_flag=0):
        row = layout.row(align=True)
        row.prop_search(item, "vertex_group", context.object, "vertex_groups", text="")
        row.label(text=item.operation.title())


class CWF_PT_layers(WrinklesPanel, bpy.types.Panel):
    bl_label = "Layers"
    bl_order = 5

    def draw(self, context):
        s = context.object.cwf
        row = self.layout.row()
        row.template_list("CWF_UL_layers", "", s, "layers", s, "active_layer", rows=2)
        col = row.column(align=True)
        col.operator("cwf.layer_add", text="", icon='ADD')
        col.operator("cwf.layer_remove", text="", icon='REMOVE')
        col.operator("cwf.layer_move", text="", icon='TRIA_UP').direction = 'UP'
        col.operator("cwf.layer_move", text="", icon='TRIA_DOWN').direction = 'DOWN'


class CWF_PT_keyframes(WrinklesPanel, bpy.types.Panel):
    bl_label = "Keyframes"
    bl_order = 10

    def draw(self, context):
        s, ui = context.object.cwf.layer, context.window_manager.cwf_ui
        self.layout.prop(ui, "new_keyframe_kind", expand=True)
        row = self.layout.row()
        row.template_list("CWF_UL_keyframes", "", s, "keyframes", s, "active_keyframe", rows=4)
        col = row.column(align=True)
        col.operator("cwf.keyframe_add", text="", icon='ADD').kind = ui.new_keyframe_kind
        col.operator("cwf.keyframe_remove", text="", icon='REMOVE')
        col.operator("cwf.keyframe_duplicate", text="", icon='DUPLICATE')
        col.operator("cwf.keyframe_sync", text="", icon='SORTTIME')
        self.layout.prop(s, "max_fold_height")
        if 0 <= s.active_keyframe < len(s.keyframes):
            item = s.keyframes[s.active_keyframe]
            if item.bound_vertices:
                self.layout.label(text=f"Max Fold Height lowered {item.bound_regions} "
                                       f"region(s), {item.bound_vertices} vertices",
                                  icon='MOD_SMOOTH')
            if item.kind == 'EDIT' and item.has_edit_values:
                box = self.layout.column(align=True)
                box.label(text=f"Edit at frame {item.frame}:")
                for e in item.edit_values:
                    row = box.row(align=True)
                    row.label(text=e.name)
                    row.prop(e, "rotate_angle", text="")
                    row.prop(e, "frequency_scale", text="")
                    row.prop(e, "amplitude_scale", text="")
            if item.kind == 'EDIT':
                self.layout.operator("cwf.keyframe_record", icon='IMPORT')


class CWF_PT_sources(WrinklesPanel, bpy.types.Panel):
    bl_label = "Sources"
    bl_order = 20

    def draw(self, context):
        layout, s = self.layout, context.object.cwf.layer
        layout.operator("cwf.source_tool", icon='FORWARD')
        row = layout.row()
        row.template_list("CWF_UL_sources", "", s, "sources", s, "active_source", rows=3)
        list_buttons(row.column(align=True), "cwf.source_add", "cwf.source_remove")
        if 0 <= s.active_source < len(s.sources):
            src = s.sources[s.active_source]
            col = layout.column(align=True)
            for name in ("location", "direction", "wavelength", "amplitude", "radius"):
                col.prop(src, name)
            col.operator("cwf.source_snap", icon='SNAP_ON')
        layout.prop(context.window_manager.cwf_ui, "show_overlay")


class CWF_PT_regions(WrinklesPanel, bpy.types.Panel):
    bl_label = "Regions"
    bl_order = 30

    def draw(self, context):
        layout, s = self.layout, context.object.cwf.layer
        row = layout.row(align=True)
        row.operator("cwf.region_group_from_selection", text="From Selection").add_region = True
        row.operator("cwf.region_group_from_seed", text="Grow from Face").add_region = True
        row = layout.row()
        row.template_list("CWF_UL_regions", "", s, "regions", s, "active_region", rows=3)
        list_buttons(row.column(align=True), "cwf.region_add", "cwf.region_remove")
        if 0 <= s.active_region < len(s.regions):
            r = s.regions[s.active_region]
            col = layout.column()
            col.use_property_split = True
            col.prop_search(r, "vertex_group", context.object, "vertex_groups")
            col.prop(r, "operation")
            col.prop(r, "rotate_angle")          # animatable: I over the field keys it
            col.prop(r, "frequency_scale")
            col.prop(r, "amplitude_scale")
            col.prop(r, "amp_omega_coupling")
            col.prop(r, "interface_width")
            col.prop(r, "threshold")


class CWF_PT_preview(WrinklesPanel, bpy.types.Panel):
    bl_label = "Preview"
    bl_order = 40

    def draw(self, context):
        s = context.object.cwf
        row = self.layout.row(align=True)
        row.operator("cwf.preview_toggle", text="Hide" if s.show_preview else "Show",
                     icon='HIDE_OFF' if s.show_preview else 'HIDE_ON').show = not s.show_preview
        row.operator("cwf.preview_update", text="", icon='FILE_REFRESH')
        self.layout.prop(s, "levels")
        row = self.layout.row(align=True)
        row.operator("cwf.preview_solve", icon='PLAY')
        row.prop(s, "preview_animation", text="", icon='TIME')


class CWF_MT_wrinkles(bpy.types.Menu):
    """Object > Wrinkles: every authoring operator, so F3 menu search finds them all."""
    bl_label = "Wrinkles"
    bl_idname = "CWF_MT_wrinkles"
    OPERATORS = ("cwf.layer_add", "cwf.layer_remove", "cwf.layer_move", None,
                 "cwf.source_tool", "cwf.source_add", "cwf.source_remove", "cwf.source_snap",
                 None, "cwf.stroke_add", "cwf.stroke_remove", "cwf.strokes_refresh",
                 None, "cwf.keyframe_add", "cwf.keyframe_remove", "cwf.keyframe_duplicate",
                 "cwf.keyframe_move", "cwf.keyframe_jump", "cwf.keyframe_sync",
                 "cwf.keyframe_record", "cwf.keyframes_from_deformation",
                 "cwf.keyframes_regenerate", None,
                 "cwf.region_group_from_selection", "cwf.region_group_from_seed",
                 "cwf.region_add", "cwf.region_remove", None, "cwf.preview_toggle",
                 "cwf.preview_update", "cwf.preview_solve", "cwf.profile_curve_reset", None,
                 "cwf.bake", "cwf.bake_clear", None, "cwf.select_problems", "cwf.mesh_clean")

    def draw(self, context):
        for op in self.OPERATORS:
            if op is None:
                self.layout.separator()
            else:
                self.layout.operator(op)

    @staticmethod
    def draw_entry(self, context):
        self.layout.menu(CWF_MT_wrinkles.bl_idname)

    @classmethod
    def register(cls):
        bpy.types.VIEW3D_MT_object.append(cls.draw_entry)

    @classmethod
    def unregister(cls):
        bpy.types.VIEW3D_MT_object.remove(cls.draw_entry)


CLASSES = (CWF_MT_wrinkles, CWF_UL_layers, CWF_UL_keyframes, CWF_UL_sources, CWF_UL_regions,
           CWF_PT_layers, CWF_PT_keyframes, CWF_PT_sources, CWF_PT_regions, CWF_PT_preview)
