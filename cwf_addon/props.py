"""Property groups: the add-on's data on the object (``Object.cwf``) and scene (``Scene.cwf``).

Everything here is a plain Blender property, so it is saved in the .blend, undoable and
(unless stated) animatable: an artist can keyframe a region's rotate angle with I like any
other value. Bulk arrays (a keyframe's ω, a, z̃) are not properties: they are ID-property
arrays on the keyframe item, read and written only through :mod:`cwf_addon.storage`.

Layout on an object::

    obj.cwf : CWFObjectSettings
        levels, wavelength, amplitude, displacement_scale, frame range, PC2 settings, ...
        sources[]   : CWFSource     sources for designed keyframes (paper §6.1)
        regions[]   : CWFRegion     vertex-group regions + their edit (paper §6.2)
        keyframes[] : CWFKeyframe   frame + kind + arrays (via storage) + fingerprint
        result      : Object        the last bake's ``<name>_wrinkles`` object
"""

import math

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty,
                       FloatVectorProperty, IntProperty, PointerProperty, StringProperty)

# Blender 4.5+ warns on "//" paths unless the property says it supports them.
_PATH_OPTIONS = {'PATH_SUPPORTS_BLEND_RELATIVE'} if bpy.app.version >= (4, 5, 0) else set()

KEYFRAME_KINDS = (
    ("DESIGNED", "Designed", "Designed from the sources (paper §6.1)"),
    ("EDIT", "Edit", "An edit of the previous keyframe in regions (paper §6.2)"),
    ("IMPORTED", "Imported", "Arrays imported from a file or set from Python"),
)

REGION_OPERATIONS = (
    ("ROTATE", "Rotate", "Rotate the wrinkle direction by an angle"),
    ("ENLARGE", "Scale Frequency", "Scale the frequency (the wavelength divides by the factor)"),
    ("NONE", "None", "Amplitude change only"),
)


class CWFSource(bpy.types.PropertyGroup):
    """One wrinkle source (drawn as an arrow): a surface point, a tangent direction and a
    wavelength."""
    face: IntProperty(name="Face", default=-1, min=-1,
                      description="Base-mesh polygon index of the surface point (-1: unset)")
    barycentric: FloatVectorProperty(name="Barycentric", size=3, default=(1 / 3, 1 / 3, 1 / 3),
                                     description="Barycentric coordinates of the point in the "
                                                 "face's triangle (fan triangulation)")
    triangle: IntProperty(name="Triangle", default=-1, min=-1, options={'HIDDEN'},
                          description="Fan triangle (bridge.mesh_to_arrays order) holding the "
                                      "point; barycentric refers to it (-1: unset)")
    location: FloatVectorProperty(name="Location", size=3, subtype='XYZ',
                                  description="Object-space surface point (cached from face and "
                                              "barycentric for drawing)")
    direction: FloatVectorProperty(name="Direction", size=3, subtype='XYZ',
                                   default=(1.0, 0.0, 0.0),
                                   description="Object-space tangent direction of the wave vector")
    wavelength: FloatProperty(name="Wavelength", default=0.05, min=1e-6, subtype='DISTANCE',
                              unit='LENGTH', description="Wrinkle wavelength, scene units")
    amplitude: FloatProperty(name="Amplitude", default=0.005, min=0.0, subtype='DISTANCE',
                             unit='LENGTH', description="Wrinkle amplitude, scene units")
    radius: FloatProperty(name="Radius", default=0.2, min=0.0, subtype='DISTANCE', unit='LENGTH',
                          description="Radius of influence around the point, scene units")


class CWFRegion(bpy.types.PropertyGroup):
    """One edit region: a vertex group and the edit applied inside it (paper §6.2)."""
    vertex_group: StringProperty(name="Vertex Group",
                                 description="Vertex group whose weights define the region")
    operation: EnumProperty(name="Operation", items=REGION_OPERATIONS, default='ROTATE')
    rotate_angle: FloatProperty(name="Rotate", default=math.radians(90.0), subtype='ANGLE',
                                description="Rotation of the wrinkle direction about the normal "
                                            "(counter-clockwise)")
    frequency_scale: FloatProperty(name="Frequency Scale", default=1.0, min=1e-3, soft_max=10.0,
                                   description="Factor on the frequency (1/wavelength)")
    amplitude_scale: FloatProperty(name="Amplitude Scale", default=1.0, min=0.0, soft_max=10.0,
                                   description="Factor on the wrinkle amplitude")
    amp_omega_coupling: BoolProperty(name="Couple Amplitude", default=False,
                                     description="Divide the amplitude by the frequency scale")
    interface_width: IntProperty(name="Interface Width", default=3, min=0, soft_max=10,
                                 description="Blend zone around the region, in face rings")
    threshold: FloatProperty(name="Threshold", default=0.5, min=0.0, max=1.0,
                             description="Vertices with at least this weight are in the region")
    seed_face: IntProperty(name="Seed Face", default=-1, min=-1,
                           description="Reference rule: seed face grown by Seed Rings "
                                       "(used to create the vertex group; -1: unset)")
    seed_rings: IntProperty(name="Seed Rings", default=7, min=0,
                            description="Reference rule: face rings grown around the seed face")


