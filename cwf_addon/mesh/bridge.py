"""Blender mesh data <-> numpy arrays (STYLE.md 2.8). The only module that reads geometry.

Conversions use ``foreach_get``/``foreach_set`` on preallocated arrays: float32 for
Blender's buffers, float64/int64 for the core.

The wrinkle mesh (:func:`wrinkle_mesh`) is the mesh the artist sees: the base as its
modifier stack makes it (the stack: :mod:`cwf_addon.mesh.modifiers`), without the deforming
modifiers (armature, lattice, shape keys …, sampled per frame by :func:`deformed_frames`).
Topology-changing modifiers that do not vary over time (Mirror, Subdivision Surface at its
viewport level, Array, Solidify …) are part of it, with the vertex groups Blender carries
through them (:func:`vertex_group_weights` reads the evaluated mesh). Polygons are
triangulated by :func:`core.polygons.triangulate` (quads along 0–2 unless that makes a
triangle without area, n-gons by ear clipping: never a zero-area triangle out of a valid
polygon, and the same triangles in every Blender version); polygon p's triangles are
consecutive and ``tri_poly[t] = p``. A :class:`core.errors.MeshError` names Blender's
polygon / edge / vertex indices and is remembered for the Select Problem Elements operator
(:func:`last_problem`).
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ... import core
from ...core import polygons
from . import modifiers
from .modifiers import check_time_invariant, evaluated_mesh, rest_evaluation, topology_modifiers


def mesh_positions(mesh):
    """(n, 3) float64 vertex positions of a ``bpy.types.Mesh``."""
    n = len(mesh.vertices)
    buf = np.empty(n * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", buf)
    return buf.reshape(n, 3).astype(np.float64)


def mesh_corners(mesh):
    """(loop_start (p,), loop_total (p,), corner_vertex (L,)) int64 arrays."""
    p, nl = len(mesh.polygons), len(mesh.loops)
    start = np.empty(p, dtype=np.int32)
    total = np.empty(p, dtype=np.int32)
    cv = np.empty(nl, dtype=np.int32)
    mesh.polygons.foreach_get("loop_start", start)
    mesh.polygons.foreach_get("loop_total", total)
    mesh.loops.foreach_get("vertex_index", cv)
    return start.astype(np.int64), total.astype(np.int64), cv.astype(np.int64)


@dataclass(frozen=True)
class WrinkleMesh:
    """The mesh the wrinkles go on (:func:`wrinkle_mesh`).

    mesh : core.TriMesh        validated triangles, object space, scene units
    tri_poly : (m,) int64      polygon of each triangle (in ``polygons`` of the mesh used)
    corner_vertex : (L,) int64 Blender's corner vertices of that mesh (topology check)
    n_polygons : int
    modifiers : tuple of str   names of the topology-changing modifiers applied ('' none)
    """
    mesh: object
    tri_poly: np.ndarray
    corner_vertex: np.ndarray
    n_polygons: int
    modifiers: tuple

    def describe(self):
        """'153 vertices, 128 faces, after modifiers: Mirror, Subdivision' (panel text)."""
        text = f"{self.mesh.n_vertices} vertices, {self.n_polygons} faces"
        return text + (f", after modifiers: {', '.join(self.modifiers)}" if self.modifiers
                       else "")


_INFO = weakref.WeakKeyDictionary()     # TriMesh -> WrinkleMesh (tri_poly without re-reading)
_PROBLEMS = {}                          # object name -> Problem of the last MeshError


@dataclass(frozen=True)
class Problem:
    """The last mesh problem of an object: MeshError ``kind`` ('vertex' | 'edge' |
    'polygon'), ``indices`` (Blender's vertex / polygon indices, or (k, 2) vertex pairs for
    edges), the message, and whether the indices are those of the base mesh (selectable in
    Edit Mode) or of the mesh the modifiers make."""
    kind: str
    indices: np.ndarray
    message: str
    on_base: bool


def last_problem(obj):
    """The :class:`Problem` of the last refused mesh of ``obj``, or None."""
    return _PROBLEMS.get(obj.name)


def _build(obj, me, mods):
    V = mesh_positions(me)
    start, total, cv = mesh_corners(me)
    where = f"object '{obj.name}'" + (f" after modifiers {', '.join(mods)}" if mods else "")
    if start.size == 0:
        raise core.MeshError(f"{where}: has no faces")
    F, tri_poly = polygons.triangulate(V, cv, start, total)
    mesh = core.TriMesh(V, F, face_polygons=tri_poly)
    return WrinkleMesh(mesh, tri_poly, cv, int(start.size), tuple(mods))


def wrinkle_mesh(obj):
    """The :class:`WrinkleMesh` of a mesh object (see the module docstring).

    Raises MeshError naming Blender's elements (remembered for :func:`last_problem`), or
    TopologyMismatchError for a stack whose topology varies over time."""
    if obj.type != 'MESH':
        raise core.CWFError(f"object '{obj.name}': expected a mesh object, got {obj.type}")
    if obj.mode == 'EDIT':
        obj.update_from_editmode()
    mods = topology_modifiers(obj)
    check_time_invariant(obj, mods)
    names = [m.name for m in mods]
    try:
        if not mods:
            wm = _build(obj, obj.data, names)
        else:
            with rest_evaluation(obj), evaluated_mesh(obj) as me:
                wm = _build(obj, me, names)
    except core.MeshError as err:
        raise _refused(obj, err, names) from None
    _PROBLEMS.pop(obj.name, None)
    _INFO[wm.mesh] = wm
    return wm


def _refused(obj, err, mods):
    """Remember the problem and return the error to raise (one line, Blender's indices)."""
    on_base = not mods
    if mods:    # is the base itself at fault? then its elements are what the artist fixes
        try:
            _build(obj, obj.data, [])
        except core.MeshError as base_err:
            err, on_base = base_err, True
    kind = getattr(err, "kind", None)
    idx = getattr(err, "indices", None)
    msg = str(err)
    if not msg.startswith("object '"):
        msg = f"object '{obj.name}'" + ("" if on_base else f" after modifiers "
                                        f"{', '.join(mods)}") + f": {msg}"
    if kind in ("vertex", "edge", "polygon") and idx is not None and len(idx):
        _PROBLEMS[obj.name] = Problem(kind, np.asarray(idx, dtype=np.int64), msg, on_base)
        msg += (" (Select Problem Elements shows them" if on_base else
                " (in the mesh the modifiers make; apply them to see it")
        if kind == "vertex" and "in no face" in msg:
            msg += "; Clean Mesh removes loose and duplicate vertices"
        msg += ")"
    else:
        _PROBLEMS.pop(obj.name, None)
    return core.MeshError(msg, kind=kind, indices=tuple(idx) if idx is not None else ())


def mesh_to_arrays(obj_or_mesh):
    """Geometry of the wrinkle mesh of an object (or of a ``bpy.types.Mesh`` as it is).

    Returns
    -------
    V : (n, 3) float64   vertex positions, object space
    F : (m, 3) int64     triangles (core.polygons.triangulate)
    """
    import bpy
    if isinstance(obj_or_mesh, bpy.types.Object):
        m = wrinkle_mesh(obj_or_mesh).mesh
        return np.array(m.V), np.array(m.F)
    me = obj_or_mesh
    start, total, cv = mesh_corners(me)
    V = mesh_positions(me)
    return V, polygons.triangulate(V, cv, start, total)[0]


def triangle_polygons(obj, mesh=None):
    """(m,) int64: the polygon of each triangle of the wrinkle mesh (``mesh``: the TriMesh
    :func:`mesh_to_trimesh` returned, to skip reading the object again)."""
    wm = _INFO.get(mesh) if mesh is not None else None
    return (wrinkle_mesh(obj) if wm is None else wm).tri_poly


def wrinkle_info(obj, mesh=None):
    """The :class:`WrinkleMesh` of ``mesh`` (a TriMesh from :func:`mesh_to_trimesh`) or of
    the object now."""
    wm = _INFO.get(mesh) if mesh is not None else None
    return wrinkle_mesh(obj) if wm is None else wm


def mesh_to_trimesh(obj_or_mesh):
    """The validated ``core.TriMesh`` of the wrinkle mesh of an object (or of a
    ``bpy.types.Mesh`` as it is); errors name the object and Blender's elements."""
    import bpy
    if isinstance(obj_or_mesh, bpy.types.Object):
        return wrinkle_mesh(obj_or_mesh).mesh
    me = obj_or_mesh
    start, total, cv = mesh_corners(me)
    if start.size == 0:
        raise core.CWFError(f"mesh '{me.name}': has no faces")
    V = mesh_positions(me)
    try:
        F, tri_poly = polygons.triangulate(V, cv, start, total)
        return core.TriMesh(V, F, face_polygons=tri_poly)
    except core.CWFError as err:
        raise type(err)(f"mesh '{me.name}': {err}") from None


def base_trimesh(obj):
    """(TriMesh, tri_poly) of the base mesh ``obj.data`` as it is (no modifiers): for
    work in the polygons the artist edits (region groups from a seed face)."""
    me = obj.data
    start, total, cv = mesh_corners(me)
    V = mesh_positions(me)
    try:
        if start.size == 0:
            raise core.MeshError("has no faces")
        F, tri_poly = polygons.triangulate(V, cv, start, total)
        return core.TriMesh(V, F, face_polygons=tri_poly), tri_poly
    except core.MeshError as err:
        raise _refused(obj, err, []) from None


def evaluated_positions(obj, depsgraph, corner_vertex=None):
    """(n, 3) float64 positions of the evaluated (deformed) mesh at the depsgraph's frame.

    Raises TopologyMismatchError when the evaluated corners differ from ``corner_vertex``
    (the wrinkle mesh's, default: the base mesh's)."""
    if corner_vertex is None:
        corner_vertex = mesh_corners(obj.data)[2]
    with evaluated_mesh(obj, depsgraph) as me:
        cv = np.empty(len(me.loops), dtype=np.int32)
        me.loops.foreach_get("vertex_index", cv)
        if cv.size != corner_vertex.size or not np.array_equal(cv, corner_vertex):
            raise core.TopologyMismatchError(
                f"object '{obj.name}': its modifiers change the mesh "
                f"({corner_vertex.size} -> {cv.size} corners)")
        return mesh_positions(me)


def deformed_frames(obj, scene, frames, wm):
    """(k, n, 3) float64 evaluated positions of the wrinkle mesh ``wm`` at each frame (the
    whole stack: deforming and topology modifiers), or None when nothing moves; the current
    frame is restored. A frame whose mesh differs from ``wm`` is refused naming the modifier
    that changes it."""
    import bpy
    cur, sub = scene.frame_current, scene.frame_subframe
    out = np.empty((len(frames),) + wm.mesh.V.shape)
    try:
        for i, f in enumerate(frames):
            scene.frame_set(int(f))
            dg = bpy.context.evaluated_depsgraph_get()
            try:
                out[i] = evaluated_positions(obj, dg, wm.corner_vertex)
            except core.TopologyMismatchError:
                raise core.TopologyMismatchError(
                    f"object '{obj.name}': at frame {int(f)} {modifiers.blame(obj)}; wrinkles "
                    "need a mesh that keeps its topology: apply or disable it") from None
    finally:
        scene.frame_set(cur, subframe=sub)
    if np.all(out == out[:1]) and np.array_equal(out[0], wm.mesh.V):
        return None  # modifiers present but nothing moves: rest path (bit-identical)
    return out


def vertex_group_weights(obj, name, mesh=None):
    """(n,) float64 weights of vertex group ``name`` on the wrinkle mesh (0 for unassigned
    vertices): read from the evaluated mesh when modifiers make it, so the weights are
    carried through them as Blender carries them. ``mesh``: the wrinkle TriMesh (checks n)."""
    vg = obj.vertex_groups.get(name)
    if vg is None:
        raise core.CWFError(f"object '{obj.name}': no vertex group named '{name}'")
    mods = topology_modifiers(obj)
    if not mods:
        w = _group_weights(obj.data, vg.index)
    else:
        with rest_evaluation(obj), evaluated_mesh(obj) as me:
            w = _group_weights(me, vg.index)
    if mesh is not None and w.size != mesh.n_vertices:
        raise core.TopologyMismatchError(
            f"object '{obj.name}': vertex group '{name}' has {w.size} vertices, the wrinkle "
            f"mesh {mesh.n_vertices}")
    return w


def _group_weights(me, idx):
    # Vertex groups have no foreach API; one pass over the deform layer via vertices.groups.
    w = np.zeros(len(me.vertices), dtype=np.float64)
    for v in me.vertices:
        for g in v.groups:
            if g.group == idx:
                w[v.index] = g.weight
                break
    return w


def set_vertex_group(obj, name, weights):
    """Create (or replace) vertex group ``name`` with (n,) weights; zero weights unassigned."""
    w = np.asarray(weights, dtype=np.float64)
    vg = obj.vertex_groups.get(name)
    if vg is not None:
        obj.vertex_groups.remove(vg)
    vg = obj.vertex_groups.new(name=name)
    for value in np.unique(w[w > 0]):
        vg.add(np.flatnonzero(w == value).tolist(), float(value), 'REPLACE')
    return vg


def new_mesh(name, V, F):
    """A new ``bpy.types.Mesh`` from (n, 3) positions and (m, 3) triangles."""
    import bpy
    V = np.ascontiguousarray(V, dtype=np.float32).reshape(-1, 3)
    F = np.ascontiguousarray(F, dtype=np.int32).reshape(-1, 3)
    me = bpy.data.meshes.new(name)
    me.vertices.add(V.shape[0])
    me.vertices.foreach_set("co", V.ravel())
    me.loops.add(F.size)
    me.loops.foreach_set("vertex_index", F.ravel())
    me.polygons.add(F.shape[0])
    me.polygons.foreach_set("loop_start", np.arange(0, F.size, 3, dtype=np.int32))
    me.update(calc_edges=True)
    me.validate(verbose=False)
    return me


def set_point_attribute(mesh, name, values):
    """Create (or replace) a FLOAT point attribute from (n,) values (stored float32)."""
    values = np.ascontiguousarray(values, dtype=np.float32).ravel()
    old = mesh.attributes.get(name)
    if old is not None:
        mesh.attributes.remove(old)
    attr = mesh.attributes.new(name=name, type='FLOAT', domain='POINT')
    attr.data.foreach_set("value", values)
    return attr


def get_point_attribute(mesh, name):
    """(n,) float64 values of a FLOAT point attribute."""
    attr = mesh.attributes.get(name)
    if attr is None:
        raise core.CWFError(f"mesh '{mesh.name}': no attribute '{name}'")
    buf = np.empty(len(attr.data), dtype=np.float32)
    attr.data.foreach_get("value", buf)
    return buf.astype(np.float64)
