"""Wrinkle keyframes generated from a deformation of the base mesh (the keyframer behind
:mod:`core.deformation`, which also gathers the sequence functions).

From rest positions V0 and deformed positions V (same triangles F) to a CWF keyframe
(ω, a, z̃) on the rest mesh:

1. strain per face (:func:`core.strain.face_strain`): C = 𝐅ᵀ𝐅 in the rest tangent plane,
   stretches s₁ ≤ s₂, compression where s₁ < 1 (tension-field theory), wave direction = the
   s₁ direction (with both < 1 the stronger compression, again s₁);
2. the compression *line* field, squared (e^{2iφ}) and averaged to the vertices with weights
   A_f·(1 − s₁)·min(1, (s₂ − s₁)/:data:`ANISOTROPY`), smoothed by the compression-weighted
   smoothest-field solve and oriented by the smoothest-orientation eigenproblem
   (:mod:`core.line_field`). The confidence
   min(1, |u|/κ)·clip(2α − 1, 0, 1) multiplies the amplitude: |u| (κ = :data:`CONFIDENCE`)
   → 0 at index-½ singularities and where directions conflict; α, the local agreement of
   the orientation (:meth:`~core.line_field.VertexConnection.agreement`), is 1 wherever the
   field is consistently oriented and ≤ 1/3 next to the seam that an index-½ singularity
   forces, so the amplitude vanishes along that seam (one ring each side);
3. the stretch s_v along the chosen direction d_v (the faces' C averaged at the vertex, the
   direction carried into each face plane), and the rest wave vector K_v = (2π s_v/λ_v) d_v:
   its one-form ω = ½(K_a + K_b)·(X_b − X_a) (:func:`core.fields.omega_from_vectors`) has
   the wavelength λ_v = λ·scale_v *on the deformed surface* (𝐅 maps d_v to a vector of length
   s_v, so the deformed phase gradient is 2π/λ_v along 𝐅d_v);
4. amplitude: ``"length"`` — the exact arc-length relation of a sinusoid,
   g(2πa/λ) = (1 − ε_c)/s (:func:`core.wrinkle_amplitude.length_preserving_amplitude`) of
   the stretch with its compression saturated, or ``"constant"`` — the artist's amplitude
   where the compression exceeds ε_c (a linear ramp from ε_c to 2ε_c); ε_c =
   ``critical_strain`` keeps round-off of unstrained surfaces (rigid motions, isometric
   bending) at exactly zero. Then bounded smoothly by the wavelength and the deformed
   base's curvature (:mod:`core.amplitude_bound`, ``max_fold_height`` c: a ≤ c·λ_v),
   faded to 0 where deformed faces collapse (a point, a line) or turn inside out;
5. z̃: the whole-mesh Knöppel solve (:class:`core.stripes.StripeSolver`), started from the
   previous keyframe's z̃ when there is one. Each wrinkled patch is then aligned to the
   previous keyframe on its own (:mod:`core.phase_alignment`: ω's sign, z̃'s phase).
   Optionally (``seed_weight`` μ > 0) z̃ first comes from the warm-started solve
   (A + μW) z = μ W z̃_prev (A the Knöppel matrix of the new ω): the previous pattern
   projected on the new one's low-energy modes (measured worse on the bending sleeve,
   docs/deformation.md, hence μ = 0).

Everything is on the rest mesh, built once per :class:`DeformationKeyframer`; only the
per-frame strain, one smoothing solve, one orientation eigen-solve and one stripe solve
are computed per keyframe.
"""
from __future__ import annotations

from dataclasses import dataclass, field as _field
from typing import Optional

import numpy as np
import scipy.sparse as sp

from .cwf import CWF, Keyframe, validate_cwf
from .errors import CWFError
from .fields import omega_from_vectors
from .line_field import VertexConnection
from .mesh import TriMesh
from .strain import FaceStrain, face_strain, rest_frames, validate_positions
from .amplitude_bound import (MAX_FOLD_HEIGHT, BoundedAmplitude, bound_amplitude,
                              collapse_factor, collapsed_faces, saturate_stretch)
from .hermitian import smallest_per_component, solve_hermitian
from .phase_alignment import align_to_previous, singularity_fade
from .stripes import StripeSolver
from .wrinkle_amplitude import AMPLITUDE_MODES, wrinkle_amplitude

