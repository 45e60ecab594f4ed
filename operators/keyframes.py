"""Keyframe operators: add at a frame, remove, duplicate, jump, move, sort, marker sync.

Every operator works on the active mesh object; ``index = -1`` means the active keyframe.
"""
import bpy
from bpy.props import EnumProperty, IntProperty

from ..cwf_addon import _core, authoring, preview

KINDS = (('DESIGNED', "Designed", "Design from the object's sources (arrows)"),
         ('EDIT', "Edit", "Edit the previous keyframe in the regions"))


class CWFObjectOperator:
    """Mixin: poll for a mesh object with CWF data; ``run()`` errors become reports."""
    bl_options = {'REGISTER', 'UNDO'}
    refresh_preview = True

    @classmethod
    def poll(cls, context):
        ob = context.object
        return (ob is not None and ob.type == 'MESH' and hasattr(ob, "cwf")
                and not preview.is_preview(ob))

    def execute(self, context):
        try:
            msg = self.run(context, context.object)
        except _core.CWFError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        warn = preview.refresh(context.object) if self.refresh_preview else None
        if warn:
            self.report({'WARNING'}, f"preview: {warn}")
        if msg:
            self.report({'INFO'}, msg)
        return {'FINISHED'}


def pick(index, active):
    """The operator's ``index`` property, −1 meaning the list's active item."""
    return active if index < 0 else index


def _index(ob, index):
    return pick(index, ob.cwf.active_keyframe)


class CWF_OT_keyframe_add(CWFObjectOperator, bpy.types.Operator):
    """Add a wrinkle keyframe (designed from the arrows, or an edit in the regions)"""
    bl_idname = "cwf.keyframe_add"
    bl_label = "Add Wrinkle Keyframe"
    frame: IntProperty(name="Frame", default=-1, description="Frame (-1: the current frame)")
    kind: EnumProperty(name="Kind", items=KINDS, default='DESIGNED')

    def run(self, context, ob):
        frame = context.scene.frame_current if self.frame < 0 else self.frame
        authoring.add_keyframe(ob, frame, self.kind, scene=context.scene)
        return f"{self.kind.title()} keyframe at frame {frame}"


class CWF_OT_keyframe_remove(CWFObjectOperator, bpy.types.Operator):
    """Remove a wrinkle keyframe and its timeline marker"""
    bl_idname = "cwf.keyframe_remove"
    bl_label = "Remove Wrinkle Keyframe"
    index: IntProperty(name="Index", default=-1, description="Keyframe (-1: the active one)")

    def run(self, context, ob):
        authoring.remove_keyframe(ob, _index(ob, self.index), scene=context.scene)


class CWF_OT_keyframe_duplicate(CWFObjectOperator, bpy.types.Operator):
    """Copy a wrinkle keyframe to another frame"""
    bl_idname = "cwf.keyframe_duplicate"
    bl_label = "Duplicate Wrinkle Keyframe"
    index: IntProperty(name="Index", default=-1, description="Keyframe (-1: the active one)")
    frame: IntProperty(name="Frame", default=-1, description="Target (-1: next free frame)")

    def run(self, context, ob):
        frame = None if self.frame < 0 else self.frame
        authoring.duplicate_keyframe(ob, _index(ob, self.index), frame, scene=context.scene)


class CWF_OT_keyframe_move(CWFObjectOperator, bpy.types.Operator):
    """Move a wrinkle keyframe to another frame (the list stays sorted by frame)"""
    bl_idname = "cwf.keyframe_move"
    bl_label = "Move Wrinkle Keyframe"
    index: IntProperty(name="Index", default=-1, description="Keyframe (-1: the active one)")
    frame: IntProperty(name="Frame", default=1)

    def run(self, context, ob):
        authoring.set_keyframe_frame(ob, _index(ob, self.index), self.frame, scene=context.scene)


class CWF_OT_keyframe_jump(CWFObjectOperator, bpy.types.Operator):
    """Make a keyframe active and set the current frame to it"""
    bl_idname = "cwf.keyframe_jump"
    bl_label = "Jump to Wrinkle Keyframe"
    index: IntProperty(name="Index", default=-1, description="Keyframe (-1: the active one)")

    def run(self, context, ob):
        s, i = ob.cwf, _index(ob, self.index)
        if not 0 <= i < len(s.keyframes):
            raise _core.CWFError(f"index: keyframe {i} out of range for "
                                 f"{len(s.keyframes)} keyframes")
        s.active_keyframe = i
        context.scene.frame_set(s.keyframes[i].frame)


class CWF_OT_keyframes_sync(CWFObjectOperator, bpy.types.Operator):
    """Sort the wrinkle keyframes by frame and sync them with the timeline markers"""
    bl_idname = "cwf.keyframes_sync"
    bl_label = "Sync Wrinkle Keyframes and Markers"

    def run(self, context, ob):
        from ..cwf_addon import storage
        storage.sort_keyframes(ob)
        authoring.sync_markers(ob, context.scene)


CLASSES = (CWF_OT_keyframe_add, CWF_OT_keyframe_remove, CWF_OT_keyframe_duplicate,
           CWF_OT_keyframe_move, CWF_OT_keyframe_jump, CWF_OT_keyframes_sync)
