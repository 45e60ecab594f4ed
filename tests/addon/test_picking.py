import numpy as np
import pytest

from cwf_addon.viewport.picking import (arrow_tip, closest_point, project_points, unproject_ray, barycentric, drag_to_arrow, face_normals_of,
                         frequency_vector, nearest_vertex, pick_arrow, ray_cast, ray_plane,
                         surface_point, tangent_direction, wavelength_of)
from core.cwf import vector_field_to_omega
from core.errors import CWFError
from core.mesh import TriMesh
from tests.core.fixtures import flat_grid, icosphere, one_triangle


def test_ray_cast_plane_hits_the_point_below():
    V, F = flat_grid(8, 2.0, jitter=0.3, seed=1)
    f, t, b = ray_cast(V, F, (0.7, 1.3, 3.0), (0, 0, -2.0))
    assert f >= 0
    assert t == pytest.approx(1.5, abs=1e-12)          # direction has length 2
    assert np.all(b >= 0) and b.sum() == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(surface_point(V, F, f, b), [0.7, 1.3, 0.0], atol=1e-12)
    np.testing.assert_allclose(barycentric(V, F, f, [0.7, 1.3, 0.0]), b, atol=1e-12)
    # from below (back side) as well
    f2, t2, _ = ray_cast(V, F, (0.7, 1.3, -1.0), (0, 0, 1.0))
    assert f2 == f and t2 == pytest.approx(1.0)


def test_ray_cast_misses_give_minus_one():
    V, F = flat_grid(4)
    f, t, b = ray_cast(V, F, (5.0, 5.0, 1.0), (0, 0, -1.0))
    assert f == -1 and t == np.inf and np.all(np.isnan(b))
    f, _, _ = ray_cast(V, F, (0.5, 0.5, 1.0), (0, 0, 1.0))     # pointing away
    assert f == -1


def test_ray_cast_sphere_takes_the_front_hit():
    V, F = icosphere(3)
    d = np.array([-1.0, -0.5, -0.2])
    o = -4.0 * d / np.linalg.norm(d)
    f, t, b = ray_cast(V, F, o, d)
    p = surface_point(V, F, f, b)
    # the hit lies on the inscribed polyhedron between the in- and circum-radius, on the near side
    r = np.linalg.norm(p)
    assert 0.98 < r <= 1.0 + 1e-12
    np.testing.assert_allclose(p / r, o / np.linalg.norm(o), atol=1e-12)
    np.testing.assert_allclose(o + t * d, p, atol=1e-12)
    n = face_normals_of(V, F, [f])[0]
    assert n @ (p / r) > 0.99                                      # outward face normal


def test_tangent_direction_and_frequency_on_sphere():
    V, F = icosphere(2)
    f, t, b = ray_cast(V, F, (0, 0, 3.0), (0.01, 0.02, -1.0))
    n = face_normals_of(V, F, [f])[0]
    d = tangent_direction(n, (1.0, 0.0, 0.0))
    assert abs(d @ n) < 1e-14 and np.linalg.norm(d) == pytest.approx(1.0)
    assert d[0] > 0.9                                              # near the pole ≈ +x
    v = frequency_vector(d, 0.25)
    np.testing.assert_allclose(v, 8 * np.pi * d, rtol=1e-14)
    assert wavelength_of(v) == pytest.approx(0.25, rel=1e-14)


def test_drag_in_tangent_plane_gives_direction_and_wavelength():
    V, F = flat_grid(4)
    p = np.array([0.4, 0.5, 0.0])
    eye = np.array([0.4, -2.0, 3.0])
    target = np.array([0.7, 0.9, 0.0])                    # drag to this surface point
    q = ray_plane(eye, target - eye, p, (0, 0, 1.0))
    np.testing.assert_allclose(q, target, atol=1e-12)
    d, lam = drag_to_arrow(p, (0, 0, 1.0), q + [0, 0, 0.3])   # normal offset is dropped
    np.testing.assert_allclose(d, [0.6, 0.8, 0.0], atol=1e-12)
    assert lam == pytest.approx(0.5, abs=1e-12)
    np.testing.assert_allclose(arrow_tip(p, d, lam), target, atol=1e-12)
    # the arrow's frequency vector reproduces the plane wave ω_e = v·(x_b − x_a)
    mesh = TriMesh(V, F)
    v = frequency_vector(d, lam)
    om = vector_field_to_omega(mesh, np.tile(v, (mesh.n_vertices, 1)))
    np.testing.assert_allclose(om, mesh.d0 @ (mesh.V @ v), atol=1e-12)
    assert np.max(np.abs(om)) == pytest.approx(2 * np.pi / lam * 0.25 * (0.6 + 0.8), rel=1e-12)


def test_pick_arrow_nearest_segment_within_radius():
    base = np.array([[0.0, 0.0], [100.0, 0.0], [np.nan, np.nan]])
    tip = np.array([[50.0, 0.0], [100.0, 50.0], [np.nan, np.nan]])
    assert pick_arrow(base, tip, (25.0, 4.0), 5.0) == 0
    assert pick_arrow(base, tip, (97.0, 30.0), 5.0) == 1
    assert pick_arrow(base, tip, (75.0, 0.0), 5.0) == -1
    assert pick_arrow(base, tip, (55.0, 0.0), 6.0) == 0              # beyond the tip: clamps
    assert pick_arrow(np.zeros((0, 2)), np.zeros((0, 2)), (0, 0), 10) == -1


