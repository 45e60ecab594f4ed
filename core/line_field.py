"""Line fields on a mesh: vertex frames, a discrete connection, smoothing and orientation.

A line field (a direction defined up to sign, e.g. the compression direction of a strain
tensor) is stored per vertex as the *squared* unit complex number u_v = e^{2iφ_v} in the vertex
tangent frame (x_v, y_v): d and −d give the same u, so averaging and smoothing u is well
defined (Knöppel et al. 2013, "Globally optimal direction fields", n = 2).

* :class:`VertexConnection` — per-vertex frames (x_v, y_v, n_v) and, per edge (i, j), the
  angle ρ_ij that transports a tangent vector from i's frame to j's: the minimal rotation
  taking n_i to n_j (a discrete Levi-Civita connection; holonomy ≈ Gaussian curvature, zero
  on a cylinder). Edge weights are w_e = A_e / ℓ_e² (positive, dimensionless, ≈ cot weights
  on good meshes; never negative as cot weights are on obtuse triangles).
* :meth:`VertexConnection.smooth_lines` — the compression-weighted smoothest line field,
  one sparse Hermitian solve (below).
* :meth:`VertexConnection.orient` — the smoothest orientation of a line field, the smallest
  eigenvector of a signed graph Laplacian (below); its magnitude tells where no consistent
  orientation exists.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import ArpackNoConvergence, eigsh

from .errors import CWFError, SolverError
from .hermitian import SIGMA, solve_hermitian

__all__ = ["VertexConnection", "REGULARISATION"]

REGULARISATION = 1e-6
"""ε of the smoothing solve: keeps it definite where no vertex carries data (a flat region
with no compression). Decay length of the extension ≈ h̄·√(τ/ε), i.e. none in practice."""


class VertexConnection:
    """Vertex tangent frames and the transport angles of one (rest) mesh.

    Parameters
    ----------
    mesh : TriMesh

    Attributes (read-only after construction)
    ----------
    frame_x, frame_y, normal : (n, 3) float64   right-handed orthonormal vertex frames;
        x_v is the normalised tangent projection of an edge at v
    rho : (e,) float64   transport angle of edge E[e] = (i, j), i < j: a vector at angle φ in
        i's frame is at angle φ + ρ_e in j's frame
    weight : (e,) float64   w_e = A_e / ℓ_e²
    """

    def __init__(self, mesh):
        self.mesh = mesh
        n, E = mesh.n_vertices, mesh.E
        N = np.asarray(mesh.vertex_normals)
        # reference direction per vertex: the edge to the next corner of one of its faces
        other = np.empty(n, dtype=np.int64)
        for k in range(3):
            other[mesh.F[:, k]] = mesh.F[:, (k + 1) % 3]
        r = mesh.V[other] - mesh.V
        x = r - N * np.sum(r * N, axis=1, keepdims=True)
        x /= np.linalg.norm(x, axis=1, keepdims=True)
        self.normal, self.frame_x, self.frame_y = N, x, np.cross(N, x)
        i, j = E[:, 0], E[:, 1]
        tx = _rotate_between(N[i], N[j], x[i])
        self.rho = np.arctan2(np.sum(tx * self.frame_y[j], 1), np.sum(tx * x[j], 1))
        self.weight = mesh.edge_areas / mesh.edge_lengths ** 2
        self.mass = mesh.vertex_areas / mesh.vertex_areas.mean()     # dimensionless
        for a in (self.normal, self.frame_x, self.frame_y, self.rho, self.weight, self.mass):
            a.flags.writeable = False
        rng = np.random.default_rng(12345)
        self._v0 = rng.standard_normal(n)

    # ------------------------------------------------------------ conversions
    def angles(self, D):
        """Angles (n,) of tangent vectors D (n, 3) in the vertex frames (after projection)."""
        return np.arctan2(np.sum(D * self.frame_y, 1), np.sum(D * self.frame_x, 1))

    def vectors(self, phi):
        """Unit tangent vectors (n, 3) at angles phi (n,) in the vertex frames."""
        return np.cos(phi)[:, None] * self.frame_x + np.sin(phi)[:, None] * self.frame_y

    def line_laplacian(self):
        """(n, n) complex CSR Hermitian PSD form uᴴLu = Σ_e w_e |u_j − e^{2iρ_e} u_i|²."""
        n, E = self.mesh.n_vertices, self.mesh.E
        i, j, w = E[:, 0], E[:, 1], self.weight
        t = np.exp(2j * self.rho)
        rows = np.concatenate([i, j, j, i])
        cols = np.concatenate([i, j, i, j])
        vals = np.concatenate([w, w, -w * t, -w * np.conj(t)]).astype(np.complex128)
        return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()

    # ------------------------------------------------------------ smoothing
    def smooth_lines(self, q, weight, smoothing):
        """Compression-weighted smoothest line field.

        Minimises Σ_v m_v c_v |u_v − q_v|² + τ Σ_e w_e |u_j − e^{2iρ_e} u_i|² + ε Σ_v m_v |u_v|²
        (m_v = A_v / Ā, τ = ``smoothing``, ε = :data:`REGULARISATION`): one sparse Hermitian
        positive-definite solve (realified, :func:`core.linalg.factorize`).

        Parameters
        ----------
        q : (n,) complex128   data: squared directions e^{2iφ}, |q| ≤ 1 (smaller where the
            faces at v disagree)
        weight : (n,) float64 in [0, 1]   data weight c_v (normalised compression)
        smoothing : float >= 0   τ, in units of edge lengths squared (≈ the squared radius,
            in rings, over which directions are averaged where c ≈ 1)

        Returns
        -------
        u : (n,) complex128   |u| ≈ 1 where the field is coherent, → 0 at index-½
            singularities and where directions conflict; arg(u)/2 is the direction angle.
        """
        n = self.mesh.n_vertices
        c = np.asarray(weight, dtype=np.float64)
        H = (float(smoothing) * self.line_laplacian()
             + sp.diags((self.mass * (c + REGULARISATION)).astype(np.complex128))).tocsr()
        return solve_hermitian(H, self.mass * c * np.asarray(q, dtype=np.complex128))

    def smoothest_lines(self):
        """The globally smoothest line field: u (n,) complex, the smallest eigenvector of
        :meth:`line_laplacian` (mass m_v), scaled to mass-weighted rms 1 and phase-normalised
        (:func:`core.stripes.normalise_phase`); used where no data gives a direction."""
        from .hermitian import normalise_phase
        n = self.mesh.n_vertices
        L = self.line_laplacian()
        M = sp.diags(self.mass.astype(np.complex128)).tocsr()
        rng = np.random.default_rng(12345)
        v0 = rng.standard_normal(n) + 1j * rng.standard_normal(n)
        try:
            _, X = eigsh(L, k=1, M=M, sigma=SIGMA, which="LM", v0=v0, tol=1e-10,
                         maxiter=max(1000, 10 * n))
        except (ArpackNoConvergence, RuntimeError, np.linalg.LinAlgError) as err:
            raise SolverError(f"smoothest line field eigen-solve failed: {err}") from None
        u = X[:, 0]
        u = u / np.sqrt(np.sum(self.mass * np.abs(u) ** 2) / np.sum(self.mass))
        return normalise_phase(u)

    # ------------------------------------------------------------ orientation
    def orient(self, phi, weight):
        """Smoothest orientation of the line field at angles ``phi`` (defined modulo π).

        Minimises Σ_e W_e |c_e| (s_j − sign(c_e) s_i)² over s ∈ ℝⁿ with Σ m_v s_v² = Σ m_v,
        c_e = cos(φ_j − φ_i − ρ_e) the agreement of the transported directions and
        W_e = w_e·weight_e: the smallest eigenvector of a signed graph Laplacian (the
        relaxation of the ±1 orientation problem). If the field is orientable the minimum is
        0 with |s| ≡ 1 and sign(s) the orientation; around index-½ singularities no
        orientation exists and s crosses 0 along a seam, placed where W is small.

        Parameters
        ----------
        phi : (n,) float64   direction angles in the vertex frames
        weight : (e,) float64 > 0   per-edge importance (e.g. compression), multiplies w_e

        Returns
        -------
        s : (n,) float64   orientation field, rms 1 (mass-weighted) on each connected
            component (solved separately); the oriented directions are sign(s)·(cos φ, sin φ),
            and |s| ≪ 1 marks the seam. Deterministic (fixed start vector; per component the
            largest |s| is positive).
        """
        n, E = self.mesh.n_vertices, self.mesh.E
        i, j = E[:, 0], E[:, 1]
        cos = np.cos(phi[j] - phi[i] - self.rho)
        W = self.weight * np.asarray(weight, dtype=np.float64)
        deg = np.bincount(i, W * np.abs(cos), minlength=n) + \
            np.bincount(j, W * np.abs(cos), minlength=n)
        L = sp.coo_matrix((np.concatenate([deg, -W * cos, -W * cos]),
                           (np.concatenate([np.arange(n), i, j]),
                            np.concatenate([np.arange(n), j, i]))), shape=(n, n)).tocsr()
        s = np.zeros(n)
        for idx in self._components():                  # one eigenproblem per component
            s[idx] = self._smallest(L[idx][:, idx], self.mass[idx])
        return s

    def _components(self):
        from scipy.sparse.csgraph import connected_components
        n, E = self.mesh.n_vertices, self.mesh.E
        G = sp.coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n))
        k, lab = connected_components(G, directed=False)
        order = np.argsort(lab, kind="stable")
        return np.split(order, np.cumsum(np.bincount(lab, minlength=k))[:-1])

    def _smallest(self, L, mass):
        """Smallest eigenvector of (L, diag(mass)), mass-rms 1, largest entry positive."""
        n = L.shape[0]
        M = sp.diags(mass).tocsr()
        if n <= 3:
            import scipy.linalg as sla
            _, X = sla.eigh(L.toarray(), M.toarray())
            s = X[:, 0]
        else:
            try:
                _, X = eigsh(L, k=1, M=M, sigma=SIGMA, which="LM", v0=self._v0[:n], tol=1e-10,
                             maxiter=max(1000, 10 * n))
            except (ArpackNoConvergence, RuntimeError, np.linalg.LinAlgError) as err:
                raise SolverError(f"orientation eigen-solve failed: {err}") from None
            s = X[:, 0]
        if not np.all(np.isfinite(s)):
            raise SolverError("orientation eigen-solve failed: non-finite eigenvector")
        s = s / np.sqrt(np.sum(mass * s * s) / np.sum(mass))
        k = int(np.argmax(np.abs(s)))
        return s if s[k] > 0 else -s

    def agreement(self, phi, signs, weight):
        """Local consistency of an orientation: (n,) in [−1, 1].

        α_v = Σ_{e∋v} W_e c_e σ_i σ_j / Σ_{e∋v} W_e |c_e| with c_e = cos(φ_j − φ_i − ρ_e),
        σ = signs (±1), W_e = w_e·weight_e: 1 where every neighbour agrees with v's oriented
        direction (whatever the field's curvature), ≈ 1/3 or less next to an orientation
        seam. 0 at isolated vertices.
        """
        n, E = self.mesh.n_vertices, self.mesh.E
        i, j = E[:, 0], E[:, 1]
        cos = np.cos(phi[j] - phi[i] - self.rho)
        W = self.weight * np.asarray(weight, dtype=np.float64)
        agree = W * cos * signs[i] * signs[j]
        num = np.bincount(i, agree, minlength=n) + np.bincount(j, agree, minlength=n)
        den = np.bincount(i, W * np.abs(cos), minlength=n) + \
            np.bincount(j, W * np.abs(cos), minlength=n)
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


def _rotate_between(a, b, v):
    """Rotate vectors v (k, 3) by the minimal rotations taking unit a (k, 3) to unit b."""
    axis = np.cross(a, b)
    s = np.linalg.norm(axis, axis=1)
    c = np.sum(a * b, axis=1)
    k = np.where(s[:, None] > 1e-15, axis / np.where(s > 1e-15, s, 1.0)[:, None], 0.0)
    kv = np.cross(k, v)
    kdv = np.sum(k * v, axis=1)
    if np.any(c < -1 + 1e-12):
        bad = int(np.flatnonzero(c < -1 + 1e-12)[0])
        raise CWFError(f"mesh: opposite vertex normals across edge {bad} (folded surface)")
    return v * c[:, None] + kv * s[:, None] + k * (kdv * (1.0 - c))[:, None]
