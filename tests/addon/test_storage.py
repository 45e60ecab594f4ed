"""Stored properties survive save -> reload; the topology check refuses changed meshes."""
import math

import numpy as np
import pytest

import bpy

from tests.addon.helpers import (icosphere, new_object, painted_group, plane_wave,  # noqa: E402
                                 sphere_object)


def _reload(path):
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    return bpy.data.objects["Base"]


def test_every_property_survives_save_and_reload(ext, tmp_blend):
    api = ext.cwf_addon.api
    ob, mesh = sphere_object(ext)
    rng = np.random.default_rng(3)
    kfs = {}
    for frame in (40, 1, 20):   # added out of order: stored sorted by frame
        c = ext.core.cwf.CWF(rng.normal(size=mesh.n_edges), rng.random(mesh.n_vertices),
                             np.exp(1j * rng.normal(size=mesh.n_vertices)))
        api.add_keyframe(ob, frame, c, kind='DESIGNED' if frame == 1 else 'EDIT')
        kfs[frame] = c
    painted_group(ob, "patch")
    point = np.array([0.2, 0.3, 0.5]) @ mesh.V[mesh.F[5]]     # on triangle 5 (polygon 5)
    api.add_source(ob, point, direction=(0, 1, 0), wavelength=0.125, amplitude=0.0075,
                   radius=0.3)
    api.add_region(ob, "patch", rotate_angle=math.radians(45.0), frequency_scale=1.5,
                   amplitude_scale=0.5, interface_width=2, coupled=True, threshold=0.25)
    s = ob.cwf
    src_before = {p: tuple(getattr(s.sources[0], p)) for p in ("location", "direction")}
    s.levels, s.wavelength, s.amplitude, s.displacement_scale = 3, 0.04, 0.002, 2.5
    s.use_frame_range, s.frame_start, s.frame_end = True, 5, 60
    s.deform, s.use_pc2, s.pc2_path, s.store_frame_attributes = 'OFF', True, "//c.pc2", True
    s.show_preview = True
    # An animated region parameter (the authoring issue keys these with I).
    s.regions[0].rotate_angle = 0.0
    ob.keyframe_insert('cwf.layers[0].regions[0].rotate_angle', frame=1)
    s.regions[0].rotate_angle = math.pi / 2
    ob.keyframe_insert('cwf.layers[0].regions[0].rotate_angle', frame=40)
    before = {p: getattr(s, p) for p in ("levels", "wavelength", "amplitude", "displacement_scale",
                                         "use_frame_range", "frame_start", "frame_end",
                                         "deform", "use_pc2", "pc2_path",
                                         "store_frame_attributes", "show_preview")}
    ob = _reload(tmp_blend)
    s = ob.cwf
    assert {p: getattr(s, p) for p in before} == before
    got = api.get_keyframes(ob)
    assert [f for f, _, _ in got] == [1, 20, 40]
    assert [k for _, k, _ in got] == ['DESIGNED', 'EDIT', 'EDIT']
    for f, _, c in got:
        assert np.array_equal(c.omega, kfs[f].omega)        # bit for bit (float64 storage)
        assert np.array_equal(c.amp, kfs[f].amp)
        assert np.array_equal(c.z, kfs[f].z)
    assert [k.fingerprint for k in s.keyframes] == [mesh.fingerprint] * 3
    src = s.sources[0]
    assert (src.face, src.wavelength, src.amplitude) == (5, pytest.approx(0.125),
                                                         pytest.approx(0.0075))
    assert tuple(src.barycentric) == pytest.approx((0.2, 0.3, 0.5), abs=1e-6)
    assert {p: tuple(getattr(src, p)) for p in src_before} == src_before
    assert abs(np.dot(src.direction, np.cross(*np.diff(mesh.V[mesh.F[5]], axis=0)))) < 1e-6
    assert src.radius == pytest.approx(0.3)
    reg = s.regions[0]
    assert (reg.vertex_group, reg.operation, reg.interface_width, reg.amp_omega_coupling) == \
        ("patch", 'ROTATE', 2, True)
    assert (reg.frequency_scale, reg.amplitude_scale, reg.threshold) == \
        (pytest.approx(1.5), pytest.approx(0.5), pytest.approx(0.25))
    params = api.region_parameters(ob, 0, frame=40)
    assert params["rotate_angle"] == pytest.approx(math.pi / 2)
    assert api.region_parameters(ob, 0, frame=1)["rotate_angle"] == pytest.approx(0.0)


