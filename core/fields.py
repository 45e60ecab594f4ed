"""Tangent vector fields ↔ edge one-forms, vector-heat extension, smooth direction fields.

* Conversions reuse :mod:`core.cwf`: :func:`omega_from_vectors` is
  ``cwf.vector_field_to_omega`` (per vertex ω_e = ½(v_a + v_b)·(x_b − x_a), B.9 step 3; or per
  face), :func:`vectors_from_omega` is ``cwf.vertex_vectors`` / ``cwf.face_vectors``.
* :class:`VectorHeat` wraps ``potpourri3d.MeshVectorHeatSolver`` (Sharp et al. 2019, the
  geometry-central code the reference calls, B.9 step 2), built on the mesh's own geometry
  (no intrinsic Delaunay retriangulation, as the reference). Its solves are prefactored.
* :func:`smoothest_vector_field`: the globally smoothest unit vector field (Knöppel et al.
  2013 style), the smallest eigenvector of the connection Laplacian.
* :func:`principal_direction_field`: principal curvature directions (libigl), a line field
  turned into a vector field by :func:`orient_line_field`.

Units: frequency vectors are in radians per scene unit; wavelength λ = 2π/|v|.
"""
from __future__ import annotations

import numpy as np

from .cwf import face_vectors, vector_field_to_omega, vertex_vectors
from .errors import CWFError, SolverError

__all__ = ["omega_from_vectors", "vectors_from_omega", "VectorHeat", "smoothest_vector_field",
           "principal_direction_field", "orient_line_field", "project_to_tangent",
           "plane_wave_omega"]


def omega_from_vectors(mesh, X, where="vertex"):
    """Edge one-form of a tangent frequency field (see ``cwf.vector_field_to_omega``).

    Parameters
    ----------
    X : (n, 3) per vertex or (m, 3) per face, radians per scene unit
    where : "vertex" | "face"

    Returns
    -------
    omega : (e,) float64, ω_e = ½(X_a + X_b)·(x_b − x_a) for ``where="vertex"``.
    """
    return vector_field_to_omega(mesh, X, where)


def vectors_from_omega(mesh, omega, where="vertex"):
    """Tangent vectors of a one-form: (n, 3) per vertex (area-weighted corner vectors) or
    (m, 3) per face (mean corner vector). A plane wave on a flat mesh gives its vector back."""
    if where == "vertex":
        return vertex_vectors(mesh, omega)
    if where == "face":
        return face_vectors(mesh, omega)
    raise CWFError(f"where: expected 'vertex' or 'face', got {where!r}")


def plane_wave_omega(mesh, k):
    """ω of the plane wave e^{i k·x}: ω_e = k·(x_b − x_a). k : (3,) radians per unit."""
    k = np.asarray(k, dtype=np.float64).reshape(3)
    E = mesh.E
    return (mesh.V[E[:, 1]] - mesh.V[E[:, 0]]) @ k


def project_to_tangent(mesh, vertices, vectors):
    """Project 3D vectors onto the tangent planes (vertex normals) of the given vertices.

    vertices : (k,) int, vectors : (k, 3) -> (k, 3)"""
    N = mesh.vertex_normals[np.asarray(vertices)]
    v = np.asarray(vectors, dtype=np.float64)
    return v - N * np.sum(v * N, axis=1, keepdims=True)


