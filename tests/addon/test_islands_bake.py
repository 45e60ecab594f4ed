"""Meshes of several islands, some of which no deformation reaches, bake from deformation
keyframes; those islands stay exactly still."""
import bpy
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from bench import scenes_animated as scenes
from tests.addon.helpers import new_object
from tests.core.fixtures import flat_grid


def _fine_islands(Ff, nf):
    E = np.concatenate([Ff[:, [0, 1]], Ff[:, [1, 2]], Ff[:, [2, 0]]])
    G = sp.coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(nf, nf))
    return connected_components(G, directed=False)[1]


def _check_still_islands(ext, ob, done, res):
    """Fine islands whose base island has a = 0 at every keyframe do not move at any frame;
    the others wrinkle. Returns the number of still fine islands."""
    api = ext.cwf_addon.api
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    comp = mesh.components
    wave = np.zeros(comp.max() + 1, dtype=bool)
    for f in done.written:
        c = api.get_keyframe(ob, api.find_keyframe(ob, f))
        wave[comp[c.amp > 0]] = True
    Vf, amp, X = np.asarray(res.Vf), np.asarray(res.amp), np.asarray(res.positions)
    lab = _fine_islands(np.asarray(res.Ff), Vf.shape[0])
    # the base island of each fine island: that of the base vertex nearest its first vertex
    first = np.unique(lab, return_index=True)[1]
    near = np.argmin(((Vf[first, None] - mesh.V[None]) ** 2).sum(-1), axis=1)
    still = ~wave[comp[near]][lab]                            # (nf,) fine vertices held
    assert still.any() and (~still).any()
    assert np.all(amp[:, still] == 0)
    np.testing.assert_array_equal(X[:, still], np.broadcast_to(X[0, still], X[:, still].shape))
    assert amp[:, ~still].max() > 0
    return int(np.unique(lab[still]).size)


def test_text_and_primitives_with_still_islands_bake(ext):
    """Before: SuperLU stopped the bake ("Factor is exactly singular") on the first frame
    block: the still islands had no kinetic term, their blocks a null phase turn."""
    ob, _ = scenes.islands(bpy, text="I", primitives=6, subdivide=1)
    api = ext.cwf_addon.api
    done = api.keyframes_from_deformation(ob)
    _, res = api.bake_object(ob)
    assert _check_still_islands(ext, ob, done, res) >= 3


def test_grid_islands_one_squashed_bake(ext):
    V, F = flat_grid(8, size=2.0)
    n = V.shape[0]
    shifts = ([0.0, 0, 0], [3.0, 0, 0], [0.0, 3.0, 0])
    V0 = np.concatenate([V + s for s in shifts])
    F0 = np.concatenate([F + i * n for i in range(len(shifts))])
    ob = new_object(ext, V0, F0, "Islands")
    target = V0.copy()
    target[:n, 0] *= 0.85                          # only the first island is squashed
    ob.shape_key_add(name="Basis")
    kb = ob.shape_key_add(name="Squash")
    kb.data.foreach_set("co", target.astype(np.float32).ravel())
    kb.value = 0.0
    kb.keyframe_insert("value", frame=1)
    kb.value = 1.0
    kb.keyframe_insert("value", frame=11)
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, 11
    api = ext.cwf_addon.api
    done = api.keyframes_from_deformation(ob, 1, 11, 5, 0.25)
    _, res = api.bake_object(ob)
    assert _check_still_islands(ext, ob, done, res) == 2
