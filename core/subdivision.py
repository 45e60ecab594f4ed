"""CWF Loop subdivision (paper §5; ALGORITHMS.md B.1–B.6) and the wrinkled surface.

One level (B.1): positions ``x' = S0 x`` (Loop, Warren weights), ``z' = Z(M, ω, z)``
(the blended-sample rule B.4 that the reference runs, not the paper's Eq. 21–22
unfolding — they agree on flat meshes), ``ω' = S1 ω`` (B.3), and the fine mesh
in the reference numbering (B.5), so our fine meshes compare vertex by vertex
with the authors' outputs.

The z rule is not linear in z, but for each fine vertex it is a fixed sum of
terms ``W_t · z[v_t] · exp(i ψ_t)`` whose phases are linear in ω:
``ψ_t = θ_s + φ_{s,k}`` with ``φ`` (Eq. 19) a fixed sparse functional of ω and
``θ_s = Ḡ_P · (P − p_s)`` where ``Ḡ_P = Σ_s w_s Σ_k b_k g_{f,k}`` blends the
per-face corner gradients ``g_{f,k} = u_{f,k} w_{f,k} + u'_{f,k} w_{f,k+2}``
(``w_{f,k} = ω(F[f,k] → F[f,k+1])``). :class:`Upsampler` precomputes the
index/weight arrays (topology only) and ``u, u', P − p_s`` (geometry), so a
frame costs sparse mat-vecs, one gather of z and one complex exponential per
term (θ and φ fused into a single phase ψ by one sparse product). ``P`` is taken
as the Loop position ``S0 x``, which B.4 notes equals ``Σ_s w_s p_s`` (to rounding).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .cwf import unit_phase
from .displace import displace, layer_heights
from .errors import CWFError
from .loop_stencils import LevelTopology, sec_edges
from .mesh import TriMesh
from .zstep import ZGeometry, ZPlan, index_dtype, zstep

__all__ = ["Upsampler", "UpsampleResult", "upsample", "vertex_normals", "vertex_face_incidence"]


def vertex_normals(V, F, incidence=None):
    """(n, 3) unit area-weighted vertex normals ``normalize(Σ_f 2A_f n̂_f)`` (B.6; igl AREA).

    ``incidence`` (optional, from :func:`vertex_face_incidence`) makes repeated calls on
    the same faces one sparse product.
    """
    # np.take on rows: ≈ 3x faster than V[F[:, k]] (numpy's fancy-index path), same values
    a, b, c = (np.take(V, F[:, k], axis=0) for k in range(3))
    b -= a
    c -= a
    cr = np.empty_like(a)                      # (b - a) × (c - a), 2A_f n̂_f
    cr[:, 0] = b[:, 1] * c[:, 2] - b[:, 2] * c[:, 1]
    cr[:, 1] = b[:, 2] * c[:, 0] - b[:, 0] * c[:, 2]
    cr[:, 2] = b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0]
    if incidence is None:
        incidence = vertex_face_incidence(F, V.shape[0])
    acc = incidence @ cr
    return acc / np.linalg.norm(acc, axis=1, keepdims=True)


def vertex_face_incidence(F, n):
    """(n, m) CSC 0/1 matrix: vertex v is a corner of face f (built without sorting)."""
    m = F.shape[0]
    idx = index_dtype(3 * m + 1)
    return sp.csc_matrix((np.ones(3 * m), F.ravel().astype(idx),
                          np.arange(0, 3 * m + 1, 3, dtype=idx)), shape=(n, m))


@dataclass
class UpsampleResult:
    """The finest level of a CWF upsampling (B.6).

    V : (n, 3) float64     fine base positions (Loop surface, before displacement)
    F : (m, 3) int64       fine faces in the reference order (B.5)
    E : (e, 2) int64       fine edges in the reference order (B.5); ``omega`` follows it
    omega : (e,) float64   fine one-form (ω(E[e,0] → E[e,1])); computed on first access
                           (the last level's ``S1 @ ω``, ≈ 7 % of a frame, is skipped when
                           only z is used, e.g. by a bake)
    z : (n,) complex128    fine z' including the amplitude
    amp : (n,) float64     |z'|, the amplitude the reference outputs (B.6)
    N : (n, 3) float64     unit area-weighted vertex normals of (V, F)
    """
    V: np.ndarray
    F: np.ndarray
    E: np.ndarray
    z: np.ndarray
    amp: np.ndarray
    N: np.ndarray
    _omega_prev: np.ndarray = field(default=None, repr=False)
    _S1_last: object = field(default=None, repr=False)
    _amp_in: np.ndarray = field(default=None, repr=False)
    _S0: tuple = field(default=(), repr=False)

    @cached_property
    def omega(self):
        """(e,) fine ω: ``S1_L @ ω_{L-1}`` (or the input ω at 0 levels), made on first access."""
        w = self._omega_prev
        return w if self._S1_last is None else self._S1_last @ w

    @property
    def phase(self):
        """(n,) arg z' in (−π, π] (the reference's upPhase files)."""
        return np.angle(self.z)

    @cached_property
    def amp_loop(self):
        """(n,) S0^L applied to the input amplitude (computed by the reference, never output)."""
        a = self._amp_in
        for S in self._S0:
            a = S @ a
        return a

    def wrinkled(self, scale=1.0, profile=None):
        """(n, 3) wrinkled surface ``V + scale · Re(z') · N`` (B.6, no tangent correction).

        ``profile`` (a :class:`~core.profiles.Profile`, a preset name or None = SINE)
        generalises it to ``V + scale · a · P(φ) · N`` with ``a = |z'|``, ``φ = arg z'``
        (:func:`core.displace.displace`); the sine (also any preset at sharpness 0) is
        ``Re z'``, bit for bit.
        """
        return displace(self.V, self.N, layer_heights(self.z, profile, scale))


class Upsampler:
    """CWF Loop-subdivision operators for one mesh and level count (paper §5, B.1–B.6).

    Build once per (topology, levels); each call costs sparse mat-vecs plus elementwise work.

    Parameters
    ----------
    mesh : TriMesh
    levels : int >= 0     number of Loop levels (the reference's ``upsampled_times``)
    fix_boundary : bool   the reference's ``fixBnd``: boundary vertices stay put (B.2–B.4)

    Attributes
    ----------
    V, F, E, N : finest-level positions, faces (B.5), edges (B.5), unit normals
    level_V, level_F, level_E : lists (levels+1) of per-level positions, faces and
        SEC edge lists; level 0 is the input (its SEC edges differ from ``mesh.E``)
    S0, S1 : lists (levels) of CSR operators in SEC numbering
    mc_of_sec : (e0,) ω in SEC order is ``omega[mc_of_sec]`` (pure permutation, B.0)

    Notes
    -----
    Cost model (build and per-frame seconds, single precision, the forms not taken):
    docs/solver_notes.md, "Loop upsampling cost".
    """

    def __init__(self, mesh: TriMesh, levels: int, fix_boundary=False, *, _topo=None):
        if not isinstance(mesh, TriMesh):
            raise CWFError(f"mesh: expected a TriMesh, got {type(mesh).__name__}")
        if isinstance(levels, bool) or not isinstance(levels, (int, np.integer)) or levels < 0:
            raise CWFError(f"levels: expected an integer >= 0, got {levels!r}")
        self.mesh, self.levels, self.fix_boundary = mesh, int(levels), bool(fix_boundary)
        if _topo is None:
            E0, FE0, mc = sec_edges(mesh.F, mesh.n_vertices)
            topo = [LevelTopology(mesh.F, E0, FE0, mesh.n_vertices, fix_boundary)]
            for _ in range(self.levels):
                topo.append(topo[-1].fine())
            plans = [ZPlan(T) for T in topo[:-1]]
            S0 = [T.S0 for T in topo[:-1]]
            S1 = [T.S1 for T in topo[:-1]]
            VF = vertex_face_incidence(topo[-1].F, topo[-1].nv)
            _topo = (topo, plans, S0, S1, mc, VF)
        self._topo = _topo
        topo, self._plans, self.S0, self.S1, self.mc_of_sec, VF = _topo
        self._T = topo
        X = [mesh.V]
        for S in self.S0:
            X.append(S @ X[-1])
        self._geo = [ZGeometry(p, T, x, xf) for p, T, x, xf in zip(self._plans, topo, X, X[1:])]
        self.level_V = X
        self.level_F = [T.F for T in topo]
        self.level_E = [T.E for T in topo]
        self.V, self.F = X[-1], topo[-1].F
        self.E = topo[-1].E if self.levels else mesh.E
        self._VF = VF
        self.N = vertex_normals(self.V, self.F, VF)
        for a in (*X, *self.level_F, *self.level_E, self.E, self.N):
            a.flags.writeable = False          # shared by every result and copy

    def with_positions(self, V):
        """Same topology and levels, new base positions (n, 3) (e.g. a deformed frame).

        Reuses every topology-dependent array (rings, S0, S1, the sample/term index
        and weight arrays, the fine vertex-face incidence); recomputes only the Loop
        positions (L sparse mat-vecs), the per-face corner-gradient solves (2x2 Gram
        inverses, elementwise), the sample offsets P − p_s (one sparse product) and
        the fine normals (one sparse product). Costs about one frame (see Notes).
        Checks shape and finiteness only (a face that degenerates gives non-finite
        gradients there, as in the reference).
        """
        V = np.asarray(V, dtype=np.float64)
        if V.shape == self.mesh.V.shape and not np.all(np.isfinite(V)):
            bad = np.flatnonzero(~np.all(np.isfinite(V), axis=1))[0]
            raise CWFError(f"vertices: non-finite position at vertex {bad}: {V[bad].tolist()}")
        return Upsampler(self.mesh.with_positions(V), self.levels, self.fix_boundary,
                         _topo=self._topo)

    def fine_positions(self, V):
        """(n_fine, 3) Loop positions ``S0_L ⋯ S0_1 @ V`` of base positions V (n, 3)."""
        X = np.asarray(V, dtype=np.float64)
        if X.shape != self.mesh.V.shape:
            raise CWFError(f"vertices: expected shape {self.mesh.V.shape}, got {X.shape}")
        for S in self.S0:
            X = S @ X
        return X

    def fine_normals(self, Vf):
        """(n_fine, 3) unit area-weighted normals of fine positions Vf on the fine faces."""
        return vertex_normals(np.asarray(Vf, dtype=np.float64), self.F, self._VF)

    def edge_permutation(self, level=None):
        """(e,) int64 ``idx`` with ``TriMesh(level_V, level_F).E == level_E[idx]``.

        ``omega_sorted = omega_level[idx]`` maps ω of that level to TriMesh order (no sign change).
        """
        level = self.levels if level is None else level
        E = self.level_E[level]
        n = np.int64(self.level_V[level].shape[0])
        return np.argsort(E[:, 0] * n + E[:, 1], kind="stable")

    def _validate(self, omega, amp, z):
        mesh = self.mesh
        from .cwf import validate_cwf
        return validate_cwf(mesh, omega, amp, z)

    def __call__(self, omega, amp, z, *, precision="double"):
        """Upsample one frame.

        Parameters
        ----------
        omega : (e,) float64     ω in ``mesh.E`` order, radians per edge
        amp : (n,) float64 or None
            None: ``z`` already carries the amplitude (the reference's zvals files, B.1).
            Otherwise ``z`` is renormalised to unit modulus (0 stays 0) and multiplied by
            ``amp``: z_full = amp · z/|z|.
        z : (n,) complex128
        precision : {"double", "single"}
            "double" (default): the reference arithmetic (complex128 throughout).
            "single": the phase pipeline (g, Ḡ, θ, ψ), cos/sin and the blended sums
            run in float32 (SIMD trig, half the memory traffic; ≈ 1.6x faster frames,
            bench/upsample.py). ψ is off by ≲ 1e-7 of the magnitudes of its terms
            (≲ 1e-6 rad for |ω| ≲ π per edge) and |Δz'| ≲ 1e-6 · max|z'| (measured
            1–4e-7 after 3 levels on the bunny and on random O(1)-ω frames; tested
            ≤ 1e-6). ω' is the unchanged float64 S1 chain (bitwise equal to "double");
            ``z`` is returned as complex128 (upcast), ``amp = |z|``. For display and
            float32 vertex buffers, not for comparing with the reference to 1e-15.

        Returns
        -------
        UpsampleResult
        """
        if precision not in ("double", "single"):
            raise CWFError(f"precision: expected 'double' or 'single', got {precision!r}")
        single = precision == "single"
        omega, amp, z = self._validate(omega, amp, z)
        if z is None or omega is None:
            raise CWFError("omega and z are required")
        if amp is not None:
            z = amp * unit_phase(z)
        amp_in = np.abs(z)
        w = omega[self.mc_of_sec] if self.levels else omega
        S1_last = None                      # the finest S1 @ ω is left to the result
        for plan, geo, S1 in zip(self._plans, self._geo, self.S1):
            if S1_last is not None:
                w = S1_last @ w
            z = zstep(plan, geo, w, z, single)
            S1_last = S1
        if single:
            z = z.astype(np.complex128)
        return UpsampleResult(V=self.V, F=self.F, E=self.E, z=z, amp=np.abs(z), N=self.N,
                              _omega_prev=w, _S1_last=S1_last, _amp_in=amp_in,
                              _S0=tuple(self.S0))


def upsample(mesh, omega, amp, z, levels, fix_boundary=False):
    """One-off form: ``Upsampler(mesh, levels, fix_boundary)(omega, amp, z)`` (see there)."""
    return Upsampler(mesh, levels, fix_boundary)(omega, amp, z)
