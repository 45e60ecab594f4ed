"""Stroke operators: add strokes from a Curve / Grease Pencil object or the annotations,
remove one, re-read the linked ones (thin wrappers over :mod:`cwf_addon.api`)."""
import bpy
from bpy.props import StringProperty

from ..cwf_addon import api
from ._base import CWFObjectOperator, given, index_property, pick


class CWF_OT_stroke_add(CWFObjectOperator, bpy.types.Operator):
    """Add wrinkle strokes drawn as a Curve or Grease Pencil object (linked: re-read at each
    designed keyframe's frame), or the annotation strokes of the current frame"""
    bl_idname = "cwf.stroke_add"
    bl_label = "Add Wrinkle Stroke"
    source_object: StringProperty(name="Object",
                                  description="Curve or Grease Pencil object to read (each "
                                              "spline or stroke becomes one stroke); empty: "
                                              "the annotation strokes of the current frame")
    # declared with CWFStroke's (api.stroke_property); only the descriptions are the operator's
    role: api.stroke_property("role", description="Crest: the wrinkles run along the stroke, "
                                                  "a crest on it; Flow: the wrinkles cross it")
    wavelength: api.stroke_property(
        "wavelength", description="Distance between two wrinkle crests, scene units (not set: "
                                  "the layer's default wavelength)")
    amplitude: api.stroke_property(
        "amplitude", description="Height of the wrinkles on the stroke, scene units (not set: "
                                 "the layer's default amplitude)")
    width: api.stroke_property(
        "width", description="Distance over the surface at which the wrinkles have faded out, "
                             "scene units (not set: 3 wavelengths)")

    def run(self, context, ob):
        values = given(self, ("wavelength", "amplitude", "width"))
        if self.source_object:
            src = bpy.data.objects.get(self.source_object)
            if src is None:
                raise api.CWFError(f"source_object: no object named '{self.source_object}'")
            first = api.add_strokes_from_object(ob, src, role=self.role, scene=context.scene,
                                                **values)
        else:
            first = api.add_strokes_from_annotations(ob, role=self.role, scene=context.scene,
                                                     **values)
        n = len(ob.cwf.layer.strokes) - first
        return f"{n} stroke(s) added; add a Designed keyframe to use them"


class CWF_OT_stroke_remove(CWFObjectOperator, bpy.types.Operator):
    """Remove a wrinkle stroke (keyframes designed with it keep their copy)"""
    bl_idname = "cwf.stroke_remove"
    bl_label = "Remove Wrinkle Stroke"
    index: index_property("Stroke")

    def run(self, context, ob):
        api.remove_stroke(ob, pick(self.index, ob.cwf.layer.active_stroke))


class CWF_OT_strokes_refresh(CWFObjectOperator, bpy.types.Operator):
    """Re-read the strokes linked to Curve or Grease Pencil objects and re-design the
    keyframes that use them (each at its own frame)"""
    bl_idname = "cwf.strokes_refresh"
    bl_label = "Refresh Linked Strokes"

    def run(self, context, ob):
        frames = api.refresh_strokes(ob, scene=context.scene)
        return f"re-designed keyframes at frames {frames}" if frames else \
            "linked strokes re-read; no designed keyframe uses them"


CLASSES = (CWF_OT_stroke_add, CWF_OT_stroke_remove, CWF_OT_strokes_refresh)
