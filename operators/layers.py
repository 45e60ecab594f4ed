"""Layer operators: add, remove and reorder the wrinkle layers of the active object
(``cwf.layer_add``, ``cwf.layer_remove``, ``cwf.layer_move``; solo and mute are toggles on
each row of the Layers list)."""
import bpy
from bpy.props import EnumProperty, StringProperty

from ..cwf_addon import api
from ._base import CWFObjectOperator, index_property, pick


class CWF_OT_layer_add(CWFObjectOperator, bpy.types.Operator):
    """Add a wrinkle layer with its own sources, regions and keyframes (the bake adds the
    layers' wrinkles)"""
    bl_idname = "cwf.layer_add"
    bl_label = "Add Wrinkle Layer"
    name: StringProperty(name="Name", default="Layer", description="Name of the new layer")

    def run(self, context, ob):
        i = api.add_layer(ob, self.name)
        return f"Layer '{ob.cwf.layers[i].name}'"


class CWF_OT_layer_remove(CWFObjectOperator, bpy.types.Operator):
    """Remove a wrinkle layer with its sources, regions, keyframes and their animation"""
    bl_idname = "cwf.layer_remove"
    bl_label = "Remove Wrinkle Layer"
    index: index_property("Layer")

    def run(self, context, ob):
        api.remove_layer(ob, pick(self.index, ob.cwf.active_layer), scene=context.scene)


class CWF_OT_layer_move(CWFObjectOperator, bpy.types.Operator):
    """Move a wrinkle layer up or down the list"""
    bl_idname = "cwf.layer_move"
    bl_label = "Move Wrinkle Layer"
    index: index_property("Layer")
    direction: EnumProperty(name="Direction", default='UP', description="Where to move it",
                            items=(('UP', "Up", "One place up the list"),
                                   ('DOWN', "Down", "One place down the list")))
    refresh_preview = False      # the order does not change the wrinkles

    def run(self, context, ob):
        api.move_layer(ob, pick(self.index, ob.cwf.active_layer), self.direction)


CLASSES = (CWF_OT_layer_add, CWF_OT_layer_remove, CWF_OT_layer_move)
