"""Preview operators: show/hide and refresh the live wrinkle preview."""
import bpy
from bpy.props import BoolProperty, IntProperty

from ..cwf_addon import api
from ._base import CWFObjectOperator, ModalJob, job_object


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
        return api.preview_gather_solve(context.object, context.scene,
                                        every=self.solve_every or None)

    def run(self, context, ob):                # synchronous (background, execute)
        stats = api.run_job(api.preview_solve_job(self._gather(context)),
                            progress=lambda *a: None)
        api.preview_finish_solve(ob, context.scene)
        return f"Preview solved: {stats['solved']} segment(s) solved"

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        return self.start_job(context, lambda: api.preview_solve_job(self._gather(context)))

    def job_done(self, context, result):
        api.preview_finish_solve(job_object(self, "solve"), context.scene)
        return f"Preview solved: {result['solved']} segment(s) solved"


CLASSES = (CWF_OT_preview_toggle, CWF_OT_preview_update, CWF_OT_preview_solve)