__all__ = ["DeformationKeyframer", "DeformationKeyframe", "CompressionField", "AMPLITUDE_MODES",
           "ANISOTROPY", "CRITICAL_STRAIN", "SEED_WEIGHT", "SMOOTHING", "CONFIDENCE",
           "MAX_FOLD_HEIGHT"]

CRITICAL_STRAIN = 1e-3
"""Default ε_c: compression (1 − s) taken up in plane before wrinkles form."""
SEED_WEIGHT = 0.0
"""Default μ of the warm-started stripe solve: 0, a global phase alignment only."""
SMOOTHING = 4.0
"""Default τ of the line-field smoothing, in squared edge lengths."""
CONFIDENCE = 0.5
"""κ: a vertex keeps its full amplitude where the smoothed line field |u| has at least this
fraction of the magnitude of a coherent one (|u| = 1)."""
ANISOTROPY = 1e-2
"""δ: faces whose principal stretches differ by less than this carry proportionally less
direction data (an isotropic compression has no direction; its vertices take the direction
smoothed in from their neighbours, or the globally smoothest line field)."""
_SEAM_FLOOR = 1e-2


@dataclass(frozen=True)
class CompressionField:
    """Per-vertex wrinkle geometry of one deformed state (rest mesh).

    direction : (n, 3) float64   oriented unit rest direction d_v of the wave vector
    stretch : (n,) float64       stretch s_v along d_v (deformed / rest length)
    confidence : (n,) float64    in [0, 1]: line-field coherence × orientation agreement
    wave_vector : (n, 3) float64 K_v = (2π s_v / λ_v) d_v, radians per rest unit
    omega : (e,) float64         ½(K_a + K_b)·(X_b − X_a)
    strain : FaceStrain          the per-face strain it came from
    collapsed : (m,) bool or None   deformed faces collapsed to a point or a line
    """
    direction: np.ndarray
    stretch: np.ndarray
    confidence: np.ndarray
    wave_vector: np.ndarray
    omega: np.ndarray
    strain: FaceStrain
    collapsed: Optional[np.ndarray] = None


@dataclass(frozen=True)
class DeformationKeyframe(Keyframe):
    """A generated :class:`core.cwf.Keyframe` (frame, cwf) that also keeps the
    :class:`CompressionField` it came from and the amplitude bound's
    :class:`core.amplitude_bound.BoundedAmplitude`; ``omega``/``amp``/``z`` read its CWF."""
    field: Optional[CompressionField] = _field(default=None, compare=False, repr=False)
    bound: Optional[BoundedAmplitude] = _field(default=None, compare=False, repr=False)

    omega = property(lambda self: self.cwf.omega)
    amp = property(lambda self: self.cwf.amp)
    z = property(lambda self: self.cwf.z)


def _positive(x, name):
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)) \
            or not np.isfinite(x) or x <= 0:
        raise CWFError(f"{name}: expected a finite number > 0, got {x!r}")
    return float(x)


def _per_vertex(x, n, name, lo, lo_open, hi=None):
    if x is None:
        return None
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise CWFError(f"{name}: expected a numeric array of shape ({n},)") from None
    if a.shape != (n,):
        raise CWFError(f"{name}: expected shape ({n},), got {a.shape}")
    bad = ~np.isfinite(a) | ((a <= lo) if lo_open else (a < lo))
    if hi is not None:
        bad |= a > hi
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        rng = (f"> {lo:g}" if lo_open else f">= {lo:g}") + \
            (f" and <= {hi:g}" if hi is not None else "")
        raise CWFError(f"{name}: expected finite values {rng}, got {a[i]} at vertex {i}")
    return a


