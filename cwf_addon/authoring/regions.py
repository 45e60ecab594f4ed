"""Edit regions (paper §6.2): vertex groups, region items and their animated parameters.

A region item (``obj.cwf.regions[i]``, :class:`~cwf_addon.data.props.CWFRegion`) names a vertex
group; vertices with weight ≥ ``threshold`` are in the region and get their weight's share of
the edit (weights are strengths), ``interface_width`` face rings around it blend
(``core.regions.region_from_weights``). Weights are read on the wrinkle mesh (through the
modifiers); the group itself lives on the base mesh. Its edit parameters
(:data:`~cwf_addon.authoring.planners.EDIT_PARAMS`: rotate angle in radians, frequency scale,
amplitude scale) can be animated; :func:`region_values_at` evaluates them at a frame.
"""
from __future__ import annotations

import math

import numpy as np

from ... import core
from ..mesh import bridge
from ..bake import fcurves
from ..data import storage
from ..data.layers import check_index
from .planners import EDIT_PARAMS, parse_region_param_path, region_edit_args, region_param_path


# ---------------------------------------------------------------- vertex groups
def region_of(obj, region, mesh):
    """The ``core.regions.Region`` of one region item on the wrinkle mesh ``mesh``: its
    vertex group's weights (carried through the modifiers) as strengths, ``threshold`` and
    ``interface_width``."""
    if not region.vertex_group:
        raise core.CWFError(f"region '{region.name}': no vertex group chosen")
    return _group_region(obj, region.vertex_group, region.threshold, region.interface_width,
                         mesh)


def _group_region(obj, vertex_group, threshold, interface_width, mesh):
    w = np.clip(bridge.vertex_group_weights(obj, vertex_group, mesh), 0.0, 1.0)
    try:
        return core.regions.region_from_weights(mesh, w, threshold, interface_width)
    except core.CWFError as err:
        text = str(err)
        text = text[len("weights: "):] if text.startswith("weights: ") else text
        raise core.CWFError(f"region '{vertex_group}': {text}") from None


def create_region_group(obj, name, faces=None, seed_face=-1, seed_rings=7, mesh=None):
    """Create (or replace) vertex group ``name`` with weight 1 on the vertices of

    * ``faces``: polygon indices of the base mesh (the Edit Mode selection), or
    * polygon ``seed_face`` of the base mesh grown ``seed_rings`` face rings (A §3.1).

    The group is on the base mesh's vertices (modifiers carry it to the wrinkle mesh).
    ``mesh`` is unused (kept for callers). Returns the vertex group."""
    start, total, cv = bridge.mesh_corners(obj.data)
    n_poly = start.size
    if faces is not None:
        faces = np.asarray(list(faces), dtype=np.int64)
        bad = faces[(faces < 0) | (faces >= n_poly)]
        if bad.size:
            raise core.CWFError(f"faces: polygon {bad[0]} out of range for {n_poly} polygons")
        if faces.size == 0:
            raise core.CWFError("faces: no face selected")
        verts = cv[np.repeat(start[faces], total[faces])
                   + np.arange(int(total[faces].sum()))
                   - np.repeat(np.cumsum(total[faces]) - total[faces], total[faces])]
    else:
        if not 0 <= seed_face < n_poly:
            raise core.CWFError(f"seed_face: polygon {seed_face} out of range for "
                                 f"{n_poly} polygons")
        base, tri_poly = bridge.base_trimesh(obj)
        sel = core.regions.grow_faces(base, np.isin(tri_poly, [seed_face]), seed_rings)
        verts = base.F[sel].ravel()
    w = np.zeros(len(obj.data.vertices))
    w[verts] = 1.0
    return bridge.set_vertex_group(obj, name, w)


# ---------------------------------------------------------------- region items
def add_region(obj, vertex_group, operation='ROTATE', rotate_angle=math.pi / 2,
               frequency_scale=1.0, amplitude_scale=1.0, interface_width=3, threshold=0.5,
               coupled=False, mesh=None, layer=None):
    """Append a region for an existing vertex group; returns its index.

    Refused (nothing added) when the group has no face whose corners all have a weight
    >= ``threshold`` on the wrinkle mesh (an empty region). The weights are strengths: a
    vertex of weight w gets w of the edit (``core.regions.region_from_weights``).

    Parameters
    ----------
    vertex_group : str          name of a vertex group of ``obj``
    operation : 'ROTATE' | 'ENLARGE' | 'NONE'
    rotate_angle : float        radians, counter-clockwise about the normal ('ROTATE')
    frequency_scale : float     factor on the frequency ('ENLARGE')
    amplitude_scale : float     factor on the amplitude (always applied)
    interface_width : int       blend zone, face rings
    threshold : float           weight from which a vertex is in the region
    coupled : bool              divide the amplitude by the frequency scale
    layer : CWFLayer or None    the layer that gets the region (None: the active one)
    """
    s = storage.layer_of(obj, layer)
    if obj.vertex_groups.get(vertex_group) is None:
        raise core.CWFError(f"vertex_group: object '{obj.name}' has no vertex group "
                             f"'{vertex_group}'")
    region_edit_args(operation, rotate_angle, frequency_scale, amplitude_scale, coupled)
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    _group_region(obj, vertex_group, threshold, interface_width, mesh)
    r = s.regions.add()
    r.name = vertex_group
    r.vertex_group = vertex_group
    r.operation = operation
    r.rotate_angle = rotate_angle
    r.frequency_scale = frequency_scale
    r.amplitude_scale = amplitude_scale
    r.interface_width = interface_width
    r.threshold = threshold
    r.amp_omega_coupling = bool(coupled)
    s.active_region = len(s.regions) - 1
    return s.active_region


