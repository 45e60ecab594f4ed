"""Arrow placement on known meshes (plane, sphere) through cwf_addon.authoring.sources and the operators."""
import importlib
import math

import bpy
import numpy as np
import pytest
from mathutils import Matrix

from tests.addon.helpers import ctx, grid_object, sphere_object


def test_source_add_on_plane_snaps_point_and_projects_direction(ext):
    ob = grid_object(ext, n=8, size=2.0)
    with ctx(ob):
        bpy.ops.cwf.source_add(location=(0.7, 1.3, 0.4), direction=(3, 4, 2), wavelength=0.25,
                               amplitude=0.02, radius=1.0)
    src = ob.cwf.sources[0]
    np.testing.assert_allclose(src.location, (0.7, 1.3, 0.0), atol=1e-6)
    np.testing.assert_allclose(src.direction, (0.6, 0.8, 0.0), atol=1e-6)
    assert (src.wavelength, src.amplitude, src.radius) == pytest.approx((0.25, 0.02, 1.0))
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    p = ext.cwf_addon.viewport.picking.surface_point(mesh.V, mesh.F, src.triangle, src.barycentric)
    np.testing.assert_allclose(p, (0.7, 1.3, 0.0), atol=1e-6)
    v = ext.cwf_addon.authoring.sources.frequency_vector(src)
    np.testing.assert_allclose(v, 8 * np.pi * np.array([0.6, 0.8, 0.0]), rtol=1e-6)


def test_click_and_drag_on_plane(ext):
    ob = grid_object(ext, n=8, size=1.0)
    arrows = ext.cwf_addon.authoring.sources
    eye = np.array([0.3, -1.0, 2.0])
    hit = arrows.hit_from_ray(ob, eye, np.array([0.4, 0.5, 0.0]) - eye)
    tri, bary, point, normal = hit
    np.testing.assert_allclose(point, (0.4, 0.5, 0.0), atol=1e-12)
    np.testing.assert_allclose(np.abs(normal), (0, 0, 1), atol=1e-12)
    d, lam = arrows.drag_from_ray(point, normal, eye, np.array([0.7, 0.9, 0.0]) - eye)
    np.testing.assert_allclose(d, (0.6, 0.8, 0.0), atol=1e-12)
    assert lam == pytest.approx(0.5, abs=1e-12)
    i = arrows.place_from_hit(ob, hit, d, lam)
    src = ob.cwf.sources[i]
    np.testing.assert_allclose(src.location, (0.4, 0.5, 0.0), atol=1e-6)
    assert src.wavelength == pytest.approx(0.5)
    # re-drag the same arrow: the item is updated, not duplicated
    d2, lam2 = arrows.drag_from_ray(point, normal, eye, np.array([0.4, 0.8, 0.0]) - eye)
    assert arrows.place_from_hit(ob, hit, d2, lam2, index=i) == i
    assert len(ob.cwf.sources) == 1
    np.testing.assert_allclose(ob.cwf.sources[0].direction, (0, 1, 0), atol=1e-6)
    assert ob.cwf.sources[0].wavelength == pytest.approx(0.3, abs=1e-6)
    assert arrows.hit_from_ray(ob, eye, (0, -1.0, 0)) is None          # looking away


def test_click_and_drag_on_sphere(ext):
    ob, _ = sphere_object(ext, level=3)
    arrows = ext.cwf_addon.authoring.sources
    hit = arrows.hit_from_ray(ob, (3.0, 0.01, 0.02), (-1.0, 0.0, 0.0))
    tri, bary, point, normal = hit
    assert point[0] == pytest.approx(1.0, abs=0.01) and point[0] <= 1.0
    assert normal @ np.array([1.0, 0, 0]) > 0.99
    # drag towards +z as seen from +x: the arrow points along +z, tangent to the hit face
    d, lam = arrows.drag_from_ray(point, normal, (3.0, 0.01, 0.32), (-1.0, 0.0, 0.0))
    assert abs(d @ normal) < 1e-12 and d[2] > 0.99
    assert lam == pytest.approx(0.3, rel=0.02)
    i = arrows.place_from_hit(ob, hit, d, lam)
    v = arrows.frequency_vector(ob.cwf.sources[i])
    np.testing.assert_allclose(v, 2 * np.pi / lam * d, rtol=1e-5, atol=1e-5)


