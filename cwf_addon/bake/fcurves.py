"""Reading the F-curves of an ID's action: the one place that knows both Action APIs.

Blender 4.4+ has layered Actions (layers → keyframe strips → one channelbag per slot; 5.x
has no ``Action.fcurves``); Blender 4.2/4.3 have ``Action.fcurves``. Writing F-curves is in
:func:`cwf_addon.bake.shapekeys.new_action_fcurves`.
"""
from __future__ import annotations


def fcurve_owners(action, id_data=None):
    """(collection, F-curve) pairs of ``action``: the collection holds the curve (its
    ``remove`` deletes it). Layered actions give the channelbags of the slot ``id_data``
    uses (all slots when ``id_data`` is None or has no slot); legacy ones ``Action.fcurves``.
    """
    if action is None:
        return []
    if hasattr(action, "layers") and len(action.layers):
        slot = None
        if id_data is not None and id_data.animation_data is not None:
            slot = getattr(id_data.animation_data, "action_slot", None)
        return [(bag.fcurves, fc) for layer in action.layers for strip in layer.strips
                for bag in strip.channelbags if slot is None or bag.slot == slot
                for fc in bag.fcurves]
    curves = getattr(action, "fcurves", None)
    return [] if curves is None else [(curves, fc) for fc in curves]


def action_fcurves(action, id_data=None):
    """All F-curves of ``action`` (see :func:`fcurve_owners` for which slot)."""
    return [fc for _, fc in fcurve_owners(action, id_data)]


def id_action(id_data):
    """The action assigned to ``id_data`` (an Object, a Key, …), or None."""
    ad = getattr(id_data, "animation_data", None)
    return None if ad is None else ad.action


def id_fcurve_owners(id_data):
    """:func:`fcurve_owners` of the action assigned to ``id_data`` (empty without one)."""
    return fcurve_owners(id_action(id_data), id_data)
