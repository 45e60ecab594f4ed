"""Polygon triangulation, polygon-indexed mesh errors, loose/duplicate clean-up (issue 12)."""
import numpy as np
import pytest

from core.errors import MeshError
from core.mesh import TriMesh, validate_mesh
from core.polygons import clean_vertices, polygons_from_lists, triangulate


def areas(V, F):
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]),
                                axis=1)


def signed_area_2d(P):
    return 0.5 * np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1])


def tri(V, polys):
    return triangulate(V, *polygons_from_lists(polys))


def check_cover(V, polys, F, tp):
    """Each polygon → k−2 triangles of positive area, areas summing to the polygon's, all
    oriented like the polygon (+z for these planar cases)."""
    for i, p in enumerate(polys):
        mine = F[tp == i]
        assert mine.shape[0] == len(p) - 2
        assert set(mine.ravel()) <= set(p)
        a = areas(V, mine)
        assert a.min() > 1e-6 * a.sum()
        assert abs(a.sum() - abs(signed_area_2d(V[p][:, :2]))) < 1e-12
        nz = np.cross(V[mine[:, 1]] - V[mine[:, 0]], V[mine[:, 2]] - V[mine[:, 0]])[:, 2]
        assert np.all(nz > 0)


def test_triangles_and_quads_convex_and_concave():
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],          # square
                  [2, 0, 0], [3, 0, 0], [2.2, 0.2, 0], [2, 1, 0],      # concave dart at 6
                  [4, 0, 0], [5, 0, 0], [4, 1, 0]], dtype=float)
    polys = [[0, 1, 2, 3], [5, 6, 7, 4], [8, 9, 10]]                # reflex corner 6
    F, tp = tri(V, polys)
    check_cover(V, polys, F, tp)
    assert np.array_equal(F[tp == 0], [[0, 1, 2], [0, 2, 3]])          # 0–2 diagonal
    assert np.array_equal(F[tp == 1], [[6, 7, 4], [6, 4, 5]])          # concave: 1–3
    assert np.array_equal(tp, [0, 0, 1, 1, 2])


def test_quad_with_a_collinear_corner_t_junction():
    # a triangle with a T-junction corner at 1 (on edge 0–2): the 0–2 diagonal has no area
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0]], dtype=float)
    F, tp = tri(V, [[0, 1, 2, 3]])
    check_cover(V, [[0, 1, 2, 3]], F, tp)


def test_ngons_concave_with_collinear_corners():
    # an L-shaped 8-gon with two T-junction corners and a 5-gon with a collinear corner
    L = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2], [0, 1]], float)
    pent = np.array([[3, 0], [4, 0], [5, 0], [5, 1], [3, 1]], float)
    star = np.array([[np.cos(t) * r, np.sin(t) * r] for t, r in
                     zip(np.arange(10) * np.pi / 5, [1, 0.4] * 5)]) + [8, 0]
    comb = np.vstack([np.c_[np.linspace(0, 1, 11), np.zeros(11)], [[1, 0.3], [0, 0.3]]])
    P = np.vstack([L, pent, star, comb + [11, 0]])          # comb: 9 T-junctions in a row
    V = np.c_[P, np.zeros(len(P))]
    polys = [list(range(8)), list(range(8, 13)), list(range(13, 23)), list(range(23, 36))]
    F, tp = tri(V, polys)
    check_cover(V, polys, F, tp)
    TriMesh(V, F)                                   # a valid manifold mesh


def test_non_planar_ngon_and_two_grids_with_a_split_edge():
    # a 4×4 grid of quads whose middle column edge is split: two neighbouring 5-gons share
    # the T-junction vertex; triangulated, the mesh is valid (issue 12: was "face 59 is
    # degenerate (zero area)")
    n = 4
    x = np.arange(n + 1, dtype=float)
    X, Y = np.meshgrid(x, x, indexing="xy")
    V = np.c_[X.ravel(), Y.ravel(), 0.1 * np.sin(X.ravel() + Y.ravel())]
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    polys = [[idx[i, j], idx[i, j + 1], idx[i + 1, j + 1], idx[i + 1, j]]
             for i in range(n) for j in range(n)]
    m = len(V)
    V = np.vstack([V, 0.5 * (V[idx[1, 2]] + V[idx[2, 2]])])    # split edge idx[1,2]–idx[2,2]
    a = polys.index([idx[1, 1], idx[1, 2], idx[2, 2], idx[2, 1]])
    b = polys.index([idx[1, 2], idx[1, 3], idx[2, 3], idx[2, 2]])
    polys[a] = [idx[1, 1], idx[1, 2], m, idx[2, 2], idx[2, 1]]
    polys[b] = [idx[1, 2], idx[1, 3], idx[2, 3], idx[2, 2], m]
    F, tp = tri(V, polys)
    mesh = TriMesh(V, F, face_polygons=tp)
    assert mesh.n_faces == sum(len(p) - 2 for p in polys)
    assert areas(V, F).min() > 1e-3