class CWFKeyframe(bpy.types.PropertyGroup):
    """One wrinkle keyframe. Its arrays live in storage (ID-property arrays on this item)."""
    frame: IntProperty(name="Frame", default=1, description="Scene frame of the keyframe",
                       options=set())
    kind: EnumProperty(name="Kind", items=KEYFRAME_KINDS, default='IMPORTED', options=set())
    fingerprint: StringProperty(name="Fingerprint", options={'HIDDEN'},
                                description="Topology fingerprint of the mesh the arrays were "
                                            "made on")
    n_vertices: IntProperty(name="Vertices", options={'HIDDEN'})
    n_edges: IntProperty(name="Edges", options={'HIDDEN'})
    uid: IntProperty(name="UID", options={'HIDDEN'},
                     description="Stable id of the keyframe (for markers and undo)")


class CWFObjectSettings(bpy.types.PropertyGroup):
    """The add-on's data on one base-mesh object (``Object.cwf``)."""
    levels: IntProperty(name="Levels", default=2, min=0, max=6, soft_max=4, options=set(),
                        description="Loop subdivision levels of the baked wrinkle mesh")
    wavelength: FloatProperty(name="Wavelength", default=0.05, min=1e-6, subtype='DISTANCE',
                              unit='LENGTH', description="Default wrinkle wavelength, scene units")
    amplitude: FloatProperty(name="Amplitude", default=0.005, min=0.0, subtype='DISTANCE',
                             unit='LENGTH', description="Default wrinkle amplitude, scene units")
    displacement_scale: FloatProperty(name="Displacement Scale", default=1.0, min=0.0,
                                      soft_max=10.0, options=set(),
                                      description="Factor on the displacement when baking "
                                                  "and in the preview (the reference's "
                                                  "wrinkle_amp_ratio)")
    use_frame_range: BoolProperty(name="Custom Range", default=False, options=set(),
                                  description="Bake Frame Start..End instead of the scene range")
    frame_start: IntProperty(name="Start", default=1, options=set())
    frame_end: IntProperty(name="End", default=250, options=set())
    deform: EnumProperty(name="Deforming Base", default='AUTO', options=set(), items=(
        ('AUTO', "Auto", "Use the evaluated mesh per frame when the object has modifiers or "
                         "shape keys"),
        ('ON', "Evaluated", "Always use the evaluated (deformed) mesh per frame"),
        ('OFF', "Rest", "Always use the rest mesh")))
    use_pc2: BoolProperty(name="PC2 Cache", default=False, options=set(),
                          description="Write a PC2 file and a Mesh Cache modifier instead of "
                                      "shape keys (for long bakes)")
    pc2_path: StringProperty(name="PC2 File", subtype='FILE_PATH', default="//wrinkles.pc2",
                             options=_PATH_OPTIONS)
    store_frame_attributes: BoolProperty(
        name="Per-Frame Attributes", default=False, options=set(),
        description="Also store amplitude and phase of every frame as attributes "
                    "cwf_amplitude_<frame> / cwf_phase_<frame>")
    use_single_precision: BoolProperty(
        name="Single Precision", default=False, options=set(),
        description="Upsample the wrinkle phases in float32: about 1.7x faster per frame, "
                    "positions within 4e-7 of the wrinkle amplitude of the double-precision "
                    "bake (Blender stores float32 positions)")
    show_preview: BoolProperty(name="Preview", default=False, options=set(),
                               description="Show the live wrinkle preview")
    solve_every: IntProperty(
        name="Solve Every N Frames", default=1, min=1, soft_max=8, options=set(),
        description="Solve the interpolation on every N-th frame of each segment and blend "
                    "in between (paper §4.1): faster, less exact; 1 = every frame (exact)")
    use_resolution_ratios: BoolProperty(
        name="Resolution Independent", default=True, options=set(),
        description="Scale the spatial balance by the mesh's edge density, so refining or "
                    "scaling the mesh keeps the motion (off: the paper's literal objective)")
    preview_animation: BoolProperty(
        name="Animated Preview", default=False, options=set(),
        description="While the preview is shown, scrubbing the timeline shows the "
                    "interpolated wrinkles of the last solve (Solve Preview or Bake)")
    sources: CollectionProperty(type=CWFSource)
    active_source: IntProperty(options={'HIDDEN'})
    regions: CollectionProperty(type=CWFRegion)
    active_region: IntProperty(options={'HIDDEN'})
    keyframes: CollectionProperty(type=CWFKeyframe)
    active_keyframe: IntProperty(options={'HIDDEN'})
    next_uid: IntProperty(default=1, options={'HIDDEN'})
    result: PointerProperty(type=bpy.types.Object, name="Result", options=set(),
                            description="The object written by the last bake")


class CWFSceneSettings(bpy.types.PropertyGroup):
    """Scene-wide state (``Scene.cwf``)."""
    progress: FloatProperty(options={'HIDDEN', 'SKIP_SAVE'}, min=0.0, max=1.0)
    status: StringProperty(options={'HIDDEN', 'SKIP_SAVE'})


CLASSES = (CWFSource, CWFRegion, CWFKeyframe, CWFObjectSettings, CWFSceneSettings)
