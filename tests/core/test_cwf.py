import numpy as np
import pytest

from core.cwf import (CWF, Keyframe, compatibility_energy, consistency_split, corner_vectors,
                      edge_incompatibility, face_vectors, project_corner_vectors, rotate,
                      unit_energy, unit_phase, validate_cwf, vector_field_to_omega,
                      vertex_a_omega2, vertex_vectors)
from core.errors import CWFError
from core.io import read_omega, read_zvals
from core.mesh import TriMesh
from tests.core.fixtures import BUNNY, bunny, cylinder, disc, icosphere


def _plane_wave(mesh, v):
    return mesh.d0 @ (mesh.V @ v)


@pytest.mark.parametrize("fixture", [bunny, disc, cylinder])
def test_corner_vectors_satisfy_their_edges_and_project_back(fixture):
    m = TriMesh(*fixture())
    om = np.random.default_rng(0).normal(size=m.n_edges)
    U = corner_vectors(m, om)
    e0, e1, r0, r1, s0, s1 = m.corner_frames()
    assert np.abs(np.einsum("fck,fck->fc", U, r0) - s0 * om[e0]).max() < 1e-12
    assert np.abs(np.einsum("fck,fck->fc", U, r1) - s1 * om[e1]).max() < 1e-12
    n = m.face_normals[:, None, :]
    assert np.abs(np.einsum("fck,fck->fc", U, np.broadcast_to(n, U.shape))).max() < 1e-10
    assert np.abs(project_corner_vectors(m, U) - om).max() < 1e-13


def test_plane_wave_vectors_are_recovered_on_flat_disc():
    m = TriMesh(*disc(5, seed=2))
    v = np.array([4.0, -1.5, 0.0])
    om = vector_field_to_omega(m, np.tile(v, (m.n_vertices, 1)))
    assert np.abs(om - _plane_wave(m, v)).max() < 1e-14
    assert np.abs(corner_vectors(m, om) - v).max() < 1e-12
    assert np.abs(face_vectors(m, om) - v).max() < 1e-12
    assert np.abs(vertex_vectors(m, om) - v).max() < 1e-12
    om_f = vector_field_to_omega(m, np.tile(v, (m.n_faces, 1)), where="face")
    assert np.abs(om_f - om).max() < 1e-14
    # a|ω|² = a |v|² for a plane wave
    a = np.full(m.n_vertices, 0.3)
    assert np.allclose(vertex_a_omega2(m, a, om), 0.3 * v @ v, rtol=1e-12)


def test_consistency_split_properties():
    m = TriMesh(*bunny())
    om = read_omega(BUNNY / "omega.txt", m.n_edges)
    z = read_zvals(BUNNY / "zvals.txt", m.n_vertices)
    com, dom = consistency_split(m, om, z)
    assert np.array_equal(com + dom, om) or np.abs(com + dom - om).max() < 1e-14
    assert dom.min() >= -np.pi and dom.max() < np.pi
    zt = z / np.abs(z)
    assert np.abs(edge_incompatibility(m, com, zt)).max() < 1e-12    # ω_com exactly compatible
    k = (com - (np.angle(z)[m.E[:, 1]] - np.angle(z)[m.E[:, 0]])) / (2 * np.pi)
    assert np.abs(k - np.round(k)).max() < 1e-12


def test_consistency_split_of_consistent_field_is_identity():
    m = TriMesh(*disc(5))
    v = np.array([2.0, 1.0, 0.0])
    om = _plane_wave(m, v)
    z = np.exp(1j * (m.V @ v))
    com, dom = consistency_split(m, om, z)
    assert np.abs(dom).max() < 1e-12


def test_energies_vanish_on_plane_wave_and_match_definition():
    m = TriMesh(*icosphere(2))
    v = np.array([1.0, 2.0, 0.5])
    z = np.exp(1j * (m.V @ v))
    om = _plane_wave(m, v)   # exact difference of the phase: compatible on every edge
    assert compatibility_energy(m, om, z) < 1e-24
    assert unit_energy(m, z) < 1e-24
    z2 = 2 * z
    assert np.isclose(unit_energy(m, z2), 9 * m.vertex_areas.sum())
    assert np.isclose(compatibility_energy(m, om + 0.1, z),
                      np.sum(m.edge_areas * np.abs(np.exp(0.1j) - 1) ** 2))


