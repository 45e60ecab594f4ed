"""Heat-method geodesic distance (the distance behind the kinetic weight w_v, ALGORITHMS.md A §2.7).

The kinetic weight itself is :func:`core.interpolation.weights.kinetic_vertex_weights`.
libigl's ``heat_geodesics_precompute`` (2.6.3) fails on the bunny, so the steps of
libigl's heat method (defaults, no intrinsic Delaunay) are implemented here with its
cotmatrix and (Voronoi) massmatrix.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .errors import CWFError
from .linalg import factorize

__all__ = ["heat_geodesic_distance"]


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
    u = factorize(A).solve(rhs)
    bnd = mesh.boundary_vertices
    if bnd.any():
        # libigl averages the Neumann solution with the zero-Dirichlet one on the boundary.
        free = ~bnd
        uD = np.zeros(n)
        Aff = A[free][:, free].tocsc()
        uD[free] = factorize(Aff).solve(rhs[free])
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
    phi = factorize(K, spd=False).solve(np.r_[div, np.zeros(k)])[:n]
    cnt = np.bincount(comp[src], minlength=k)
    shift = np.bincount(comp[src], phi[src], minlength=k) / np.maximum(cnt, 1)
    d = phi - shift[comp]
    sgn = np.where(np.bincount(comp, d, minlength=k) < 0, -1.0, 1.0)
    d = np.where(cnt[comp] > 0, d * sgn[comp], np.inf)
    return d

