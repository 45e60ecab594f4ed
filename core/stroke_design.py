"""Keyframe design from strokes (and sources): drawn crest and flow lines → a CWF.

Each stroke (:class:`core.strokes.Stroke`) and the sources as one group (via
:meth:`core.design.Designer.fields`) give, per vertex, a reach r ∈ [0, 1], a wrinkle
direction (ω's), a wavelength and an amplitude:

* distance d to a stroke: max(Euclidean distance to its dense samples, heat-method geodesic
  distance from its faces' corners − their longest edge), ∞ on islands it does not touch;
  reach r = cos²(π d / 2W) for d < W (the stroke's width), exactly 0 beyond;
* direction: the nearest sample's tangent t (FLOW: ω ∥ t) or n × t (CREST: ω ⟂ t);
* direction field: the smoothest line field (:meth:`core.line_field.VertexConnection.
  smooth_lines`, Knöppel et al. 2013 with n = 2) with data Σ_i c_i |u − e^{2iφ_i}|², the
  data weight c_i = cos²(π d / 2W') over W' = max(0.3 W, 1.5 h̄), so each stroke holds its
  own direction along itself and the field blends smoothly between strokes; oriented by
  :meth:`~core.line_field.VertexConnection.orient`;
* |ω| = Σ_i b_i 2π/λ_i with blend weights b_i ∝ r_i²; amplitude a = Σ_i b_i A_i ·
  (1 − Π_i (1 − r_i)): A on a lone stroke, fading to exactly 0 where no item reaches;
* phase: the plain stripe energy zᴴAz (B.9 step 5) on the influenced vertices (0 outside),
  on patches holding CREST samples minimised with the soft constraint μ Σ_p |z(p) − 1|²
  (z(p) the barycentric value at sample p): one Hermitian solve that puts a crest (arg z̃
  = 0, Re z̃ = |z̃|) on the stroke; other patches take the smallest eigenvector as in B.9.

Singularities of the direction field (faces of nonzero line-field index inside the
wrinkled area) are listed in the :class:`StrokeReport`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .cwf import CWF, unit_phase, vertex_vectors
from .design import Designer
from .errors import CWFError, SolverError
from .fields import omega_from_vectors
from .hermitian import solve_hermitian
from .line_field import VertexConnection
from .strokes import check_stroke, stroke_samples

__all__ = ["StrokeDesigner", "StrokeReport", "design_from_strokes", "reach"]

DATA_WIDTH = 0.3
"""Width of a stroke's direction data, as a fraction of its width (at least 1.5 edges)."""
CREST_WEIGHT = 10.0
"""μ of the crest constraint, times the mean diagonal of the stripe matrix."""


def reach(d, width):
    """cos²(π d / 2 width) for d < width, exactly 0 beyond (and at d = ∞)."""
    t = np.minimum(np.asarray(d, dtype=np.float64) / width, 1.0)
    return np.where(t < 1.0, np.cos(0.5 * np.pi * t) ** 2, 0.0)


@dataclass
class StrokeReport:
    """What a stroke design found.

    singular_faces : (k,) int       faces of nonzero line-field index in the wrinkled area
    singular_points : (k, 3)        their centroids (scene units)
    singular_index : (k,) float     their indices (±½, ±1, …)
    crest_error : (s,) float        per stroke: rms |arg z̃| (radians) at its samples for a
                                    CREST stroke (0 = a crest exactly on it), nan for FLOW
    reach_vertices : (s,) int       vertices each stroke reaches (d < width)
    """
    singular_faces: np.ndarray
    singular_points: np.ndarray
    singular_index: np.ndarray
    crest_error: np.ndarray
    reach_vertices: np.ndarray

    def summary(self):
        """One line for an artist."""
        n = len(self.singular_faces)
        s = "no singularity" if n == 0 else f"{n} singularit{'y' if n == 1 else 'ies'}"
        return f"{len(self.reach_vertices)} stroke(s), {s} in the wrinkles"


