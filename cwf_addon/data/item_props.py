"""Properties declared once for a property group and the operator that adds its items.

``CWFSource`` and ``cwf.source_add``, ``CWFRegion`` and ``cwf.region_add`` share these
declarations (name, type, default, limits, subtype); an operator may only give its own
description (what leaving the value unset means there, for instance)::

    wavelength: source_property("wavelength")                              # the group
    wavelength: api.source_property("wavelength", description="...")       # the operator
"""
import math

from bpy.props import EnumProperty, FloatProperty, FloatVectorProperty, IntProperty, StringProperty

REGION_OPERATIONS = (
    ("ROTATE", "Rotate", "Rotate the wrinkle direction by an angle"),
    ("ENLARGE", "Scale Frequency", "Scale the frequency (the wavelength divides by the factor)"),
    ("NONE", "None", "Change only the wrinkle height (Amplitude Scale)"),
)

SOURCE = {
    "location": (FloatVectorProperty, dict(
        name="Location", size=3, subtype='XYZ',
        description="Object-space surface point (cached from face and barycentric for "
                    "drawing)")),
    "direction": (FloatVectorProperty, dict(
        name="Direction", size=3, subtype='XYZ', default=(1.0, 0.0, 0.0),
        description="Object-space tangent direction of the wave vector")),
    "wavelength": (FloatProperty, dict(
        name="Wavelength", default=0.05, subtype='DISTANCE', unit='LENGTH',
        description="Distance from one wrinkle crest to the next (> 0)")),
    "amplitude": (FloatProperty, dict(
        name="Amplitude", default=0.005, subtype='DISTANCE', unit='LENGTH',
        description="Height of the wrinkles near the source (> 0)")),
    "radius": (FloatProperty, dict(
        name="Radius", default=0.2, subtype='DISTANCE', unit='LENGTH',
        description="How far over the surface the source's wrinkles reach (> 0)")),
}

REGION = {
    "vertex_group": (StringProperty, dict(
        name="Vertex Group", description="Vertex group whose weights define the region")),
    "operation": (EnumProperty, dict(
        name="Operation", items=REGION_OPERATIONS, default='ROTATE',
        description="What an Edit keyframe changes inside the region")),
    "rotate_angle": (FloatProperty, dict(
        name="Rotate", default=math.radians(90.0), subtype='ANGLE',
        description="Turn the wrinkles inside the region by this angle (counter-clockwise "
                    "seen from outside)")),
    "frequency_scale": (FloatProperty, dict(
        name="Frequency Scale", default=1.0, min=1e-3, soft_max=10.0,
        description="Multiply the number of wrinkles per length (2: twice as many, half the "
                    "wavelength)")),
    "amplitude_scale": (FloatProperty, dict(
        name="Amplitude Scale", default=1.0, min=0.0, soft_max=10.0,
        description="Multiply the wrinkle height inside the region")),
    "interface_width": (IntProperty, dict(
        name="Interface Width", default=3, min=0, soft_max=10,
        description="Width of the soft transition around the region, in rings of faces")),
    "threshold": (FloatProperty, dict(
        name="Threshold", default=0.5, min=0.0, max=1.0,
        description="Vertices painted with at least this weight are inside the region")),
}


def declare(table, name, description=None):
    """The ``bpy.props`` declaration ``table[name]``, with ``description`` if given."""
    kind, keywords = table[name]
    if description is not None:
        keywords = {**keywords, "description": description}
    return kind(**keywords)


def source_property(name, description=None):
    """``CWFSource``'s property ``name`` (:data:`SOURCE`) for an annotation."""
    return declare(SOURCE, name, description)


def region_property(name, description=None):
    """``CWFRegion``'s property ``name`` (:data:`REGION`) for an annotation."""
    return declare(REGION, name, description)
