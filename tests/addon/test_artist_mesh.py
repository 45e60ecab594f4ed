"""Issue 12 on artist meshes: islands (Suzanne), n-gons with a T-junction, errors in
Blender's indices with Select Problem Elements and Clean Mesh, the modifier stack (Mirror +
Subdivision Surface), sources whose radius is the geodesic distance they reach, region
weights as strengths, and removals that are all or nothing."""
import math

import bpy
import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from tests.addon.helpers import ctx, grid_object, icosphere, new_object, painted_group


def _object_from_polygons(name, V, polygons):
    me = bpy.data.meshes.new(name)
    me.from_pydata(np.asarray(V, dtype=np.float64).tolist(), [], [list(p) for p in polygons])
    me.update()
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def _quad_grid(n, size=1.0):
    xs = np.linspace(0.0, size, n + 1)
    X, Y = np.meshgrid(xs, xs, indexing="xy")
    V = np.c_[X.ravel(), Y.ravel(), np.zeros(X.size)]
    i = np.arange(n)
    a = (i[None, :] + (n + 1) * i[:, None]).ravel()
    return V, np.stack([a, a + 1, a + n + 2, a + n + 1], 1).tolist()


def _components(n, F):
    F = np.asarray(F)
    i = np.r_[F[:, 0], F[:, 1], F[:, 2]]
    j = np.r_[F[:, 1], F[:, 2], F[:, 0]]
    return connected_components(coo_matrix((np.ones(i.size), (i, j)), shape=(n, n)),
                                directed=False)[1]


def _amp(ext, ob, frame=1):
    return next(c for f, _, c in ext.cwf_addon.api.get_keyframes(ob) if f == frame).amp


# ---------------------------------------------------------------- islands
def test_suzanne_one_source_on_the_head_keyframe_edit_bake(ext):
    bpy.ops.mesh.primitive_monkey_add()
    ob = bpy.context.object
    api, bridge = ext.cwf_addon.api, ext.cwf_addon.mesh.bridge
    mesh = bridge.mesh_to_trimesh(ob)
    lab = _components(mesh.n_vertices, mesh.F)
    assert lab.max() + 1 == 3                           # head and two eyes
    head = np.argmax(np.bincount(lab))
    with ctx(ob):
        bpy.ops.cwf.source_add(location=(0.0, 0.0, 1.0), direction=(1, 0, 0), wavelength=0.1,
                               amplitude=0.01, radius=0.6)
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
    a = _amp(ext, ob)
    assert np.all(np.isfinite(a)) and a[lab == head].max() > 0.005
    assert np.all(a[lab != head] == 0)                  # the eyes: no source, no wrinkles
    P = np.asarray(mesh.V)
    top = P[:, 2] >= np.quantile(P[lab == head, 2], 0.8)
    vg = ob.vertex_groups.new(name="Top")
    vg.add(np.flatnonzero(top & (lab == head)).tolist(), 1.0, 'REPLACE')
    with ctx(ob):
        bpy.ops.cwf.region_add(vertex_group="Top", operation='ROTATE',
                               rotate_angle=math.radians(90))
        bpy.ops.cwf.keyframe_add(frame=3, kind='EDIT')
    res_ob, res = api.bake_object(ob, frames=(1, 3), levels=1)
    assert np.all(np.isfinite(res.positions)) and np.all(np.isfinite(res.amp))
    fine = _components(res.Vf.shape[0], res.Ff)
    sizes = np.bincount(fine)
    big = np.argmax(sizes)
    assert res.amp[:, fine == big].max() > 0.005
    assert np.all(res.amp[:, fine != big] == 0)


# ---------------------------------------------------------------- n-gons and problems
def test_t_junction_five_gons_are_triangulated_without_zero_area(ext):
    """A quad grid whose middle edge is split by a vertex: the two quads beside it are
    5-gons with a straight corner. The fan from corner 0 makes a zero-area triangle in one of
    them; the wrinkle mesh has none, every triangle maps to its polygon, and a design works."""
    V, quads = _quad_grid(4)
    n = len(V)
    a, b = 6, 11                       # vertical edge x = 0.25, y in [0.25, 0.5]
    V = np.r_[V, [(V[a] + V[b]) / 2]]
    polys = []
    for q in quads:
        q = list(q)
        for k in range(4):
            if {q[k], q[(k + 1) % 4]} == {a, b}:
                q.insert(k + 1, n)
                break
        polys.append(q)
    five = [i for i, p in enumerate(polys) if len(p) == 5]
    assert len(five) == 2
    for i in five:                     # put the straight corner first: a fan makes 0 area
        j = polys[i].index(n)
        polys[i] = polys[i][j - 1:] + polys[i][:j - 1] if j else polys[i]
    ob = _object_from_polygons("TGrid", V, polys)
    bridge = ext.cwf_addon.mesh.bridge
    mesh = bridge.mesh_to_trimesh(ob)
    tri_poly = bridge.triangle_polygons(ob, mesh)
    assert np.all(np.asarray(mesh.face_areas) > 1e-6)
    assert np.array_equal(np.bincount(tri_poly), [len(p) - 2 for p in polys])
    with ctx(ob):
        bpy.ops.cwf.source_add(location=(0.5, 0.5, 0), direction=(1, 0, 0), wavelength=0.2,
                               amplitude=0.01, radius=0.5)
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
    assert np.all(np.isfinite(_amp(ext, ob)))


