"""``cwf.bake``: interpolate the object's keyframes and bake ``<name>_wrinkles``.

Interactive: the job runs in a worker thread behind a modal timer (:class:`._base.ModalJob`),
with progress in the status bar and Esc to cancel. In background mode (and with the bpy
module, where timers never fire) ``invoke`` runs the bake synchronously. Either way the
scene is only written after the job succeeded.
"""
import bpy

from ..cwf_addon import api
from ._base import OUT_OF_MEMORY, ModalJob, job_object


class CWF_OT_bake(ModalJob, bpy.types.Operator):
    """Interpolate the wrinkle keyframes and bake them onto a Loop-subdivided copy"""
    bl_idname = "cwf.bake"
    bl_label = "Bake Wrinkles"
    bl_options = {'REGISTER', 'UNDO'}
    cancelled_text = "Bake cancelled"

    @classmethod
    def poll(cls, context):
        ob = context.object
        return (ob is not None and ob.type == 'MESH'
                and not ob.name.endswith(api.RESULT_SUFFIX))

    def execute(self, context):
        try:
            ob, _ = api.bake_object(context.object, scene=context.scene)
        except api.CWFError as err:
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

        def prepare():
            self._input = inp = api.bake_gather(context.object, scene=context.scene)
            return lambda p, c: api.bake_compute(inp, p, c)
        return self.start_job(context, prepare)

    def job_done(self, context, result):
        ob = api.bake_write(job_object(self, "bake"), self._input, result, scene=context.scene)
        return f"Baked {ob.name}"


CLASSES = (CWF_OT_bake,)
