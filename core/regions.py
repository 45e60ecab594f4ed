"""Edit regions: face labels (selected / interface / fixed) and the derived vertex and edge
sets of ALGORITHMS.md A §3.1, built from a seed face, a face or vertex selection, or
per-vertex weights (Blender vertex groups).

Main objects
------------
* :class:`Region` — one edited region: its selected faces and its interface faces.
* :class:`RegionLabels` — the global labels of A §3.1 for a list of regions:
  ``face_labels`` (m,) int8 with :data:`FIXED` = 0, :data:`INTERFACE` = 1, :data:`SELECTED` = 2,
  and the boolean masks ``V_sel, V_int, V_fix`` (n,) and ``E_sel, E_int, E_fix`` (e,).
  ``free_vertices = V_sel | V_int`` (= ``~V_fix``) are the vertices whose z changes in an edit.

Rules (A §3.1)
--------------
* Rings are combinatorial: one ring of **face dilation** adds every face sharing an *edge* with the
  current set (the step reads the old set and writes a new one).
* Selected faces F_sel; interface faces of a region = (F_sel grown ``interface_dilation`` rings) \\ F_sel.
  Global labels: selected = ∪ F_sel; interface = in some region's interface and not selected;
  fixed = the rest.
* V_sel = vertices of selected faces; V_fix = vertices of fixed faces not in V_sel;
  V_int = the remaining vertices (touching interface faces only). E_sel / E_fix / E_int alike.
* Regions whose selected faces or whose effective vertices (V of F_sel) overlap an earlier
  region are refused (the reference aborts).

Weights → labels (documented rule for vertex groups)
----------------------------------------------------
A vertex is *painted* when its weight is ≥ ``threshold`` (default 0.5). A face is selected when
**all three** of its corners are painted (so edits never leak outside the painted area). The
interface is the faces within ``interface_width`` face-dilation rings of the selection, plus
every other face with a corner of weight > 0 (a soft brush fall-off becomes blend zone).
Weights are strengths: a painted vertex of weight w receives w of the edit
(:attr:`Region.strength`), so a brush at 0.5 gives half a rotation.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Optional

import numpy as np

from .errors import CWFError
from .mesh import readonly_array

__all__ = ["FIXED", "INTERFACE", "SELECTED", "Region", "RegionLabels", "grow_faces",
           "region_from_seed", "region_from_faces", "region_from_vertices",
           "region_from_weights", "labels_from_regions",
           "labels_from_reference", "vertex_weights"]

FIXED, INTERFACE, SELECTED = 0, 1, 2


def _int_arg(value, name, minimum=0):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer, float)):
        raise CWFError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    if float(value) != int(value) or int(value) < minimum:
        raise CWFError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return int(value)


def _face_mask(mesh, faces, name):
    """Face indices or a boolean mask → (m,) bool."""
    m = mesh.n_faces
    a = np.asarray(faces)
    if a.dtype == bool:
        if a.shape != (m,):
            raise CWFError(f"{name}: expected a boolean mask of shape ({m},), got {a.shape}")
        return a.copy()
    a = a.reshape(-1)
    if a.size and a.dtype.kind not in "iu":
        if a.dtype.kind == "f" and np.all(a == np.round(a)):
            a = a.astype(np.int64)
        else:
            raise CWFError(f"{name}: expected face indices (integers), got dtype {a.dtype}")
    bad = np.flatnonzero((a < 0) | (a >= m))
    if bad.size:
        raise CWFError(f"{name}: face {a[bad[0]]} out of range for {m} faces (entry {bad[0]})")
    mask = np.zeros(m, dtype=bool)
    mask[a.astype(np.int64)] = True
    return mask


def grow_faces(mesh, faces, rings):
    """Dilate a face set by ``rings`` rings of edge-adjacent faces (A §3.1).

    Parameters
    ----------
    mesh : TriMesh
    faces : (m,) bool mask or (k,) int face indices
    rings : int >= 0

    Returns
    -------
    (m,) bool   each ring adds every face sharing an edge with the previous set
    """
    rings = _int_arg(rings, "rings")
    cur = _face_mask(mesh, faces, "faces")
    adj = mesh.face_adjacency
    # Frontier form of "new = old ∪ {faces sharing an edge with old}": only the faces added in
    # the previous ring can have neighbours outside the set.
    frontier = np.flatnonzero(cur)
    for _ in range(rings):
        nb = adj[frontier].ravel()
        nb = nb[nb >= 0]
        nb = np.unique(nb[~cur[nb]])
        if nb.size == 0:
            break
        cur[nb] = True
        frontier = nb
    return cur


@dataclass(frozen=True)
class Region:
    """One edited region.

    Attributes
    ----------
    selected : (m,) bool   faces receiving the edit (F_sel)
    interface : (m,) bool  the region's interface faces (blended), disjoint from ``selected``
    strength : (n,) float64 in [0, 1] or None
        how much of the edit each vertex receives (a painted weight): rotation w·θ,
        frequency factor s^w, amplitude factor m^w (:func:`core.edit.edit_keyframe`);
        None: the full edit (1) on every vertex of the selected faces
    """
    selected: np.ndarray
    interface: np.ndarray
    strength: Optional[np.ndarray] = None

    def vertices(self, mesh):
        """(n,) bool: the effective vertices (all vertices of the selected faces)."""
        v = np.zeros(mesh.n_vertices, dtype=bool)
        v[mesh.F[self.selected].ravel()] = True
        return v


def _region(mesh, selected, interface_width, name, why="select at least one face"):
    if not selected.any():
        raise CWFError(f"{name}: empty region: {why}")
    width = _int_arg(interface_width, "interface_width")
    big = grow_faces(mesh, selected, width)
    return Region(readonly_array(selected), readonly_array(big & ~selected))


def region_from_seed(mesh, face_id, effective_radius, interface_dilation):
    """The reference's region: seed face grown ``effective_radius`` rings, interface
    ``interface_dilation`` rings more (A §3.1).

    Parameters
    ----------
    face_id : int   seed face, 0 <= face_id < m
    effective_radius : int >= 0
    interface_dilation : int >= 0
    """
    m = mesh.n_faces
    if isinstance(face_id, bool) or not isinstance(face_id, (int, np.integer)):
        raise CWFError(f"face_id: expected an integer face index, got {face_id!r}")
    if not 0 <= int(face_id) < m:
        raise CWFError(f"face_id: face {face_id} out of range for {m} faces")
    r = _int_arg(effective_radius, "effective_radius")
    sel = grow_faces(mesh, np.array([int(face_id)]), r)
    return _region(mesh, sel, _int_arg(interface_dilation, "interface_dilation"), "face_id")


def region_from_faces(mesh, faces, interface_width=3):
    """Region from a face selection (indices or (m,) bool mask) plus an interface width."""
    return _region(mesh, _face_mask(mesh, faces, "faces"), interface_width, "faces")


def region_from_vertices(mesh, vertices, interface_width=3):
    """Region from a vertex selection (indices or (n,) bool mask).

    A face is selected when all three of its corners are selected (see module docstring)."""
    n = mesh.n_vertices
    a = np.asarray(vertices)
    if a.dtype == bool:
        if a.shape != (n,):
            raise CWFError(f"vertices: expected a boolean mask of shape ({n},), got {a.shape}")
        vm = a
    else:
        a = a.reshape(-1)
        if a.size and a.dtype.kind not in "iu":
            raise CWFError(f"vertices: expected vertex indices (integers), got dtype {a.dtype}")
        bad = np.flatnonzero((a < 0) | (a >= n))
        if bad.size:
            raise CWFError(f"vertices: vertex {a[bad[0]]} out of range for {n} vertices "
                           f"(entry {bad[0]})")
        vm = np.zeros(n, dtype=bool)
        vm[a] = True
    sel = np.all(vm[mesh.F], axis=1)
    return _region(mesh, sel, interface_width, "vertices",
                   "select at least one face (all three corners of a triangle)")


def region_from_weights(mesh, weights, threshold=0.5, interface_width=3):
    """Region from per-vertex weights in [0, 1] (e.g. a Blender vertex group).

    Parameters
    ----------
    weights : (n,) float   values outside [0, 1] are refused
    threshold : float in (0, 1]   a vertex is painted when ``weight >= threshold``
    interface_width : int  interface rings (face dilation) around the selected faces; faces
                           with a corner of weight > 0 outside the selection are interface too

    Returns
    -------
    Region with ``strength`` = the weights on the painted vertices, 0 elsewhere: weights are
    strengths (a vertex of weight w gets w of the edit), the threshold only says which
    vertices take part. Refused when no face has all its corners painted.
    """
    n = mesh.n_vertices
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (n,):
        raise CWFError(f"weights: expected shape ({n},), got {w.shape}")
    bad = np.flatnonzero(~np.isfinite(w) | (w < 0) | (w > 1))
    if bad.size:
        raise CWFError(f"weights: expected values in [0, 1], got {w[bad[0]]} at vertex {bad[0]}")
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float, np.number)) \
            or not (0 < threshold <= 1):
        raise CWFError(f"threshold: expected a number in (0, 1], got {threshold}")
    painted = w >= threshold
    if not painted.any():
        raise CWFError(f"weights: empty region: no vertex has a weight >= {threshold:g} "
                       f"(the largest is {w.max():.3g}); paint the region or lower its "
                       f"threshold")
    sel = np.all(painted[mesh.F], axis=1)
    r = _region(mesh, sel, interface_width, "weights",
                f"no face has all its corners painted with weight >= {threshold:g}; paint a "
                f"wider area")
    soft = np.any(w[mesh.F] > 0, axis=1) & ~r.selected
    return Region(r.selected, readonly_array(r.interface | soft),
                  readonly_array(np.where(painted, w, 0.0)))


class RegionLabels:
    """Global face labels and the derived vertex/edge sets of A §3.1.

    Parameters
    ----------
    mesh : TriMesh
    face_labels : (m,) int   FIXED (0), INTERFACE (1) or SELECTED (2)

    Attributes (read-only)
    ----------------------
    face_labels : (m,) int8
    V_sel, V_int, V_fix : (n,) bool   partition of the vertices
    E_sel, E_int, E_fix : (e,) bool   partition of the edges
    free_vertices : (n,) bool         V_sel | V_int (vertices whose z may change)
    """

    def __init__(self, mesh, face_labels):
        lab = np.asarray(face_labels)
        if lab.shape != (mesh.n_faces,):
            raise CWFError(f"face_labels: expected shape ({mesh.n_faces},), got {lab.shape}")
        bad = np.flatnonzero((lab != FIXED) & (lab != INTERFACE) & (lab != SELECTED))
        if bad.size:
            raise CWFError(f"face_labels: expected 0, 1 or 2, got {lab[bad[0]]} at face {bad[0]}")
        self.mesh = mesh
        self.face_labels = readonly_array(lab.astype(np.int8))

    @property
    def selected_faces(self):
        return self.face_labels == SELECTED

    @property
    def interface_faces(self):
        return self.face_labels == INTERFACE

    @property
    def fixed_faces(self):
        return self.face_labels == FIXED

    @cached_property
    def _vsets(self):
        F, n = self.mesh.F, self.mesh.n_vertices
        sel = np.zeros(n, dtype=bool)
        sel[F[self.selected_faces].ravel()] = True
        fix = np.zeros(n, dtype=bool)
        fix[F[self.fixed_faces].ravel()] = True
        fix &= ~sel
        return readonly_array(sel), readonly_array(~sel & ~fix), readonly_array(fix)

    @cached_property
    def _esets(self):
        FE, e = self.mesh.face_edges, self.mesh.n_edges
        sel = np.zeros(e, dtype=bool)
        sel[FE[self.selected_faces].ravel()] = True
        fix = np.zeros(e, dtype=bool)
        fix[FE[self.fixed_faces].ravel()] = True
        fix &= ~sel
        return readonly_array(sel), readonly_array(~sel & ~fix), readonly_array(fix)

    V_sel = property(lambda self: self._vsets[0])
    V_int = property(lambda self: self._vsets[1])
    V_fix = property(lambda self: self._vsets[2])
    E_sel = property(lambda self: self._esets[0])
    E_int = property(lambda self: self._esets[1])
    E_fix = property(lambda self: self._esets[2])

    @property
    def free_vertices(self):
        return ~self.V_fix

    @property
    def has_selection(self):
        return bool(np.any(self.face_labels == SELECTED))

    def __repr__(self):
        c = np.bincount(self.face_labels, minlength=3)
        return (f"RegionLabels({c[SELECTED]} selected, {c[INTERFACE]} interface, "
                f"{c[FIXED]} fixed faces)")


def labels_from_regions(mesh, regions):
    """Global labels of a list of :class:`Region` (A §3.1).

    Raises CWFError if a region's selected faces or effective vertices overlap an earlier one.
    An empty list gives all faces FIXED.
    """
    m = mesh.n_faces
    sel = np.zeros(m, dtype=bool)
    inter = np.zeros(m, dtype=bool)
    verts = np.zeros(mesh.n_vertices, dtype=bool)
    for i, r in enumerate(regions):
        if r.selected.shape != (m,) or r.interface.shape != (m,):
            raise CWFError(f"regions[{i}]: face masks of shape {r.selected.shape} "
                           f"do not match the mesh ({m} faces)")
        rv = r.vertices(mesh)
        if np.any(sel & r.selected):
            f = int(np.flatnonzero(sel & r.selected)[0])
            raise CWFError(f"regions[{i}]: selected faces overlap an earlier region (face {f}): "
                           f"make the regions disjoint or edit them in separate keyframes")
        if np.any(verts & rv):
            v = int(np.flatnonzero(verts & rv)[0])
            raise CWFError(f"regions[{i}]: vertices overlap an earlier region (vertex {v}): "
                           f"leave a face between the regions or edit them in separate "
                           f"keyframes")
        sel |= r.selected
        inter |= r.interface
        verts |= rv
    lab = np.full(m, FIXED, dtype=np.int8)
    lab[inter] = INTERFACE
    lab[sel] = SELECTED
    return RegionLabels(mesh, lab)


def vertex_weights(labels):
    """(n,) float64 weights of a labelling: 1 on V_sel, 0 elsewhere.

    ``region_from_weights(mesh, vertex_weights(L))`` selects every face whose three corners are
    in V_sel, a superset of L's selected faces (equal when no unselected face has all its
    corners in V_sel)."""
    return labels.V_sel.astype(np.float64)


def labels_from_reference(mesh, data_config):
    """Regions of a reference data.json (``region_local_details``), A §3.1.

    Parameters
    ----------
    mesh : TriMesh
    data_config : dict   as returned by :func:`core.io.read_data_json`

    Returns
    -------
    labels : RegionLabels
    regions : list of Region, one per ``region_local_details`` entry (in order)
    """
    entries = data_config.get("region_local_details") or []
    if not isinstance(entries, list):
        raise CWFError("region_local_details: expected a list")
    regions = []
    for i, ent in enumerate(entries):
        if not isinstance(ent, dict):
            raise CWFError(f"region_local_details[{i}]: expected an object")
        for key in ("face_id", "effective_radius", "interface_dilation"):
            if key not in ent:
                raise CWFError(f"region_local_details[{i}]: missing key '{key}'")
        try:
            regions.append(region_from_seed(mesh, ent["face_id"], ent["effective_radius"],
                                            ent["interface_dilation"]))
        except CWFError as err:
            raise CWFError(f"region_local_details[{i}]: {err}") from None
    return labels_from_regions(mesh, regions), regions
