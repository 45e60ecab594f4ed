"""Region operators: vertex groups for edit regions (from the face selection, or grown from
one face by rings of faces), and adding/removing regions with their edit."""
import bpy
import numpy as np
from bpy.props import BoolProperty, IntProperty, StringProperty

from ..cwf_addon import api
from ._base import CWFObjectOperator, in_object_mode, index_property, pick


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
        vg = in_object_mode(ob, lambda: api.create_region_group(ob, self.name, faces))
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
        vg = in_object_mode(ob, lambda: api.create_region_group(
            ob, self.name, seed_face=self.seed_face, seed_rings=self.rings))
        _region_for(ob, vg, self.add_region)
        return f"Vertex group '{vg.name}'"


class CWF_OT_region_add(CWFObjectOperator, bpy.types.Operator):
    """Add an edit region for a vertex group (rotate / scale frequency / scale amplitude)"""
    bl_idname = "cwf.region_add"
    bl_label = "Add Wrinkle Region"
    # declared with CWFRegion's (api.region_property); some descriptions are the operator's
    vertex_group: api.region_property(
        "vertex_group", description="Vertex group of the region (empty: the active group)")
    operation: api.region_property(
        "operation", description="What Edit keyframes change inside the region")
    rotate_angle: api.region_property(
        "rotate_angle", description="Turn the wrinkles inside the region by this angle")
    frequency_scale: api.region_property(
        "frequency_scale", description="Multiply the number of wrinkles per length")
    amplitude_scale: api.region_property("amplitude_scale")
    interface_width: api.region_property("interface_width")
    threshold: api.region_property("threshold")

    def run(self, context, ob):
        vg = self.vertex_group or (ob.vertex_groups.active.name if ob.vertex_groups.active
                                   else "")
        if not vg:
            raise api.CWFError("vertex_group: the object has no vertex group")
        api.add_region(ob, vg, self.operation, self.rotate_angle, self.frequency_scale,
                       self.amplitude_scale, self.interface_width, self.threshold)


class CWF_OT_region_remove(CWFObjectOperator, bpy.types.Operator):
    """Remove an edit region (its vertex group is kept)"""
    bl_idname = "cwf.region_remove"
    bl_label = "Remove Wrinkle Region"
    index: index_property("Region")

    def run(self, context, ob):
        api.remove_region(ob, pick(self.index, ob.cwf.layer.active_region))


CLASSES = (CWF_OT_region_group_from_selection, CWF_OT_region_group_from_seed,
           CWF_OT_region_add, CWF_OT_region_remove)
