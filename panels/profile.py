"""The wrinkle profile panel (shape of one wave) in the sidebar tab "Wrinkles". Drawing only."""
import bpy

from ..cwf_addon.data import profile
from .base import WrinklesPanel


class CWF_PT_profile(WrinklesPanel, bpy.types.Panel):
    bl_label = "Profile"
    bl_order = 90

    def draw(self, context):
        layout, s = self.layout, context.object.cwf.layer     # the active layer's profile
        layout.use_property_split = True
        layout.prop(s, "profile")
        if s.profile == 'CUSTOM':
            node = profile.curve_node(s)
            if node is not None:
                layout.template_curve_mapping(node, "mapping")
            layout.operator("cwf.profile_curve_reset", icon='LOOP_BACK')
        elif s.profile != 'SINE':
            layout.prop(s, "profile_sharpness")     # animatable: I over the field keys it
        warning = profile.last_warning(context.object)
        if warning and s.profile != 'SINE':
            layout.label(text=warning, icon='ERROR')


CLASSES = (CWF_PT_profile,)
