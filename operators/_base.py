"""What every ``cwf`` operator shares: the mixin that polls for a mesh object and turns
``CWFError`` into a report, the modal-job mixin, and the ``index = -1`` = active item rule."""
from .. import core
from ..cwf_addon import api
from ..cwf_addon.bake import cost, jobs

OUT_OF_MEMORY = f"the job ran out of memory: use {cost.ADVICE}"


class CWFObjectOperator:
    """Mixin: poll for a mesh object with CWF data (not a preview); ``run(context, ob)``
    does the work through :mod:`cwf_addon.api` and returns an optional report text. A
    ``CWFError`` becomes an error report and the operator is cancelled; the preview is
    refreshed after success unless ``refresh_preview`` is False."""
    bl_options = {'REGISTER', 'UNDO'}
    refresh_preview = True

    @classmethod
    def poll(cls, context):
        ob = context.object
        return (ob is not None and ob.type == 'MESH' and hasattr(ob, "cwf")
                and not api.is_preview(ob))

    def execute(self, context):
        try:
            api.ensure_layer(context.object)      # an object's first use gives it a layer
            msg = self.run(context, context.object)
        except core.CWFError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        warn = api.refresh_preview(context.object) if self.refresh_preview else None
        if warn:
            self.report({'WARNING'}, f"preview: {warn}")
        if msg:
            self.report({'INFO'}, msg)
        return {'FINISHED'}


def pick(index, active):
    """The operator's ``index`` property, −1 meaning the list's active item."""
    return active if index < 0 else index


class ModalJob:
    """Mixin: a job in a worker thread behind a modal timer (DESIGN.md data flow).

    :meth:`start_job` starts ``job(progress, should_cancel)`` (:class:`cwf_addon.bake.jobs.JobRunner`)
    with progress in the status bar; Esc cancels. When it succeeds, ``job_done(context,
    result)`` (main thread, the only place that writes) returns the report text; a CWFError
    there or in the job is reported and the operator cancelled, any other error is reported
    and re-raised. ``job_title`` prefixes the status text, ``cancelled_text`` is the warning
    of a cancel."""
    job_title = "Wrinkles"
    cancelled_text = "Cancelled"

    def start_job(self, context, job):
        self._runner = jobs.JobRunner(job).start()
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.progress_begin(0.0, 1.0)
        wm.modal_handler_add(self)
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        r = self._runner
        if event.type == 'ESC':
            r.cancel()
            return {'RUNNING_MODAL'}
        if event.type != 'TIMER' and not r.done:
            return {'PASS_THROUGH'}
        wm = context.window_manager
        wm.progress_update(r.fraction)
        context.workspace.status_text_set(f"{self.job_title}: {r.message}  (Esc to cancel)")
        if not r.done:
            return {'PASS_THROUGH'}
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        context.workspace.status_text_set(None)
        if r.state == jobs.DONE:
            try:
                msg = self.job_done(context, r.result)
            except core.CWFError as err:
                self.report({'ERROR'}, str(err))
                return {'CANCELLED'}
            if msg:
                self.report({'INFO'}, msg)
            return {'FINISHED'}
        if r.state == jobs.ERROR:
            if isinstance(r.error, MemoryError):
                self.report({'ERROR'}, OUT_OF_MEMORY)
                return {'CANCELLED'}
            self.report({'ERROR'}, str(r.error))
            if not isinstance(r.error, core.CWFError):
                raise r.error
        else:
            self.report({'WARNING'}, self.cancelled_text)
        return {'CANCELLED'}

