"""The add-on's preferences (Edit > Preferences > Add-ons > Complex Wrinkle Fields).

``max_memory`` (GB) is the memory budget of bakes and previews (:mod:`cwf_addon.bake.cost`); its
default is ``core.budget.default_max_memory()`` (half the physical memory) of the machine
the add-on was first enabled on. ``workers`` caps the worker processes that solve a bake's
segments at once (0: one per core; 1: one segment after the other); ``python -m cwf_addon``
has ``--workers`` instead. The class is registered only when the add-on runs as an
extension (its ``bl_idname`` must be the extension's module name); with the bpy module's
``python -m cwf_addon`` the budget is the default or ``--max-memory``.
"""
from __future__ import annotations

import bpy
from bpy.props import FloatProperty, IntProperty

from .. import core

GIB = float(1 << 30)
ROOT = (__package__ or "").rpartition(".")[0]      # the extension's module name, or ""


def _default_gb():
    return round(core.budget.default_max_memory() / GIB, 1)


class CWFPreferences(bpy.types.AddonPreferences):
    """Memory budget of bakes and previews."""
    bl_idname = ROOT or "cwf_addon"
    max_memory: FloatProperty(
        name="Max Memory", default=_default_gb(), min=0.1, soft_max=256.0, unit='NONE',
        description="Largest amount of memory (GB) a bake or preview may need: bigger jobs "
                    "are refused before they start, with what to lower")
    workers: IntProperty(
        name="Worker Processes", default=0, min=0, soft_max=64,
        description="Segments solved at once by worker processes, at most one per segment "
                    "(0: one per core; 1: one after the other). The result is the same "
                    "either way")

    def draw(self, context):
        self.layout.prop(self, "max_memory", text="Max Memory (GB)")
        self.layout.prop(self, "workers")


def max_memory_bytes(context=None):
    """The budget in bytes from the preferences, else the default."""
    addon = None
    if ROOT:
        prefs = (context or bpy.context).preferences
        addon = prefs.addons.get(ROOT) if prefs is not None else None
    p = getattr(addon, "preferences", None)
    if p is None or not hasattr(p, "max_memory"):
        return core.budget.default_max_memory()
    return int(float(p.max_memory) * GIB)


def segment_workers(context=None):
    """The Worker Processes preference: an int >= 1, or None (one per core; also without
    the preferences)."""
    addon = None
    if ROOT:
        prefs = (context or bpy.context).preferences
        addon = prefs.addons.get(ROOT) if prefs is not None else None
    n = int(getattr(getattr(addon, "preferences", None), "workers", 0) or 0)
    return n if n >= 1 else None


CLASSES = (CWFPreferences,) if ROOT else ()
