"""The wrinkle profile of a layer for the bake and the preview.

Settings of each wrinkle layer (``obj.cwf.layers[i]``, :class:`~cwf_addon.data.props.CWFLayer`):
``profile`` (a ``core.profiles.PRESETS`` name: :data:`ENUM_ITEMS`), ``profile_sharpness``
(animatable: the bake evaluates it at every baked frame) and, for CUSTOM, ``profile_curve``: a
node group the add-on owns (``CWF Profile <object>``, fake user) holding one *Float Curve*
node. Its curve is one wave: x from 0 to 1 is the phase φ/2π from one crest to the next
(x = 0 is the crest position φ = 0 of ``core.profiles``), y in [−1, 1] is P(φ). It is
sampled at :data:`CUSTOM_SAMPLES` points ``x = j/64`` for ``core.profiles.Profile.custom``.

The displacement is ``s · a · P(φ) · n`` (``core.subdivision.UpsampleResult.wrinkled``);
Sine, and any preset at sharpness 0, is ``s · Re(z') · n`` bit for bit.

:func:`resolution_message` is the panel's warning when a sharp profile has fewer than ~8 fine
vertices per wavelength (``core.profiles.resolution_warning``); the preview and the bake
remember it per object (:func:`last_warning`), because the panel cannot afford an upsampling.
"""
from __future__ import annotations

import math

import numpy as np

from ... import core
from ...core.displace import shaped
from ..bake import fcurves
from . import layers

CUSTOM_SAMPLES = 64
CURVE_NODE = "Profile"
#: the default Custom curve: a cosine through 9 points (crest at both ends, valley at 0.5)
DEFAULT_POINTS = tuple((j / 8, round(math.cos(math.pi * j / 4), 6)) for j in range(9))
_warnings: dict = {}

#: label and tooltip of each ``core.profiles.PRESETS`` name in the layer's Profile menu
_LABELS = {
    "SINE": ("Sine", "Smooth, symmetric waves (the classic wrinkle shape)"),
    "FOLD": ("Fold", "Sharp crests and wide, soft valleys, like cloth folds"),
    "CREASE": ("Crease", "Narrow, sharp valleys and flat crests, like skin lines or paper "
                         "creases"),
    "RIDGE": ("Ridge", "Narrow, sharp crests and flat valleys"),
    "CUSTOM": ("Custom", "One wave drawn as a curve (Profile Curve)"),
}
#: the items of ``CWFLayer.profile``: one per ``core.profiles.PRESETS`` name, in its order
ENUM_ITEMS = tuple((name, *_LABELS[name]) for name in core.profiles.PRESETS)


def curve_name(obj_name):
    return f"CWF Profile {obj_name}"


def ensure_curve(settings, reset=False):
    """The Float Curve node of ``settings.profile_curve``, creating the node group (fake
    user, so it is saved) if the layer has none; ``reset`` restores the default cosine."""
    import bpy
    nt = settings.profile_curve
    if nt is None:
        owner = settings.id_data
        nt = bpy.data.node_groups.new(curve_name(owner.name), "ShaderNodeTree")
        nt.use_fake_user = True
        settings.profile_curve = nt
        reset = True
    node = nt.nodes.get(CURVE_NODE)
    if node is None or node.bl_idname != "ShaderNodeFloatCurve":
        node = nt.nodes.new("ShaderNodeFloatCurve")
        node.name = node.label = CURVE_NODE
        reset = True
    if reset:
        _set_points(node.mapping, DEFAULT_POINTS)
    return node


def _set_points(mapping, points):
    mapping.clip_min_x, mapping.clip_max_x = 0.0, 1.0
    mapping.clip_min_y, mapping.clip_max_y = -1.0, 1.0
    mapping.use_clip = True
    curve = mapping.curves[0]
    while len(curve.points) > 2:
        curve.points.remove(curve.points[-1])
    curve.points[0].location = points[0]
    curve.points[1].location = points[-1]
    for x, y in points[1:-1]:
        curve.points.new(x, y)
    for p in curve.points:
        p.handle_type = 'AUTO'
    mapping.update()


def curve_node(settings):
    """The Float Curve node of the Custom profile, or None if there is none."""
    nt = settings.profile_curve
    node = None if nt is None else nt.nodes.get(CURVE_NODE)
    return node if node is not None and node.bl_idname == "ShaderNodeFloatCurve" else None


def custom_samples(settings, n=CUSTOM_SAMPLES):
    """(n,) float64 P(2πj/n), j = 0..n−1, sampled from the Custom profile curve (clipped to
    [−1, 1]); CWFError if the object has no curve."""
    node = curve_node(settings)
    if node is None:
        raise core.CWFError(f"object '{settings.id_data.name}': the Custom profile has no "
                             "curve (press Reset Curve in the Profile settings)")
    mapping = node.mapping
    mapping.initialize()
    curve = mapping.curves[0]
    y = np.array([mapping.evaluate(curve, j / n) for j in range(n)], dtype=np.float64)
    return np.clip(y, -1.0, 1.0)


def sharpness_path(layer=0):
    """The F-curve path of a layer's Sharpness, ``cwf.layers[<layer>].profile_sharpness``."""
    return layers.layer_path(layer, ".profile_sharpness")


def sharpness_at(obj, frames, layer=None):
    """(k,) float64 sharpness of ``layer`` (default the active one) at each frame: the
    F-curve's value where it is animated (clipped to [0, 1]), else the property."""
    from .storage import layer_index
    layer = obj.cwf.layer if layer is None else layer
    frames = np.atleast_1d(np.asarray(frames, dtype=np.float64))
    path = sharpness_path(layer_index(layer))
    fc = next((fc for _, fc in fcurves.id_fcurve_owners(obj) if fc.data_path == path), None)
    if fc is None:
        return np.full(frames.shape, float(layer.profile_sharpness))
    return np.clip([fc.evaluate(float(f)) for f in frames], 0.0, 1.0)


def profiles_at(obj, frames, layer=None):
    """One ``core.profiles.Profile`` of ``layer`` (default the active one) per frame (equal
    frames share one object).

    Sine (or no animation) gives the same Profile for every frame; the Custom curve is
    sampled once."""
    s = obj.cwf.layer if layer is None else layer
    Profile = core.profiles.Profile
    if s.profile == 'SINE':
        return [Profile("SINE")] * len(np.atleast_1d(frames))
    if s.profile == 'CUSTOM':
        return [Profile.custom(custom_samples(s))] * len(np.atleast_1d(frames))
    made = {}
    out = []
    for k in sharpness_at(obj, frames, s):
        if k not in made:
            made[k] = Profile(s.profile, float(k))
        out.append(made[k])
    return out


def resolution_message(profile, upsample_result):
    """``core.profiles.resolution_warning`` for one upsampled frame (None when resolved)."""
    prof = core.profiles
    if not shaped(profile):
        return None
    r = upsample_result
    q = prof.vertices_per_wavelength(r.E, r.omega, r.V.shape[0])
    return prof.resolution_warning(profile, q, r.amp)


def remember_warning(obj_name, message):
    """Remember the last resolution message of an object (None clears it)."""
    if message:
        _warnings[obj_name] = message
    else:
        _warnings.pop(obj_name, None)


def last_warning(obj):
    """The last resolution message of the preview or bake of ``obj``, or None."""
    return _warnings.get(obj.name)
