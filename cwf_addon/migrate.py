"""Settings saved by older versions of the add-on, brought up to date when a file loads.

``Object.cwf.amplitude_scale`` (the displacement scale of the bake and preview) was renamed
``displacement_scale`` (a region's ``amplitude_scale``, the edit's amplitude factor, keeps
its name). A property group keeps the ID property of a removed property in the file, so the
old value is still there under its old name: :func:`migrate_objects` moves it.
"""
from __future__ import annotations

#: old ID-property name -> property of ``CWFObjectSettings``
RENAMED_OBJECT_SETTINGS = {"amplitude_scale": "displacement_scale"}


def migrate_settings(settings):
    """Move renamed values of one ``CWFObjectSettings``; returns the names moved.

    A value under the new name (set by this version) wins; the old one is then dropped."""
    moved = []
    keys = set(settings.keys())
    for old, new in RENAMED_OBJECT_SETTINGS.items():
        if old not in keys:
            continue
        if new not in keys:
            setattr(settings, new, float(settings[old]))
            moved.append(old)
        del settings[old]
    return moved


def migrate_objects(objects):
    """:func:`migrate_settings` for every object with add-on settings (``bpy.data.objects``
    on load); returns {object name: [moved names]} of the objects that changed."""
    out = {}
    for ob in objects:
        s = getattr(ob, "cwf", None)
        if s is None:
            continue
        moved = migrate_settings(s)
        if moved:
            out[ob.name] = moved
    return out
