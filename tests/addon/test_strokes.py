"""Strokes in the add-on: API strokes, Curve and Grease Pencil objects, annotations,
keyframes that remember their strokes, refusals, save and reload (headless)."""
import bpy
import numpy as np
import pytest

from tests.addon.helpers import ctx, new_object, sphere_object
from tests.addon.test_authoring_panels import Layout
from tests.core.fixtures import cylinder, flat_grid

LAM, AMP, WIDTH = 0.25, 0.02, 0.6


def sleeve(ext):
    """A cylinder of radius 0.5 along z from 0 to 2 (64 × 32 quads split in triangles)."""
    return new_object(ext, *cylinder(n_around=64, n_up=32, height=2.0, radius=0.5),
                      name="Sleeve")


def circle_curve(z=1.0, name="Crease"):
    """A Bezier circle of radius 0.5 at height z, as Blender's primitive makes it."""
    cu = bpy.data.curves.new(name, 'CURVE')
    cu.dimensions = '3D'
    sp = cu.splines.new('BEZIER')
    sp.bezier_points.add(3)
    k = 0.5 * 0.5523
    for p, (x, y) in zip(sp.bezier_points, ((0.5, 0), (0, 0.5), (-0.5, 0), (0, -0.5))):
        p.co = (x, y, 0.0)
        p.handle_left = (x + k * (y / 0.5), y - k * (x / 0.5), 0.0)
        p.handle_right = (x - k * (y / 0.5), y + k * (x / 0.5), 0.0)
    sp.use_cyclic_u = True
    ob = bpy.data.objects.new(name, cu)
    ob.location = (0, 0, z)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def stroke_xyz(ext, ob, item):
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    s = ext.cwf_addon.authoring.strokes.read_stroke(ob, item, mesh)
    return ext.core.strokes.stroke_points(mesh, s)


def test_api_stroke_designs_a_crest_keyframe(ext):
    api = ext.cwf_addon.api
    ob = sleeve(ext)
    a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    pts = np.c_[0.5 * np.cos(a), 0.5 * np.sin(a), np.full(24, 1.0)]
    i = api.add_stroke(ob, pts, role='CREST', wavelength=LAM, amplitude=AMP, width=WIDTH,
                       closed=True)
    assert i == 0 and ob.cwf.strokes[0].closed and ob.cwf.strokes[0].role == 'CREST'
    k = api.add_keyframe(ob, 1, kind='DESIGNED')
    kf = api.get_keyframe(ob, k)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    d = np.abs(mesh.V[:, 2] - 1.0)
    assert np.all(kf.amp[d >= WIDTH] == 0) and kf.amp.max() == pytest.approx(AMP, rel=0.01)
    X = ext.core.cwf.vertex_vectors(mesh, kf.omega)[kf.amp > 0.2 * AMP]
    assert np.abs(X[:, 2] / np.linalg.norm(X, axis=1)).min() > np.cos(np.radians(5))
    # a crest on the stroke: Re z̃ = |z̃| at the ring z = 1
    ring = d < 1e-9
    assert np.angle(kf.z[ring]).std() < 0.05 and np.abs(np.angle(kf.z[ring])).max() < 0.15
    # the keyframe remembers its stroke; editing the layer's stroke does not change it
    item = ob.cwf.keyframes[k]
    assert len(item.strokes) == 1 and item.strokes[0].wavelength == pytest.approx(LAM)
    ob.cwf.strokes[0].wavelength = 0.4
    assert item.strokes[0].wavelength == pytest.approx(LAM)


