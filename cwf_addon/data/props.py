"""Property groups: the add-on's data on the object (``Object.cwf``) and scene (``Scene.cwf``).

Everything here is a plain Blender property, so it is saved in the .blend, undoable and
(unless stated) animatable: an artist can keyframe a region's rotate angle with I like any
other value. Bulk arrays (a keyframe's ω, a, z̃) are not properties: they are ID-property
arrays on the keyframe item, read and written only through :mod:`cwf_addon.data.storage`.

Layout on an object::

    obj.cwf : CWFObjectSettings
        levels, frame range, deforming base, PC2 settings, preview, ...
        layers[]    : CWFLayer      wrinkle layers, summed by the bake
            name, mute, solo, wavelength, amplitude, displacement_scale, solve_every,
            use_resolution_ratios, profile, profile_sharpness, profile_curve
            sources[]   : CWFSource     sources for designed keyframes (paper §6.1)
            strokes[]   : CWFStroke     drawn crest/flow lines for designed keyframes
            regions[]   : CWFRegion     vertex-group regions + their edit (paper §6.2)
            keyframes[] : CWFKeyframe   frame + kind + arrays (via storage) + fingerprint
        active_layer: int           the layer the panels and operators act on
        result      : Object        the last bake's ``<name>_wrinkles`` object

``obj.cwf.sources``, ``obj.cwf.displacement_scale`` … (:data:`LAYER_SETTINGS`) forward to
the active layer, so scripts written before layers keep working.
"""

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty,
                       FloatVectorProperty, IntProperty, PointerProperty, StringProperty)

from ...core.amplitude_bound import MAX_FOLD_HEIGHT
from .item_props import REGION_OPERATIONS, region_property, source_property  # noqa: F401
from .profile import ENUM_ITEMS
from .stroke_props import CWFStroke

# Blender 4.5+ warns on "//" paths unless the property says it supports them.
_PATH_OPTIONS = {'PATH_SUPPORTS_BLEND_RELATIVE'} if bpy.app.version >= (4, 5, 0) else set()

KEYFRAME_KINDS = (
    ("DESIGNED", "Designed", "Wrinkles made from the object's sources"),
    ("EDIT", "Edit", "The wrinkles of the keyframe before it, changed inside the regions"),
    ("IMPORTED", "Imported", "Wrinkles imported from a file or set from a script"),
    ("DEFORMATION", "Deformation", "Wrinkles generated from how the animated base "
                                   "compresses (Keyframes From Deformation)"),
)

PROFILES = ENUM_ITEMS   # one item per core.profiles.PRESETS name (cwf_addon.data.profile)


def _profile_changed(settings, context):
    """Profile set to Custom: make sure the object has its Profile Curve."""
    if settings.profile == 'CUSTOM' and settings.profile_curve is None:
        from . import profile
        profile.ensure_curve(settings)


class CWFSource(bpy.types.PropertyGroup):
    """One wrinkle source (drawn as an arrow): a surface point, a tangent direction and a
    wavelength."""
    face: IntProperty(name="Face", default=-1, min=-1,
                      description="Base-mesh polygon index of the surface point (-1: unset)")
    barycentric: FloatVectorProperty(name="Barycentric", size=3, default=(1 / 3, 1 / 3, 1 / 3),
                                     description="Barycentric coordinates of the point in the "
                                                 "face's triangle (fan triangulation)")
    triangle: IntProperty(name="Triangle", default=-1, min=-1, options={'HIDDEN'},
                          description="Triangle of the wrinkle mesh (bridge.wrinkle_mesh) with the "
                                      "point; barycentric refers to it (-1: unset)")
    # shared with the operator cwf.source_add (item_props.SOURCE)
    location: source_property("location")
    direction: source_property("direction")
    wavelength: source_property("wavelength")
    amplitude: source_property("amplitude")
    radius: source_property("radius")


class CWFRegion(bpy.types.PropertyGroup):
    """One edit region: a vertex group and the edit applied inside it (paper §6.2)."""
    # shared with the operator cwf.region_add (item_props.REGION)
    vertex_group: region_property("vertex_group")
    operation: region_property("operation")
    rotate_angle: region_property("rotate_angle")
    frequency_scale: region_property("frequency_scale")
    amplitude_scale: region_property("amplitude_scale")
    amp_omega_coupling: BoolProperty(name="Couple Amplitude", default=False,
                                     description="Make denser wrinkles shallower: divide the "
                                                 "height by the Frequency Scale")
    interface_width: region_property("interface_width")
    threshold: region_property("threshold")
    seed_face: IntProperty(name="Seed Face", default=-1, min=-1,
                           description="Face the region was grown from (-1: painted or "
                                       "made from a selection)")
    seed_rings: IntProperty(name="Seed Rings", default=7, min=0,
                            description="Rings of faces the region was grown by around its "
                                        "seed face")