def test_nearest_vertex_and_barycentric_roundtrip():
    V, F = one_triangle()
    assert nearest_vertex(F, 0, (0.1, 0.2, 0.7)) == 2
    b = barycentric(V, F, 0, (0.25, 0.25, 0.0))
    np.testing.assert_allclose(b, [0.5, 0.25, 0.25], atol=1e-15)


def test_closest_point_snaps_onto_plane_and_sphere():
    V, F = flat_grid(6, 1.0, jitter=0.2, seed=3)
    f, b, d = closest_point(V, F, (0.31, 0.62, 0.4))
    np.testing.assert_allclose(surface_point(V, F, f, b), [0.31, 0.62, 0.0], atol=1e-12)
    assert d == pytest.approx(0.4, abs=1e-12)
    f, b, d = closest_point(V, F, (1.5, 0.5, 0.0))             # outside: snaps to the border
    np.testing.assert_allclose(surface_point(V, F, f, b), [1.0, 0.5, 0.0], atol=1e-12)
    assert d == pytest.approx(0.5, abs=1e-12)
    V, F = icosphere(2)
    q = np.array([0.3, -0.5, 0.8])
    f, b, d = closest_point(V, F, 2 * q)
    p = surface_point(V, F, f, b)
    # agrees with the ray cast from outside towards the centre within the faceting error
    f2, _, b2 = ray_cast(V, F, 2 * q, -q)
    assert np.linalg.norm(p - surface_point(V, F, f2, b2)) < 0.05
    assert np.linalg.norm(p) > 0.95 and d == pytest.approx(np.linalg.norm(2 * q - p))


def _look_at(eye, target, fov=0.8, near=0.1, far=100.0, aspect=1.5, ortho=False):
    f = np.asarray(target, float) - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, [0, 0, 1.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    Vm = np.eye(4)
    Vm[:3, :3] = np.stack([r, u, -f])
    Vm[:3, 3] = -Vm[:3, :3] @ eye
    Pm = np.zeros((4, 4))
    if ortho:
        Pm[0, 0], Pm[1, 1] = 1 / (2 * aspect), 1 / 2
        Pm[2, 2], Pm[2, 3], Pm[3, 3] = -2 / (far - near), -(far + near) / (far - near), 1
    else:
        t = 1 / np.tan(fov / 2)
        Pm[0, 0], Pm[1, 1] = t / aspect, t
        Pm[2, 2], Pm[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
        Pm[3, 2] = -1
    return Pm @ Vm


@pytest.mark.parametrize("ortho", [False, True])
def test_project_and_unproject_are_inverse_and_hit_the_point(ortho):
    P = _look_at(np.array([3.0, -4.0, 5.0]), [0.5, 0.5, 0.0], ortho=ortho)
    V, F = flat_grid(6)
    pts = np.array([[0.3, 0.6, 0.0], [0.9, 0.1, 0.0], [0.5, 0.5, 0.0]])
    px = project_points(P, 1200, 800, pts)
    assert np.all(np.isfinite(px)) and np.all((px > 0) & (px < [1200, 800]))
    np.testing.assert_allclose(px[2], [600, 400], atol=1e-9)        # the target is centred
    for q, c in zip(pts, px):
        o, d = unproject_ray(P, 1200, 800, c)
        f, t, b = ray_cast(V, F, o, d)
        np.testing.assert_allclose(surface_point(V, F, f, b), q, atol=1e-9)
    behind = project_points(P, 1200, 800, [[6.0, -8.0, 10.0]])      # behind the eye
    assert ortho or np.all(np.isnan(behind))


@pytest.mark.parametrize("call, match", [
    (lambda V, F: ray_cast(V, F, (0, 0, 1), (0, 0, 0)), "direction: expected a non-zero"),
    (lambda V, F: ray_cast(V, F, (0, 0), (0, 0, 1)), r"origin: expected shape \(3,\)"),
    (lambda V, F: surface_point(V, F, 3, (1, 0, 0)), "face: face 3 out of range for 1 faces"),
    (lambda V, F: surface_point(V, F, 0, (0.5, 0.6, 0)), "bary: expected non-negative"),
    (lambda V, F: tangent_direction((0, 0, 1), (0, 0, 2)), "no component in the tangent"),
    (lambda V, F: frequency_vector((1, 0, 0), 0.0), "wavelength: expected a positive"),
    (lambda V, F: frequency_vector((0, 0, 0), 1.0), "direction: expected a non-zero"),
    (lambda V, F: wavelength_of((0, 0, 0)), "zero frequency vector"),
    (lambda V, F: ray_plane((0, 0, 1), (1, 0, 0), (0, 0, 0), (0, 0, 1)), "parallel"),
    (lambda V, F: drag_to_arrow((0, 0, 0), (0, 0, 1), (0, 0, 1)), "below the minimum"),
    (lambda V, F: pick_arrow(np.zeros((2, 2)), np.zeros((1, 2)), (0, 0), 1), "tip: expected"),
    (lambda V, F: surface_point(V, F, True, (1, 0, 0)), "face: expected an integer"),
    (lambda V, F: project_points(np.eye(3), 10, 10, V), r"expected a finite \(4, 4\)"),
    (lambda V, F: unproject_ray(np.zeros((4, 4)), 10, 10, (1, 1)), "singular"),
])
def test_error_messages(call, match):
    V, F = one_triangle()
    with pytest.raises(CWFError, match=match):
        call(V, F)