def test_stroke_add_from_curve_and_animated_curve(ext):
    api = ext.cwf_addon.api
    ob = sleeve(ext)
    cu = circle_curve(0.7)
    scene = bpy.context.scene
    cu.keyframe_insert("location", frame=1)
    cu.location = (0, 0, 1.3)
    cu.keyframe_insert("location", frame=20)
    scene.frame_set(1)
    with ctx(ob):
        bpy.ops.cwf.stroke_add(source_object=cu.name, role='CREST', wavelength=LAM,
                               amplitude=AMP, width=WIDTH)
    item = ob.cwf.strokes[0]
    assert item.source_object == cu and item.closed
    P = stroke_xyz(ext, ob, item)
    assert np.abs(P[:, 2] - 0.7).max() < 1e-6 and len(P) > 20
    assert np.abs(np.linalg.norm(P[:, :2], axis=1) - 0.5).max() < 0.01
    api.add_keyframe(ob, 1, kind='DESIGNED')
    api.add_keyframe(ob, 20, kind='DESIGNED')
    assert scene.frame_current == 1                       # the frame is restored
    z = [stroke_xyz(ext, ob, kf.strokes[0])[:, 2].mean() for kf in ob.cwf.keyframes]
    assert z == pytest.approx([0.7, 1.3], abs=1e-6)       # read at each keyframe's frame
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    amp20 = api.get_keyframe(ob, 1).amp
    assert abs(mesh.V[np.argmax(amp20), 2] - 1.3) < 0.04
    # the animation changes: refresh re-reads the curve at each keyframe's frame
    cu.location = (0, 0, 1.5)
    cu.keyframe_insert("location", frame=20)
    with ctx(ob):
        bpy.ops.cwf.strokes_refresh()
    assert stroke_xyz(ext, ob, ob.cwf.keyframes[1].strokes[0])[:, 2].mean() == \
        pytest.approx(1.5, abs=1e-6)
    assert abs(mesh.V[np.argmax(api.get_keyframe(ob, 1).amp), 2] - 1.5) < 0.04


def test_refusals_change_nothing(ext):
    api = ext.cwf_addon.api
    ob, _ = sphere_object(ext, level=2)
    far = circle_curve(3.0, name="Far")
    with ctx(ob), pytest.raises(RuntimeError, match=r"spline 0: stroke: point \d+ is 2\.\d* "
                                                    r"units from the surface"):
        bpy.ops.cwf.stroke_add(source_object=far.name, wavelength=LAM, amplitude=AMP)
    assert len(ob.cwf.strokes) == 0
    with pytest.raises(ext.core.CWFError, match="needs at least 2 points, got 1"):
        api.add_stroke(ob, [[0, 0, 1.0]], wavelength=LAM, amplitude=AMP)
    with pytest.raises(ext.core.CWFError, match="width: expected a number > 0"):
        api.add_stroke(ob, [[0, 0, 1.0], [0, 1, 0]], wavelength=LAM, amplitude=AMP, width=0.0)
    with ctx(ob), pytest.raises(RuntimeError, match="strokes come from a Curve or Grease "
                                                    "Pencil object, got a Mesh"):
        bpy.ops.cwf.stroke_add(source_object=ob.name)
    with ctx(ob), pytest.raises(RuntimeError, match="no annotation stroke at frame 1"):
        bpy.ops.cwf.stroke_add()
    with pytest.raises(ext.core.CWFError, match="at least one source"):
        api.add_keyframe(ob, 1, kind='DESIGNED')
    assert len(ob.cwf.strokes) == 0 and len(ob.cwf.keyframes) == 0


def test_annotation_strokes(ext):
    if not hasattr(bpy.data, "annotations"):
        pytest.skip("Blender 4.x annotation frames have no strokes.new(): strokes can only "
                    "be drawn there, not made by a script")
    ob, _ = sphere_object(ext, level=3)
    note = bpy.data.annotations.new("Notes")
    bpy.context.scene.annotation = note
    frame = note.layers.new("Note").frames.new(1)
    st = frame.strokes.new()
    a = np.linspace(-0.6, 0.6, 9)
    st.points.add(len(a))
    for p, t in zip(st.points, a):
        p.co = (np.sin(t), 0.0, np.cos(t))               # an arc over the north pole
    with ctx(ob):
        bpy.ops.cwf.stroke_add(role='FLOW', wavelength=LAM, amplitude=AMP, width=0.5)
    item = ob.cwf.strokes[0]
    assert item.role == 'FLOW' and item.source_object is None and not item.closed
    P = stroke_xyz(ext, ob, item)
    assert np.abs(P[:, 1]).max() < 1e-9 and len(P) == len(a)


def _grease_pencil_object(name="Pencil"):
    coll = bpy.data.grease_pencils_v3 if hasattr(bpy.data, "grease_pencils_v3") \
        else bpy.data.grease_pencils                     # 4.3-4.5: v3 data, 5.x: the same
    gp = coll.new(name)
    ob = bpy.data.objects.new(name, gp)
    bpy.context.scene.collection.objects.link(ob)
    drawing = gp.layers.new("Lines").frames.new(1).drawing
    drawing.add_strokes([5])
    for p, x in zip(drawing.strokes[0].points, np.linspace(0.1, 0.9, 5)):
        p.position = (x, 0.5, 0.0)
    return ob