def test_errors_name_blender_polygons_and_select_problems_selects_them(ext):
    V, quads = _quad_grid(3)
    V = np.r_[V, [(5, 0, 0), (6, 0, 0), (7, 0, 0)]]      # a flat triangle: polygon 9
    ob = _object_from_polygons("Bad", V, quads + [[16, 17, 18]])
    with pytest.raises(ext.core.errors.MeshError, match=r"polygon 9 is degenerate") as err:
        ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    assert "Select Problem Elements" in str(err.value)
    with ctx(ob):
        with pytest.raises(RuntimeError, match="polygon 9 is degenerate"):
            bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
        bpy.ops.cwf.select_problems()
    assert ob.mode == 'EDIT'
    bpy.ops.object.mode_set(mode='OBJECT')
    sel = np.zeros(len(ob.data.polygons), dtype=bool)
    ob.data.polygons.foreach_get("select", sel)
    assert np.flatnonzero(sel).tolist() == [9]


def test_loose_and_duplicate_vertices_are_offered_a_clean(ext):
    V, quads = _quad_grid(3)
    V = np.r_[V, [(9, 9, 9), (1 / 3, 1 / 3, 0)]]          # a loose vertex; a duplicate of 5
    quads[0] = [0, 1, 17, 4]                             # polygon 0 uses the duplicate
    ob = _object_from_polygons("Loose", V, quads)
    with pytest.raises(ext.core.errors.MeshError, match=r"vertex 16.*Clean Mesh"):
        ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    with ctx(ob):
        bpy.ops.cwf.select_problems()
        bpy.ops.object.mode_set(mode='OBJECT')
        sel = np.zeros(len(ob.data.vertices), dtype=bool)
        ob.data.vertices.foreach_get("select", sel)
        assert np.flatnonzero(sel).tolist() == [16]
        bpy.ops.cwf.mesh_clean()
    assert len(ob.data.vertices) == 16
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)      # accepted now: one piece
    assert _components(mesh.n_vertices, mesh.F).max() == 0


# ---------------------------------------------------------------- the modifier stack
def test_mirror_and_subdivision_are_the_wrinkle_mesh(ext):
    V, quads = _quad_grid(6, size=1.0)                   # x in [0, 1]; mirrored to [-1, 0]
    ob = _object_from_polygons("Half", V, quads)
    ob.modifiers.new("Mirror", 'MIRROR')
    sub = ob.modifiers.new("Subdivision", 'SUBSURF')
    sub.levels = 1
    vg = ob.vertex_groups.new(name="Band")
    P = np.asarray(V)
    vg.add(np.flatnonzero(P[:, 1] <= 0.5).tolist(), 1.0, 'REPLACE')
    bridge, api = ext.cwf_addon.mesh.bridge, ext.cwf_addon.api
    wm = bridge.wrinkle_mesh(ob)
    dg = bpy.context.evaluated_depsgraph_get()
    ev = ob.evaluated_get(dg).data
    assert wm.mesh.n_vertices == len(ev.vertices) > 2 * len(V)
    assert wm.describe().endswith("after modifiers: Mirror, Subdivision")
    assert ext.panels.mesh.mesh_summary(bpy.context, ob).startswith(
        f"{len(ev.vertices)} vertices, {len(ev.polygons)} faces")
    w = bridge.vertex_group_weights(ob, "Band", wm.mesh)  # carried through both modifiers
    X = np.asarray(wm.mesh.V)
    assert np.all(w[X[:, 1] < 0.4] > 0.99) and np.all(w[X[:, 1] > 0.6] == 0)
    assert np.allclose(np.sort(X[w > 0.99, 0]), np.sort(-X[w > 0.99, 0]))   # both halves
    with ctx(ob):
        bpy.ops.cwf.source_add(location=(-0.5, 0.5, 0), direction=(0, 1, 0), wavelength=0.2,
                               amplitude=0.01, radius=0.4)
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
    assert ob.cwf.keyframes[0].fingerprint == wm.mesh.fingerprint
    a = _amp(ext, ob)
    assert a[X[:, 0] < -0.3].max() > 0.008 and a[X[:, 0] > 0.3].max() == 0
    _, res = api.bake_object(ob, frames=(1, 1), levels=1)
    assert res.Vf.shape[0] > wm.mesh.n_vertices and np.all(np.isfinite(res.positions))
    sub.keyframe_insert("levels", frame=1)              # animated: topology may vary
    with pytest.raises(ext.core.TopologyMismatchError, match="modifier 'Subdivision'"):
        bridge.wrinkle_mesh(ob)


