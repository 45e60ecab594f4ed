"""Tangent fields ↔ one-forms, vector heat, smooth fields (core/fields.py)."""
import numpy as np
import pytest

from core.errors import CWFError
from core.fields import (VectorHeat, omega_from_vectors, orient_line_field, plane_wave_omega,
                         principal_direction_field,
                         project_to_tangent, smoothest_vector_field, vectors_from_omega)
from core.mesh import TriMesh
from tests.core.fixtures import flat_grid, icosphere


@pytest.fixture(scope="module")
def grid():
    return TriMesh(*flat_grid(12, 1.0, jitter=0.3))


@pytest.fixture(scope="module")
def sphere():
    return TriMesh(*icosphere(3))


def test_constant_field_gives_plane_wave_and_back(grid):
    k = np.array([3.0, -2.0, 0.0])
    om = omega_from_vectors(grid, np.tile(k, (grid.n_vertices, 1)))
    np.testing.assert_allclose(om, plane_wave_omega(grid, k), atol=1e-15)
    np.testing.assert_allclose(omega_from_vectors(grid, np.tile(k, (grid.n_faces, 1)), "face"),
                               om, atol=1e-15)
    np.testing.assert_allclose(vectors_from_omega(grid, om), np.tile(k, (grid.n_vertices, 1)),
                               atol=1e-12)
    np.testing.assert_allclose(vectors_from_omega(grid, om, "face"),
                               np.tile(k, (grid.n_faces, 1)), atol=1e-12)
    # midpoint rule by hand on one edge
    rng = np.random.default_rng(0)
    X = rng.standard_normal((grid.n_vertices, 3))
    a, b = grid.E[7]
    assert abs(omega_from_vectors(grid, X)[7]
               - 0.5 * (X[a] + X[b]) @ (grid.V[b] - grid.V[a])) < 1e-15


def test_vector_heat_single_source_flat_is_constant(grid):
    vh = VectorHeat(grid)
    v = np.array([[0.3, 0.4, 0.0]])
    X = vh.extend([84], v)
    # one source: magnitude exactly the source's; the source keeps its vector
    np.testing.assert_allclose(np.linalg.norm(X, axis=1), 0.5, rtol=1e-9)
    np.testing.assert_allclose(X[84], v[0], atol=1e-12)
    # flat: parallel transport is trivial, so the field is constant away from the boundary
    # (geometry-central's boundary treatment bends it there by up to ~0.1 rad)
    err = np.linalg.norm(X - v, axis=1)
    interior = ~grid.boundary_vertices
    assert err[interior].max() < 0.01 and err.max() < 0.1
    # frames are orthonormal and tangent
    assert np.abs(np.sum(vh.frame_x * vh.frame_y, 1)).max() < 1e-12
    assert np.abs(vh.frame_x[:, 2]).max() < 1e-12


def test_vector_heat_two_sources_magnitude_is_scalar_extension(sphere):
    vh = VectorHeat(sphere)
    src = [0, 5]
    vecs = project_to_tangent(sphere, src, [[0, 0, 1.0], [1.0, 0, 0]])
    vecs = vecs / np.linalg.norm(vecs, axis=1, keepdims=True) * np.array([[2.0], [4.0]])
    X = vh.extend(src, vecs)
    mag = vh.extend_scalar(src, [2.0, 4.0])
    np.testing.assert_allclose(np.linalg.norm(X, axis=1), mag, rtol=1e-6)
    # tangent everywhere, and the sources keep their direction
    assert np.abs(np.sum(X * vh.frame_n, 1)).max() < 1e-9 * mag.max()
    for i, v in enumerate(src):
        cos = X[v] @ vecs[i] / (np.linalg.norm(X[v]) * np.linalg.norm(vecs[i]))
        assert cos > 0.99


def test_smoothest_field_is_unit_tangent_smooth_and_deterministic(sphere, grid):
    X = smoothest_vector_field(sphere)
    nrm = np.linalg.norm(X, axis=1)
    assert np.all((np.abs(nrm - 1) < 1e-12) | (nrm == 0))
    vh = VectorHeat(sphere)
    assert np.abs(np.sum(X * vh.frame_n, 1)).max() < 1e-12
    E = sphere.E
    assert np.median(np.sum(X[E[:, 0]] * X[E[:, 1]], 1)) > 0.98   # 0.989 here
    assert np.array_equal(X, smoothest_vector_field(sphere))
    # flat grid: nearly constant away from the boundary (geometry-central's boundary frames)
    Xg = smoothest_vector_field(grid)
    far = np.all(np.abs(grid.V[:, :2] - 0.5) < 0.25, axis=1)
    assert np.linalg.norm(Xg[far] - Xg[far].mean(0), axis=1).max() < 0.1


def test_errors(grid):
    vh = VectorHeat(grid)
    n = grid.n_vertices
    with pytest.raises(CWFError, match=f"vertices: vertex {n} out of range for {n} vertices"):
        vh.extend([n], [[1.0, 0, 0]])
    with pytest.raises(CWFError, match=r"values: expected shape \(1, 3\)"):
        vh.extend([0], [[1.0, 0]])
    with pytest.raises(CWFError, match="no tangent component"):
        vh.extend([0], [[0, 0, 1.0]])
    with pytest.raises(CWFError, match="at least one source"):
        vh.extend([], np.zeros((0, 3)))
    with pytest.raises(CWFError, match="t_coef: expected a number > 0"):
        VectorHeat(grid, 0.0)
    with pytest.raises(CWFError, match="where: expected 'vertex' or 'face'"):
        vectors_from_omega(grid, np.zeros(grid.n_edges), "edge")


def test_orient_line_field_and_principal_directions():
    from tests.core.fixtures import cylinder
    mesh = TriMesh(*cylinder(48, 30, height=2.0, radius=0.5))
    rng = np.random.default_rng(2)
    # a constant field with random signs is oriented back to one sign
    D = np.tile([0.0, 0.0, 1.0], (mesh.n_vertices, 1)) * rng.choice([-1.0, 1.0], (mesh.n_vertices, 1))
    O = orient_line_field(mesh, D)
    assert np.all(np.abs(O) == np.abs(D))
    assert np.all(O[:, 2] == O[0, 2])
    # cylinder: minimal curvature along the axis, maximal around it
    dmin = principal_direction_field(mesh, "min")
    dmax = principal_direction_field(mesh, "max")
    assert np.abs(dmin[:, 2]).min() > 0.999
    assert np.abs(dmax[:, 2]).max() < 0.05
    E = mesh.E
    assert np.sum(dmin[E[:, 0]] * dmin[E[:, 1]], 1).min() > 0.99      # oriented, no seam
    assert np.sum(dmax[E[:, 0]] * dmax[E[:, 1]], 1).min() > 0.9
    with pytest.raises(CWFError, match="which: expected 'min' or 'max'"):
        principal_direction_field(mesh, "mean")
    with pytest.raises(CWFError, match=r"D: expected shape"):
        orient_line_field(mesh, D[:3])