def test_cwf_from_full_z_and_validation():
    m = TriMesh(*disc(3))
    z = np.full(m.n_vertices, 0.5 + 0.5j)
    z[0] = 0
    c = CWF.from_full_z(m, np.zeros(m.n_edges), z)
    assert c.z[0] == 0 and np.isclose(abs(c.z[1]), 1) and np.isclose(c.amp[1], 2 ** -0.5)
    assert np.allclose(c.full_z(), z)
    with pytest.raises(CWFError, match=rf"omega: expected shape \({m.n_edges},\), got \(3,\)"):
        validate_cwf(m, omega=np.zeros(3))
    with pytest.raises(CWFError, match=r"amp: negative amplitude at vertex 2"):
        a = np.ones(m.n_vertices)
        a[2] = -1
        validate_cwf(m, amp=a)
    with pytest.raises(CWFError, match=r"z: non-finite value at index 4"):
        zz = np.ones(m.n_vertices, complex)
        zz[4] = np.nan
        validate_cwf(m, z=zz)
    with pytest.raises(CWFError, match=r"where: expected 'vertex' or 'face'"):
        vector_field_to_omega(m, np.zeros((m.n_vertices, 3)), where="edge")


def test_unit_phase_is_z_over_its_modulus_and_zero_at_zero():
    z = np.array([3 + 4j, 0j, -2.0, 1e-300j])
    u = unit_phase(z)
    np.testing.assert_allclose(u[[0, 2, 3]], [0.6 + 0.8j, -1.0, 1j], rtol=1e-15)
    assert u[1] == 0
    rng = np.random.default_rng(4)
    z = rng.standard_normal((5, 7)) + 1j * rng.standard_normal((5, 7))
    assert np.allclose(np.abs(unit_phase(z)), 1.0, atol=1e-15)
    np.testing.assert_allclose(np.abs(z) * unit_phase(z), z, rtol=1e-15)


def test_rotate_is_rodrigues_about_the_axis():
    """Quarter turn about z maps x to y; any rotation keeps lengths and the axial part, and
    a precomputed axis·u gives the same rotation."""
    x = np.array([[1.0, 0, 0]])
    np.testing.assert_allclose(rotate(x, np.array([[0, 0, 1.0]]), np.array([np.pi / 2])),
                               [[0, 1.0, 0]], atol=1e-15)
    rng = np.random.default_rng(1)
    u = rng.standard_normal((4, 3, 3))
    n = rng.standard_normal((4, 3, 3))
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    t = rng.uniform(-np.pi, np.pi, (4, 3))
    r = rotate(u, n, t)
    np.testing.assert_allclose(np.linalg.norm(r, axis=-1), np.linalg.norm(u, axis=-1),
                               rtol=1e-14)
    np.testing.assert_allclose(np.sum(r * n, -1), np.sum(u * n, -1), atol=1e-14)
    np.testing.assert_allclose(rotate(u, n, t, axial=np.sum(n * u, -1)), r, atol=1e-15)
    np.testing.assert_allclose(rotate(r, n, -t), u, atol=1e-14)


def test_keyframe_pairs_a_frame_with_a_cwf():
    mesh = TriMesh(*disc(rings=2, seed=1))
    c = CWF(np.zeros(mesh.n_edges), np.ones(mesh.n_vertices), np.ones(mesh.n_vertices, complex))
    k = Keyframe(np.int64(4), c)
    assert k.frame == 4 and type(k.frame) is int and k.cwf is c
    with pytest.raises(AttributeError):
        k.frame = 5                                     # frozen
    with pytest.raises(CWFError, match="frame: expected an integer, got 2.5"):
        Keyframe(2.5, c)
    with pytest.raises(CWFError, match="cwf: expected a core.cwf.CWF, got tuple"):
        Keyframe(1, (c.omega, c.amp, c.z))


def test_corner_vectors_of_a_face_subset_equal_the_full_ones_bit_for_bit():
    mesh = TriMesh(*bunny())
    w = read_omega(BUNNY / "omega.txt")
    faces = np.array([5, 17, 400, 999])
    assert np.array_equal(corner_vectors(mesh, w, faces), corner_vectors(mesh, w)[faces])