def test_keyframe_replace_remove_duplicate(ext):
    api = ext.cwf_addon.api
    ob, mesh = sphere_object(ext)
    a = plane_wave(ext, mesh, (10, 0, 0))
    b = plane_wave(ext, mesh, (0, 10, 0))
    api.add_keyframe(ob, 10, a)
    api.add_keyframe(ob, 10, b)                       # same frame: replaced
    assert len(ob.cwf.keyframes) == 1
    assert np.array_equal(api.get_keyframe(ob, 0).omega, b.omega)
    with pytest.raises(ext.core.CWFError, match="already has a keyframe at frame 10"):
        api.add_keyframe(ob, 10, a, replace=False)
    i = api.duplicate_keyframe(ob, 0, 3)
    assert i == 0 and [k.frame for k in ob.cwf.keyframes] == [3, 10]
    assert np.array_equal(api.get_keyframe(ob, 0).z, b.z)
    api.remove_keyframe(ob, 1)
    assert [k.frame for k in ob.cwf.keyframes] == [3]


def test_bad_arrays_are_refused_and_nothing_is_stored(ext):
    api = ext.cwf_addon.api
    ob, mesh = sphere_object(ext)
    good = plane_wave(ext, mesh, (5, 0, 0))
    with pytest.raises(ext.core.CWFError, match=rf"omega: expected shape \({mesh.n_edges},\), "
                                                rf"got \({mesh.n_edges - 1},\)"):
        api.add_keyframe(ob, 1, omega=good.omega[:-1], amp=good.amp, z=good.z)
    with pytest.raises(ext.core.CWFError, match="amp: negative amplitude at vertex 0"):
        api.add_keyframe(ob, 1, omega=good.omega, amp=-good.amp, z=good.z)
    assert len(ob.cwf.keyframes) == 0
    api.add_keyframe(ob, 1, good)
    with pytest.raises(ext.core.CWFError, match="z: expected shape"):
        api.set_keyframe_arrays(ob, 0, ext.core.cwf.CWF(good.omega, good.amp, good.z[:3]))
    assert np.array_equal(api.get_keyframe(ob, 0).z, good.z)   # unchanged


def test_changed_topology_gives_the_clear_error(ext, tmp_blend):
    api = ext.cwf_addon.api
    ob, mesh = sphere_object(ext, level=1)
    api.add_keyframe(ob, 7, plane_wave(ext, mesh, (5, 0, 0)))
    ob = _reload(tmp_blend)
    old = ob.data
    V, F = icosphere(2)
    ob.data = ext.cwf_addon.mesh.bridge.new_mesh("other", V, F)   # same object, new topology
    n2 = len(V)
    msg = (rf"object 'Base': keyframe at frame 7 was made on a different mesh topology "
           rf"\({mesh.n_vertices} vertices, {mesh.n_edges} edges, fingerprint "
           rf"{mesh.fingerprint[:12]}\); the mesh now has {n2} vertices")
    with pytest.raises(ext.core.TopologyMismatchError, match=msg):
        api.get_keyframes(ob)
    with pytest.raises(ext.core.TopologyMismatchError, match="different mesh topology"):
        api.bake_object(ob, frames=(1, 2))
    assert ext.cwf_addon.bake.result.find_result(ob) is None
    # Same vertices, faces in another order: still refused (faces are in the fingerprint).
    ob.data = old
    Vo, Fo = ext.cwf_addon.mesh.bridge.mesh_to_arrays(ob)
    Fo = Fo[::-1].copy()
    ob.data = ext.cwf_addon.mesh.bridge.new_mesh("flipped", Vo, Fo)
    with pytest.raises(ext.core.TopologyMismatchError, match="keyframe at frame 7"):
        api.get_keyframes(ob)


