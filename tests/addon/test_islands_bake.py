"""A mesh of several islands, only one of them deformed, bakes from deformation keyframes;
the islands no deformation reaches stay exactly still."""
import bpy
import numpy as np

from tests.addon.helpers import new_object
from tests.core.fixtures import flat_grid


def test_multi_island_mesh_bakes_and_undeformed_islands_stay_still(ext):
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
    assert len(done.written) >= 2
    _, res = api.bake_object(ob)
    Vf, amp = np.asarray(res.Vf), np.asarray(res.amp)
    first = (Vf[:, 0] < 2.5) & (Vf[:, 1] < 2.5)    # fine vertices of the squashed island
    assert amp[:, first].max() > 0                 # it wrinkles
    assert np.all(amp[:, ~first] == 0)             # the others carry no wave at any frame
    np.testing.assert_array_equal(np.asarray(res.positions)[:, ~first],
                                  np.broadcast_to(Vf[~first], (amp.shape[0],) + Vf[~first].shape))
