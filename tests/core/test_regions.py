"""Regions and labels (ALGORITHMS.md A §3.1)."""
import numpy as np
import pytest

from core.errors import CWFError
from core.io import read_data_json
from core.mesh import TriMesh
from core.regions import (FIXED, INTERFACE, SELECTED, RegionLabels, grow_faces,
                          labels_from_reference, labels_from_regions, region_from_faces,
                          region_from_seed, region_from_vertices, region_from_weights,
                          vertex_weights)
from tests.core.fixtures import BUNNY, bunny, flat_grid


@pytest.fixture(scope="module")
def bmesh():
    return TriMesh(*bunny())


@pytest.fixture(scope="module")
def grid():
    return TriMesh(*flat_grid(10))


def test_bunny_reference_counts(bmesh):
    cfg = read_data_json(BUNNY / "data.json")
    L, regions = labels_from_reference(bmesh, cfg)
    assert len(regions) == 1
    assert L.selected_faces.sum() == 88
    assert L.interface_faces.sum() == 79
    assert L.V_int.sum() == 5
    assert L.E_int.sum() == 84
    assert regions[0].selected.sum() == 88 and regions[0].interface.sum() == 79
    assert regions[0].selected[532]


def test_sets_partition_and_definitions(bmesh):
    L = labels_from_regions(bmesh, [region_from_seed(bmesh, 532, 7, 3),
                                    region_from_seed(bmesh, 10, 2, 2)])
    F, FE = bmesh.F, bmesh.face_edges
    for a, b, c, n in ((L.V_sel, L.V_int, L.V_fix, bmesh.n_vertices),
                       (L.E_sel, L.E_int, L.E_fix, bmesh.n_edges)):
        assert np.array_equal(a.astype(int) + b + c, np.ones(n, int))
    sel_v = np.unique(F[L.selected_faces])
    assert np.array_equal(np.flatnonzero(L.V_sel), sel_v)
    fix_v = np.setdiff1d(np.unique(F[L.fixed_faces]), sel_v)
    assert np.array_equal(np.flatnonzero(L.V_fix), fix_v)
    sel_e = np.unique(FE[L.selected_faces])
    assert np.array_equal(np.flatnonzero(L.E_sel), sel_e)
    # every V_int vertex touches interface faces only
    touch = np.zeros(bmesh.n_vertices, bool)
    touch[F[~L.interface_faces].ravel()] = True
    assert not np.any(touch & L.V_int)
    assert np.array_equal(L.free_vertices, ~L.V_fix)


def test_grow_faces_rings(grid):
    # interior face: one ring adds exactly its 3 edge neighbours
    f = 2 * 10 * 0 + 45          # an interior face of the 10x10 grid
    one = grow_faces(grid, [f], 1)
    assert one.sum() == 4
    adj = grid.face_adjacency[f]
    assert np.array_equal(np.sort(np.flatnonzero(one)), np.sort(np.r_[f, adj]))
    # the step reads the old set: two rings = one ring applied twice; input untouched
    mask = np.zeros(grid.n_faces, bool)
    mask[f] = True
    two = grow_faces(grid, mask, 2)
    assert np.array_equal(two, grow_faces(grid, one, 1))
    assert mask.sum() == 1
    assert np.array_equal(grow_faces(grid, mask, 0), mask)
    # rings are monotone and saturate at the whole (connected) mesh
    assert grow_faces(grid, mask, 100).all()


def test_region_from_selections(grid):
    r = region_from_faces(grid, [45], interface_width=2)
    assert np.array_equal(r.interface, grow_faces(grid, [45], 2) & ~r.selected)
    # vertex selection: a face is selected when all three corners are
    v = np.flatnonzero(np.linalg.norm(grid.V[:, :2] - 0.5, axis=1) < 0.25)
    rv = region_from_vertices(grid, v, 1)
    inside = np.isin(grid.F, v).all(axis=1)
    assert np.array_equal(rv.selected, inside)
    w = np.zeros(grid.n_vertices)
    w[v] = 0.5                                              # threshold is inclusive
    assert np.array_equal(region_from_weights(grid, w, interface_width=1).selected, inside)
    w[v[0]] = 0.49
    assert region_from_weights(grid, w, interface_width=1).selected.sum() < inside.sum()
    # a soft fall-off (0 < w < threshold) becomes interface, on top of the rings
    w = np.clip(1.5 - 4 * np.linalg.norm(grid.V[:, :2] - 0.5, axis=1), 0, 1)
    r0 = region_from_weights(grid, w, interface_width=0)
    assert np.array_equal(r0.selected, np.all(w[grid.F] >= 0.5, axis=1))
    assert np.array_equal(r0.interface, np.any(w[grid.F] > 0, axis=1) & ~r0.selected)
    r2 = region_from_weights(grid, w, interface_width=2)
    assert np.all(r2.interface >= r0.interface)
    assert np.array_equal(r2.interface, r0.interface | (grow_faces(grid, r0.selected, 2)
                                                        & ~r0.selected))
    # labels ↔ weights
    L = labels_from_regions(grid, [rv])
    wts = vertex_weights(L)
    assert np.array_equal(wts, L.V_sel.astype(float))
    back = region_from_weights(grid, wts, interface_width=1)
    assert np.all(back.selected >= L.selected_faces)


