import igl
import numpy as np
import pytest

from core.errors import CWFError, MeshError
from core.mesh import TriMesh
from tests.core.fixtures import (bunny, cylinder, disc, flat_grid, icosphere, one_triangle,
                                 tetrahedron, two_triangle_square)

ALL = [one_triangle, two_triangle_square, tetrahedron, flat_grid, disc, cylinder, icosphere, bunny]


def test_edges_sorted_oriented_and_unique():
    m = TriMesh(*bunny())
    E = m.E
    assert np.all(E[:, 0] < E[:, 1])
    key = E[:, 0] * m.n_vertices + E[:, 1]
    assert np.all(np.diff(key) > 0)           # strictly increasing: sorted and unique
    assert m.n_vertices - m.n_edges + m.n_faces == 2   # closed genus-0 bunny


def test_face_edges_opposite_corner_and_signs():
    m = TriMesh(*two_triangle_square())
    F, E, FE, S = m.F, m.E, m.face_edges, m.face_edge_signs
    for f in range(m.n_faces):
        for j in range(3):
            a, b = F[f, (j + 1) % 3], F[f, (j + 2) % 3]
            assert set(E[FE[f, j]]) == {a, b}
            assert S[f, j] == (1 if a < b else -1)
    # ccw convention: face_edges_ccw[f, k] joins F[f,k], F[f,k+1]
    for f in range(m.n_faces):
        for k in range(3):
            assert set(E[m.face_edges_ccw[f, k]]) == {F[f, k], F[f, (k + 1) % 3]}


@pytest.mark.parametrize("fixture", ALL)
def test_d1_d0_is_zero(fixture):
    m = TriMesh(*fixture())
    assert abs(m.d1 @ m.d0).max() == 0.0


@pytest.mark.parametrize("fixture", ALL)
def test_edge_faces_consistent(fixture):
    m = TriMesh(*fixture())
    EF = m.edge_faces
    for side, sign in ((0, 1), (1, -1)):
        has = EF[:, side] >= 0
        f = EF[has, side]
        # the face lists the edge with the expected traversal sign
        match = (m.face_edges[f] == np.flatnonzero(has)[:, None])
        assert np.all(match.sum(1) == 1)
        assert np.all(m.face_edge_signs[f][match] == sign)
    assert np.array_equal(m.boundary_edges, np.any(EF < 0, axis=1))


@pytest.mark.parametrize("fixture", ALL)
def test_cotan_laplacian_identities(fixture):
    V, F = fixture()
    m = TriMesh(V, F)
    L = m.cotan_laplacian
    assert abs(L - igl.cotmatrix(V, F)).max() < 1e-12
    assert np.abs(L @ np.ones(m.n_vertices)).max() < 1e-12
    assert abs(L - L.T).max() == 0.0
    # -x^T L x = sum_e c_e (x_i - x_j)^2 (Dirichlet energy) on a random field
    x = np.random.default_rng(0).normal(size=m.n_vertices)
    dx = m.d0 @ x
    assert np.isclose(-x @ (L @ x), np.sum(m.cot_weights * dx * dx), rtol=1e-12)


def test_cotan_laplacian_reproduces_linear_functions_on_flat_interior():
    V, F = flat_grid(6, jitter=0.3)
    m = TriMesh(V, F)
    Lx = m.cotan_laplacian @ V[:, 0]
    assert np.abs(Lx[~m.boundary_vertices]).max() < 1e-12


@pytest.mark.parametrize("fixture", ALL)
def test_areas_sum_to_same_total(fixture):
    m = TriMesh(*fixture())
    total = m.face_areas.sum()
    assert np.isclose(m.vertex_areas.sum(), total, rtol=1e-13)
    assert np.isclose(m.edge_areas.sum(), 1.5 * total, rtol=1e-13)   # each face gives ½A to 3 edges
    M = igl.massmatrix(m.V, m.F, igl.MASSMATRIX_TYPE_BARYCENTRIC)
    assert np.abs(M.diagonal() - m.vertex_areas).max() < 1e-15
    assert np.isclose(m.voronoi_mass.sum(), total, rtol=1e-12)


def test_one_triangle_hand_values():
    m = TriMesh(*one_triangle())
    assert np.isclose(m.face_areas[0], 0.5)
    assert np.allclose(m.face_normals[0], [0, 0, 1])
    # right angle at corner 0 -> cot 0; 45° at the others -> cot 1
    assert np.allclose(m.corner_cotangents[0], [0, 1, 1])
    assert m.boundary_edges.all() and m.boundary_vertices.all()
    assert np.allclose(m.edge_areas, 0.25)


@pytest.mark.parametrize("fixture", [bunny, icosphere, tetrahedron])
def test_vertex_normals_match_libigl_area_weighting(fixture):
    V, F = fixture()
    m = TriMesh(V, F)
    N = igl.per_vertex_normals(V, F, igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_AREA)
    assert np.abs(N - m.vertex_normals).max() < 1e-14
    if fixture is icosphere:   # outward on the unit sphere
        assert np.min(np.sum(m.vertex_normals * V, axis=1)) > 0.99


def test_boundary_loops():
    m = TriMesh(*cylinder(16, 6))
    assert m.boundary_edges.sum() == 32 and m.boundary_vertices.sum() == 32
    m = TriMesh(*disc(4))
    r = np.linalg.norm(m.V, axis=1)
    assert np.array_equal(m.boundary_vertices, np.isclose(r, 1.0))