def remove_region(obj, index, layer=None):
    """Remove region ``index`` (its vertex group stays) and keep the F-curves of the edit
    parameters pointing at the right regions: the removed region's curves are deleted, the
    later regions' curves are renumbered."""
    s = storage.layer_of(obj, layer)
    check_index(s.regions, index, "region")
    li = storage.layer_index(s)
    for curves, fc in fcurves.id_fcurve_owners(obj):
        key = parse_region_param_path(fc.data_path, li)
        if key is None:
            continue
        j, prop = key
        if j == index:
            curves.remove(fc)
        elif j > index:
            fc.data_path = region_param_path(j - 1, prop, li)
    s.regions.remove(index)
    s.active_region = min(s.active_region, max(len(s.regions) - 1, 0))


# ---------------------------------------------------------------- animated edit parameters
def edit_param_fcurves(obj, layer=None):
    """{(region index, parameter): F-curve} of the animated region edit parameters of
    ``layer`` (default the active one; curves of removed regions are ignored)."""
    s = storage.layer_of(obj, layer)
    n, li = len(s.regions), storage.layer_index(s)
    out = {}
    for _, fc in fcurves.id_fcurve_owners(obj):
        key = parse_region_param_path(fc.data_path, li)
        if key is not None and key[0] < n:
            out[key] = fc
    return out


def param_key_frames(obj, layer=None):
    """Sorted frames (int, rounded) of every key on a region edit parameter of ``layer``."""
    frames = set()
    for fc in edit_param_fcurves(obj, layer).values():
        frames.update(int(round(k.co[0])) for k in fc.keyframe_points)
    return sorted(frames)


def region_values_at(obj, frame=None, curves=None, layer=None):
    """[{param: float}] per region: the F-curve's value at ``frame`` where the parameter is
    animated, else the property (always the property when ``frame`` is None).

    ``curves`` is :func:`edit_param_fcurves` (read here when None)."""
    s = storage.layer_of(obj, layer)
    if frame is None:
        curves = {}
    elif curves is None:
        curves = edit_param_fcurves(obj, s)
    out = []
    for i, r in enumerate(s.regions):
        vals = {}
        for p in EDIT_PARAMS:
            fc = curves.get((i, p))
            vals[p] = float(fc.evaluate(float(frame))) if fc is not None else float(getattr(r, p))
        out.append(vals)
    return out


def region_parameters(obj, index, frame=None, layer=None):
    """{rotate_angle (radians), frequency_scale, amplitude_scale} of region ``index`` at
    ``frame`` (:func:`region_values_at`)."""
    s = storage.layer_of(obj, layer)
    check_index(s.regions, index, "region")
    return region_values_at(obj, frame, layer=s)[index]


def region_edits(obj, mesh, frame, curves=None, values=None, layer=None):
    """``core.edit.RegionEdit`` list of all regions with their parameters at ``frame``
    (or ``values``, [{param: float}] per region, e.g. those recorded on an Edit keyframe)."""
    s = storage.layer_of(obj, layer)
    if not len(s.regions):
        raise core.CWFError(f"object '{obj.name}': an edit keyframe needs at least one region")
    values = region_values_at(obj, frame, curves, s) if values is None else values
    out = []
    for r, vals in zip(s.regions, values):
        args = region_edit_args(r.operation, coupled=r.amp_omega_coupling,
                                **{p: vals[p] for p in EDIT_PARAMS})
        out.append(core.edit.RegionEdit(region=region_of(obj, r, mesh), **args))
    return out


def edit_region_labels(obj, mesh=None, layer=None):
    """``core.regions.RegionLabels`` of all the regions of ``layer`` (selected / interface /
    fixed faces), or None without regions: the ``region`` argument of the interpolation
    (active set and kinetic weight, A §2.6–2.7)."""
    s = storage.layer_of(obj, layer)
    if not len(s.regions):
        return None
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    return core.regions.labels_from_regions(mesh, [region_of(obj, r, mesh) for r in s.regions])
