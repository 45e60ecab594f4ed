"""Regions: vertex groups → core regions, group-creation operators, edit keyframes."""
import math

import bpy
import numpy as np
import pytest

from tests.addon.helpers import ctx, designed, grid_object, keys
from tests.addon.helpers import new_object


def _weights(ext, ob, name):
    return ext.cwf_addon.mesh.bridge.vertex_group_weights(ob, name)


def test_painted_weights_reach_the_core_region(ext):
    ob = grid_object(ext, n=10)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    rng = np.random.default_rng(4)
    x, y = mesh.V[:, 0], mesh.V[:, 1]
    w = np.clip(1.2 - 4 * np.hypot(x - 0.5, y - 0.5), 0, 1)          # a soft painted blob
    w = np.round(w + 0.05 * rng.uniform(-1, 1, w.size), 3).clip(0, 1)
    ext.cwf_addon.mesh.bridge.set_vertex_group(ob, "Paint", w)
    with ctx(ob):
        bpy.ops.cwf.region_add(vertex_group="Paint", interface_width=2, threshold=0.6)
    r = ob.cwf.regions[0]
    assert (r.vertex_group, r.interface_width, r.threshold) == ("Paint", 2, pytest.approx(0.6))
    got = ext.cwf_addon.authoring.regions.region_of(ob, r, mesh)
    w32 = _weights(ext, ob, "Paint")
    np.testing.assert_allclose(w32, w, atol=1e-7)                 # Blender stores float32
    want = ext.core.regions.region_from_weights(mesh, w32, r.threshold, 2)
    assert got.selected.any() and got.interface.any()
    np.testing.assert_array_equal(got.selected, want.selected)
    np.testing.assert_array_equal(got.interface, want.interface)
    # rule: a face is selected iff all three corners are painted (weight >= threshold)
    np.testing.assert_array_equal(got.selected, np.all(w32[mesh.F] >= r.threshold, axis=1))


def test_group_from_seed_follows_the_reference_rule(ext):
    ob = grid_object(ext, n=10)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    with ctx(ob):
        bpy.ops.cwf.region_group_from_seed(name="Seed", seed_face=57, rings=3)
    sel = ext.core.regions.grow_faces(mesh, np.array([57]), 3)
    want = np.zeros(mesh.n_vertices)
    want[mesh.F[sel].ravel()] = 1.0
    np.testing.assert_array_equal(_weights(ext, ob, "Seed"), want)
    assert len(ob.cwf.regions) == 0                        # scripts add regions explicitly
    with ctx(ob):                                          # the panel's button adds one
        bpy.ops.cwf.region_group_from_seed(name="Seed", seed_face=57, rings=2, add_region=True)
        bpy.ops.cwf.region_group_from_seed(name="Seed", seed_face=57, rings=3, add_region=True)
    assert [r.vertex_group for r in ob.cwf.regions] == ["Seed"]


def test_group_from_selected_quads(ext):
    V = np.array([[x, y, 0.0] for y in range(4) for x in range(4)])
    quads = [(4 * j + i, 4 * j + i + 1, 4 * j + i + 5, 4 * j + i + 4)
             for j in range(3) for i in range(3)]
    me = bpy.data.meshes.new("Quads")
    me.from_pydata(V.tolist(), [], quads)
    ob = bpy.data.objects.new("Quads", me)
    bpy.context.scene.collection.objects.link(ob)
    for p in me.polygons:
        p.select = p.index in (0, 4)
    with ctx(ob):
        bpy.ops.cwf.region_group_from_selection(name="Sel")
    want = np.zeros(16)
    want[list(quads[0]) + list(quads[4])] = 1.0
    np.testing.assert_array_equal(_weights(ext, ob, "Sel"), want)
    # in edit mode the edit-mesh selection counts, and edit mode is restored afterwards
    import bmesh
    with ctx(ob):
        bpy.ops.object.mode_set(mode='EDIT')
        bm = bmesh.from_edit_mesh(me)
        bm.faces.ensure_lookup_table()
        for f in bm.faces:
            f.select_set(f.index == 8)
        bpy.ops.cwf.region_group_from_selection(name="EditSel")
        assert ob.mode == 'EDIT'
        bpy.ops.object.mode_set(mode='OBJECT')
    want = np.zeros(16)
    want[list(quads[8])] = 1.0
    np.testing.assert_array_equal(_weights(ext, ob, "EditSel"), want)
    for p in me.polygons:
        p.select = False
    with ctx(ob), pytest.raises(RuntimeError, match="faces: no face selected"):
        bpy.ops.cwf.region_group_from_selection(name="Empty")
    assert ob.vertex_groups.get("Empty") is None