def test_fingerprint_and_with_positions():
    V, F = bunny()
    m = TriMesh(V, F)
    m2 = m.with_positions(V * 2.0)
    assert m2.fingerprint == m.fingerprint
    assert np.array_equal(m2.E, m.E)
    assert np.isclose(m2.face_areas.sum(), 4 * m.face_areas.sum())
    F2 = F.copy()
    F2[[0, 1]] = F2[[1, 0]]
    assert TriMesh(V, F2).fingerprint != m.fingerprint
    with pytest.raises(MeshError, match=r"vertices: expected shape \(502, 3\), got \(3, 3\)"):
        m.with_positions(np.zeros((3, 3)))


def test_arrays_are_read_only():
    m = TriMesh(*bunny())
    for a in (m.V, m.F, m.E, m.face_edges, m.vertex_areas):
        with pytest.raises(ValueError):
            a[0] = 0


# ------------------------------------------------------------------ validation
def _square():
    return two_triangle_square()


def test_error_is_a_value_error():
    assert issubclass(MeshError, CWFError) and issubclass(CWFError, ValueError)


def test_rejects_non_triangles():
    V, _ = _square()
    with pytest.raises(MeshError, match=r"faces: expected triangles, shape \(m, 3\), got \(1, 4\)"):
        TriMesh(V, np.array([[0, 1, 2, 3]]))


def test_rejects_bad_vertex_shape():
    with pytest.raises(MeshError, match=r"vertices: expected shape \(n, 3\), got \(4, 2\)"):
        TriMesh(np.zeros((4, 2)), np.array([[0, 1, 2]]))


def test_rejects_out_of_range():
    V, F = _square()
    F = F.copy()
    F[1, 2] = 7
    with pytest.raises(MeshError, match=r"faces: index 7 out of range for 4 vertices \(face 1\)"):
        TriMesh(V, F)
    F[1, 2] = -1
    with pytest.raises(MeshError, match=r"index -1 out of range"):
        TriMesh(V, F)


def test_rejects_nan_positions():
    V, F = _square()
    V = V.copy()
    V[2, 1] = np.nan
    with pytest.raises(MeshError, match=r"non-finite position at vertex 2"):
        TriMesh(V, F)
    V[2, 1] = np.inf
    with pytest.raises(MeshError, match=r"non-finite position at vertex 2"):
        TriMesh(V, F)


def test_rejects_degenerate_faces():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]])
    F = np.array([[0, 1, 3], [0, 1, 2]])
    with pytest.raises(MeshError, match=r"face 1 is degenerate \(zero area\)"):
        TriMesh(V, F)
    with pytest.raises(MeshError, match=r"face 0 repeats a vertex"):
        TriMesh(V, np.array([[0, 0, 3]]))


def test_rejects_non_manifold_edge():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]])
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(MeshError, match=r"non-manifold edge \(0, 1\)"):
        TriMesh(V, F)


def test_rejects_inconsistent_orientation():
    V, F = _square()
    F = F.copy()
    F[1] = F[1][[0, 2, 1]]
    with pytest.raises(MeshError, match=r"inconsistent orientation at edge \(0, 2\)"):
        TriMesh(V, F)


def test_rejects_bow_tie_vertex():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0]])
    F = np.array([[0, 1, 2], [0, 3, 4]])
    with pytest.raises(MeshError, match=r"non-manifold vertex 0 \(its faces form more than one fan\)"):
        TriMesh(V, F)


def test_rejects_unreferenced_vertices():
    V, F = _square()
    V = np.vstack([V, [[5.0, 5, 5]]])
    with pytest.raises(MeshError, match=r"1 vertices are in no face \(first: vertex 4\)"):
        TriMesh(V, F)


def test_rejects_non_integer_faces():
    V, F = _square()
    with pytest.raises(MeshError, match="indices must be integers"):
        TriMesh(V, F + 0.5)


def test_structured_error_attributes_for_selection():
    # the add-on selects MeshError.indices of MeshError.kind (issue 12, Select Problem Elements)
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]])
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(MeshError, match=r"^faces: non-manifold edge \(0, 1\) is in 3 faces$") as e:
        TriMesh(V, F)
    assert e.value.kind == "edge" and e.value.indices == ((0, 1),)
    V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0]])
    with pytest.raises(MeshError, match="non-manifold vertex 0") as e:
        TriMesh(V, np.array([[0, 1, 2], [0, 3, 4]]))
    assert e.value.kind == "vertex" and e.value.indices == (0,)
    V, F = _square()
    with pytest.raises(MeshError, match=r"^polygon 3 repeats a vertex: \[0, 0, 2\]$") as e:
        TriMesh(V, np.array([[0, 1, 2], [0, 0, 2]]), face_polygons=np.array([1, 3]))
    assert e.value.kind == "polygon" and e.value.indices == (3,)
    with pytest.raises(MeshError, match=r"^faces: index 9 out of range for 4 vertices "
                                        r"\(polygon 5\)$") as e:
        TriMesh(V, np.array([[0, 1, 2], [0, 9, 2]]), face_polygons=np.array([4, 5]))
    assert e.value.kind == "polygon" and e.value.indices == (5,)
    with pytest.raises(MeshError, match=r"face_polygons: expected \(2,\) integers"):
        TriMesh(V, F, face_polygons=np.array([0.5, 1.0]))


def test_components_of_islands():
    V1, F1 = one_triangle()
    V2, F2 = _square()
    mesh = TriMesh(np.vstack([V2 + [5.0, 0, 0], V1]), np.vstack([F2, F1 + len(V2)]))
    assert np.array_equal(mesh.components, [0, 0, 0, 0, 1, 1, 1]) and mesh.n_components == 2
    other = mesh.with_positions(mesh.V + 1.0)
    assert other.components is mesh.components                # topology cache shared
    assert TriMesh(*icosphere(1)).n_components == 1
