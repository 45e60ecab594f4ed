"""Settings saved by older versions of the add-on, brought up to date when a file loads.

* Wrinkle layers: files made before layers keep the object's sources, regions,
  keyframes (with their ID-property arrays ``_omega``/``_amp``/``_z``), their active indices,
  ``next_uid`` and the per-layer settings (displacement scale, profile, …) as raw ID
  properties on ``Object.cwf``, since those are no longer properties of
  ``CWFObjectSettings``. :func:`migrate_settings` moves them, unchanged, into
  ``cwf.layers[0]`` (a layer named "Wrinkles" with uid 0, so the keyframes' timeline markers
  ``cwf:<object>:<uid>`` keep their names) and re-points the animation: F-curves and drivers
  on ``cwf.regions[i].…``, ``cwf.profile_sharpness`` … become ``cwf.layers[0].…``, in both
  Action APIs (:mod:`cwf_addon.bake.fcurves`).
* ``Object.cwf.amplitude_scale`` (the displacement scale of the bake and preview) was renamed
  ``displacement_scale`` (a region's ``amplitude_scale``, the edit's amplitude factor, keeps
  its name). A property group keeps the ID property of a removed property in the file, so the
  old value is still there under its old name.

Both run on every load and are idempotent: a migrated file has nothing left to move.
"""
from __future__ import annotations

from . import layers

#: old ID-property name -> property of ``CWFLayer`` (formerly of ``CWFObjectSettings``)
RENAMED_OBJECT_SETTINGS = {"amplitude_scale": "displacement_scale"}


def _layer_settings():
    from .props import LAYER_SETTINGS
    return LAYER_SETTINGS


_COLLECTIONS = ("sources", "strokes", "regions", "keyframes")


def move_into_layer(settings):
    """Move the pre-layer ID properties of one ``CWFObjectSettings`` into its first layer
    (created if missing). Returns the names moved.

    This version never writes those names on the object (its settings live in the layers),
    so a number found there in a file that already has layers was written raw by a script
    (``ob.cwf["displacement_scale"] = 2``) after the layer: it wins over the layer's value,
    and the bake's checks see it. Collections (sources, regions, keyframes) found there
    never replace the layer's."""
    keys = set(settings.keys())
    old = [k for k in _layer_settings() if k in keys]
    if not old:
        return []
    if not len(settings.layers):
        layers.ensure_settings(settings)
    first = settings.layers[0]
    have = set(first.keys())
    for k in old:
        if k not in have or k not in _COLLECTIONS:
            first[k] = settings[k]        # a deep copy (groups, arrays, ID pointers)
        del settings[k]
    return old


def migrate_settings(settings):
    """Bring one ``CWFObjectSettings`` up to date; returns the names moved or renamed.

    A value under the new name wins; the old one is then dropped."""
    moved = move_into_layer(settings)
    keys = set(settings.keys())
    for old, new in RENAMED_OBJECT_SETTINGS.items():
        if old not in keys:
            continue
        first = settings.layers[0] if len(settings.layers) else layers.ensure_settings(settings)
        if new not in first.keys():
            setattr(first, new, float(settings[old]))
            moved.append(old)
        del settings[old]
    return moved


def old_path(path):
    """``cwf.layers[0].<rest>`` for a pre-layer animation path ``cwf.<rest>`` whose first
    name is a layer setting (``cwf.regions[0].rotate_angle``, ``cwf.profile_sharpness``), or
    None for any other path."""
    if not path.startswith("cwf."):
        return None
    rest = path[4:]
    head = rest.split("[", 1)[0].split(".", 1)[0]
    if head not in _layer_settings():
        return None
    return layers.layer_path(0, f".{rest}")


def repoint_animation(obj):
    """Re-point ``obj``'s pre-layer F-curves and drivers to ``cwf.layers[0]``; returns how
    many paths changed."""
    from ..bake import fcurves
    curves = [fc for _, fc in fcurves.id_fcurve_owners(obj)]
    ad = getattr(obj, "animation_data", None)
    if ad is not None:
        curves += list(ad.drivers)
    n = 0
    for fc in curves:
        new = old_path(fc.data_path)
        if new is not None:
            fc.data_path = new
            fc.is_valid = True     # evaluated before with the old path: disabled, re-enable
            n += 1
    if n:
        # the depsgraph evaluates the animation of the paths it was built with: re-tag
        obj.update_tag(refresh={'TIME'})
    return n


def migrate_objects(objects):
    """:func:`migrate_settings` and :func:`repoint_animation` for every local object with
    add-on settings (``bpy.data.objects`` on load); returns {object name: [moved names]} of
    the objects that changed."""
    out = {}
    for ob in objects:
        s = getattr(ob, "cwf", None)
        if s is None or getattr(ob, "library", None) is not None:
            continue
        moved = migrate_settings(s)
        if repoint_animation(ob):
            moved.append("animation")
        if moved:
            out[ob.name] = moved
    return out
