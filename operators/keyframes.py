"""Keyframe operators: add at a frame, remove, duplicate, jump, move, sort and marker sync.

Every operator works on the active mesh object; ``index = -1`` means the active keyframe.
"""
import bpy
from bpy.props import EnumProperty, IntProperty

from ..cwf_addon import api
from ._base import CWFObjectOperator, index_property, pick

KINDS = (('DESIGNED', "Designed", "Wrinkles made from the object's sources"),
         ('EDIT', "Edit", "The wrinkles of the keyframe before, changed inside the regions "
                          "with the regions' current values"))


def _index(ob, index):
    return pick(index, ob.cwf.layer.active_keyframe)


class CWF_OT_keyframe_add(CWFObjectOperator, bpy.types.Operator):
    """Add a wrinkle keyframe (designed from the sources, or an edit in the regions)"""
    bl_idname = "cwf.keyframe_add"
    bl_label = "Add Wrinkle Keyframe"
    frame: IntProperty(name="Frame", default=-1, description="Frame (-1: the current frame)")
    kind: EnumProperty(name="Kind", items=KINDS, default='DESIGNED',
                       description="How the new keyframe's wrinkles are made")

    def run(self, context, ob):
        frame = context.scene.frame_current if self.frame < 0 else self.frame
        i = api.add_keyframe(ob, frame, kind=self.kind, scene=context.scene)
        item = ob.cwf.layer.keyframes[i]
        notes = [n for n in (item.design_note, api.bound_text(item)) if n]
        return f"{self.kind.title()} keyframe at frame {frame}" + \
            (f": {'; '.join(notes)}" if notes else "")


class CWF_OT_keyframe_remove(CWFObjectOperator, bpy.types.Operator):
    """Remove a wrinkle keyframe and its timeline marker"""
    bl_idname = "cwf.keyframe_remove"
    bl_label = "Remove Wrinkle Keyframe"
    index: index_property("Keyframe")

    def run(self, context, ob):
        api.remove_keyframe(ob, _index(ob, self.index), scene=context.scene)


class CWF_OT_keyframe_duplicate(CWFObjectOperator, bpy.types.Operator):
    """Copy a wrinkle keyframe to another frame"""
    bl_idname = "cwf.keyframe_duplicate"
    bl_label = "Duplicate Wrinkle Keyframe"
    index: index_property("Keyframe")
    frame: IntProperty(name="Frame", default=-1, description="Target (-1: next free frame)")

    def run(self, context, ob):
        frame = None if self.frame < 0 else self.frame
        api.duplicate_keyframe(ob, _index(ob, self.index), frame, scene=context.scene)


class CWF_OT_keyframe_move(CWFObjectOperator, bpy.types.Operator):
    """Move a wrinkle keyframe to another frame (the list stays sorted by frame)"""
    bl_idname = "cwf.keyframe_move"
    bl_label = "Move Wrinkle Keyframe"
    index: index_property("Keyframe")
    frame: IntProperty(name="Frame", default=1, description="Frame to move the keyframe to")

    def run(self, context, ob):
        api.move_keyframe(ob, _index(ob, self.index), self.frame, scene=context.scene)


class CWF_OT_keyframe_jump(CWFObjectOperator, bpy.types.Operator):
    """Make a keyframe active and set the current frame to it"""
    bl_idname = "cwf.keyframe_jump"
    bl_label = "Jump to Wrinkle Keyframe"
    index: index_property("Keyframe")

    def run(self, context, ob):
        api.jump_to_keyframe(ob, _index(ob, self.index), scene=context.scene)


class CWF_OT_keyframe_sync(CWFObjectOperator, bpy.types.Operator):
    """Sort the wrinkle keyframes by frame and sync them with the timeline markers"""
    bl_idname = "cwf.keyframe_sync"
    bl_label = "Sync Wrinkle Keyframes and Markers"

    def run(self, context, ob):
        api.sync_keyframes(ob, context.scene)


class CWF_OT_keyframe_record(CWFObjectOperator, bpy.types.Operator):
    """Store the regions' current values in an Edit keyframe (it then bakes with them)"""
    bl_idname = "cwf.keyframe_record"
    bl_label = "Update Edit Keyframe from Regions"
    index: index_property("Keyframe")

    def run(self, context, ob):
        api.record_edit_values(ob, _index(ob, self.index))
        return "Edit keyframe updated from the regions' values"


CLASSES = (CWF_OT_keyframe_record, CWF_OT_keyframe_add, CWF_OT_keyframe_remove,
           CWF_OT_keyframe_duplicate, CWF_OT_keyframe_move, CWF_OT_keyframe_jump,
           CWF_OT_keyframe_sync)
