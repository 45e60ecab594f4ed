"""UI-only state (``WindowManager.cwf_ui``, not saved) and the authoring handlers.

:func:`install_hooks` (a step of :mod:`cwf_addon.install`'s table, after the class is
registered) installs ``WindowManager.cwf_ui`` and:

* a ``depsgraph_update_post`` handler that keeps keyframes and timeline markers in sync
  (:func:`cwf_addon.authoring.markers.sync_all`) and, in the UI, re-designs the active designed
  keyframe when a source was edited in the panel (:func:`cwf_addon.authoring.keyframes.follow_sources`)
  and schedules a preview refresh when an object with a shown preview changed;
* undo/redo/load_post handlers that forget the remembered source signatures;
* in the UI only (timers never fire in the bpy module): a 0.5 s timer running the marker sync
  (moving a marker in the timeline does not always send a depsgraph update) and the viewport
  overlay of the sources (:mod:`cwf_addon.viewport.overlay`).
"""
from __future__ import annotations

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, PointerProperty

from ... import core

_busy = {"sync": False, "pending": set(), "sigs": {}}
SYNC_INTERVAL = 0.5


class CWFUIState(bpy.types.PropertyGroup):
    """Window-manager state of the authoring UI."""
    new_keyframe_kind: EnumProperty(
        name="New Keyframe", default='DESIGNED',
        description="Kind of keyframe the + button adds",
        items=(('DESIGNED', "Designed", "Wrinkles made from the object's sources"),
               ('EDIT', "Edit", "The wrinkles of the keyframe before, changed inside the "
                                "regions")))
    show_overlay: BoolProperty(name="Show Sources", default=True,
                               description="Draw the wrinkle sources as arrows in the viewport")
    stroke_object: PointerProperty(
        type=bpy.types.Object, name="Stroke Object",
        poll=lambda self, ob: ob.type in {'CURVE', 'GPENCIL', 'GREASEPENCIL'},
        description="Curve or Grease Pencil object the Strokes panel's Add reads (empty: "
                    "the annotation strokes of the current frame)")
    pick_radius: FloatProperty(name="Pick Radius", default=12.0, min=2.0, max=50.0,
                               subtype='PIXEL',
                               description="How close to a source a click picks it, in pixels")


def install_hooks():
    """``WindowManager.cwf_ui`` (after :class:`CWFUIState` is registered) and the authoring
    handlers: depsgraph, undo/redo/load reset, in the UI the marker-sync timer and the
    overlay (module docstring). A step of :mod:`cwf_addon.install`'s table."""
    bpy.types.WindowManager.cwf_ui = bpy.props.PointerProperty(type=CWFUIState)
    if on_depsgraph_update not in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.append(on_depsgraph_update)
    for hs in _RESET_HANDLERS:
        if on_data_replaced not in hs():
            hs().append(on_data_replaced)
    if not bpy.app.background:
        from ..viewport import overlay
        overlay.add()
        if not bpy.app.timers.is_registered(_sync_timer):
            bpy.app.timers.register(_sync_timer, first_interval=SYNC_INTERVAL,
                                    persistent=True)


def remove_hooks():
    """Undo :func:`install_hooks`, last first."""
    if not bpy.app.background:
        from ..viewport import overlay
        if bpy.app.timers.is_registered(_sync_timer):
            bpy.app.timers.unregister(_sync_timer)
        overlay.remove()
    for hs in _RESET_HANDLERS:
        if on_data_replaced in hs():
            hs().remove(on_data_replaced)
    if on_depsgraph_update in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.remove(on_depsgraph_update)
    del bpy.types.WindowManager.cwf_ui


_RESET_HANDLERS = (lambda: bpy.app.handlers.undo_post, lambda: bpy.app.handlers.redo_post,
                   lambda: bpy.app.handlers.load_post)


@bpy.app.handlers.persistent
def on_data_replaced(*_args):
    """Undo, redo and file loads replace the data: forget the remembered source signatures,
    so restored sources are not mistaken for edits (which would re-design a keyframe)."""
    _busy["sigs"].clear()
    _busy["pending"].clear()


def _sync(scene):
    from ..authoring import markers
    if _busy["sync"] or scene is None:
        return False
    _busy["sync"] = True
    try:
        return markers.sync_all(scene)
    except core.CWFError:
        return False
    finally:
        _busy["sync"] = False


@bpy.app.handlers.persistent
def on_depsgraph_update(scene, depsgraph=None):
    """Marker sync; in the UI also schedule preview refreshes of changed objects."""
    _sync(scene)
    if bpy.app.background or depsgraph is None:
        return
    for upd in depsgraph.updates:
        ob = upd.id.original if isinstance(upd.id, bpy.types.Object) else None
        object_changed(ob)
    if _busy["pending"] and not bpy.app.timers.is_registered(_refresh_timer):
        bpy.app.timers.register(_refresh_timer, first_interval=0.05)


def object_changed(ob):
    """One object changed (UI depsgraph update): if its sources differ from the last seen ones
    (edited in the panel), re-design the active designed keyframe; queue a preview refresh.
    Returns True if a keyframe was re-designed."""
    from ..authoring import keyframes, sources
    from ..viewport import preview
    if ob is None or ob.type != 'MESH' or preview.is_preview(ob) or not hasattr(ob, "cwf"):
        return False
    sig = sources.sources_signature(ob)
    key = (ob.name, int(ob.cwf.layer.uid))      # per layer: switching layers edits nothing
    redesigned = False
    if _busy["sigs"].get(key, sig) != sig:
        try:
            redesigned = keyframes.follow_sources(ob) is not None
        except core.CWFError:
            pass
    _busy["sigs"][key] = sig
    if getattr(ob.cwf, "show_preview", False):
        _busy["pending"].add(ob.name)
    return redesigned


def _refresh_timer():
    from ..viewport import preview
    names, _busy["pending"] = _busy["pending"], set()
    for name in names:
        preview.refresh(bpy.data.objects.get(name))
    return None


def _sync_timer():
    _sync(bpy.context.scene)
    return SYNC_INTERVAL


CLASSES = (CWFUIState,)