class CWFEditValue(bpy.types.PropertyGroup):
    """The edit values of one region recorded on an Edit keyframe when it was added
    (``name`` is the region's name). Keyed (animated) region values take precedence."""
    rotate_angle: FloatProperty(name="Rotate", subtype='ANGLE', options=set(),
                                description="Turn of the wrinkles inside the region at this "
                                            "keyframe")
    frequency_scale: FloatProperty(name="Frequency Scale", default=1.0, min=1e-3, soft_max=10.0,
                                   options=set(),
                                   description="Wrinkles per length inside the region at this "
                                               "keyframe, as a factor")
    amplitude_scale: FloatProperty(name="Amplitude Scale", default=1.0, min=0.0, soft_max=10.0,
                                   options=set(),
                                   description="Wrinkle height inside the region at this "
                                               "keyframe, as a factor")


class CWFKeyframe(bpy.types.PropertyGroup):
    """One wrinkle keyframe. Its arrays live in storage (ID-property arrays on this item)."""
    frame: IntProperty(name="Frame", default=1, description="Scene frame of the keyframe",
                       options=set())
    kind: EnumProperty(name="Kind", items=KEYFRAME_KINDS, default='IMPORTED', options=set(),
                       description="How the keyframe's wrinkles were made")
    strokes: CollectionProperty(type=CWFStroke, name="Strokes",
                                description="Designed keyframes: the strokes they were "
                                            "designed with, as at their frame")
    design_note: StringProperty(name="Design Note", options=set(),
                                description="Designed from strokes: what the design found "
                                            "(strokes, the singularities they force)")
    edit_values: CollectionProperty(type=CWFEditValue, name="Edit Values",
                                    description="Edit keyframes: each region's values when the "
                                                "keyframe was added")
    has_edit_values: BoolProperty(name="Has Edit Values", default=False, options={'HIDDEN'},
                                  description="The edit values were recorded (files made before "
                                              "this version use the regions' current values)")
    fingerprint: StringProperty(name="Fingerprint", options={'HIDDEN'},
                                description="Topology fingerprint of the mesh the arrays were "
                                            "made on")
    n_vertices: IntProperty(name="Vertices", options={'HIDDEN'},
                            description="Vertex count of the mesh the keyframe was made on")
    n_edges: IntProperty(name="Edges", options={'HIDDEN'},
                         description="Edge count of the mesh the keyframe was made on")
    uid: IntProperty(name="UID", options={'HIDDEN'},
                     description="Stable id of the keyframe (for markers and undo)")
    bound_regions: IntProperty(name="Bounded Regions", options={'HIDDEN'},
                               description="Regions where the fold-height bound lowered the "
                                           "wrinkles of this keyframe")
    bound_vertices: IntProperty(name="Bounded Vertices", options={'HIDDEN'},
                                description="Vertices where the fold-height bound lowered "
                                            "the wrinkles of this keyframe")


def _layer_name_update(item, context):
    from .layers import make_name_unique
    make_name_unique(item, context)