def test_arrow_segments_follow_the_object_transform(ext):
    ob = grid_object(ext)
    with ctx(ob):
        bpy.ops.cwf.source_add(location=(0.5, 0.5, 0), direction=(1, 0, 0), wavelength=0.2)
    ob.matrix_world = Matrix.Translation((1, 2, 3)) @ Matrix.Rotation(math.pi / 2, 4, 'Z')
    base, tip = ext.cwf_addon.authoring.sources.arrow_segments(ob)
    np.testing.assert_allclose(base, [[0.5, 2.5, 3.0]], atol=1e-6)
    np.testing.assert_allclose(tip, [[0.5, 2.7, 3.0]], atol=1e-6)
    overlay = importlib.import_module(f"{ext.__name__}.cwf_addon.viewport.overlay")
    lines = overlay.arrow_lines(base, tip, normals=[[0, 0, 1]])
    assert lines.shape == (6, 3)
    np.testing.assert_allclose(lines[[0, 1]], [base[0], tip[0]], atol=1e-6)   # the shaft
    np.testing.assert_allclose(lines[[2, 4]], [tip[0], tip[0]], atol=1e-6)    # head strokes
    assert np.allclose(lines[:, 2], 3.0)                                        # tangent plane
    assert overlay.wavelength_label(0.25) == "λ 0.25"
    units = bpy.context.scene.unit_settings
    units.system = 'METRIC'
    assert overlay.wavelength_label(0.25, units) == "λ 25 cm"


def test_tool_and_snap_operators(ext):
    ob = grid_object(ext)
    with ctx(ob), pytest.raises(RuntimeError, match="source tool is interactive"):
        bpy.ops.cwf.source_tool('INVOKE_DEFAULT')      # no modal operators in the bpy module
    with ctx(ob):
        bpy.ops.cwf.source_add(location=(0.25, 0.25, 0), direction=(0, 1, 0), wavelength=0.1)
    src = ob.cwf.sources[0]
    src.location = (0.75, 0.5, 0.3)                 # edited in the panel, off the surface
    src.direction = (0.0, 1.0, 1.0)
    with ctx(ob):
        bpy.ops.cwf.source_snap()
    np.testing.assert_allclose(src.location, (0.75, 0.5, 0.0), atol=1e-6)
    np.testing.assert_allclose(src.direction, (0, 1, 0), atol=1e-6)
    with ctx(ob), pytest.raises(RuntimeError, match="no component in the tangent plane"):
        bpy.ops.cwf.source_add(location=(0.5, 0.5, 0), direction=(0, 0, 1))
    with ctx(ob):
        bpy.ops.cwf.source_remove()
    assert len(ob.cwf.sources) == 0


def test_tool_drag_state_places_picks_and_redrags(ext):
    ob = grid_object(ext, n=8, size=1.0)
    drag = ext.cwf_addon.authoring.sources.ArrowDrag(ob)
    eye = np.array([0.5, 0.5, 2.0])

    def ray(x, y):
        return eye, np.array([x, y, 0.0]) - eye
    assert not drag.press(ray(3.0, 3.0)) and len(ob.cwf.sources) == 0      # missed
    assert drag.press(ray(0.25, 0.25)) and len(ob.cwf.sources) == 0        # nothing yet
    drag.move(ray(0.35, 0.25))
    assert drag.move(ray(0.25, 0.65)) == 0 and len(ob.cwf.sources) == 1
    assert drag.release() == 0 and not drag.active
    src = ob.cwf.sources[0]
    np.testing.assert_allclose(src.location, (0.25, 0.25, 0), atol=1e-6)
    np.testing.assert_allclose(src.direction, (0, 1, 0), atol=1e-6)
    assert src.wavelength == pytest.approx(0.4, abs=1e-6)
    # pick it again (as the screen-space pick would) and drag it to a new direction
    assert drag.press(ray(0.9, 0.9), picked=0)
    drag.move(ray(0.55, 0.25))
    drag.release()
    assert len(ob.cwf.sources) == 1
    np.testing.assert_allclose(src.location, (0.25, 0.25, 0), atol=1e-6)     # point kept
    np.testing.assert_allclose(src.direction, (1, 0, 0), atol=1e-6)
    assert src.wavelength == pytest.approx(0.3, abs=1e-6)