def test_grease_pencil_object(ext):
    if bpy.app.version < (4, 3, 0):
        pytest.skip("Grease Pencil v3 objects exist from Blender 4.3")
    ob = new_object(ext, *flat_grid(16, 1.0), name="Grid")
    gp = _grease_pencil_object()
    with ctx(ob):
        bpy.ops.cwf.stroke_add(source_object=gp.name, wavelength=0.1, amplitude=AMP,
                               width=0.3)
    item = ob.cwf.strokes[0]
    assert item.source_object == gp
    P = stroke_xyz(ext, ob, item)
    np.testing.assert_allclose(P[:, 1], 0.5, atol=1e-6)
    np.testing.assert_allclose(P[[0, -1], 0], [0.1, 0.9], atol=1e-6)


def test_save_reload_round_trip(ext, tmp_blend):
    api = ext.cwf_addon.api
    ob = sleeve(ext)
    cu = circle_curve(1.0)
    cu_name = cu.name
    api.add_strokes_from_object(ob, cu, role='CREST', wavelength=LAM, amplitude=AMP,
                                width=WIDTH)
    api.add_stroke(ob, [[0.5, 0, 0.3], [0.5, 0, 1.7]], role='FLOW', wavelength=0.3,
                   amplitude=0.01, width=0.4)
    api.add_keyframe(ob, 1, kind='DESIGNED')
    before = [stroke_xyz(ext, ob, it) for it in ob.cwf.strokes]
    kf_before = api.get_keyframe(ob, 0)
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_blend))
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=str(tmp_blend))
    ob = bpy.data.objects["Sleeve"]
    after = [stroke_xyz(ext, ob, it) for it in ob.cwf.strokes]
    assert len(after) == 2 and all(np.array_equal(a, b) for a, b in zip(before, after))
    s0, s1 = ob.cwf.strokes
    assert s0.source_object.name == cu_name and s1.source_object is None
    assert (s1.role, s1.wavelength, s1.width) == ('FLOW', pytest.approx(0.3),
                                                  pytest.approx(0.4))
    assert [it.name for it in ob.cwf.keyframes[0].strokes] == [s0.name, s1.name]
    np.testing.assert_array_equal(api.get_keyframe(ob, 0).z, kf_before.z)


def test_turned_stroke_keyframes_travel_smoothly(ext):
    api = ext.cwf_addon.api
    ob = new_object(ext, *flat_grid(24, 1.0, jitter=0.2), name="Grid")
    c = np.array([0.5, 0.5, 0.0])
    for frame, deg in ((1, 0.0), (25, 45.0)):
        t = np.array([np.cos(np.radians(deg)), np.sin(np.radians(deg)), 0.0])
        if len(ob.cwf.strokes):
            api.remove_stroke(ob, 0)
        api.add_stroke(ob, c + np.linspace(-0.35, 0.35, 5)[:, None] * t, wavelength=0.25,
                       amplitude=AMP, width=0.3)
        api.add_keyframe(ob, frame, kind='DESIGNED')
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    kfs = [ext.core.cwf.Keyframe(f, k) for f, k in api.collect_wrinkle_keyframes(ob)]
    seq = ext.core.interpolate_keyframes(mesh, kfs)
    H = np.real(seq.full_z())
    assert np.all(np.isfinite(H))
    assert np.abs(np.diff(H, axis=0)).max() <= 0.5 * AMP         # measured 0.42


def test_overlay_lines_and_panel_data(ext):
    api = ext.cwf_addon.api
    ob = new_object(ext, *flat_grid(8, 1.0), name="Grid")
    ob.location = (2.0, 0, 0)
    bpy.context.view_layer.update()                       # matrix_world follows location
    api.add_stroke(ob, [[0.1, 0.5, 0], [0.9, 0.5, 0]], wavelength=0.1, amplitude=AMP)
    seg, owner = ext.cwf_addon.authoring.strokes.stroke_lines(ob)
    assert seg.shape == (2, 3) and owner.tolist() == [0]
    np.testing.assert_allclose(seg, [[2.1, 0.5, 0], [2.9, 0.5, 0]], atol=1e-6)
    log = []
    bpy.context.view_layer.objects.active = ob
    panel = bpy.types.CWF_PT_strokes
    assert panel.bl_category == "Wrinkles" and panel.poll(bpy.context)
    panel.draw(type("P", (), {"layout": Layout(log)})(), bpy.context)
    bpy.types.CWF_UL_strokes.draw_item(None, bpy.context, Layout(log), ob.cwf.layer,
                                       ob.cwf.strokes[0], 0, ob.cwf.layer, "", 0)
    assert {"cwf.stroke_add", "cwf.stroke_remove", "cwf.strokes_refresh"} <= \
        {x for k, x in log if k == "operator"}
    assert {"role", "wavelength", "amplitude", "width", "source_object"} <= \
        {x for k, x in log if k == "prop"}
    assert ("list", "CWF_UL_strokes") in log
    with ctx(ob):
        bpy.ops.cwf.stroke_remove()
    assert len(ob.cwf.strokes) == 0