class DeformationKeyframer:
    """Generates CWF keyframes from deformed states of one rest mesh.

    Parameters
    ----------
    V0 : (n, 3) float   rest positions, scene units
    F : (m, 3) int      triangles (consistently oriented manifold)
    smoothing : float >= 0   τ of the line-field smoothing (:data:`SMOOTHING`)
    critical_strain : float in [0, 1)   ε_c (:data:`CRITICAL_STRAIN`)
    seed_weight : float >= 0   μ of the warm-started stripe solve (:data:`SEED_WEIGHT`)
    max_fold_height : float >= 0   c of the bound a ≤ c·λ (:data:`MAX_FOLD_HEIGHT`; 0: none)
    curvature_fraction : float >= 0   ρ of a ≤ ρ/κ (0: no curvature bound)

    Notes
    -----
    Built once (rest frames, vertex connection, stripe solver); :meth:`keyframe` costs one
    strain evaluation, one sparse solve, one eigen-solve and one stripe solve.
    """

    def __init__(self, V0, F, *, smoothing=SMOOTHING, critical_strain=CRITICAL_STRAIN,
                 seed_weight=SEED_WEIGHT, max_fold_height=MAX_FOLD_HEIGHT,
                 curvature_fraction=0.5):
        self.mesh = TriMesh(V0, F)
        if not np.isfinite(smoothing) or smoothing < 0:
            raise CWFError(f"smoothing: expected a number >= 0, got {smoothing}")
        if not np.isfinite(critical_strain) or not 0 <= critical_strain < 1:
            raise CWFError(f"critical_strain: expected a number in [0, 1), got {critical_strain}")
        if not np.isfinite(seed_weight) or seed_weight < 0:
            raise CWFError(f"seed_weight: expected a number >= 0, got {seed_weight}")
        self.smoothing = float(smoothing)
        self.critical_strain = float(critical_strain)
        self.seed_weight = float(seed_weight)
        for name, v in (("max_fold_height", max_fold_height),
                        ("curvature_fraction", curvature_fraction)):
            if isinstance(v, bool) or not np.isfinite(v) or v < 0:
                raise CWFError(f"{name}: expected a number >= 0 (0: no bound), got {v!r}")
        self.max_fold_height = float(max_fold_height)
        self.curvature_fraction = float(curvature_fraction)
        self._frames = rest_frames(self.mesh.V, self.mesh.F)
        self.connection = VertexConnection(self.mesh)
        self.stripes = StripeSolver(self.mesh)

    # ----------------------------------------------------------------- fields
    def strain(self, V):
        """:class:`core.strain.FaceStrain` of deformed positions V (n, 3)."""
        return face_strain(self.mesh.V, self.mesh.F, V, frames=self._frames)

    def fields(self, V, wavelength, wavelength_scale=None):
        """Steps 1–3: the oriented compression field and ω of deformed positions V.

        Parameters
        ----------
        V : (n, 3) float   deformed positions
        wavelength : float > 0   λ on the deformed surface, scene units
        wavelength_scale : (n,) float > 0 or None   per-vertex factor on λ

        Returns
        -------
        CompressionField (direction 0 and confidence 0 everywhere when nothing is
        compressed beyond ε_c; ω is then 0)
        """
        mesh, conn = self.mesh, self.connection
        n, F = mesh.n_vertices, mesh.F
        lam = _positive(wavelength, "wavelength")
        scale = _per_vertex(wavelength_scale, n, "wavelength_scale", 0.0, True)
        lam_v = lam if scale is None else lam * scale
        st = self.strain(V)
        collapsed = collapsed_faces(mesh.V, np.asarray(V, np.float64), F)
        comp = np.where(collapsed, 0.0, st.compression)    # a collapsed face has no direction
        if comp.max() <= self.critical_strain:
            z3 = np.zeros((n, 3))
            return CompressionField(z3, np.ones(n), np.zeros(n), z3, np.zeros(mesh.n_edges), st,
                                    collapsed)
        # face directions squared, in each corner's vertex frame, weighted by
        # A_f (1 − s₁)₊ · min(1, (s₂ − s₁)/δ): an isotropic compression has no direction
        aniso = np.minimum((st.stretch[:, 1] - st.stretch[:, 0]) / ANISOTROPY, 1.0)
        cf = mesh.face_areas * comp * aniso
        Fv = F.ravel()
        Dc = np.repeat(st.direction_min, 3, axis=0)
        ang = np.arctan2(np.sum(Dc * conn.frame_y[Fv], 1), np.sum(Dc * conn.frame_x[Fv], 1))
        wc = np.repeat(cf, 3)
        num = (np.bincount(Fv, wc * np.cos(2 * ang), n)
               + 1j * np.bincount(Fv, wc * np.sin(2 * ang), n))
        den = np.bincount(Fv, wc, n)
        area = np.bincount(Fv, np.repeat(mesh.face_areas, 3), n)
        if den.max() <= 1e-9 * area.max() * comp.max():
            u = conn.smoothest_lines()                # no direction anywhere: the smoothest
            cv = np.bincount(Fv, np.repeat(mesh.face_areas * comp, 3), n) / area
        else:
            q = np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)
            cv = den / area                                       # vertex data weight
            u = conn.smooth_lines(q, cv / cv.max(), self.smoothing)
        cv = cv / cv.max()
        phi = 0.5 * np.angle(u)
        coh = np.abs(u)
        g = cv * np.minimum(coh, 1.0)
        E = mesh.E
        We = np.sqrt(g[E[:, 0]] * g[E[:, 1]]) + _SEAM_FLOOR
        sign = np.where(conn.orient(phi, We) >= 0, 1.0, -1.0)
        d = sign[:, None] * conn.vectors(phi)
        alpha = conn.agreement(phi, sign, We)
        conf = np.minimum(coh / CONFIDENCE, 1.0) * np.clip(2.0 * alpha - 1.0, 0.0, 1.0)
        sv = self._stretch_along(st, d, collapsed)
        K = (2 * np.pi * sv / lam_v)[:, None] * d
        omega = omega_from_vectors(mesh, K)
        return CompressionField(d, sv, conf, K, omega, st, collapsed)

    def _stretch_along(self, st, d, collapsed=None):
        """s_v = √(Σ_f A_f d̂_fᵀ C_f d̂_f / Σ_f A_f), d̂_f = d_v carried into face f's plane
        (normalised projection), C_f as the tangent tensor T C Tᵀ."""
        mesh = self.mesh
        F, n = mesh.F, mesh.n_vertices
        Nf = np.repeat(mesh.face_normals, 3, axis=0)
        dv = d[F.ravel()]
        dp = dv - Nf * np.sum(dv * Nf, 1, keepdims=True)
        nrm = np.linalg.norm(dp, axis=1)
        dp = dp / np.where(nrm > 0, nrm, 1.0)[:, None]
        Ct = np.repeat(st.tensor3(), 3, axis=0)
        val = np.einsum("ka,kab,kb->k", dp, Ct, dp)
        fa = mesh.face_areas if collapsed is None else np.where(collapsed, 0.0, mesh.face_areas)
        w = np.repeat(fa, 3)
        den = np.bincount(F.ravel(), w, n)
        s2 = np.where(den > 0, np.bincount(F.ravel(), w * val, n) / np.where(den > 0, den, 1.0),
                      1.0)                       # every face collapsed: no stretch data
        return np.sqrt(np.maximum(s2, 0.0))

    # ----------------------------------------------------------------- keyframe
    def amplitude(self, fld, wavelength, *, wavelength_scale=None, mask=None,
                  amplitude_mode="length", amplitude=None, positions=None):
        """Step 4: the bounded amplitude of a :class:`CompressionField`.

        :func:`core.wrinkle_amplitude.wrinkle_amplitude` of its stretch (compression
        saturated, :func:`core.amplitude_bound.saturate_stretch`) × confidence × ``mask``,
        0 at the vertices of collapsed faces, then :func:`core.amplitude_bound.bound_amplitude`
        with λ_v and the curvature of ``positions`` (n, 3) (None: the rest mesh).

        Returns
        -------
        BoundedAmplitude (amp (n,) scene units, cap (n,), limited (n,) bool)
        """
        mesh = self.mesh
        n = mesh.n_vertices
        lam = _positive(wavelength, "wavelength")
        scale = _per_vertex(wavelength_scale, n, "wavelength_scale", 0.0, True)
        m = _per_vertex(mask, n, "mask", 0.0, False, 1.0)
        lam_v = lam if scale is None else lam * scale
        a = wrinkle_amplitude(saturate_stretch(fld.stretch), lam_v, amplitude_mode, amplitude,
                              self.critical_strain)
        a = a * fld.confidence
        if m is not None:
            a = a * m
        if positions is not None:
            a = a * collapse_factor(mesh.V, positions, mesh.F)
        if fld.collapsed is not None and fld.collapsed.any():
            a[np.unique(mesh.F[fld.collapsed])] = 0.0
        return bound_amplitude(mesh, a, fld.omega, wavelength=lam_v, positions=positions,
                               max_fold_height=self.max_fold_height,
                               curvature_fraction=self.curvature_fraction)

    def keyframe(self, V, wavelength, *, frame=0, wavelength_scale=None, mask=None,
                 amplitude_mode="length", amplitude=None, previous=None):
        """A CWF keyframe (steps 1–5) of deformed positions V.

        Parameters
        ----------
        V : (n, 3) float   deformed positions (same vertex order as V0)
        wavelength : float > 0   wrinkle wavelength on the deformed surface, scene units
        frame : int   frame number stored on the result
        wavelength_scale : (n,) float > 0 or None   per-vertex factor on the wavelength
        mask : (n,) float in [0, 1] or None   per-vertex factor on the amplitude
        amplitude_mode : "length" | "constant"
        amplitude : float >= 0 or None   the constant amplitude, or the cap of "length"
        previous : core.cwf.Keyframe or CWF (omega (e,), amp (n,), z (n,) unit) or None
            the previous generated keyframe, to seed the orientation and the phase

        Returns
        -------
        DeformationKeyframe(frame, CWF(omega (e,), amp (n,), z (n,) unit), field, bound).
        Nothing compressed: a = 0 and the previous keyframe's ω and z̃ (a zero keyframe).
        """
        mesh = self.mesh
        V = validate_positions(V, mesh.n_vertices, "V")
        fld = self.fields(V, wavelength, wavelength_scale)
        bnd = self.amplitude(fld, wavelength, wavelength_scale=wavelength_scale, mask=mask,
                             amplitude_mode=amplitude_mode, amplitude=amplitude, positions=V)
        amp = bnd.amp
        prev = None
        if previous is not None:
            try:
                c = previous.cwf if isinstance(previous, Keyframe) else previous
                prev = validate_cwf(mesh, c.omega, c.amp, c.z)
            except CWFError as err:
                raise CWFError(f"previous: {err}") from None
            except AttributeError:
                raise CWFError(f"previous: expected a keyframe with omega, amp and z, got "
                               f"{type(previous).__name__}") from None
        omega = fld.omega
        if not np.any(omega) or not np.any(amp):
            amp = np.zeros_like(amp)
            if prev is not None:                   # nothing compressed: keep the pattern
                c = CWF(prev[0].copy(), amp, prev[2].copy())
            else:
                c = CWF(omega, amp, np.ones(mesh.n_vertices, np.complex128))
            return DeformationKeyframe(int(frame), c, fld, bnd)
        x = self.phase(omega, None if prev is None else prev[2], raw=True)
        z = np.exp(1j * np.angle(x))
        amp = amp * singularity_fade(mesh.vertex_areas, x)
        if prev is not None and np.any(prev[2]):
            omega, z, d, flip, _ = align_to_previous(mesh, omega, z, amp, prev,
                                                     direction=fld.direction)
            if flip.any():
                K = np.where(flip[:, None], -fld.wave_vector, fld.wave_vector)
                fld = CompressionField(d, fld.stretch, fld.confidence, K, omega, fld.strain,
                                       fld.collapsed)
        return DeformationKeyframe(int(frame), CWF(omega, amp, z), fld, bnd)

    def phase(self, omega, z_previous=None, weight=None, raw=False):
        """Step 5: unit z̃ (n,) for ω, before the per-patch alignment.

        Without a previous z̃ (or an all-zero one): e^{i arg x}, x the Knöppel eigenvector.
        With one: the eigen-solve started from z̃_prev (μ = 0), or the warm-started solve
        (A + μW) z = μ W z̃_prev, W = diag(A_v w_v) (``weight`` (n,) >= 0 is w_v, None: 1).
        ``raw``: the solution x itself (its modulus vanishes at the singularities).
        """
        mesh = self.mesh
        if z_previous is None or not np.any(z_previous):
            x = self.stripes.eigenvector(omega)
            return x if raw else np.exp(1j * np.angle(x))
        zp = np.asarray(z_previous, dtype=np.complex128)
        A = self.stripes.matrix(omega)
        if self.seed_weight == 0:
            x, _ = smallest_per_component(A, self.stripes.mass, zp)
        else:
            wv = mesh.vertex_areas * (1.0 if weight is None else np.asarray(weight, np.float64))
            Mw = self.seed_weight * wv
            x = solve_hermitian(A + sp.diags(Mw.astype(np.complex128)), Mw * zp)
        return x if raw else np.exp(1j * np.angle(x))

