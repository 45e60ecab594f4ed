"""After the bake (issue 12 §6): the base hides behind its result, and Clear Bake undoes it.

A bake hides the base object in the viewport (``hide_set``, the eye icon) and in renders
(``hide_render``), unless ``obj.cwf.keep_base_visible``: otherwise the smooth base shows
through the wrinkle troughs of ``<name>_wrinkles``. It remembers what *it* hid
(``base_hidden_viewport`` / ``base_hidden_render``), so :func:`clear_bake` shows again only
what the bake hid, never what the artist hid themselves.

:func:`is_our_result` is the one test of "this object was written by our bake": a mesh
object whose mesh carries the bake's ``cwf_levels`` mark. Only such an object is ever removed.
"""
from __future__ import annotations

from . import _core


def is_our_result(ob):
    """True if ``ob`` is a bake result (a mesh object whose mesh has our mark)."""
    return (ob is not None and getattr(ob, "type", None) == 'MESH' and ob.data is not None
            and "cwf_levels" in ob.data.keys())


def hide_base(obj, view_layer=None):
    """Hide the base in the viewport and in renders after a bake (unless Keep Base Visible);
    returns True if anything was hidden."""
    s = obj.cwf
    if s.keep_base_visible:
        return False
    changed = False
    try:
        if not obj.hide_get(view_layer=view_layer):
            obj.hide_set(True, view_layer=view_layer)
            s.base_hidden_viewport = changed = True
    except RuntimeError:        # not in this view layer: nothing to hide there
        pass
    if not obj.hide_render:
        obj.hide_render = True
        s.base_hidden_render = changed = True
    return changed


def show_base(obj, view_layer=None):
    """Show again what :func:`hide_base` hid; returns True if anything changed."""
    s = obj.cwf
    changed = False
    if s.base_hidden_viewport:
        try:
            obj.hide_set(False, view_layer=view_layer)
        except RuntimeError:
            pass
        s.base_hidden_viewport, changed = False, True
    if s.base_hidden_render:
        obj.hide_render = False
        s.base_hidden_render, changed = False, True
    return changed


def clear_bake(obj, view_layer=None):
    """Remove the bake result of ``obj`` (only if it is ours) and show the base again.

    Returns the removed object's name, or None if there was no result. Refuses (CWFError,
    nothing changed) when ``obj.cwf.result`` points at an object that is not a bake result.
    """
    from .bake import _remove_result, find_result
    if obj is None or getattr(obj, "type", None) != 'MESH':
        raise _core.CWFError("object: expected a mesh object")
    res = obj.cwf.result
    if res is not None and not is_our_result(res):
        raise _core.CWFError(f"object '{obj.name}': its result '{res.name}' was not made by a "
                             "bake (its mesh has no wrinkle mark); remove it by hand")
    res = find_result(obj) if res is None else res
    name = None
    if res is not None and is_our_result(res):
        name = res.name
        _remove_result(res)
        obj.cwf.result = None
    show_base(obj, view_layer)
    return name