def test_polygons_are_triangulated_as_the_core_does_with_the_polygon_map(ext):
    """Triangles stay, quads split along 0-2 (the triangles of files made before), n-gons are
    ear-clipped; the triangle -> polygon map is ascending and names Blender's polygons."""
    bridge = ext.cwf_addon.mesh.bridge
    V, Fg = icosphere(1)
    ob = new_object(ext, V, Fg)
    V2, F2 = bridge.mesh_to_arrays(ob)
    assert np.array_equal(F2, Fg)
    assert np.array_equal(V2, V.astype(np.float32).astype(np.float64))
    import bpy
    quad = bpy.data.objects.new("Quads", _quad_grid(3))
    bpy.context.scene.collection.objects.link(quad)
    mesh = bridge.mesh_to_trimesh(quad)
    start, total, cv = bridge.mesh_corners(quad.data)
    tri_poly = bridge.triangle_polygons(quad, mesh)
    assert np.array_equal(tri_poly, np.repeat(np.arange(start.size), 2))
    c = cv[start[:, None] + np.arange(4)]
    want = np.stack([c[:, [0, 1, 2]], c[:, [0, 2, 3]]], 1).reshape(-1, 3)
    assert np.array_equal(mesh.F, want)


def _quad_grid(n):
    """A ``bpy.types.Mesh``: an n x n grid of unit quads (from polygon lists)."""
    import bpy
    xs = np.arange(n + 1, dtype=np.float64)
    V = np.stack(np.meshgrid(xs, xs, indexing="xy"), -1).reshape(-1, 2)
    V = np.c_[V, np.zeros(len(V))]
    i = np.arange(n)
    a = (i[None, :] + (n + 1) * i[:, None]).ravel()
    quads = np.stack([a, a + 1, a + n + 2, a + n + 1], 1)
    me = bpy.data.meshes.new("quads")
    me.from_pydata(V.tolist(), [], quads.tolist())
    return me


def test_displacement_scale_of_a_file_saved_before_the_rename_is_migrated(ext, tmp_blend):
    """Older files hold the object's displacement scale as the ID property
    ``amplitude_scale``; loading moves it to ``displacement_scale`` (a value already under
    the new name wins) and leaves the regions' own ``amplitude_scale`` alone."""
    api = ext.cwf_addon.api
    ob, _ = sphere_object(ext)
    ob.cwf["amplitude_scale"] = 2.5                 # what the old property stored
    painted_group(ob, "R")
    api.add_region(ob, "R", amplitude_scale=0.5)
    new, _ = sphere_object(ext, name="New")
    new.cwf.displacement_scale = 3.0
    new.cwf["amplitude_scale"] = 9.0
    plain, _ = sphere_object(ext, name="Plain")
    assert ob.cwf.displacement_scale == 1.0         # not migrated before a load
    ob = _reload(tmp_blend)
    assert ob.cwf.displacement_scale == 2.5 and "amplitude_scale" not in ob.cwf.keys()
    assert ob.cwf.regions[0].amplitude_scale == 0.5
    new = bpy.data.objects["New"]
    assert new.cwf.displacement_scale == 3.0 and "amplitude_scale" not in new.cwf.keys()
    assert bpy.data.objects["Plain"].cwf.displacement_scale == 1.0
    assert ext.cwf_addon.data.migrate.migrate_objects(bpy.data.objects) == {}    # idempotent


def test_rewriting_a_keyframe_on_a_new_topology_stores_the_new_lengths(ext):
    """Blender keeps an ID-property array's length (or corrupts memory) when a numpy array
    of another length is assigned over it: write_arrays deletes the old arrays first."""
    api = ext.cwf_addon.api
    ob, mesh = sphere_object(ext, level=0)
    api.add_keyframe(ob, 1, plane_wave(ext, mesh, (3, 0, 0)))
    V, F = icosphere(1)
    ob.data = ext.cwf_addon.mesh.bridge.new_mesh("finer", V, F)
    fine = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    api.add_keyframe(ob, 1, plane_wave(ext, fine, (3, 0, 0)), mesh=fine)
    c = api.get_keyframe(ob, 0)
    assert c.omega.shape == (fine.n_edges,) and c.z.shape == (fine.n_vertices,)
    assert np.allclose(c.omega, plane_wave(ext, fine, (3, 0, 0)).omega)
