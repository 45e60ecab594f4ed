"""Preview operators: show/hide and refresh the live wrinkle preview."""
import bpy
from bpy.props import BoolProperty, IntProperty

from .. import core
from ..cwf_addon import api
from ..cwf_addon.bake import jobs
from ..cwf_addon.viewport import scrub
from ._base import CWFObjectOperator, ModalJob


class CWF_OT_preview_toggle(CWFObjectOperator, bpy.types.Operator):
    """Show or hide the live wrinkle preview of the active keyframe"""
    bl_idname = "cwf.preview_toggle"
    bl_label = "Toggle Wrinkle Preview"
    show: BoolProperty(name="Show", default=True,
                       description="Show the preview (off: hide it)")
    refresh_preview = False

    def run(self, context, ob):
        api.show_preview(ob, self.show)
        if self.show:
            t, _ = api.preview_seconds()
            return f"Preview updated in {t:.3f} s"


class CWF_OT_preview_update(CWFObjectOperator, bpy.types.Operator):
    """Recompute the live wrinkle preview"""
    bl_idname = "cwf.preview_update"
    bl_label = "Update Wrinkle Preview"
    refresh_preview = False

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.object.cwf.show_preview

    def run(self, context, ob):
        api.update_preview(ob)


class CWF_OT_preview_solve(ModalJob, CWFObjectOperator, bpy.types.Operator):
    """Solve the interpolation (cached segments) and show it on the preview while scrubbing"""
    bl_idname = "cwf.preview_solve"
    bl_label = "Solve Preview"
    solve_every: IntProperty(name="Solve Every N Frames", default=0, min=0,
                             description="0: the object's setting; N > 1 for a fast draft")
    refresh_preview = False
    job_title = "Wrinkle preview"
    cancelled_text = "Preview solve cancelled"

    def _gather(self, context):
        return scrub.gather_solve(context.object, context.scene,
                                  every=self.solve_every or None)

    def run(self, context, ob):                # synchronous (background, execute)
        stats = jobs.run_sync(scrub.solve_job(self._gather(context)), progress=lambda *a: None)
        scrub.finish_solve(ob, context.scene)
        return f"Preview solved: {stats['solved']} segment(s) solved"

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        try:
            job = scrub.solve_job(self._gather(context))
        except core.CWFError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        self._object_name = context.object.name
        return self.start_job(context, job)

    def job_done(self, context, result):
        ob = bpy.data.objects.get(self._object_name)
        if ob is None:
            raise core.CWFError(f"object '{self._object_name}' was deleted during the solve")
        scrub.finish_solve(ob, context.scene)
        return f"Preview solved: {result['solved']} segment(s) solved"


CLASSES = (CWF_OT_preview_toggle, CWF_OT_preview_update, CWF_OT_preview_solve)