def test_mesh_errors_name_the_users_polygons():
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0]], float)
    # polygon 1 is a zero-area triangle (three collinear points)
    polys = [[0, 1, 2, 3], [1, 4, 5]]
    F, tp = tri(V, polys)
    with pytest.raises(MeshError, match=r"^polygon 1 is degenerate \(zero area\)$") as e:
        validate_mesh(V, F, tp)
    assert e.value.kind == "polygon" and e.value.indices == (1,)
    with pytest.raises(MeshError, match=r"^faces: face 2 is degenerate \(zero area\)$") as e:
        validate_mesh(V, F)
    assert e.value.kind == "face" and e.value.indices == (2,)


def test_mesh_error_kinds_and_all_indices():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [5, 5, 5], [6, 5, 5]], float)
    F = np.array([[0, 1, 2], [1, 3, 2]])
    with pytest.raises(MeshError, match=r"vertices: 2 vertices are in no face \(first: vertex "
                                        r"4\); remove the loose vertices first") as e:
        validate_mesh(V, F)
    assert e.value.kind == "vertex" and e.value.indices == (4, 5)
    V = V[:4]
    flipped = np.array([[0, 1, 2], [1, 2, 3]])            # both traverse 1 -> 2
    with pytest.raises(MeshError, match=r"inconsistent orientation at edge \(1, 2\) \(polygons "
                                        r"7 and 9 traverse it the same way\): recalculate "
                                        r"the normals") as e:
        validate_mesh(V, flipped, np.array([7, 9]))
    assert e.value.kind == "edge" and e.value.indices == ((1, 2),)
    fin = V.copy()
    fin[2, 0] = np.nan
    with pytest.raises(MeshError, match="non-finite position at vertex 2") as e:
        validate_mesh(fin, F)
    assert e.value.kind == "vertex" and e.value.indices == (2,)


def test_triangulate_input_errors():
    V = np.zeros((4, 3))
    V[:, :2] = [[0, 0], [1, 0], [1, 1], [0, 1]]
    with pytest.raises(MeshError, match=r"^polygon 1 has 2 corners, expected at least 3$") as e:
        tri(V, [[0, 1, 2], [2, 3]])
    assert e.value.kind == "polygon" and e.value.indices == (1,)
    with pytest.raises(MeshError, match=r"^polygon 0: vertex index 7 out of range for 4 "
                                        r"vertices$"):
        tri(V, [[0, 1, 7]])
    line = np.c_[np.arange(5.0), np.zeros(5), np.zeros(5)]
    with pytest.raises(MeshError, match=r"^polygon 0 is degenerate \(zero area\)$"):
        tri(line, [[0, 1, 2, 3, 4]])


def test_clean_vertices_loose_and_duplicates_round_trip():
    # two squares sharing an edge, but the shared edge's vertices are duplicated, plus a
    # loose vertex: cleaning merges the copies and drops the loose one
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                  [1, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [9, 9, 9]], float)
    polys = [[0, 1, 2, 3], [4, 5, 6, 7]]
    r = clean_vertices(V, *polygons_from_lists(polys))
    assert np.array_equal(r.loose, [8])
    assert np.array_equal(r.duplicates, [[4, 1], [7, 2]])
    assert np.array_equal(r.vertex_map, [0, 1, 2, 3, 1, 4, 5, 2, -1])
    assert r.V.shape == (6, 3) and r.dropped_polygons.size == 0
    kept = r.vertex_map >= 0
    np.testing.assert_array_equal(r.V[r.vertex_map[kept]], V[kept])   # positions preserved
    F, tp = triangulate(r.V, r.corner_verts, r.loop_start, r.loop_total)
    mesh = TriMesh(r.V, F, face_polygons=tp)
    assert mesh.n_components == 1 and mesh.boundary_edges.sum() == 6
    # a polygon collapsed by the merge is dropped and reported
    V2 = np.vstack([V[:8], [[1.0 + 1e-9, 1, 0]]])
    r2 = clean_vertices(V2, *polygons_from_lists(polys + [[2, 7, 8]]), merge_distance=1e-6)
    assert np.array_equal(r2.dropped_polygons, [2]) and r2.loop_total.size == 2
    with pytest.raises(MeshError, match=r"merge_distance: expected a number >= 0, got -1"):
        clean_vertices(V, *polygons_from_lists(polys), merge_distance=-1)
