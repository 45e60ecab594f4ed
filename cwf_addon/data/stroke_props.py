"""The stroke property group (``CWFStroke``): one drawn crest or flow line of a layer.

Its points are not properties: ID-property arrays on the item, written and read only through
:mod:`cwf_addon.authoring.strokes`::

    item["_face"] : (k,) int      triangle of the wrinkle mesh of each point
    item["_bary"] : (3k,) float   barycentric coordinates in that triangle

``fingerprint`` is the topology fingerprint of the mesh the points were bound on.
"""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, PointerProperty, StringProperty

from .item_props import declare

STROKE_ROLES = (
    ("CREST", "Crest", "The wrinkles run along the stroke and a crest lies on it"),
    ("FLOW", "Flow", "The wrinkles cross the stroke (their waves travel along it)"),
)


STROKE = {     # declared once for CWFStroke and cwf.stroke_add (item_props.declare)
    "role": (EnumProperty, dict(
        name="Role", items=STROKE_ROLES, default='CREST',
        description="Whether the wrinkles run along the stroke or cross it")),
    "wavelength": (FloatProperty, dict(
        name="Wavelength", default=0.05, subtype='DISTANCE', unit='LENGTH',
        description="Distance from one wrinkle crest to the next near the stroke (> 0)")),
    "amplitude": (FloatProperty, dict(
        name="Amplitude", default=0.005, subtype='DISTANCE', unit='LENGTH',
        description="Height of the wrinkles on the stroke (> 0)")),
    "width": (FloatProperty, dict(
        name="Width", default=0.2, subtype='DISTANCE', unit='LENGTH',
        description="Distance over the surface at which the stroke's wrinkles have faded to "
                    "nothing (> 0)")),
}


def stroke_property(name, description=None):
    """``CWFStroke``'s property ``name`` (:data:`STROKE`) for an annotation; an operator
    may give its own ``description``."""
    return declare(STROKE, name, description)


def _linkable(self, ob):
    return ob.type in {'CURVE', 'GPENCIL', 'GREASEPENCIL'}


class CWFStroke(bpy.types.PropertyGroup):
    """One stroke: a polyline on the base surface with a wavelength, amplitude, width and
    role; optionally linked to the Curve or Grease Pencil object it was read from."""
    # shared with the operator cwf.stroke_add (:data:`STROKE`)
    role: stroke_property("role")
    wavelength: stroke_property("wavelength")
    amplitude: stroke_property("amplitude")
    width: stroke_property("width")
    closed: BoolProperty(name="Closed", default=False,
                         description="The last point joins the first (a loop)")
    source_object: PointerProperty(type=bpy.types.Object, name="Linked Object", poll=_linkable,
                                   description="Curve or Grease Pencil object the stroke is "
                                               "read from (re-read at each designed keyframe's "
                                               "frame); empty: the stroke stays as drawn")
    spline: bpy.props.IntProperty(name="Spline", default=0, min=0, options={'HIDDEN'},
                                  description="Which spline or stroke of the linked object")
    fingerprint: StringProperty(name="Fingerprint", options={'HIDDEN'},
                                description="Topology fingerprint of the mesh the points "
                                            "were bound on")