def test_authoring_doc_strokes_script_runs(ext):
    import re
    from pathlib import Path
    doc = (Path(__file__).resolve().parents[2] / "docs" / "authoring.md").read_text()
    code = next(b for b in re.findall(r"```python\n(.*?)```", doc, re.S)
                if "add_strokes_from_object" in b)
    ob = sleeve(ext)
    circle_curve(1.0)
    exec(compile(code.replace("bl_ext.user_default.complex_wrinkle_fields", ext.__name__),
                 "authoring.md", "exec"), {})
    assert [s.role for s in ob.cwf.strokes] == ['CREST', 'FLOW']
    assert [(k.frame, k.kind, len(k.strokes)) for k in ob.cwf.keyframes] == [(1, 'DESIGNED', 2)]


def test_baked_crest_ring_from_a_bezier_circle(ext):
    """The crest check on the bake: a Bezier circle primitive at the middle of a cylinder."""
    api = ext.cwf_addon.api
    ob = sleeve(ext)
    bpy.ops.curve.primitive_bezier_circle_add(radius=0.5, location=(0, 0, 1.0))
    cu = bpy.context.active_object
    with ctx(ob):
        bpy.ops.cwf.stroke_add(source_object=cu.name, role='CREST', wavelength=LAM,
                               amplitude=AMP, width=WIDTH)
    api.add_keyframe(ob, 1, kind='DESIGNED')
    res, _ = api.bake_object(ob, frames=(1, 1), levels=1)
    kb = res.data.shape_keys.key_blocks
    X = np.array([tuple(v.co) for v in kb[-1].data])
    B = np.array([tuple(v.co) for v in kb[0].data])
    h = np.sum((X - B) * np.c_[B[:, :2], np.zeros(len(B))] / 0.5, axis=1)  # along the normal
    fine = ext.core.TriMesh(B, np.array([tuple(p.vertices) for p in res.data.polygons]))
    d = np.abs(B[:, 2] - 1.0)
    assert d[np.argmax(h)] < 0.1 * LAM
    assert np.abs(h[d > WIDTH]).max() < 0.05 * AMP
    E = fine.E
    dh = h[E[:, 1]] - h[E[:, 0]]
    G = ext.core.cwf.vertex_vectors(fine, dh)                  # gradient of the height
    near = (d < 0.8 * WIDTH) & (d > 0.02)
    M = G[near].T @ G[near]
    axis = np.linalg.eigh(M)[1][:, -1]
    assert np.degrees(np.arccos(min(abs(axis[2]), 1.0))) < 5.0
    # wavelength: the crests' spacing along the axis next to the stroke
    col = np.abs(np.arctan2(B[:, 1], B[:, 0])) < 0.02
    z, hz = B[col, 2], h[col]
    o = np.argsort(z)
    z, hz = z[o], hz[o]
    i = 1 + np.flatnonzero((hz[1:-1] > hz[:-2]) & (hz[1:-1] > hz[2:]) & (hz[1:-1] > 0.3 * AMP))
    a, b, c = hz[i - 1], hz[i], hz[i + 1]
    peaks = z[i] + 0.5 * (a - c) / (a - 2 * b + c) * (z[i + 1] - z[i])    # parabola vertex
    assert len(peaks) >= 3
    print("baked ring:", d[np.argmax(h)] / LAM, np.abs(h[d > WIDTH]).max() / AMP,
          np.degrees(np.arccos(min(abs(axis[2]), 1.0))), np.median(np.diff(peaks)) / LAM)
    assert abs(np.median(np.diff(peaks)) / LAM - 1) < 0.05


