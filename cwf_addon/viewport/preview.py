"""Live preview: the current keyframe upsampled (CWF Loop) and displaced on a preview object.

The preview object ``<name>_cwf_preview`` holds the fine mesh of
``core.subdivision.Upsampler(mesh, levels)`` (cached in :mod:`cwf_addon.bake.cache`, so only the
first build is expensive); an update writes its positions ``V_f + s·Re(z_f)·N_f`` with one
``foreach_set`` — the same formula as the bake (s = ``displacement_scale``).

With several layers the preview shows the sum of the baked layers (not muted; the soloed
ones while any is), each layer's own active keyframe. Which keyframe is shown
(:func:`preview_cwf`): the active keyframe of the list, exactly as the
bake will use it: an ``EDIT`` keyframe is recomputed from its base with its recorded edit
values (keyed region values at its frame; :func:`cwf_addon.authoring.keyframes.keyframe_edit_values`),
so editing them in the Keyframes panel shows the edit; a designed or imported one shows its stored
arrays (source edits re-design the active designed keyframe first,
:func:`cwf_addon.authoring.keyframes.follow_sources`). With no keyframe, the sources' design is shown.
Updates are driven by the operators that change sources, regions or keyframes and, in the
UI, by a depsgraph handler (see :mod:`cwf_addon.data.ui_state`).
"""
from __future__ import annotations

import time

import numpy as np

from ... import core
from ...core.displace import displace, layer_heights
from ..bake import safety

SUFFIX = "_cwf_preview"
_last = {"seconds": None, "build_seconds": None}


def preview_name(obj):
    return f"{obj.name}{SUFFIX}"


def is_preview(obj):
    return obj is not None and obj.name.endswith(SUFFIX)


def find_preview(obj):
    import bpy
    return bpy.data.objects.get(preview_name(obj))


def preview_cwf(obj, mesh, live=True, layer=None):
    """The CWF the preview shows of ``layer`` (default the active one; see module doc);
    CWFError if there is nothing to show."""
    from ..authoring import keyframes
    from ..data import storage
    s = obj.cwf.layer if layer is None else layer
    kfs = s.keyframes
    if not len(kfs):
        if live and len(s.sources):
            return keyframes.design_keyframe(obj, mesh, s)
        raise core.CWFError(f"object '{obj.name}': nothing to preview (add a keyframe or a "
                             "source)")
    item = kfs[min(max(s.active_keyframe, 0), len(kfs) - 1)]
    if live and item.kind == 'EDIT' and len(s.regions):
        base = keyframes.base_before(obj, item.frame, mesh, s)
        return keyframes.edit_keyframe(obj, mesh, base, item.frame,
                                       values=keyframes.keyframe_edit_values(obj, item, layer=s),
                                       layer=s)
    return storage.get_keyframe_arrays(obj, item, mesh=mesh)


def _layer_values(obj, layer, mesh):
    """(displacement scale, Profile at the current frame) of ``layer``
    (:func:`cwf_addon.bake.spec.read_layer`)."""
    import bpy
    from ..bake import spec
    ls = spec.read_layer(obj, layer, mesh, [bpy.context.scene.frame_current], keyframes=False)
    return ls.scale, ls.profiles[0]


def _layer_cwfs(obj, mesh):
    """[(CWF, Profile, displacement scale, Follow Layer Below)] of every baked layer the
    preview shows
    (:func:`preview_cwf` of each; a layer with nothing to show is left out). CWFError when
    no layer has anything."""
    from ..data import layers
    if len(obj.cwf.layers) <= 1:
        scale, prof = _layer_values(obj, obj.cwf.layer, mesh)
        return [(preview_cwf(obj, mesh), prof, scale, False)]
    out, first_err = [], None
    for layer in layers.baked(obj):
        try:
            scale, prof = _layer_values(obj, layer, mesh)
            out.append((preview_cwf(obj, mesh, layer=layer), prof, scale,
                        bool(getattr(layer, "follow_below", False))))
        except core.TopologyMismatchError:
            raise
        except core.CWFError as err:
            first_err = first_err or err
    if not out:
        raise first_err or core.CWFError(f"object '{obj.name}': nothing to preview")
    return out