class StrokeDesigner:
    """Stroke design on one mesh: connection, stripe, heat and distance solvers built once.

    Parameters
    ----------
    mesh : TriMesh (rest shape)
    smoothing : float > 0   τ of the line-field solve, in edge lengths squared
    designer : core.design.Designer or None   shared with source design
    """

    def __init__(self, mesh, smoothing=1.0, designer=None):
        if not np.isfinite(smoothing) or smoothing <= 0:
            raise CWFError(f"smoothing: expected a number > 0, got {smoothing}")
        self.mesh = mesh
        self.smoothing = float(smoothing)
        self.designer = designer or Designer(mesh)
        self.conn = VertexConnection(mesh)
        self._dist = None

    # ------------------------------------------------------------ per stroke
    def _heat_distance(self, verts):
        if self._dist is None:
            import potpourri3d as pp3d
            self._dist = pp3d.MeshHeatMethodDistanceSolver(
                np.ascontiguousarray(self.mesh.V), np.ascontiguousarray(self.mesh.F))
        return np.asarray(self._dist.compute_distance_multisource(verts.tolist()),
                          dtype=np.float64)

    def stroke_fields(self, s):
        """(d (n,) distance, D (n, 3) unit ω direction, samples (P, face, bary, T))."""
        mesh = self.mesh
        P, face, bary, T = stroke_samples(mesh, s)
        d_eu, j = cKDTree(P).query(mesh.V)
        verts = np.unique(mesh.F[face].ravel())
        fe = mesh.face_edges[face].ravel()
        d = np.maximum(d_eu, self._heat_distance(verts) - mesh.edge_lengths[fe].max())
        comp = mesh.components
        d = np.where(np.isin(comp, np.unique(comp[verts])), d, np.inf)
        t = T[j]
        N = self.conn.normal
        D = np.cross(N, t) if s.role == "CREST" else t - N * np.sum(t * N, 1, keepdims=True)
        nd = np.linalg.norm(D, axis=1, keepdims=True)
        D = np.where(nd > 0, D / np.where(nd > 0, nd, 1), 0.0)
        return d, D, (P, face, bary, T)

    # ------------------------------------------------------------ design
    def design(self, strokes, sources=(), reference=None):
        """Keyframe from strokes (and sources).

        reference : (e,) float or None   ω of a neighbouring keyframe: each island's
            orientation of the field (ω or −ω: a drawn line has none) is the one closer to
            it, so consecutive keyframes turn the short way; None: closer to the fixed
            :data:`REFERENCE` direction

        Returns
        -------
        CWF(omega (e,), amp (n,), z (n,) unit phase, 0 outside every reach), StrokeReport
        """
        mesh = self.mesh
        n = mesh.n_vertices
        strokes, sources = list(strokes), list(sources)
        if not strokes:
            raise CWFError("strokes: expected at least one stroke, got none")
        for i, s in enumerate(strokes):
            check_stroke(mesh, s, f"strokes[{i}]: ")
        h = mesh.mean_edge_length
        R, C, Phi, K, A, crest = [], [], [], [], [], []
        n_reach = []
        for s in strokes:
            d, D, smp = self.stroke_fields(s)
            R.append(reach(d, s.width))
            C.append(reach(d, max(DATA_WIDTH * s.width, 1.5 * h)))
            Phi.append(self.conn.angles(D))
            K.append(np.full(n, 2 * np.pi / s.wavelength))
            A.append(float(s.amplitude))
            crest.append(smp if s.role == "CREST" else None)
            n_reach.append(int(np.count_nonzero(d < s.width)))
        if sources:
            r, phi, k, a_top = self._source_item(sources)
            R.append(r), C.append(r), Phi.append(phi), K.append(k), A.append(a_top)
        R, C, Phi, K = map(np.asarray, (R, C, Phi, K))
        # line field: Σ_i c_i|u − q_i|² = C_tot|u − Q/C_tot|² + const
        Ctot = C.sum(0)
        Q = (C * np.exp(2j * Phi)).sum(0)
        q = np.where(Ctot > 0, Q / np.where(Ctot > 0, Ctot, 1), 0)
        u = self.conn.smooth_lines(q, np.minimum(Ctot, 1.0), self.smoothing)
        phi = 0.5 * np.angle(u)
        amp, k = _blend(R, K, np.asarray(A))
        live_f = np.any(amp[mesh.F] > 0, axis=1)
        infl = np.zeros(n, dtype=bool)
        infl[mesh.F[live_f].ravel()] = True
        E = mesh.E
        w_e = 1e-3 + np.abs(u[E[:, 0]]) + np.abs(u[E[:, 1]])
        sign = np.sign(self.conn.orient(phi, w_e))
        sign[sign == 0] = 1.0
        X = (sign * k)[:, None] * self.conn.vectors(phi)
        X *= _reference_flip(mesh, X, amp, reference)[:, None]
        live_e = np.zeros(mesh.n_edges, dtype=bool)
        live_e[mesh.face_edges[live_f].ravel()] = True
        omega = np.where(live_e, omega_from_vectors(mesh, X), 0.0)
        z = self._phase(omega, infl, [c for c in crest if c is not None])
        report = self._report(u, amp, z, crest, n_reach)
        return CWF(omega, amp, z), report

    def _source_item(self, sources):
        """The sources as one item: reach amp/max c_s, direction and |ω| of their field."""
        mesh = self.mesh
        omega, amp, infl = self.designer.fields(sources)
        a_top = max(float(s.amplitude) for s in sources)
        X = vertex_vectors(mesh, omega)
        k = np.linalg.norm(X, axis=1)
        E = mesh.E
        rim = np.zeros(mesh.n_vertices, dtype=bool)
        off = (omega == 0) & (infl[E[:, 0]] | infl[E[:, 1]])
        rim[E[off].ravel()] = True
        inner = infl & ~rim & (k > 0)
        k_in = float(np.median(k[inner])) if inner.any() else \
            float(np.median([2 * np.pi / s.wavelength for s in sources]))
        k = np.where(inner, k, k_in)
        return np.clip(amp / a_top, 0.0, 1.0), self.conn.angles(X), k, a_top

    def _phase(self, omega, infl, crests):
        """z̃ (n,): unit phase on the influenced vertices, crests on CREST samples."""
        mesh = self.mesh
        n = mesh.n_vertices
        st = self.designer.stripes
        z = np.zeros(n, dtype=np.complex128)
        if not infl.any():
            return z
        E = mesh.E
        both = infl[E[:, 0]] & infl[E[:, 1]]
        G = sp.coo_matrix((np.ones(int(both.sum())), (E[both, 0], E[both, 1])), shape=(n, n))
        _, lab = connected_components(G, directed=False)
        lab = np.where(infl, lab, -1)
        fixed_patches = np.zeros(0, dtype=np.int64)
        if crests:
            face = np.concatenate([c[1] for c in crests])
            bary = np.concatenate([c[2] for c in crests])
            corner = mesh.F[face]
            ok = infl[corner].all(1)
            face, bary, corner = face[ok], bary[ok], corner[ok]
            fixed_patches = np.unique(lab[corner[:, 0]])
        done = np.isin(lab, fixed_patches) & infl
        if fixed_patches.size:
            A = st.matrix(omega)
            idx = np.flatnonzero(done)
            pos = np.full(n, -1, dtype=np.int64)
            pos[idx] = np.arange(idx.size)
            q = len(face)
            B = sp.coo_matrix((bary.ravel().astype(np.complex128),
                               (np.repeat(np.arange(q), 3), pos[corner].ravel())),
                              shape=(q, idx.size)).tocsr()
            Aff = A[idx][:, idx]
            mu = CREST_WEIGHT * float(np.real(Aff.diagonal()).mean())
            H = (Aff + mu * (B.conj().T @ B)).tocsr()
            try:
                zc = solve_hermitian(H, mu * (B.conj().T @ np.ones(q, dtype=np.complex128)))
            except SolverError as err:
                raise SolverError("the crest strokes' phase could not be solved: check the "
                                  "mesh near the strokes for overlapping or very thin "
                                  "faces") from err
            z[idx] = unit_phase(zc)
        rest = infl & ~done
        if rest.any():
            u = st.solve_fixed(omega, ~rest, np.zeros(n), None, raw=True)
            z[rest] = unit_phase(u[rest])
        z[~infl] = 0
        return z

    def _report(self, u, amp, z, crest, n_reach):
        mesh = self.mesh
        E = mesh.E
        dE = np.angle(u[E[:, 1]] * np.conj(u[E[:, 0]]) * np.exp(-2j * self.conn.rho))
        tot = (mesh.face_edge_signs * dE[mesh.face_edges]).sum(1)
        idx = np.rint(tot / (2 * np.pi)) / 2
        sing = np.flatnonzero((idx != 0) & np.all(amp[mesh.F] > 0, axis=1))
        pts = mesh.V[mesh.F[sing]].mean(1)
        err = []
        for c in crest:
            if c is None:
                err.append(np.nan)
                continue
            _, face, bary, _ = c
            zp = np.einsum("kj,kj->k", bary, z[mesh.F[face]])
            err.append(float(np.sqrt(np.mean(np.angle(zp) ** 2))))
        return StrokeReport(sing, pts, idx[sing], np.asarray(err), np.asarray(n_reach))