def test_a_modifier_that_varies_over_time_is_refused_by_name(ext):
    ob = grid_object(ext)
    ob.modifiers.new("Grow", 'BUILD')
    with pytest.raises(ext.core.TopologyMismatchError, match=r"modifier 'Grow' \(BUILD\)"):
        ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)


# ---------------------------------------------------------------- sources do what they say
def _cylinder(rings=48, rows=40, height=4.0):
    t = np.arange(rings) * 2 * np.pi / rings
    z = np.linspace(-height / 2, height / 2, rows + 1)
    V = np.array([(math.cos(a), math.sin(a), h) for h in z for a in t])
    F = []
    for r in range(rows):
        for k in range(rings):
            a, b = r * rings + k, r * rings + (k + 1) % rings
            c, d = a + rings, b + rings
            F += [(a, b, d), (a, d, c)]
    return V, np.array(F)


@pytest.mark.parametrize("shape", ["sphere", "cylinder"])
def test_radius_reaches_its_geodesic_distance_and_amplitude_is_as_requested(ext, shape):
    if shape == "sphere":
        ob = new_object(ext, *icosphere(4), name="Sphere")
        p, d, R = np.array([1.0, 0, 0]), (0, 0, 1), 0.8

        def dist(X):
            return np.arccos(np.clip(X @ p / np.linalg.norm(X, axis=1), -1, 1))
    else:
        ob = new_object(ext, *_cylinder(), name="Cylinder")
        p, d, R = np.array([1.0, 0, 0]), (0, 0, 1), 1.0

        def dist(X):
            return np.hypot(np.arctan2(X[:, 1], X[:, 0]), X[:, 2])
    amp = 0.01
    with ctx(ob):
        bpy.ops.cwf.source_add(location=tuple(p), direction=d, wavelength=0.25, amplitude=amp,
                               radius=R)
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
    X = np.asarray(ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob).V)
    a, g = _amp(ext, ob), dist(X)
    assert a[g < 0.8 * R].min() >= 0.5 * amp
    core = a[g < 0.5 * R]
    assert np.all(np.abs(core - amp) <= 0.15 * amp)
    assert np.all(a[g > 1.3 * R] == 0)


@pytest.mark.parametrize("kwargs, match", [
    (dict(wavelength=0.0), r"wavelength: expected a length > 0"),
    (dict(wavelength=-0.1), r"wavelength: expected a length > 0"),
    (dict(amplitude=0.0), r"amplitude: expected a length > 0"),
    (dict(radius=-1.0), r"radius: expected a length > 0"),
])
def test_source_add_refuses_values_that_are_not_positive(ext, kwargs, match):
    ob = grid_object(ext)
    with ctx(ob), pytest.raises(RuntimeError, match=match):
        bpy.ops.cwf.source_add(location=(0.5, 0.5, 0), direction=(1, 0, 0), **kwargs)
    assert len(ob.cwf.sources) == 0


def test_a_source_value_set_to_zero_in_the_panel_is_refused_at_design(ext):
    ob = grid_object(ext)
    with ctx(ob):
        bpy.ops.cwf.source_add(location=(0.5, 0.5, 0), direction=(1, 0, 0), wavelength=0.2)
    ob.cwf.sources[0].wavelength = 0.0                   # not clamped to a tiny value
    assert ob.cwf.sources[0].wavelength == 0.0
    with ctx(ob), pytest.raises(RuntimeError, match=r"source 'Source 1' \(0\): wavelength"):
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
    assert len(ob.cwf.keyframes) == 0