def test_edit_keyframe_equals_the_core_edit(ext):
    ob = grid_object(ext, n=12)
    designed(ext, ob, frame=1, wavelength=0.2, radius=5.0)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    with ctx(ob):
        bpy.ops.cwf.region_group_from_seed(name="R", seed_face=140, rings=3)
        bpy.ops.cwf.region_add(vertex_group="R", operation='ROTATE',
                               rotate_angle=math.radians(90), interface_width=2)
        bpy.ops.cwf.keyframe_add(frame=30, kind='EDIT')
    assert keys(ob) == [(1, 'DESIGNED'), (30, 'EDIT')]
    st = ext.cwf_addon.data.storage
    base, got = st.get_keyframe_arrays(ob, 0), st.get_keyframe_arrays(ob, 1)
    w = _weights(ext, ob, "R")
    region = ext.core.regions.region_from_weights(mesh, w, 0.5, 2)
    deg = math.degrees(ob.cwf.regions[0].rotate_angle)          # 90° stored as float32
    assert deg == pytest.approx(90.0, abs=1e-5)
    want = ext.core.edit.edit_keyframe(mesh, base.omega, base.amp, base.z,
                                       [ext.core.edit.RegionEdit(region=region, rotate_deg=deg)])
    np.testing.assert_array_equal(got.omega, want.omega)
    np.testing.assert_array_equal(got.amp, want.amp)
    np.testing.assert_allclose(got.z, want.z, atol=1e-12)
    # inside the region the wave direction turned by +90° about the normal (+z)
    fv0 = ext.core.cwf.face_vectors(mesh, base.omega)[region.selected]
    fv1 = ext.core.cwf.face_vectors(mesh, got.omega)[region.selected]
    ang = np.degrees(np.arctan2(fv0[:, 0] * fv1[:, 1] - fv0[:, 1] * fv1[:, 0],
                                np.einsum("ij,ij->i", fv0, fv1)))
    np.testing.assert_allclose(ang, 90.0, atol=2.0)          # corner averaging near the rim
    np.testing.assert_allclose(np.linalg.norm(fv1, axis=1), np.linalg.norm(fv0, axis=1),
                               rtol=0.02)


def test_region_errors(ext):
    ob = grid_object(ext)
    with ctx(ob), pytest.raises(RuntimeError, match="no vertex group 'Missing'"):
        bpy.ops.cwf.region_add(vertex_group="Missing")
    with ctx(ob), pytest.raises(RuntimeError, match="seed_face: polygon 500 out of range"):
        bpy.ops.cwf.region_group_from_seed(name="X", seed_face=500)
    with ctx(ob), pytest.raises(RuntimeError, match="region 0 out of range"):
        bpy.ops.cwf.region_remove(index=0)
    assert len(ob.cwf.regions) == 0 and len(ob.vertex_groups) == 0


def test_edit_region_labels_for_the_interpolation(ext):
    ob = grid_object(ext, n=10)
    auth = ext.cwf_addon.authoring.regions
    assert auth.edit_region_labels(ob) is None
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    auth.create_region_group(ob, "A", seed_face=20, seed_rings=1)
    auth.create_region_group(ob, "B", seed_face=170, seed_rings=1)
    auth.add_region(ob, "A", interface_width=1)
    auth.add_region(ob, "B", interface_width=2)
    got = auth.edit_region_labels(ob)
    regs = [ext.core.regions.region_from_weights(mesh, _weights(ext, ob, n), 0.5, w)
            for n, w in (("A", 1), ("B", 2))]
    want = ext.core.regions.labels_from_regions(mesh, regs)
    np.testing.assert_array_equal(got.face_labels, want.face_labels)
    assert got.has_selection and got.V_int.dtype == bool
