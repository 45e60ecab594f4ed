"""``cwf.bake``: interpolate the object's keyframes and bake ``<name>_wrinkles``.

Interactive: the job runs in a worker thread (cwf_addon.bake.jobs) behind a modal timer, with
progress in the status bar and Esc to cancel. In background mode (and with the bpy module,
where timers never fire) ``invoke`` runs the bake synchronously. Either way the scene is only
written after the job succeeded.
"""
import bpy

from .. import core
from ..cwf_addon import api
from ..cwf_addon.bake import bake
from ._base import OUT_OF_MEMORY, ModalJob


class CWF_OT_bake(ModalJob, bpy.types.Operator):
    """Interpolate the wrinkle keyframes and bake them onto a Loop-subdivided copy"""
    bl_idname = "cwf.bake"
    bl_label = "Bake Wrinkles"
    bl_options = {'REGISTER', 'UNDO'}
    cancelled_text = "Bake cancelled"

    @classmethod
    def poll(cls, context):
        ob = context.object
        return ob is not None and ob.type == 'MESH' and not ob.name.endswith(bake.RESULT_SUFFIX)

    def execute(self, context):
        try:
            ob, _ = api.bake_object(context.object, scene=context.scene)
        except core.CWFError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        except MemoryError:
            self.report({'ERROR'}, OUT_OF_MEMORY)
            return {'CANCELLED'}
        self.report({'INFO'}, f"Baked {ob.name}")
        return {'FINISHED'}

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        try:
            self._input = bake.gather(context.object, scene=context.scene)
        except core.CWFError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        inp = self._input
        self._object_name = context.object.name
        return self.start_job(context, lambda p, c: bake.compute(inp, p, c))

    def job_done(self, context, result):
        base = bpy.data.objects.get(self._object_name)
        if base is None:
            raise core.CWFError(f"object '{self._object_name}' was deleted during the bake")
        ob = bake.write(base, self._input, result, scene=context.scene)
        return f"Baked {ob.name}"


CLASSES = (CWF_OT_bake,)
