"""Which object is a bake result of which base: the mark the bake deletes or replaces by.

The bake deletes or replaces only an object it made itself. When it creates
``<name>_wrinkles`` it stores a random token on both objects:

    base["cwf_result_token"]  : str     32 hex digits, made once per base
    result["cwf_result_of"]   : str     "<token>"
    result["cwf_result_base"] : str     the base's name when the result was made (messages)

:func:`is_our_result` is true only if ``result`` carries the token of ``base``: a
``cwf.result`` pointer (or an object called ``<name>_wrinkles``) naming a user's object,
or the result of another base, is not ours and is left alone. A duplicated base gets a new
token on its next bake (two bases never share one: :func:`token_of` checks uniqueness;
while they do, only a result parented to the base counts as its own). A result made before
marks existed (no mark, parented to the base, its mesh carrying ``cwf_levels`` and
``cwf_frames``) is still recognised, so old files re-bake in place.

After a bake the base hides behind its result: :func:`hide_base` hides it in
the viewport (``hide_set``) and in renders (``hide_render``) unless
``obj.cwf.keep_base_visible``, remembering what *it* hid (``base_hidden_viewport`` /
``base_hidden_render``), so :func:`clear_bake` shows again only what the bake hid.
"""
from __future__ import annotations

import secrets

from ... import core

RESULT_SUFFIX = "_wrinkles"
TOKEN_KEY = "cwf_result_token"
MARK_KEY = "cwf_result_of"
BASE_KEY = "cwf_result_base"


def _get(idb, key):
    try:
        v = idb.get(key)
    except (AttributeError, TypeError):
        return None
    return v if isinstance(v, str) and v else None


def token_of(base, create=False):
    """The base's token (str), or None; ``create`` makes one if missing or shared with
    another object (a duplicated base)."""
    import bpy
    tok = _get(base, TOKEN_KEY)
    if tok is not None and create:
        if any(o is not base and _get(o, TOKEN_KEY) == tok for o in bpy.data.objects):
            tok = None
    if tok is None and create:
        tok = secrets.token_hex(16)
        base[TOKEN_KEY] = tok
    return tok


def mark(result, base):
    """Mark ``result`` as the bake result of ``base`` (the token is made if needed)."""
    result[MARK_KEY] = token_of(base, create=True)
    result[BASE_KEY] = base.name


def is_our_result(obj, base=None):
    """True if ``obj`` is a bake result: of ``base`` if given, else of some object of the
    open file (its mark matches a base's token).

    Parameters
    ----------
    obj : bpy.types.Object or None
    base : bpy.types.Object or None
    """
    if obj is None or obj is base:
        return False
    import bpy
    mark_tok = _get(obj, MARK_KEY)
    if mark_tok is None:
        return _legacy(obj, base)
    owners = [o for o in bpy.data.objects if o is not obj and _get(o, TOKEN_KEY) == mark_tok]
    if base is None:
        return bool(owners)
    if _get(base, TOKEN_KEY) != mark_tok:
        return False
    return len(owners) == 1 or obj.parent is base


def _legacy(obj, base):
    """A result of a version without marks: parented to a base, our keys on its mesh."""
    me = getattr(obj, "data", None)
    if obj.type != 'MESH' or me is None or obj.parent is None:
        return False
    if not all(k in me.keys() for k in ("cwf_levels", "cwf_frames")):
        return False
    return obj.parent is base if base is not None else True


def find_our_result(base, name):
    """The previous result of ``base`` to replace: ``base.cwf.result`` or the object
    called ``name``, whichever carries the base's mark; None otherwise.

    Returns (result or None, foreign) where ``foreign`` names an object the pointer or the
    name designates that is NOT ours (left alone; the new result is made beside it)."""
    import bpy
    foreign = None
    ptr = getattr(base.cwf, "result", None)
    for cand in (ptr, bpy.data.objects.get(name)):
        if cand is None or cand.name not in bpy.data.objects:
            continue
        if is_our_result(cand, base):
            return cand, None
        foreign = foreign or cand.name
    return None, foreign


def remove_result(obj_res):
    """Delete a bake result object with its mesh and shape-key action (if no longer used)."""
    import bpy
    from . import fcurves
    me = obj_res.data
    key = me.shape_keys if me is not None else None
    action = fcurves.id_action(key)
    bpy.data.objects.remove(obj_res, do_unlink=True)
    if me is not None and me.users == 0:
        bpy.data.meshes.remove(me)
    if action is not None and action.users == 0:
        bpy.data.actions.remove(action)


def result_name(obj):
    """``<name>_wrinkles``: the name of the object a bake of ``obj`` writes."""
    return f"{obj.name}{RESULT_SUFFIX}"


def find_result(obj):
    """The previous bake result of ``obj`` that the bake may replace, or None: the object
    ``obj.cwf.result`` points at, or the one called ``<name>_wrinkles``, only if it carries
    ``obj``'s result mark (:func:`is_our_result`)."""
    return find_our_result(obj, result_name(obj))[0]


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
    if obj is None or getattr(obj, "type", None) != 'MESH':
        raise core.CWFError("object: expected a mesh object")
    res = obj.cwf.result
    if res is not None and not is_our_result(res, obj):
        raise core.CWFError(f"object '{obj.name}': its result '{res.name}' was not made by a "
                             "bake (it has no wrinkle mark); remove it by hand")
    res = find_result(obj) if res is None else res
    name = None
    if res is not None and is_our_result(res, obj):
        name = res.name
        remove_result(res)
        obj.cwf.result = None
    show_base(obj, view_layer)
    return name
