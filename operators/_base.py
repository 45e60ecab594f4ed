"""What every ``cwf`` operator shares: the mixin that polls for a mesh object and turns
``CWFError`` into a report, and the ``index = -1`` = active item rule."""
from ..cwf_addon import _core, api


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
            msg = self.run(context, context.object)
        except _core.CWFError as err:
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