class _Event:
    def __init__(self, type, value, x=0.0, y=0.0, region=None):
        ox, oy = (region.x, region.y) if region is not None else (0, 0)
        self.type, self.value = type, value
        self.mouse_x, self.mouse_y = int(round(x)) + ox, int(round(y)) + oy   # window pixels


def test_source_tool_modal_with_synthetic_events(ext):
    """The modal handler with the startup file's 3D view (events are synthetic: the bpy
    module has no event loop). A 20-unit grid spans a few hundred pixels in that view."""
    ob = grid_object(ext, n=8, size=20.0)
    tool = bpy.types.CWF_OT_source_tool
    reports = []

    class Fake:                        # what modal() needs from the operator instance
        _drag = ext.cwf_addon.authoring.sources.ArrowDrag(ob)
        _region = _rv3d = None

        def report(self, kind, msg):
            reports.append((kind, msg))
    with ctx(ob):
        region, rv3d = bpy.context.region, bpy.context.region_data
        Fake._region, Fake._rv3d = region, bpy.context.area.spaces.active.region_3d
        assert region.type == 'WINDOW' and Fake._rv3d == rv3d
        P = np.array(rv3d.perspective_matrix)

        def px(x, y):
            return ext.cwf_addon.viewport.picking.project_points(P, region.width, region.height,
                                                  [[x, y, 0.0]])[0]

        def send(type, value, x, y):
            return tool.modal(Fake(), bpy.context, _Event(type, value, *px(x, y), region))
        assert send('LEFTMOUSE', 'PRESS', 5, 5) == {'RUNNING_MODAL'}
        assert send('MOUSEMOVE', 'NOTHING', 5, 13) == {'RUNNING_MODAL'}
        assert send('LEFTMOUSE', 'RELEASE', 5, 13) == {'RUNNING_MODAL'}
        src = ob.cwf.sources[0]
        tol = 0.15                                    # one pixel is ~0.05 units here
        np.testing.assert_allclose(src.location, (5, 5, 0), atol=tol)
        np.testing.assert_allclose(src.direction, (0, 1, 0), atol=0.02)
        assert src.wavelength == pytest.approx(8.0, abs=2 * tol)
        # pick the arrow on its shaft and re-drag it along +x
        send('LEFTMOUSE', 'PRESS', 5, 10)
        send('MOUSEMOVE', 'NOTHING', 11, 5)
        send('LEFTMOUSE', 'RELEASE', 11, 5)
        assert len(ob.cwf.sources) == 1
        np.testing.assert_allclose(src.location, (5, 5, 0), atol=tol)
        np.testing.assert_allclose(src.direction, (1, 0, 0), atol=0.02)
        assert src.wavelength == pytest.approx(6.0, abs=2 * tol)
        # a click outside the view region (e.g. on the sidebar) and one on the sky pass
        # through; Esc ends the tool
        outside = _Event('LEFTMOUSE', 'PRESS', region.width + 5, 10, region)
        assert tool.modal(Fake(), bpy.context, outside) == {'PASS_THROUGH'}
        corner = _Event('LEFTMOUSE', 'PRESS', 2, region.height - 2, region)     # the sky
        assert tool.modal(Fake(), bpy.context, corner) == {'PASS_THROUGH'}
        assert len(ob.cwf.sources) == 1
        assert tool.modal(Fake(), bpy.context, _Event('ESC', 'PRESS')) == {'FINISHED'}
    assert reports == []
