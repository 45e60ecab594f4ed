"""Heat-method distance and kinetic weights on meshes of several islands (issue 12)."""
import numpy as np

from core.geodesic import heat_geodesic_distance
from core.interpolation.weights import WEIGHT_CAP, kinetic_vertex_weights
from core.mesh import TriMesh
from core.regions import labels_from_regions, region_from_faces
from tests.core.fixtures import cylinder, icosphere


def two_islands():
    V1, F1 = icosphere(3)
    V2, F2 = cylinder(24, 10, 1.0, 0.5)
    return (TriMesh(np.vstack([V1, V2 + [3.0, 0, 0]]), np.vstack([F1, F2 + len(V1)])),
            TriMesh(V1, F1), len(V1))


def test_distance_per_island_equals_the_island_alone():
    mesh, alone, n1 = two_islands()
    d = heat_geodesic_distance(mesh, np.array([7]))
    # the same heat time t = t_factor · h² (h: the mean edge length of the mesh given)
    ref = heat_geodesic_distance(alone, np.array([7]),
                                 (mesh.mean_edge_length / alone.mean_edge_length) ** 2)
    np.testing.assert_allclose(d[:n1], ref, rtol=0, atol=1e-10)
    assert np.all(np.isinf(d[n1:]))
    # on the sphere it is a distance: ≈ the great-circle distance (heat method, coarse mesh)
    gc = np.arccos(np.clip(alone.V @ alone.V[7], -1, 1))
    assert np.abs(ref - gc).max() < 0.1 and np.corrcoef(ref, gc)[0, 1] > 0.999
    # sources on both islands: both finite, each the island's own
    d2 = heat_geodesic_distance(mesh, np.array([7, n1 + 30]))
    np.testing.assert_allclose(d2[:n1], ref, atol=1e-10)
    assert np.all(np.isfinite(d2))


def test_kinetic_weights_freeze_islands_without_an_edit():
    mesh, _, n1 = two_islands()
    sel = np.zeros(mesh.n_faces, bool)
    sel[:10] = True
    labels = labels_from_regions(mesh, [region_from_faces(mesh, sel, 1)])
    w = kinetic_vertex_weights(mesh, labels)
    assert np.all(w[n1:] == WEIGHT_CAP)
    assert np.all(np.isfinite(w)) and w[:n1].min() == 1.0 and np.all(w >= 1.0)
