"""Heat-method geodesic distance and the kinetic vertex weight w_v (ALGORITHMS.md A §2.7).

The reference weights the kinetic term of the space-time objective by
w_v = min(exp(d_v²/σ²), 1e10), d the heat-method distance from the edited region,
which effectively freezes the far field in time. This is not in the paper.
libigl's ``heat_geodesics_precompute`` (2.6.3) fails on the bunny, so the steps of
libigl's heat method (defaults, no intrinsic Delaunay) are implemented here with its
cotmatrix and (Voronoi) massmatrix.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .errors import CWFError

__all__ = ["heat_geodesic_distance", "kinetic_vertex_weights", "region_sources",
           "EFFECTIVE_DISTANCE_FACTOR", "WEIGHT_CAP"]

EFFECTIVE_DISTANCE_FACTOR = 4.0   # the reference CLI's fixed constant
WEIGHT_CAP = 1e10


def _face_gradients(mesh):
    """(m, 3, 3): gradient of the hat function of corner j on face f (constant per face)."""
    V, F = mesh.V, mesh.F
    n = mesh.face_normals
    dbl = 2.0 * mesh.face_areas
    G = np.empty((mesh.n_faces, 3, 3))
    for j in range(3):
        e = V[F[:, (j + 2) % 3]] - V[F[:, (j + 1) % 3]]       # edge opposite corner j, ccw
        G[:, j] = np.cross(n, e) / dbl[:, None]
    return G


def heat_geodesic_distance(mesh, sources, t_factor=1.0):
    """Heat-method distance from a vertex set (Crane et al. 2013, libigl's conventions).

    Parameters
    ----------
    mesh : TriMesh
    sources : (n,) bool or (k,) int   source vertices, non-empty
    t_factor : float                  heat time t = t_factor · h², h = mean edge length

    Returns
    -------
    d : (n,) float64   approximately geodesic distance, shifted so that the mean over the
                       sources is 0 and flipped so that the mean over all vertices is >= 0
                       (per island); +inf on islands without a source
    """
    n = mesh.n_vertices
    src = np.asarray(sources)
    if src.dtype != bool:
        mask = np.zeros(n, dtype=bool)
        mask[src.astype(np.int64)] = True
        src = mask
    if src.shape != (n,) or not src.any():
        raise CWFError(f"sources: expected a non-empty vertex set on {n} vertices")
    L = mesh.cotan_laplacian.tocsc()
    mvec = mesh.voronoi_mass
    M = sp.diags(mvec).tocsc()
    t = t_factor * mesh.mean_edge_length ** 2
    rhs = src.astype(np.float64)
    A = (M - t * L).tocsc()
    u = spla.splu(A).solve(rhs)
    bnd = mesh.boundary_vertices
    if bnd.any():
        # libigl averages the Neumann solution with the zero-Dirichlet one on the boundary.
        free = ~bnd
        uD = np.zeros(n)
        Aff = A[free][:, free].tocsc()
        uD[free] = spla.splu(Aff).solve(rhs[free])
        u = 0.5 * (u + uD)
    G = _face_gradients(mesh)
    gu = np.einsum("fj,fjk->fk", u[mesh.F], G)
    norm = np.linalg.norm(gu, axis=1, keepdims=True)
    X = np.where(norm > 0, -gu / np.where(norm > 0, norm, 1.0), 0.0)
    contrib = 0.25 * (2.0 * mesh.face_areas)[:, None] * np.einsum("fjk,fk->fj", G, X)
    div = np.bincount(mesh.F.ravel(), contrib.ravel(), minlength=n)
    # (−½L) φ = div subject to Σ_{v ∈ island} M φ = 0 on every island (one Lagrange
    # multiplier each: L has one null vector per connected component).
    comp, k = mesh.components, mesh.n_components
    C = sp.csc_matrix((mvec, (comp, np.arange(n))), shape=(k, n))
    K = sp.bmat([[-0.5 * L, C.T], [C, None]], format="csc")
    phi = spla.splu(K).solve(np.r_[div, np.zeros(k)])[:n]
    cnt = np.bincount(comp[src], minlength=k)
    shift = np.bincount(comp[src], phi[src], minlength=k) / np.maximum(cnt, 1)
    d = phi - shift[comp]
    sgn = np.where(np.bincount(comp, d, minlength=k) < 0, -1.0, 1.0)
    d = np.where(cnt[comp] > 0, d * sgn[comp], np.inf)
    return d


def region_sources(mesh, labels):
    """(n,) bool: vertices of selected or interface faces (the sources of A §2.7)."""
    from .regions import FIXED
    S = np.zeros(mesh.n_vertices, dtype=bool)
    S[mesh.F[np.asarray(labels.face_labels) != FIXED].ravel()] = True
    return S


def kinetic_vertex_weights(mesh, labels):
    """The reference's kinetic weight w_v (A §2.7).

    Parameters
    ----------
    mesh : TriMesh
    labels : RegionLabels or None

    Returns
    -------
    w : (n,) float64   1 everywhere without a selection (or if the sources cover the mesh);
                       else min(exp(d²/σ²), 1e10) with d the heat distance from the sources
                       (0 on them) and σ = (max d − min d)/(2·4) over the islands with
                       an edit; the cap 1e10 on islands without one (frozen in time)
    """
    n = mesh.n_vertices
    if labels is None or not labels.has_selection:
        return np.ones(n)
    S = region_sources(mesh, labels)
    if S.all():
        return np.ones(n)
    d = heat_geodesic_distance(mesh, S)
    d[S] = 0.0
    fin = np.isfinite(d)                 # islands without an edit: +inf, frozen (the cap)
    sigma = (d[fin].max() - d[fin].min()) / (2.0 * EFFECTIVE_DISTANCE_FACTOR)
    with np.errstate(over="ignore", invalid="ignore"):
        return np.where(fin, np.minimum(np.exp((d / sigma) ** 2), WEIGHT_CAP), WEIGHT_CAP)