def test_strokes_of_a_second_layer_read_no_forwarding_property(ext, monkeypatch):
    """Strokes live on the layer they are given; the stroke functions pass it and never
    read the forwarding properties ``ob.cwf.strokes`` …"""
    api = ext.cwf_addon.api
    ob = new_object(ext, *flat_grid(16, 1.0), name="Grid")
    api.ensure_layer(ob)
    fine = ob.cwf.layers[api.add_layer(ob, "Fine")]
    api.set_active_layer(ob, 0)                           # the strokes go to another layer
    cu = circle_curve(0.0, name="Loop")
    cu.scale = (0.6, 0.6, 1.0)
    cu.location = (0.5, 0.5, 0.0)
    bpy.context.view_layer.update()
    cls = ext.cwf_addon.data.props.CWFObjectSettings
    used = []
    for name in ext.cwf_addon.data.props.LAYER_SETTINGS:
        fwd = getattr(cls, name)

        def get(self, fwd=fwd, name=name):
            used.append(name)
            return fwd.fget(self)
        monkeypatch.setattr(cls, name, property(get, fwd.fset))
    api.add_strokes_from_object(ob, cu, wavelength=0.08, amplitude=AMP, width=0.2, layer=fine)
    api.add_stroke(ob, [[0.2, 0.5, 0], [0.8, 0.5, 0]], role='FLOW', wavelength=0.1,
                   amplitude=AMP, width=0.15, layer=fine)
    api.add_keyframe(ob, 1, kind='DESIGNED', layer=fine)
    assert api.refresh_strokes(ob) == [1]
    api.remove_stroke(ob, 1, layer=fine)
    ext.cwf_addon.authoring.strokes.stroke_lines(ob, layer=fine)
    assert used == []
    assert [len(lay.strokes) for lay in ob.cwf.layers] == [0, 1]
    assert len(fine.keyframes[0].strokes) == 2 and len(ob.cwf.layers[0].keyframes) == 0


def test_keyframe_add_reports_what_the_stroke_design_found(ext):
    """A designed keyframe keeps the design's note (strokes, singularities) and the operator
    reports it; a keyframe designed from sources alone has none."""
    api = ext.cwf_addon.api
    ob = sleeve(ext)
    a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = np.c_[0.5 * np.cos(a), 0.5 * np.sin(a), np.full(24, 1.0)]
    api.add_stroke(ob, ring, role='CREST', wavelength=LAM, amplitude=AMP, width=WIDTH,
                   closed=True)
    with ctx(ob):
        assert bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED') == {'FINISHED'}
    note = ob.cwf.keyframes[0].design_note
    assert note.startswith("1 stroke(s), no singularity"), note
    # a second stroke along the length, through the ring's reach: the two directions meet
    z = np.linspace(0.4, 1.6, 13)
    api.add_stroke(ob, np.c_[np.full(13, 0.5), np.zeros(13), z], role='CREST',
                   wavelength=LAM, amplitude=AMP, width=WIDTH)
    k = api.add_keyframe(ob, 5, kind='DESIGNED')
    note = ob.cwf.keyframes[k].design_note
    assert note.startswith("2 stroke(s), "), note
    if "no singularity" not in note:                   # forced ones are located
        assert " at (" in note


def test_a_turned_stroke_keeps_the_orientation_of_the_keyframe_before(ext):
    """A drawn line has no orientation (ω or −ω): a keyframe drawn after another is oriented
    as it, so the interpolation turns the short way (core.stroke_design reference)."""
    api = ext.cwf_addon.api
    ob = new_object(ext, *flat_grid(24, 1.0), name="Sheet")
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    vv = ext.core.cwf.vertex_vectors
    c = np.array([0.5, 0.5, 0.0])
    kfs = []
    for frame, deg in ((1, 0.0), (20, 45.0), (40, 100.0)):
        t = np.array([np.cos(np.radians(deg)), np.sin(np.radians(deg)), 0.0])
        while len(ob.cwf.layer.strokes):
            api.remove_stroke(ob, 0)
        api.add_stroke(ob, c + np.linspace(-0.35, 0.35, 5)[:, None] * t, role='CREST',
                       wavelength=LAM, amplitude=AMP, width=0.3)
        kfs.append(api.get_keyframe(ob, api.add_keyframe(ob, frame, kind='DESIGNED')))
    for a, b in zip(kfs, kfs[1:]):
        live = (a.amp > 0) & (b.amp > 0)
        assert np.sum((vv(mesh, a.omega) * vv(mesh, b.omega))[live]) > 0   # the short way