class VectorHeat:
    """Vector-heat extension of tangent vectors on one mesh (B.9 step 2).

    Parameters
    ----------
    mesh : TriMesh
    t_coef : float > 0   diffusion time t = t_coef · h̄² (h̄ = mean edge length), the
        reference's ``vector_heat_timeStep``

    Notes
    -----
    Vectors are 3D; they are expressed in potpourri3d's per-vertex tangent frames (X_v, Y_v)
    by projection, and results are mapped back as ``Re·X_v + Im·Y_v``.
    """

    def __init__(self, mesh, t_coef=1.0):
        if not np.isfinite(t_coef) or t_coef <= 0:
            raise CWFError(f"t_coef: expected a number > 0, got {t_coef}")
        import potpourri3d as pp3d
        self.mesh = mesh
        self.t_coef = float(t_coef)
        self._solver = pp3d.MeshVectorHeatSolver(np.ascontiguousarray(mesh.V),
                                                 np.ascontiguousarray(mesh.F),
                                                 self.t_coef, use_intrinsic_delaunay=False)
        X, Y, N = self._solver.get_tangent_frames()
        self.frame_x = np.asarray(X)
        self.frame_y = np.asarray(Y)
        self.frame_n = np.asarray(N)

    def _check_sources(self, vertices, values, width):
        n = self.mesh.n_vertices
        v = np.asarray(vertices).reshape(-1)
        if v.size == 0:
            raise CWFError("vertices: expected at least one source vertex")
        if v.dtype.kind not in "iu":
            raise CWFError(f"vertices: expected vertex indices, got dtype {v.dtype}")
        bad = np.flatnonzero((v < 0) | (v >= n))
        if bad.size:
            raise CWFError(f"vertices: vertex {v[bad[0]]} out of range for {n} vertices "
                           f"(source {bad[0]})")
        x = np.asarray(values, dtype=np.float64)
        shape = (v.size,) if width is None else (v.size, width)
        if x.shape != shape:
            raise CWFError(f"values: expected shape {shape}, got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise CWFError("values: non-finite source value")
        return v.astype(np.int64), x

    def to_tangent(self, vertices, vectors):
        """(k,) int, (k, 3) → (k, 2) coordinates in the vertex tangent frames."""
        v = np.asarray(vertices)
        w = np.asarray(vectors, dtype=np.float64)
        return np.stack([np.sum(w * self.frame_x[v], 1), np.sum(w * self.frame_y[v], 1)], 1)

    def to_3d(self, T):
        """(n, 2) tangent coordinates → (n, 3) vectors."""
        T = np.asarray(T, dtype=np.float64)
        return T[:, :1] * self.frame_x + T[:, 1:2] * self.frame_y

    def extend(self, vertices, vectors):
        """Extend source vectors to every vertex.

        Parameters
        ----------
        vertices : (k,) int   source vertices
        vectors : (k, 3) float   source vectors (projected onto the tangent planes)

        Returns
        -------
        (n, 3) float64   direction from the connection-Laplacian heat solve of the unit source
        vectors; magnitude the source's for one source, else heat(Σ|v_s|δ_s)/heat(Σδ_s).
        Zero on every island (connected component) without a source.
        """
        v, x = self._check_sources(vertices, vectors, 3)
        T = self.to_tangent(v, x)
        if np.any(np.linalg.norm(T, axis=1) == 0):
            k = int(np.flatnonzero(np.linalg.norm(T, axis=1) == 0)[0])
            raise CWFError(f"vectors: source {k} has no tangent component at vertex {v[k]}")
        out = self._solver.transport_tangent_vectors(v, T)
        out = self._per_component(v, np.asarray(out, dtype=np.float64))
        return self.to_3d(out)

    def _per_component(self, v, out):
        """Zero on islands without a source (the heat solve divides 0 by 0 there)."""
        comp = self.mesh.components
        has = np.zeros(self.mesh.n_components, dtype=bool)
        has[comp[v]] = True
        reached = has[comp]
        out = np.where(reached.reshape((-1,) + (1,) * (out.ndim - 1)), out, 0.0)
        bad = np.flatnonzero(~np.all(np.isfinite(out.reshape(out.shape[0], -1)), axis=1))
        if bad.size:
            raise SolverError(f"the source directions could not be spread over the surface "
                              f"(vertex {bad[0]} got no direction): check the mesh around "
                              f"it for very thin or overlapping faces")
        return out

    def extend_scalar(self, vertices, values):
        """Scalar extension heat(Σ c_s δ_s)/heat(Σ δ_s): (k,) int, (k,) -> (n,), 0 on islands
        without a source."""
        v, x = self._check_sources(vertices, values, None)
        return self._per_component(v, np.asarray(self._solver.extend_scalar(v, x),
                                                 dtype=np.float64))

    def connection_laplacian(self):
        """(n, n) complex CSC positive semi-definite connection Laplacian in the frames."""
        return self._solver.get_connection_laplacian()


def smoothest_vector_field(mesh, vh=None):
    """Globally smoothest unit tangent vector field (n, 3).

    The smallest eigenvector u of the connection Laplacian (in the vertex tangent frames,
    mass = barycentric vertex areas), normalised to unit length per vertex (Knöppel et al.
    2013 without the line-field power). Deterministic: fixed start vector, and the phase
    convention of :func:`core.stripes.normalise_phase`, per island (connected component):
    each island gets its own smoothest field. Vertices where |u| vanishes (singularities)
    get the zero vector.
    """
    import scipy.sparse as sp

    from .stripes import smallest_per_component

    vh = vh or VectorHeat(mesh)
    L = sp.csr_matrix(vh.connection_laplacian()).astype(np.complex128)
    M = sp.diags(mesh.vertex_areas.astype(np.complex128)).tocsr()
    rng = np.random.default_rng(12345)
    v0 = rng.standard_normal(mesh.n_vertices) + 1j * rng.standard_normal(mesh.n_vertices)
    try:
        u, _ = smallest_per_component(L, M, v0)              # one field per island
    except SolverError as err:
        raise SolverError("no smooth wrinkle direction field could be computed on this mesh: "
                          "check it for overlapping or very thin faces") from err
    mag = np.abs(u)
    unit = np.where(mag > 1e-12 * mag.max(), u / np.where(mag > 0, mag, 1), 0)
    return vh.to_3d(np.stack([unit.real, unit.imag], 1))


def orient_line_field(mesh, D):
    """Choose signs for a line field so that neighbouring vectors agree where possible.

    Parameters
    ----------
    D : (n, 3) float   per-vertex directions defined up to sign

    Returns
    -------
    (n, 3) float64   ``s_v · D_v`` with s_v = ±1 constant along a maximum-agreement spanning
    tree (edge cost 1 − |cos| between the neighbours' directions), so flips concentrate on
    the few edges off the tree. A line field with half-integer singularities cannot be
    oriented everywhere: there a seam of opposite neighbours remains (ω ≈ 0 across it).

    Notes
    -----
    The sign of a vertex is the product of the edge signs on its tree path to the root,
    computed by pointer jumping (log₂(depth) vectorised steps, no per-vertex loop).
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import breadth_first_order, connected_components, \
        minimum_spanning_tree

    n = mesh.n_vertices
    D = np.asarray(D, dtype=np.float64)
    if D.shape != (n, 3):
        raise CWFError(f"D: expected shape ({n}, 3), got {D.shape}")
    E = mesh.E
    nd = np.linalg.norm(D, axis=1)
    cos = np.sum(D[E[:, 0]] * D[E[:, 1]], 1) / np.maximum(nd[E[:, 0]] * nd[E[:, 1]], 1e-300)
    G = sp.coo_matrix((1.0 - np.abs(cos) + 1e-3, (E[:, 0], E[:, 1])), shape=(n, n)).tocsr()
    T = minimum_spanning_tree(G)
    T = (T + T.T).tocsr()
    ncomp, lab = connected_components(T, directed=False)
    pred = np.full(n, -1, dtype=np.int64)
    for c in range(ncomp):                                   # one BFS per component
        root = int(np.flatnonzero(lab == c)[0])
        _, p = breadth_first_order(T, root, directed=False, return_predecessors=True)
        mine = lab == c
        pred[mine] = p[mine]
    pred[pred < 0] = -1
    has = pred >= 0
    sgn = np.ones(n)
    sgn[has] = np.sign(np.sum(D[has] * D[pred[has]], 1))
    sgn[sgn == 0] = 1.0
    # pointer jumping: acc[v] = product of edge signs from v up to (but excluding) p[v]
    acc, p = sgn.copy(), pred.copy()
    while np.any(p >= 0):
        live = p >= 0
        acc[live] = acc[live] * acc[p[live]]
        p[live] = p[p[live]]
    return D * acc[:, None]


def principal_direction_field(mesh, which="min", radius=5):
    """Unit principal curvature directions as an oriented vector field (n, 3).

    Parameters
    ----------
    which : "min" | "max"   direction of minimal or maximal curvature (libigl
        ``principal_curvature``, quadric fit on the ``radius``-ring)
    radius : int >= 1

    Returns
    -------
    (n, 3) float64 unit tangent vectors, oriented by :func:`orient_line_field`. Near umbilics
    (sphere-like regions) the directions are arbitrary.
    """
    import igl
    if which not in ("min", "max"):
        raise CWFError(f"which: expected 'min' or 'max', got {which!r}")
    if isinstance(radius, bool) or not isinstance(radius, (int, np.integer)) or radius < 1:
        raise CWFError(f"radius: expected an integer >= 1, got {radius!r}")
    out = igl.principal_curvature(np.ascontiguousarray(mesh.V), np.ascontiguousarray(mesh.F),
                                  int(radius))
    PD1, PD2 = np.asarray(out[0]), np.asarray(out[1])     # libigl: PD1 max, PD2 min
    D = PD2 if which == "min" else PD1
    D = project_to_tangent(mesh, np.arange(mesh.n_vertices), D)
    nrm = np.linalg.norm(D, axis=1, keepdims=True)
    D = np.where(nrm > 0, D / np.where(nrm > 0, nrm, 1), 0)
    return orient_line_field(mesh, D)
