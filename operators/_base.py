"""What every ``cwf`` operator shares: the mixin that polls for a mesh object and turns
``CWFError`` into a report, the modal-job mixin with its deleted-object guard, the
``index = -1`` = active item rule, the properties a caller left unset, and the object-mode
helper."""
import bpy

from ..cwf_addon import api

OUT_OF_MEMORY = f"the job ran out of memory: use {api.BAKE_ADVICE}"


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
        except api.CWFError as err:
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


def index_property(item):
    """The ``index`` property of an operator on one list item (``item``: "Keyframe", ...)."""
    return bpy.props.IntProperty(name="Index", default=-1,
                                 description=f"{item} (-1: the active one)")


def given(op, names):
    """{name: value} of the operator's properties ``names``, None for those the caller left
    unset (the API then uses the layer's defaults)."""
    return {k: getattr(op, k) if op.properties.is_property_set(k) else None for k in names}


def in_object_mode(ob, fn):
    """``fn()`` with ``ob`` in Object Mode (vertex groups and mesh data are written there);
    Edit Mode is restored afterwards."""
    was_edit = ob.mode == 'EDIT'
    if was_edit:
        bpy.ops.object.mode_set(mode='OBJECT')
    try:
        return fn()
    finally:
        if was_edit:
            bpy.ops.object.mode_set(mode='EDIT')


def job_object(op, during):
    """The object the modal job ``op`` started on; a CWFError if it was deleted meanwhile
    (``during``: "bake", "job", "solve" for the message)."""
    ob = bpy.data.objects.get(op._object_name)
    if ob is None:
        raise api.CWFError(f"object '{op._object_name}' was deleted during the {during}")
    return ob


class ModalJob:
    """Mixin: a job in a worker thread behind a modal timer (DESIGN.md data flow).

    :meth:`start_job` calls ``prepare()`` (reads the scene, returns ``job(progress,
    should_cancel)``) and starts the job (``api.JobRunner``) with progress in the status
    bar; Esc cancels. When it succeeds, ``job_done(context, result)`` (main thread, the only
    place that writes; :func:`job_object` gives the object) returns the report text; a CWFError there, in ``prepare`` or in the job is reported and the
    operator cancelled, any other error is reported and re-raised. ``job_title`` prefixes
    the status text, ``cancelled_text`` is the warning of a cancel."""
    job_title = "Wrinkles"
    cancelled_text = "Cancelled"

    def start_job(self, context, prepare):
        try:
            job = prepare()
        except api.CWFError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        self._object_name = context.object.name
        self._runner = api.JobRunner(job).start()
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
        if r.state == api.JOB_DONE:
            try:
                msg = self.job_done(context, r.result)
            except api.CWFError as err:
                self.report({'ERROR'}, str(err))
                return {'CANCELLED'}
            if msg:
                self.report({'INFO'}, msg)
            return {'FINISHED'}
        if r.state == api.JOB_ERROR:
            if isinstance(r.error, MemoryError):
                self.report({'ERROR'}, OUT_OF_MEMORY)
                return {'CANCELLED'}
            self.report({'ERROR'}, str(r.error))
            if not isinstance(r.error, api.CWFError):
                raise r.error
        else:
            self.report({'WARNING'}, self.cancelled_text)
        return {'CANCELLED'}