class CWFLayer(bpy.types.PropertyGroup):
    """One wrinkle layer: its own sources, regions, keyframes, interpolation and
    look. The bake sums the layers' displacements ``s_l·a_l·P_l(φ_l)·n`` on the object's one
    Loop mesh (the layers share the levels, the frame range and the deforming base)."""
    name: StringProperty(name="Name", default="Wrinkles",
                         description="Name of the wrinkle layer (the CLI's --layer; unique "
                                     "per object)",
                         update=lambda self, ctx: _layer_name_update(self, ctx))
    uid: IntProperty(name="Layer ID", default=0, options={'HIDDEN'},
                     description="Stable id of the layer (its keyframes' timeline markers)")
    mute: BoolProperty(name="Mute", default=False, options=set(),
                       description="Leave this layer out of the bake and the preview")
    solo: BoolProperty(name="Solo", default=False, options=set(),
                       description="Bake and preview only the soloed layers (when any layer "
                                   "is soloed)")
    wavelength: FloatProperty(name="Wavelength", default=0.05, subtype='DISTANCE',
                              unit='LENGTH', description="Default wrinkle wavelength, scene units")
    amplitude: FloatProperty(name="Amplitude", default=0.005, subtype='DISTANCE',
                             unit='LENGTH', description="Default wrinkle amplitude, scene units")
    max_fold_height: FloatProperty(
        name="Max Fold Height", default=MAX_FOLD_HEIGHT, min=0.0, soft_max=1.0, options=set(),
        description="Tallest fold of this layer's designed and edited keyframes, as a "
                    "fraction of their wavelength (also kept below half the radius the "
                    "surface curves with); approached smoothly, heights under half of it "
                    "are kept exactly. 0: no limit")
    displacement_scale: FloatProperty(name="Displacement Scale", default=1.0, min=0.0,
                                      soft_max=10.0,
                                      description="Multiply the height of every wrinkle "
                                                  "in the bake and the preview; can be "
                                                  "keyframed or driven (e.g. by a bone's "
                                                  "angle), the bake reads it per frame")
    follow_below: BoolProperty(
        name="Follow Layer Below", default=False, options=set(),
        description="Scale this layer's wrinkles by the amplitude of the layer below "
                    "(relative to its largest): they appear only where the broad folds are")
    solve_every: IntProperty(name="Solve Every N Frames", default=1, min=1, soft_max=8,
                             options=set(),
                             description="Work out the wrinkles' motion on every N-th frame "
                                         "only and fill in between: faster and lighter, "
                                         "slightly less smooth")
    use_resolution_ratios: BoolProperty(
        name="Resolution Independent", default=True, options=set(),
        description="Scale the spatial balance by the mesh's edge density, so refining or "
                    "scaling the mesh keeps the motion (off: the paper's literal objective)")
    profile: EnumProperty(name="Profile", items=PROFILES, default='SINE', options=set(),
                          update=_profile_changed,
                          description="Shape of one wrinkle wave, from crest to crest")
    profile_sharpness: FloatProperty(name="Sharpness", default=1.0, min=0.0, max=1.0,
                                     subtype='FACTOR',
                                     description="From the smooth sine (0) to the full shape "
                                                 "of the profile (1); can be animated")
    profile_curve: PointerProperty(type=bpy.types.NodeTree, name="Profile Curve",
                                   options=set(),
                                   description="Node group holding the Custom profile's curve "
                                               "(one wave: crest at the left, values -1 to 1)")
    sources: CollectionProperty(type=CWFSource, name="Sources",
                                description="Wrinkle sources of Designed keyframes")
    active_source: IntProperty(options={'HIDDEN'}, name="Active Source",
                               description="Index of the source shown in the panel")
    strokes: CollectionProperty(type=CWFStroke, name="Strokes",
                                description="Drawn strokes the next Designed keyframe uses")
    active_stroke: IntProperty(options={'HIDDEN'}, name="Active Stroke",
                               description="Index of the stroke shown in the panel")
    regions: CollectionProperty(type=CWFRegion, name="Regions",
                                description="Regions that Edit keyframes change")
    active_region: IntProperty(options={'HIDDEN'}, name="Active Region",
                               description="Index of the region shown in the panel")
    keyframes: CollectionProperty(type=CWFKeyframe, name="Keyframes",
                                  description="Wrinkle keyframes, sorted by frame")
    active_keyframe: IntProperty(options={'HIDDEN'}, name="Active Keyframe",
                                 description="Index of the keyframe shown in the panel and the "
                                             "preview")
    next_uid: IntProperty(default=1, options={'HIDDEN'}, name="Next ID",
                          description="Id given to the next new keyframe")


def _is_other_mesh(settings, ob):
    """Collider candidates: mesh objects other than the wrinkled one."""
    return ob.type == 'MESH' and ob != settings.id_data