# ---------------------------------------------------------------- regions
def _rotation_deg(mesh, omega0, omega1, verts):
    """Mean angle (degrees) between per-vertex least-squares frequency vectors fitted to the
    edge values omega0 and omega1 (flat grid: ω_e = v·(x_b − x_a))."""
    E, V = np.asarray(mesh.E), np.asarray(mesh.V)
    D = V[E[:, 1], :2] - V[E[:, 0], :2]
    out = []
    for v in verts:
        e = np.flatnonzero((E[:, 0] == v) | (E[:, 1] == v))
        v0 = np.linalg.lstsq(D[e], omega0[e], rcond=None)[0]
        v1 = np.linalg.lstsq(D[e], omega1[e], rcond=None)[0]
        c = np.dot(v0, v1) / np.linalg.norm(v0) / np.linalg.norm(v1)
        out.append(math.degrees(math.acos(np.clip(abs(c), 0, 1))))
    return float(np.mean(out))


@pytest.mark.parametrize("weight, want", [(1.0, 90.0), (0.5, 45.0)])
def test_region_weight_is_the_share_of_the_rotation(ext, weight, want):
    ob = grid_object(ext, n=16)
    with ctx(ob):
        bpy.ops.cwf.source_add(location=(0.5, 0.5, 0), direction=(1, 0, 0), wavelength=0.2,
                               amplitude=0.01, radius=2.0)
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
    painted_group(ob, "Half", weight=weight)
    with ctx(ob):
        bpy.ops.cwf.region_add(vertex_group="Half", operation='ROTATE',
                               rotate_angle=math.radians(90), threshold=0.25)
        bpy.ops.cwf.keyframe_add(frame=5, kind='EDIT')
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    kf = {f: c for f, _, c in ext.cwf_addon.api.get_keyframes(ob)}
    X = np.asarray(mesh.V)
    inner = np.flatnonzero((X[:, 0] > 0.1) & (X[:, 0] < 0.3) & (X[:, 1] > 0.3) & (X[:, 1] < 0.7))
    got = _rotation_deg(mesh, np.asarray(kf[1].omega), np.asarray(kf[5].omega), inner)
    assert abs(got - want) < 5.0, got


def test_an_empty_region_is_refused_when_made(ext):
    ob = grid_object(ext)
    painted_group(ob, "Faint", weight=0.3)
    with ctx(ob), pytest.raises(RuntimeError, match="region 'Faint': empty region: no vertex "
                                                    r"has a weight >= 0.5 \(the largest is 0.3\)"):
        bpy.ops.cwf.region_add(vertex_group="Faint")
    assert len(ob.cwf.regions) == 0


# ---------------------------------------------------------------- removals
def test_a_source_removal_whose_redesign_fails_changes_nothing(ext, monkeypatch):
    ob = grid_object(ext, n=10)
    with ctx(ob):
        for x in (0.3, 0.7):
            bpy.ops.cwf.source_add(location=(x, 0.5, 0), direction=(1, 0, 0), wavelength=0.2,
                                   amplitude=0.01, radius=0.3)
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
    before = _amp(ext, ob).copy()
    arrows = ext.cwf_addon.authoring.sources

    def fail(*_a, **_k):
        raise ext.core.errors.CWFError("design: failed on purpose")
    monkeypatch.setattr(arrows, "design_from_sources", fail)
    with ctx(ob), pytest.raises(RuntimeError, match="failed on purpose"):
        bpy.ops.cwf.source_remove(index=0)
    assert len(ob.cwf.sources) == 2
    assert np.array_equal(_amp(ext, ob), before)
    monkeypatch.undo()
    with ctx(ob):
        bpy.ops.cwf.source_remove(index=0)
    assert len(ob.cwf.sources) == 1
    a = _amp(ext, ob)
    X = np.asarray(ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob).V)
    assert a[X[:, 0] < 0.2].max() == 0 and a[X[:, 0] > 0.6].max() > 0.005


def test_region_and_keyframe_removals_refused_change_nothing(ext):
    ob = grid_object(ext)
    with ctx(ob):
        bpy.ops.cwf.source_add(location=(0.5, 0.5, 0), direction=(1, 0, 0), wavelength=0.2)
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
    painted_group(ob, "R")
    ext.cwf_addon.api.add_region(ob, "R")
    ob.cwf.regions[0].keyframe_insert("rotate_angle", frame=10)
    state = (len(ob.cwf.regions), len(ob.cwf.keyframes),
             len(ext.cwf_addon.authoring.regions.edit_param_fcurves(ob)))
    with ctx(ob):
        with pytest.raises(RuntimeError, match="region 3 out of range"):
            bpy.ops.cwf.region_remove(index=3)
        with pytest.raises(RuntimeError, match="index: keyframe 4 out of range"):
            bpy.ops.cwf.keyframe_remove(index=4)
    assert state == (len(ob.cwf.regions), len(ob.cwf.keyframes),
                     len(ext.cwf_addon.authoring.regions.edit_param_fcurves(ob)))
