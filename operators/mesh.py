"""Mesh operators: Select Problem Elements (the elements the last mesh error names, like
Select Non-Manifold) and Clean Mesh (remove loose vertices, merge duplicate ones)."""
import bpy
from bpy.props import BoolProperty, FloatProperty

from ..cwf_addon import api
from ._base import in_object_mode


class _MeshOperator:
    """Mixin: poll for a mesh object; ``work(ob)`` runs in Object Mode and its result goes
    to ``done(context, ob, result)``, which returns the report text. A CWFError becomes an
    error report and the operator is cancelled."""
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        ob = context.object
        return ob is not None and ob.type == 'MESH'

    def execute(self, context):
        ob = context.object
        try:
            result = in_object_mode(ob, lambda: self.work(ob))
        except api.CWFError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        self.report({'INFO'}, self.done(context, ob, result))
        return {'FINISHED'}


class CWF_OT_select_problems(_MeshOperator, bpy.types.Operator):
    """Select in Edit Mode the vertices, edges or faces the last wrinkle mesh error named"""
    bl_idname = "cwf.select_problems"
    bl_label = "Select Problem Elements"

    def work(self, ob):
        return api.select_problem_elements(ob)

    def done(self, context, ob, result):
        kind, count = result
        context.view_layer.objects.active = ob
        context.tool_settings.mesh_select_mode = api.PROBLEM_SELECT_MODES[kind]
        if ob.mode != 'EDIT':
            bpy.ops.object.mode_set(mode='EDIT')
        names = {"vertex": "vertices", "edge": "edges", "polygon": "faces"}
        return f"Selected {count} problem {names[kind]}"


class CWF_OT_mesh_clean(_MeshOperator, bpy.types.Operator):
    """Remove vertices that are in no face and merge vertices at the same place, so the
    mesh can carry wrinkles (undo restores them)"""
    bl_idname = "cwf.mesh_clean"
    bl_label = "Clean Mesh for Wrinkles"
    merge_distance: FloatProperty(name="Merge Distance", default=1e-6, min=0.0,
                                  subtype='DISTANCE',
                                  description="Vertices closer than this are merged into one")
    remove_loose: BoolProperty(name="Remove Loose", default=True,
                               description="Delete the vertices that are in no face")

    def work(self, ob):
        return api.clean_mesh(ob, self.merge_distance, self.remove_loose)

    def done(self, context, ob, result):
        loose, merged = result
        return f"Removed {loose} loose vertices, merged {merged} duplicate vertices"


CLASSES = (CWF_OT_select_problems, CWF_OT_mesh_clean)