class CWFObjectSettings(bpy.types.PropertyGroup):
    """The add-on's data on one base-mesh object (``Object.cwf``)."""
    # No hard max: a value above the maximum is refused with a message by the bake and the
    # preview (cwf_addon.bake.checks.check_levels), never clamped silently.
    levels: IntProperty(name="Levels", default=2, min=0, soft_max=4, options=set(),
                        description="Subdivision levels of the wrinkled mesh: each level has "
                                    "about 4 times the vertices (more detail, more memory)")
    use_frame_range: BoolProperty(name="Custom Range", default=False, options=set(),
                                  description="Bake Frame Start..End instead of the scene range")
    frame_start: IntProperty(name="Start", default=1, options=set(),
                             description="First frame to bake (with Custom Range)")
    frame_end: IntProperty(name="End", default=250, options=set(),
                           description="Last frame to bake (with Custom Range)")
    deform: EnumProperty(name="Deforming Base", default='AUTO', options=set(),
                         description="Whether the wrinkles follow the object's animation "
                                     "(armature, shape keys, deforming modifiers)", items=(
        ('AUTO', "Auto", "Follow the object's animation when it has modifiers or shape keys"),
        ('ON', "Evaluated", "Always follow the object's animation, frame by frame"),
        ('OFF', "Rest", "Use the object at rest: the wrinkles do not follow its animation")))
    use_pc2: BoolProperty(name="PC2 Cache", default=False, options=set(),
                          description="Write a PC2 file and a Mesh Cache modifier instead of "
                                      "shape keys (for long bakes)")
    pc2_path: StringProperty(name="PC2 File", subtype='FILE_PATH', default="//wrinkles.pc2",
                             options=_PATH_OPTIONS,
                             description="Cache file the bake writes with PC2 Cache "
                                         "(// is the folder of the .blend)")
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
    preview_animation: BoolProperty(
        name="Animated Preview", default=False, options=set(),
        description="While the preview is shown, scrubbing the timeline shows the "
                    "interpolated wrinkles of the last solve (Solve Preview or Bake)")
    keep_base_visible: BoolProperty(name="Keep Base Visible", default=False, options=set(),
                                    description="Leave the object visible after a bake (by "
                                                "default it is hidden in the viewport and in "
                                                "renders, so it does not show through the "
                                                "wrinkles)")
    base_hidden_viewport: BoolProperty(options={'HIDDEN'}, name="Hidden by Bake",
                                       description="The last bake hid the object in the "
                                                   "viewport (Clear Bake shows it again)")
    base_hidden_render: BoolProperty(options={'HIDDEN'}, name="Hidden in Renders by Bake",
                                     description="The last bake hid the object in renders "
                                                 "(Clear Bake shows it again)")
    layers: CollectionProperty(type=CWFLayer, name="Layers",
                               description="Wrinkle layers, bottom first; the bake sums them")
    active_layer: IntProperty(options={'HIDDEN'}, name="Active Layer",
                              description="Index of the layer the panels and operators use")
    next_layer_uid: IntProperty(default=1, options={'HIDDEN'}, name="Next Layer ID",
                                description="Id given to the next new layer")
    no_layer: PointerProperty(type=CWFLayer, name="No Layer", options={'HIDDEN'},
                              description="Defaults read while the object has no layer yet "
                                          "(never written)")
    limit_foldover: BoolProperty(
        name="Prevent Fold-Over", default=True, options=set(),
        description="Lower the wrinkles locally and smoothly where they would turn the "
                    "surface inside out (deep creases, where two parts of the mesh meet)")
    collider: PointerProperty(
        type=bpy.types.Object, name="Collider", options=set(), poll=_is_other_mesh,
        description="A body the wrinkles must not push into (e.g. the character under a "
                    "garment); its evaluated surface is read at every baked frame")
    collider_margin: FloatProperty(
        name="Collider Margin", default=0.0, min=0.0, subtype='DISTANCE', unit='LENGTH',
        options=set(), description="Distance the wrinkles keep from the collider's surface")
    result: PointerProperty(type=bpy.types.Object, name="Result", options=set(),
                            description="The object written by the last bake")


    @property
    def layer_index(self):
        """Index of the active layer (``active_layer`` clamped to the list)."""
        return min(max(int(self.active_layer), 0), max(len(self.layers) - 1, 0))

    @property
    def layer(self):
        """The active :class:`CWFLayer` (:attr:`layer_index`), or the read-only defaults
        ``no_layer`` while the object has none (:func:`cwf_addon.data.layers.ensure` gives it
        one on first use)."""
        layers = self.layers
        if not len(layers):
            return self.no_layer
        return layers[self.layer_index]


#: Settings of the active layer that stay reachable on the object (``ob.cwf.sources``,
#: ``ob.cwf.displacement_scale = 2`` …) for users' scripts written before layers: Python
#: properties on CWFObjectSettings that forward to ``ob.cwf.layer`` (checked in bpy 4.5 and
#: 5.3). They are not RNA properties: F-curves and ``ob.cwf["…"]`` use the layer paths
#: ``cwf.layers[i].…``. The add-on itself never reads through them (it passes the layer;
#: tests/addon/test_layers.py checks it).
LAYER_SETTINGS = ("wavelength", "amplitude", "displacement_scale", "solve_every",
                  "use_resolution_ratios", "profile", "profile_sharpness", "profile_curve",
                  "sources", "active_source", "strokes", "active_stroke", "regions",
                  "active_region", "keyframes", "active_keyframe", "next_uid")


def _forward(name):
    def get(self):
        return getattr(self.layer, name)

    def set_(self, value):
        from . import layers
        setattr(layers.ensure_settings(self), name, value)
    return property(get, set_, doc=f"The active layer's ``{name}`` (``cwf.layer.{name}``)")


for _name in LAYER_SETTINGS:
    setattr(CWFObjectSettings, _name, _forward(_name))
del _name


class CWFSceneSettings(bpy.types.PropertyGroup):
    """Scene-wide state (``Scene.cwf``)."""
    progress: FloatProperty(options={'HIDDEN', 'SKIP_SAVE'}, min=0.0, max=1.0, name="Progress",
                            description="Progress of the running bake")
    status: StringProperty(options={'HIDDEN', 'SKIP_SAVE'}, name="Status",
                           description="What the running bake is doing")


CLASSES = (CWFSource, CWFStroke, CWFRegion, CWFEditValue, CWFKeyframe, CWFLayer, CWFObjectSettings,
           CWFSceneSettings)
