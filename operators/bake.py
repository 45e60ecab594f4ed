"""``cwf.bake``: interpolate the object's keyframes and bake ``<name>_wrinkles``.

Interactive: the job runs in a worker thread (cwf_addon.jobs) behind a modal timer, with
progress in the status bar and Esc to cancel. In background mode (and with the bpy module,
where timers never fire) ``invoke`` runs the bake synchronously. Either way the scene is only
written after the job succeeded.
"""
import bpy

from ..cwf_addon import _core, api, bake, cost, jobs

OUT_OF_MEMORY = f"the bake ran out of memory: use {cost.ADVICE}"


class CWF_OT_bake(bpy.types.Operator):
    """Interpolate the wrinkle keyframes and bake them onto a Loop-subdivided copy"""
    bl_idname = "cwf.bake"
    bl_label = "Bake Wrinkles"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        ob = context.object
        return ob is not None and ob.type == 'MESH' and not ob.name.endswith(bake.RESULT_SUFFIX)

    def execute(self, context):
        try:
            ob, _ = api.bake_object(context.object, scene=context.scene)
        except _core.CWFError as err:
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
        except _core.CWFError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        inp = self._input
        self._object_name = context.object.name
        self._runner = jobs.JobRunner(lambda p, c: bake.compute(inp, p, c)).start()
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
        context.window_manager.progress_update(r.fraction)
        context.workspace.status_text_set(f"Wrinkles: {r.message}  (Esc to cancel)")
        if not r.done:
            return {'PASS_THROUGH'}
        self._finish(context)
        if r.state == jobs.DONE:
            base = bpy.data.objects.get(self._object_name)
            try:
                if base is None:
                    raise _core.CWFError(f"object '{self._object_name}' was deleted during "
                                         "the bake")
                ob = bake.write(base, self._input, r.result, scene=context.scene)
            except _core.CWFError as err:
                self.report({'ERROR'}, str(err))
                return {'CANCELLED'}
            self.report({'INFO'}, f"Baked {ob.name}")
            return {'FINISHED'}
        if r.state == jobs.ERROR:
            if isinstance(r.error, MemoryError):
                self.report({'ERROR'}, OUT_OF_MEMORY)
                return {'CANCELLED'}
            self.report({'ERROR'}, str(r.error))
            if not isinstance(r.error, _core.CWFError):
                raise r.error
        else:
            self.report({'WARNING'}, "Bake cancelled")
        return {'CANCELLED'}

    def _finish(self, context):
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        context.workspace.status_text_set(None)


CLASSES = (CWF_OT_bake,)
