"""core.line_field: vertex connection, smoothest line field, smoothest orientation."""
import numpy as np
import pytest

from core.errors import CWFError
from core.line_field import VertexConnection
from core.mesh import TriMesh

from .fixtures import cylinder, disc, flat_grid


def _wrap(x):
    return np.angle(np.exp(1j * x))


@pytest.mark.parametrize("field", ["axial", "around"])
def test_parallel_fields_on_a_cylinder_are_transported_exactly(field):
    """The cylinder is intrinsically flat: e_z and e_θ are parallel, so φ_j − φ_i = ρ_ij."""
    V, F = cylinder(16, 6)
    c = VertexConnection(TriMesh(V, F))
    D = np.tile([0.0, 0.0, 1.0], (len(V), 1)) if field == "axial" else \
        np.stack([-V[:, 1], V[:, 0], 0 * V[:, 0]], 1)
    phi = c.angles(D)
    E = c.mesh.E
    assert np.abs(_wrap(phi[E[:, 1]] - phi[E[:, 0]] - c.rho)).max() < 1e-12
    u = np.exp(2j * phi)
    assert np.abs(c.line_laplacian() @ u).max() < 1e-12          # a parallel line field
    P = D - c.normal * np.sum(D * c.normal, 1, keepdims=True)      # D in the tangent planes
    np.testing.assert_allclose(c.vectors(phi), P / np.linalg.norm(P, axis=1, keepdims=True),
                               atol=1e-12)


def test_frames_are_orthonormal_and_right_handed():
    V, F = disc(4)
    c = VertexConnection(TriMesh(V, F))
    X, Y, N = c.frame_x, c.frame_y, c.normal
    np.testing.assert_allclose(np.einsum("nk,nk->n", X, Y), 0, atol=1e-15)
    np.testing.assert_allclose(np.cross(X, Y), N, atol=1e-15)
    with pytest.raises(ValueError):
        c.rho[0] = 1.0                                             # read-only


def test_smoothing_keeps_a_coherent_field_and_kills_index_half():
    V, F = disc(12)
    c = VertexConnection(TriMesh(V, F))
    th = np.arctan2(V[:, 1], V[:, 0])
    r = np.linalg.norm(V[:, :2], axis=1)
    q = np.exp(2j * c.angles(np.tile([np.cos(0.4), np.sin(0.4), 0.0], (len(V), 1))))
    u = c.smooth_lines(q, np.ones(len(V)), 4.0)
    assert np.abs(u - q).max() < 1e-5                              # only ε = 1e-6 bias
    half = np.exp(2j * c.angles(np.stack([np.cos(th / 2), np.sin(th / 2), 0 * th], 1)))
    u = c.smooth_lines(half, np.ones(len(V)), 4.0)
    assert np.abs(u[r < 0.1]).max() < 0.5 < 0.9 < np.abs(u[r > 0.5]).min()


def test_orientation_of_orientable_and_non_orientable_fields():
    V, F = disc(12)
    mesh = TriMesh(V, F)
    c = VertexConnection(mesh)
    th = np.arctan2(V[:, 1], V[:, 0])
    r = np.linalg.norm(V[:, :2], axis=1)
    W = np.ones(mesh.n_edges)
    # radial lines with scrambled signs: orientable (index 1), recovered up to one global sign
    rng = np.random.default_rng(3)
    phi = c.angles(np.stack([np.cos(th), np.sin(th), 0 * th], 1)) + np.pi * rng.integers(0, 2, len(V))
    s = c.orient(phi, W)
    sign = np.where(s >= 0, 1.0, -1.0)
    radial = sign * np.cos(phi - c.angles(np.stack([np.cos(th), np.sin(th), 0 * th], 1)))
    away = r > 0.2
    assert np.all(radial[away] > 0.99) or np.all(radial[away] < -0.99)
    assert np.all(c.agreement(phi, sign, W)[away] == pytest.approx(1.0, abs=1e-12))
    # index ½ (φ = θ/2): no orientation exists; the disagreement is confined to a thin seam
    phi = c.angles(np.stack([np.cos(th / 2), np.sin(th / 2), 0 * th], 1))
    s = c.orient(phi, W)
    sign = np.where(s >= 0, 1.0, -1.0)
    a = c.agreement(phi, sign, W)
    bad = a < 0.5
    assert 0 < bad.mean() < 0.08
    assert np.abs(s).max() > 1.0                                   # rms 1, not uniform
    np.testing.assert_array_equal(c.orient(phi, W), s)             # deterministic


def test_flat_grid_has_zero_holonomy():
    V, F = flat_grid(6, jitter=0.3)
    c = VertexConnection(TriMesh(V, F))
    phi = c.angles(np.tile([1.0, 2.0, 0.0], (len(V), 1)))
    E = c.mesh.E
    assert np.abs(_wrap(phi[E[:, 1]] - phi[E[:, 0]] - c.rho)).max() < 1e-13
