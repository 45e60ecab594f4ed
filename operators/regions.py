"""Region operators: vertex groups for edit regions (from the face selection, or grown from
one face by rings of faces), and adding/removing regions with their edit."""
import math

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from .. import core
from ..cwf_addon import api
from ..cwf_addon.data.props import REGION_OPERATIONS
from ._base import CWFObjectOperator, pick


def _selected_polygons(ob):
    if ob.mode == 'EDIT':
        ob.update_from_editmode()
    sel = np.zeros(len(ob.data.polygons), dtype=bool)
    ob.data.polygons.foreach_get("select", sel)
    return np.flatnonzero(sel)


def _region_for(ob, vg, add):
    """Add a region (default edit) for vertex group ``vg`` unless one uses it already."""
    if add and not any(r.vertex_group == vg.name for r in ob.cwf.layer.regions):
        api.add_region(ob, vg.name)


def _with_object_mode(ob, fn):
    """Vertex groups are written in object mode; edit mode is restored afterwards."""
    was_edit = ob.mode == 'EDIT'
    if was_edit:
        bpy.ops.object.mode_set(mode='OBJECT')
    try:
        return fn()
    finally:
        if was_edit:
            bpy.ops.object.mode_set(mode='EDIT')


class CWF_OT_region_group_from_selection(CWFObjectOperator, bpy.types.Operator):
    """Create a vertex group (weight 1) on the vertices of the selected faces"""
    bl_idname = "cwf.region_group_from_selection"
    bl_label = "Region Group from Selection"
    name: StringProperty(name="Name", default="Region",
                         description="Name of the new vertex group")
    add_region: BoolProperty(name="Add Region", default=False,
                             description="Also add an edit region for the new group")

    def run(self, context, ob):
        faces = _selected_polygons(ob)
        vg = _with_object_mode(ob, lambda: api.create_region_group(ob, self.name, faces))
        _region_for(ob, vg, self.add_region)
        return f"Vertex group '{vg.name}' from {len(faces)} faces"


class CWF_OT_region_group_from_seed(CWFObjectOperator, bpy.types.Operator):
    """Create a vertex group around one face, grown by rings of neighbouring faces"""
    bl_idname = "cwf.region_group_from_seed"
    bl_label = "Region Group from Seed Face"
    name: StringProperty(name="Name", default="Region",
                         description="Name of the new vertex group")
    seed_face: IntProperty(name="Seed Face", default=0, min=0,
                           description="Index of the face the region grows from (shown with "
                                       "the viewport's Indices overlay)")
    rings: IntProperty(name="Rings", default=7, min=0,
                       description="Rings of neighbouring faces added around the seed face")
    add_region: BoolProperty(name="Add Region", default=False,
                             description="Also add an edit region for the new group")

    def run(self, context, ob):
        vg = _with_object_mode(ob, lambda: api.create_region_group(
            ob, self.name, seed_face=self.seed_face, seed_rings=self.rings))
        _region_for(ob, vg, self.add_region)
        return f"Vertex group '{vg.name}'"


class CWF_OT_region_add(CWFObjectOperator, bpy.types.Operator):
    """Add an edit region for a vertex group (rotate / scale frequency / scale amplitude)"""
    bl_idname = "cwf.region_add"
    bl_label = "Add Wrinkle Region"
    vertex_group: StringProperty(name="Vertex Group",
                                 description="Vertex group of the region (empty: the active "
                                             "group)")
    operation: EnumProperty(name="Operation", items=REGION_OPERATIONS, default='ROTATE',
                            description="What Edit keyframes change inside the region")
    rotate_angle: FloatProperty(name="Rotate", default=math.radians(90), subtype='ANGLE',
                                description="Turn the wrinkles inside the region by this angle")
    frequency_scale: FloatProperty(name="Frequency Scale", default=1.0, min=1e-3,
                                   description="Multiply the number of wrinkles per length")
    amplitude_scale: FloatProperty(name="Amplitude Scale", default=1.0, min=0.0,
                                   description="Multiply the wrinkle height inside the region")
    interface_width: IntProperty(name="Interface Width", default=3, min=0,
                                 description="Width of the soft transition around the region, "
                                             "in rings of faces")
    threshold: FloatProperty(name="Threshold", default=0.5, min=0.001, max=1.0,
                             description="Vertices painted with at least this weight are "
                                         "inside the region")

    def run(self, context, ob):
        vg = self.vertex_group or (ob.vertex_groups.active.name if ob.vertex_groups.active
                                   else "")
        if not vg:
            raise core.CWFError("vertex_group: the object has no vertex group")
        api.add_region(ob, vg, self.operation, self.rotate_angle, self.frequency_scale,
                             self.amplitude_scale, self.interface_width, self.threshold)


class CWF_OT_region_remove(CWFObjectOperator, bpy.types.Operator):
    """Remove an edit region (its vertex group is kept)"""
    bl_idname = "cwf.region_remove"
    bl_label = "Remove Wrinkle Region"
    index: IntProperty(name="Index", default=-1, description="Region (-1: the active one)")

    def run(self, context, ob):
        api.remove_region(ob, pick(self.index, ob.cwf.layer.active_region))


CLASSES = (CWF_OT_region_group_from_selection, CWF_OT_region_group_from_seed,
           CWF_OT_region_add, CWF_OT_region_remove)
