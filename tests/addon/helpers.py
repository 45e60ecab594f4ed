"""Small helpers for the add-on tests (bpy needed)."""
import numpy as np

from tests.core.fixtures import flat_grid, icosphere  # noqa: F401


def new_object(ext, V, F, name="Base"):
    import bpy
    me = ext.cwf_addon.bridge.new_mesh(name, V, F)
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def plane_wave(ext, mesh, k, amp=0.01, phase0=0.0):
    """CWF of the plane wave exp(i k·x) with constant amplitude on ``mesh``."""
    V, E = mesh.V, mesh.E
    k = np.asarray(k, dtype=np.float64)
    omega = (V[E[:, 1]] - V[E[:, 0]]) @ k
    z = np.exp(1j * (V @ k + phase0))
    return ext.core.cwf.CWF(omega, np.full(mesh.n_vertices, float(amp)), z)


def sphere_object(ext, level=1, name="Base"):
    V, F = icosphere(level)
    ob = new_object(ext, V, F, name)
    return ob, ext.cwf_addon.bridge.mesh_to_trimesh(ob)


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