def _blend(R, K, A):
    """Amplitude (n,) and |ω| (n,) of the items: b_i ∝ r_i², a = Σ b_i A_i (1 − Π(1 − r_i))."""
    w = R ** 2
    tot = w.sum(0)
    b = np.where(tot > 0, w / np.where(tot > 0, tot, 1), 1.0 / len(R))
    cover = 1.0 - np.prod(1.0 - R, axis=0)
    amp = (b * A[:, None]).sum(0) * cover
    return np.where(cover > 0, amp, 0.0), (b * K).sum(0)


REFERENCE = np.array([0.8, 0.5, 0.33]) / np.linalg.norm([0.8, 0.5, 0.33])
"""A fixed generic direction that picks each island's orientation of the wrinkle field."""


def _reference_flip(mesh, X, amp, reference=None):
    """(n,) ±1 per vertex: −1 on the islands where the amplitude-weighted sum of
    X_v · R_v is negative, R_v the vertex vectors of the ``reference`` one-form (e,) or the
    fixed :data:`REFERENCE` direction. A line field's orientation is arbitrary up to one
    sign per island; the orientation eigenvector fixes it by its largest entry, a tie decided
    by rounding when the field is orientable (|s| ≡ 1), so the same strokes could give ω or
    −ω on another numpy."""
    lab = mesh.components
    if reference is None:
        R = REFERENCE
    else:
        ref = np.asarray(reference, dtype=np.float64)
        if ref.shape != (mesh.n_edges,) or not np.all(np.isfinite(ref)):
            raise CWFError(f"reference: expected ({mesh.n_edges},) finite ω, got shape "
                           f"{ref.shape}")
        R = vertex_vectors(mesh, ref)
    dots = np.bincount(lab, amp * np.sum(X * R, axis=-1), minlength=int(lab.max()) + 1)
    scale = np.bincount(lab, amp * np.linalg.norm(X, axis=1), minlength=dots.size)
    flip = np.where(dots < -1e-9 * np.maximum(scale, 1e-300), -1.0, 1.0)
    return flip[lab]


def design_from_strokes(mesh, strokes, sources=(), smoothing=1.0, reference=None):
    """One-off form of :meth:`StrokeDesigner.design`: (CWF, StrokeReport)."""
    return StrokeDesigner(mesh, smoothing).design(strokes, sources, reference)
