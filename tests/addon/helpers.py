"""The helpers of the add-on tests (bpy needed): test objects, fields, operator context.

Fixtures are in conftest.py; mesh data comes from :mod:`tests.core.fixtures`.
"""
import contextlib

import numpy as np

from tests.core.fixtures import flat_grid, icosphere  # noqa: F401


# ---------------------------------------------------------------- objects and fields
def new_object(ext, V, F, name="Base"):
    """A mesh object from (n, 3) positions and (m, 3) triangles, linked to the scene."""
    import bpy
    me = ext.cwf_addon.mesh.bridge.new_mesh(name, V, F)
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def sphere_object(ext, level=1, name="Base"):
    """(object, its TriMesh) of a unit icosphere subdivided ``level`` times."""
    ob = new_object(ext, *icosphere(level), name=name)
    return ob, ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)


def grid_object(ext, n=8, size=1.0, name="Grid"):
    """A flat ``n`` × ``n`` grid object of side ``size`` (z = 0)."""
    return new_object(ext, *flat_grid(n, size), name=name)


def plane_wave(ext, mesh, k, amp=0.01, phase0=0.0):
    """CWF of the plane wave exp(i k·x) with constant amplitude on ``mesh``."""
    V, E = mesh.V, mesh.E
    k = np.asarray(k, dtype=np.float64)
    omega = (V[E[:, 1]] - V[E[:, 0]]) @ k
    z = np.exp(1j * (V @ k + phase0))
    return ext.core.cwf.CWF(omega, np.full(mesh.n_vertices, float(amp)), z)


def positions(ob):
    """(n, 3) float32 vertex positions of a mesh object."""
    n = len(ob.data.vertices)
    buf = np.empty(3 * n, dtype=np.float32)
    ob.data.vertices.foreach_get("co", buf)
    return buf.reshape(n, 3)


def painted_group(ob, name, weight=1.0):
    """Vertex group ``name`` with ``weight`` on the base vertices of x below the middle of
    the object's x range (half of the mesh: a region that is not empty)."""
    P = positions(ob)
    mid = 0.5 * (P[:, 0].min() + P[:, 0].max())
    vg = ob.vertex_groups.new(name=name)
    vg.add(np.flatnonzero(P[:, 0] <= mid).tolist(), float(weight), 'REPLACE')
    return vg


# ---------------------------------------------------------------- operators
@contextlib.contextmanager
def ctx(ob):
    """Operator context: the first window, its 3D view area and ``ob`` active (undo needs
    a window and an area; the bpy module has a window after read_homefile)."""
    import bpy
    bpy.context.view_layer.objects.active = ob
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == 'VIEW_3D')
    region = next(r for r in area.regions if r.type == 'WINDOW')
    with bpy.context.temp_override(window=win, screen=win.screen, area=area, region=region,
                                   object=ob, active_object=ob, selected_objects=[ob]):
        yield


def designed(ext, ob, frame=1, wavelength=0.25, location=(0.5, 0.5, 0.0), direction=(1, 0, 0),
             radius=5.0):
    """A source plus a designed keyframe at ``frame`` through the operators."""
    import bpy
    with ctx(ob):
        bpy.ops.cwf.source_add(location=location, direction=direction, wavelength=wavelength,
                               amplitude=0.01, radius=radius)
        bpy.ops.cwf.keyframe_add(frame=frame, kind='DESIGNED')


# ---------------------------------------------------------------- state
def markers(scene=None):
    """Sorted (name, frame) of the scene's timeline markers."""
    import bpy
    scene = bpy.context.scene if scene is None else scene
    return sorted((m.name, m.frame) for m in scene.timeline_markers)


def keys(ob):
    """(frame, kind) of the object's keyframe list, in list order."""
    return [(k.frame, k.kind) for k in ob.cwf.keyframes]


def data_snapshot():
    """Names of every datablock that a bake could create, plus each mesh's shape keys."""
    import bpy
    snap = {}
    for coll in ("objects", "meshes", "actions", "shape_keys", "collections", "materials"):
        snap[coll] = sorted(x.name for x in getattr(bpy.data, coll))
    snap["links"] = sorted((c.name, o.name) for c in bpy.data.collections for o in c.objects)
    snap["scene_links"] = sorted(o.name for o in bpy.context.scene.collection.objects)
    snap["frame"] = (bpy.context.scene.frame_current, bpy.context.scene.frame_subframe)
    snap["results"] = sorted((o.name, o.cwf.result.name if o.cwf.result else "")
                             for o in bpy.data.objects)
    return snap