def test_labels_roundtrip_face_labels(grid):
    L = labels_from_regions(grid, [region_from_faces(grid, [45], 2)])
    L2 = RegionLabels(grid, np.asarray(L.face_labels))
    assert np.array_equal(L2.V_int, L.V_int) and np.array_equal(L2.E_fix, L.E_fix)
    assert set(np.unique(L.face_labels)) == {FIXED, INTERFACE, SELECTED}
    assert "1 selected" in repr(L)
    assert not labels_from_regions(grid, []).has_selection


def test_errors(grid, bmesh):
    m = grid.n_faces
    with pytest.raises(CWFError, match=f"face_id: face {m} out of range for {m} faces"):
        region_from_seed(grid, m, 1, 1)
    with pytest.raises(CWFError, match="effective_radius: expected an integer >= 0, got -1"):
        region_from_seed(grid, 0, -1, 1)
    with pytest.raises(CWFError, match="interface_dilation: expected an integer >= 0"):
        region_from_seed(grid, 0, 1, 1.5)
    with pytest.raises(CWFError, match=r"faces: face -3 out of range .* \(entry 1\)"):
        region_from_faces(grid, [0, -3])
    with pytest.raises(CWFError, match=r"^vertices: empty region: select at least one face "
                                       r"\(all three corners of a triangle\)$"):
        region_from_vertices(grid, [0])
    with pytest.raises(CWFError, match=r"^faces: empty region: select at least one face$"):
        region_from_faces(grid, [])
    w = np.zeros(grid.n_vertices)
    w[:5] = 0.3
    with pytest.raises(CWFError, match=r"^weights: empty region: no vertex has a weight >= 0.5 "
                                       r"\(the largest is 0.3\); paint the region or lower "
                                       r"its threshold$"):
        region_from_weights(grid, w)
    w[3] = 0.9                                               # one painted vertex: no face
    with pytest.raises(CWFError, match=r"^weights: empty region: no face has all its corners "
                                       r"painted with weight >= 0.5; paint a wider area$"):
        region_from_weights(grid, w)
    with pytest.raises(CWFError, match=r"weights: expected values in \[0, 1\], got 2.0 at vertex 3"):
        w = np.zeros(grid.n_vertices)
        w[3] = 2
        region_from_weights(grid, w)
    with pytest.raises(CWFError, match=r"threshold: expected a number in \(0, 1\], got 0"):
        region_from_weights(grid, np.zeros(grid.n_vertices), threshold=0)
    with pytest.raises(CWFError, match="weights: expected shape"):
        region_from_weights(grid, np.zeros(3))
    r = region_from_faces(grid, [45], 1)
    with pytest.raises(CWFError, match=r"^regions\[1\]: selected faces overlap an earlier region "
                                       r"\(face 45\): make the regions disjoint or edit them "
                                       r"in separate keyframes$"):
        labels_from_regions(grid, [r, r])
    near = region_from_faces(grid, [int(grid.face_adjacency[45, 0])], 1)
    with pytest.raises(CWFError, match=r"^regions\[1\]: vertices overlap an earlier region "
                                       r"\(vertex \d+\): leave a face between the regions or "
                                       r"edit them in separate keyframes$"):
        labels_from_regions(grid, [r, near])
    with pytest.raises(CWFError, match=r"region_local_details\[0\]: missing key 'face_id'"):
        labels_from_reference(grid, {"region_local_details": [{"effective_radius": 1}]})
    with pytest.raises(CWFError, match=r"region_local_details\[0\]: face_id: face 9999"):
        labels_from_reference(bmesh, {"region_local_details": [
            {"face_id": 9999, "effective_radius": 1, "interface_dilation": 1}]})
    with pytest.raises(CWFError, match="face_labels: expected 0, 1 or 2, got 5 at face 0"):
        RegionLabels(grid, np.full(m, 5))
