"""Mesh operators: Select Problem Elements (the elements the last mesh error names, like
Select Non-Manifold) and Clean Mesh (remove loose vertices, merge duplicate ones)."""
import bpy
from bpy.props import BoolProperty, FloatProperty

from .. import core
from ..cwf_addon.mesh import mesh_fix


def _mesh_poll(context):
    ob = context.object
    return ob is not None and ob.type == 'MESH'


def _in_object_mode(ob, fn, end_in_edit):
    """Run ``fn`` with ``ob`` in Object Mode; end in Edit Mode if ``end_in_edit`` (or if it
    was in Edit Mode)."""
    was_edit = ob.mode == 'EDIT'
    if was_edit:
        bpy.ops.object.mode_set(mode='OBJECT')
    try:
        return fn()
    finally:
        if was_edit or end_in_edit:
            bpy.ops.object.mode_set(mode='EDIT')


class CWF_OT_select_problems(bpy.types.Operator):
    """Select in Edit Mode the vertices, edges or faces the last wrinkle mesh error named"""
    bl_idname = "cwf.select_problems"
    bl_label = "Select Problem Elements"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return _mesh_poll(context)

    def execute(self, context):
        ob = context.object
        try:
            kind, count = _in_object_mode(ob, lambda: mesh_fix.select_problem(ob), False)
        except core.CWFError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        context.view_layer.objects.active = ob
        context.tool_settings.mesh_select_mode = mesh_fix.SELECT_MODES[kind]
        if ob.mode != 'EDIT':
            bpy.ops.object.mode_set(mode='EDIT')
        names = {"vertex": "vertices", "edge": "edges", "polygon": "faces"}
        self.report({'INFO'}, f"Selected {count} problem {names[kind]}")
        return {'FINISHED'}


class CWF_OT_mesh_clean(bpy.types.Operator):
    """Remove vertices that are in no face and merge vertices at the same place, so the
    mesh can carry wrinkles (undo restores them)"""
    bl_idname = "cwf.mesh_clean"
    bl_label = "Clean Mesh for Wrinkles"
    bl_options = {'REGISTER', 'UNDO'}
    merge_distance: FloatProperty(name="Merge Distance", default=1e-6, min=0.0,
                                  subtype='DISTANCE',
                                  description="Vertices closer than this are merged into one")
    remove_loose: BoolProperty(name="Remove Loose", default=True,
                               description="Delete the vertices that are in no face")

    @classmethod
    def poll(cls, context):
        return _mesh_poll(context)

    def execute(self, context):
        ob = context.object
        try:
            loose, merged = _in_object_mode(
                ob, lambda: mesh_fix.clean_mesh(ob, self.merge_distance, self.remove_loose),
                False)
        except core.CWFError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        self.report({'INFO'}, f"Removed {loose} loose vertices, merged {merged} duplicate "
                              "vertices")
        return {'FINISHED'}


CLASSES = (CWF_OT_select_problems, CWF_OT_mesh_clean)
