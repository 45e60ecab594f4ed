"""The base's modifier stack: which modifiers make the wrinkle mesh, and its evaluation.

Deforming modifiers (:data:`DEFORM_MODIFIERS`: armature, lattice, …) only move vertices and
are sampled per frame (:func:`cwf_addon.mesh.bridge.deformed_frames`); every other enabled
(viewport) modifier changes the topology and is part of the wrinkle mesh
(:func:`cwf_addon.mesh.bridge.wrinkle_mesh`), provided it does not vary over time
(:func:`check_time_invariant`). :func:`rest_evaluation` + :func:`evaluated_mesh` give the
rest wrinkle mesh as Blender evaluates it; :func:`wrinkle_counts` its sizes without
triangulating or validating (cheap: fit for drawing a panel and for a budget check).
"""
from __future__ import annotations

import contextlib

from ... import core


# Modifiers that only move vertices (keep the topology): sampled per frame, not part of the
# wrinkle mesh.
DEFORM_MODIFIERS = frozenset((
    'ARMATURE', 'CAST', 'CLOTH', 'CORRECTIVE_SMOOTH', 'CURVE', 'DISPLACE', 'HOOK',
    'LAPLACIANDEFORM', 'LAPLACIANSMOOTH', 'LATTICE', 'MESH_CACHE', 'MESH_DEFORM',
    'MESH_SEQUENCE_CACHE', 'SHRINKWRAP', 'SIMPLE_DEFORM', 'SMOOTH', 'SOFT_BODY',
    'SURFACE_DEFORM', 'WARP', 'WAVE', 'VOLUME_DISPLACE', 'GREASE_PENCIL_NOISE'))
# Modifiers whose topology changes from frame to frame by design.
TIME_VARYING_MODIFIERS = frozenset((
    'BUILD', 'EXPLODE', 'PARTICLE_INSTANCE', 'PARTICLE_SYSTEM', 'FLUID', 'DYNAMIC_PAINT',
    'OCEAN'))


def topology_modifiers(obj):
    """Enabled (viewport) modifiers of ``obj`` that are not deforming, in stack order."""
    return [m for m in obj.modifiers if m.show_viewport and m.type not in DEFORM_MODIFIERS]


def _animated_modifiers(obj):
    """Names of modifiers with an F-curve or a driver on one of their settings."""
    from ..bake import fcurves
    paths = [fc.data_path for _, fc in fcurves.id_fcurve_owners(obj)]
    ad = obj.animation_data
    if ad is not None:
        paths += [d.data_path for d in ad.drivers]
    out = set()
    for p in paths:
        if p.startswith('modifiers["'):
            out.add(p[len('modifiers["'):].split('"]', 1)[0])
    return out


def check_time_invariant(obj, mods=None):
    """Refuse a stack whose topology can change over time, naming the modifier."""
    mods = topology_modifiers(obj) if mods is None else mods
    animated = _animated_modifiers(obj)
    for m in mods:
        if m.type in TIME_VARYING_MODIFIERS:
            raise core.TopologyMismatchError(
                f"object '{obj.name}': modifier '{m.name}' ({m.type}) changes the mesh over "
                "time; wrinkles need a fixed mesh: apply it or disable it in the viewport")
        if m.name in animated:
            raise core.TopologyMismatchError(
                f"object '{obj.name}': modifier '{m.name}' ({m.type}) has animated settings, "
                "so its mesh may change over time; remove the animation, or apply or disable "
                "the modifier")


@contextlib.contextmanager
def rest_evaluation(obj):
    """Temporarily disable the deforming modifiers and show only the basis shape key, so the
    evaluated mesh is the rest wrinkle mesh; everything is restored on exit."""
    off = [m for m in obj.modifiers if m.show_viewport and m.type in DEFORM_MODIFIERS]
    keys = obj.data.shape_keys
    only = (obj.show_only_shape_key, obj.active_shape_key_index) if keys is not None else None
    for m in off:
        m.show_viewport = False
    if only is not None:
        obj.show_only_shape_key, obj.active_shape_key_index = True, 0
    try:
        yield
    finally:
        for m in off:
            m.show_viewport = True
        if only is not None:
            obj.show_only_shape_key, obj.active_shape_key_index = only


@contextlib.contextmanager
def evaluated_mesh(obj, depsgraph=None):
    """The evaluated ``bpy.types.Mesh`` of ``obj`` (freed on exit)."""
    import bpy
    dg = bpy.context.evaluated_depsgraph_get() if depsgraph is None else depsgraph
    ob_eval = obj.evaluated_get(dg)
    me = ob_eval.to_mesh()
    try:
        yield me
    finally:
        ob_eval.to_mesh_clear()


def is_deforming(obj):
    """True when the evaluated mesh may move away from the rest mesh: shape keys, or an
    enabled modifier that only deforms (armature, lattice, …)."""
    if obj.data.shape_keys is not None and len(obj.data.shape_keys.key_blocks) > 1:
        return True
    return any(m.show_viewport and m.type in DEFORM_MODIFIERS for m in obj.modifiers)


def base_deforms(obj, deform=None):
    """Whether the wrinkles follow the evaluated base (the bake, the scrub, the estimate):
    Deforming Base 'ON', or 'AUTO' with shape keys or deforming modifiers
    (:func:`is_deforming`); ``deform`` overrides the object's setting."""
    mode = obj.cwf.deform if deform is None else deform
    return mode == 'ON' or (mode == 'AUTO' and is_deforming(obj))


def blame(obj):
    """'modifier 'X' (TYPE) changes the mesh': the first modifier of the stack after which
    the evaluated corners differ from the wrinkle mesh's (error path only)."""
    mods = topology_modifiers(obj)
    n_rest = len(obj.data.loops)
    state = [m.show_viewport for m in mods]
    try:
        for k, m in enumerate(mods):
            for j, other in enumerate(mods):
                other.show_viewport = j <= k
            with rest_evaluation(obj), evaluated_mesh(obj) as rest_me:
                n_ok = len(rest_me.loops)
            with evaluated_mesh(obj) as me:
                n_now = len(me.loops)
            if n_now != n_ok:
                return f"modifier '{m.name}' ({m.type}) changes the mesh"
        with evaluated_mesh(obj) as me:
            if len(me.loops) != n_rest and not mods:
                return "a deforming modifier changes the mesh"
    finally:
        for m, on in zip(mods, state):
            m.show_viewport = on
    names = ", ".join(f"'{m.name}'" for m in mods) or "the deforming modifiers"
    return f"the modifiers ({names}) change the mesh"


def wrinkle_counts(obj, depsgraph=None):
    """(n_vertices, n_polygons, modifier names) of the wrinkle mesh of ``obj``.

    The base mesh's counts without topology modifiers; otherwise the evaluated object's
    (the depsgraph's current mesh: deforming modifiers keep the counts, so these are the
    counts of :func:`cwf_addon.mesh.bridge.wrinkle_mesh`). Nothing is triangulated or validated.
    """
    mods = [m.name for m in topology_modifiers(obj)]
    if not mods:
        me = obj.data
    else:
        import bpy
        dg = bpy.context.evaluated_depsgraph_get() if depsgraph is None else depsgraph
        me = obj.evaluated_get(dg).data
    return len(me.vertices), len(me.polygons), mods
