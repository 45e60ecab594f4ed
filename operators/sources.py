"""Source operators: add/edit/remove by properties, and the interactive source tool.

The tool (``cwf.source_tool``) is modal: click on the surface to place a source and drag in
the tangent plane to set direction and wavelength (the drawn arrow's length is one
wavelength); click an existing source to pick it and re-drag it; Enter/right-click/Esc ends
the tool. The maths (rays, picking, the drag) lives behind :mod:`cwf_addon.api`
(``view_ray``, ``pick_source``, ``ArrowDrag``); only event handling is here.
"""
import bpy

from ..cwf_addon import api
from ._base import CWFObjectOperator, given, index_property, pick


def _followed(ob):
    """Re-design the active designed keyframe from the sources; the report text."""
    frame = api.follow_sources(ob)
    return None if frame is None else f"Keyframe at frame {frame} re-designed"


class CWF_OT_source_add(CWFObjectOperator, bpy.types.Operator):
    """Add a wrinkle source at a surface point with a direction and wavelength"""
    bl_idname = "cwf.source_add"
    bl_label = "Add Wrinkle Source"
    # declared with CWFSource's (api.source_property); only the descriptions are the operator's
    location: api.source_property(
        "location", description="Object-space point (snapped onto the surface)")
    direction: api.source_property(
        "direction", description="Wave direction (projected onto the surface)")
    wavelength: api.source_property(
        "wavelength", description="Distance between two wrinkle crests, scene units (not set: "
                                  "the object's default wavelength)")
    amplitude: api.source_property(
        "amplitude", description="Height of the wrinkles, scene units (not set: the object's "
                                 "default amplitude)")
    radius: api.source_property(
        "radius", description="Distance over the surface the source reaches, scene units (not "
                              "set: four wavelengths)")

    def run(self, context, ob):
        values = given(self, ("wavelength", "amplitude", "radius"))
        api.add_source(ob, tuple(self.location), tuple(self.direction), **values)
        return _followed(ob)


class CWF_OT_source_remove(CWFObjectOperator, bpy.types.Operator):
    """Remove a wrinkle source"""
    bl_idname = "cwf.source_remove"
    bl_label = "Remove Wrinkle Source"
    index: index_property("Source")

    def run(self, context, ob):
        frame = api.remove_source(ob, pick(self.index, ob.cwf.layer.active_source))
        return None if frame is None else f"Keyframe at frame {frame} re-designed"


class CWF_OT_source_snap(CWFObjectOperator, bpy.types.Operator):
    """Re-project a source onto the surface after editing it (re-designs the active keyframe)"""
    bl_idname = "cwf.source_snap"
    bl_label = "Snap Wrinkle Source"
    index: index_property("Source")

    def run(self, context, ob):
        i = pick(self.index, ob.cwf.layer.active_source)
        src = ob.cwf.layer.sources[i] if 0 <= i < len(ob.cwf.layer.sources) else None
        api.set_source(ob, i, location=None if src is None else tuple(src.location))
        return _followed(ob)


class CWF_OT_source_tool(CWFObjectOperator, bpy.types.Operator):
    """Place wrinkle sources by clicking on the surface and dragging their direction"""
    bl_idname = "cwf.source_tool"
    bl_label = "Wrinkle Source Tool"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.area is not None \
            and context.area.type == 'VIEW_3D'

    def execute(self, context):    # the work happens in modal(); UNDO pushes one step at the end
        self.report({'ERROR'}, "the source tool is interactive; scripts use cwf.source_add")
        return {'CANCELLED'}

    def invoke(self, context, event):
        if bpy.app.background:
            self.report({'ERROR'}, "the source tool needs an interactive 3D view")
            return {'CANCELLED'}
        # started from the sidebar, the context region is 'UI': work in the view's WINDOW
        self._region = next(r for r in context.area.regions if r.type == 'WINDOW')
        self._rv3d = context.area.spaces.active.region_3d
        self._drag = api.ArrowDrag(context.object, depsgraph=context.evaluated_depsgraph_get())
        context.window_manager.modal_handler_add(self)
        context.workspace.status_text_set("Click: place/pick a source, drag: direction and "
                                          "wavelength, Enter/Esc: done")
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        if event.type in {'RET', 'RIGHTMOUSE', 'ESC'} and event.value == 'PRESS':
            context.workspace.status_text_set(None)
            return {'FINISHED'}
        reg, rv3d, ob = self._region, self._rv3d, context.object
        coord = (event.mouse_x - reg.x, event.mouse_y - reg.y)
        inside = 0 <= coord[0] < reg.width and 0 <= coord[1] < reg.height
        try:
            if event.type == 'LEFTMOUSE' and event.value == 'PRESS' and inside:
                ray = api.view_ray(reg, rv3d, coord, ob)
                picked = api.pick_source(ob, reg, rv3d, coord,
                                         context.window_manager.cwf_ui.pick_radius)
                if not self._drag.press(ray, picked):
                    return {'PASS_THROUGH'}
            elif event.type == 'MOUSEMOVE' and self._drag.active:
                self._drag.move(api.view_ray(reg, rv3d, coord, ob))
                context.area.tag_redraw()
            elif event.type == 'LEFTMOUSE' and event.value == 'RELEASE' and self._drag.active:
                if self._drag.release() is not None:
                    _followed(ob)
                    api.refresh_preview(ob)
            else:
                return {'PASS_THROUGH'}
        except api.CWFError as err:   # e.g. a zero-length drag: keep the tool running
            self.report({'WARNING'}, str(err))
        return {'RUNNING_MODAL'}


CLASSES = (CWF_OT_source_add, CWF_OT_source_remove, CWF_OT_source_snap, CWF_OT_source_tool)