def _upsampled(up, cwf):
    return up(cwf.omega, cwf.amp, cwf.z)


def ensure_object(obj, up):
    """The preview object with the upsampler's fine topology (re-created if it differs)."""
    import bpy
    from ..mesh import bridge
    name = preview_name(obj)
    ob = bpy.data.objects.get(name)
    nf, mf = up.V.shape[0], up.F.shape[0]
    if ob is not None and (ob.type != 'MESH' or len(ob.data.vertices) != nf
                           or len(ob.data.polygons) != mf):
        remove_preview(obj)
        ob = None
    if ob is None:
        me = bridge.new_mesh(name, np.asarray(up.V), np.asarray(up.F))
        ob = bpy.data.objects.new(name, me)
        for col in (obj.users_collection or (bpy.context.scene.collection,)):
            col.objects.link(ob)
        ob.hide_select = True
        ob.hide_render = True               # a viewport aid; the bake makes the real object
    ob.matrix_world = obj.matrix_world
    return ob


def checked_levels(obj, mesh):
    """The object's Levels for a preview or scrub frame of ``mesh``: checked
    (:func:`cwf_addon.bake.checks.check_levels`) and within the memory budget
    (:func:`cwf_addon.bake.cost.estimate_preview`), before any upsampler is built."""
    from ..bake import checks, cost
    levels = checks.check_levels(obj.cwf.levels, f"preview of '{obj.name}'")
    cost.check(cost.estimate_preview(mesh.n_vertices, levels), cost.max_memory(),
               f"preview of '{obj.name}'")
    return levels


def update_preview(obj, cwf=None, mesh=None):
    """Compute and write the preview of ``obj``; returns the preview object.

    Reads and computes everything first; the preview object is only touched afterwards."""
    from ..bake import cache
    from ..data import profile
    from ..mesh import bridge
    t0 = time.perf_counter()
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    levels = checked_levels(obj, mesh)
    if cwf is not None:
        scale, prof = _layer_values(obj, obj.cwf.layer, mesh)
        shown = [(cwf, prof, scale, False)]
    else:
        shown = _layer_cwfs(obj, mesh)
    tb = time.perf_counter()
    up = cache.upsampler(mesh, levels)
    tb = time.perf_counter() - tb
    H, below, warn = None, None, None
    for c, prof, scale, follow in shown:
        r = _upsampled(up, c)
        h = layer_heights(r.z, prof, scale)
        if follow and below is not None:     # Follow Layer Below (this frame's largest)
            h = h * safety.relative(below)
        H = h if H is None else H + h        # Σ_l s_l·a_l·P_l(φ_l), in layer order
        below = r.amp
        warn = warn or profile.resolution_message(prof, r)
    H = safety.limited(mesh, up, up.V, up.N, H, bool(obj.cwf.limit_foldover))
    X = displace(up.V, up.N, H).astype(np.float32)   # the bake's rule
    profile.remember_warning(obj.name, warn)
    ob = ensure_object(obj, up)
    ob.data.vertices.foreach_set("co", X.ravel())
    ob.data.update()
    _last["seconds"] = time.perf_counter() - t0
    _last["build_seconds"] = tb
    return ob


def remove_preview(obj):
    import bpy
    ob = find_preview(obj)
    if ob is not None:
        me = ob.data
        bpy.data.objects.remove(ob)
        if me is not None and me.users == 0:
            bpy.data.meshes.remove(me)


def set_preview(obj, show):
    """Turn the preview on (build/update it) or off (remove it)."""
    if show:
        ob = update_preview(obj)
        obj.cwf.show_preview = True
        return ob
    remove_preview(obj)
    obj.cwf.show_preview = False
    return None


def refresh(obj):
    """Update the preview if it is shown; errors are returned as a string (never raised), so
    operators that changed a source or region still succeed. Returns None or the message."""
    if obj is None or not getattr(obj.cwf, "show_preview", False):
        return None
    try:
        update_preview(obj)
    except core.CWFError as err:
        return str(err)
    return None


def last_update_seconds():
    """Wall time of the last :func:`update_preview` (s) and of its upsampler fetch/build."""
    return _last["seconds"], _last["build_seconds"]
