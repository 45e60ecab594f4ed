"""Wrinkle keyframes generated from a deformation of the base mesh (issue 15).

From rest positions V0 and deformed positions V (same triangles F) to a CWF keyframe
(ω, a, z̃) on the rest mesh:

1. strain per face (:func:`core.strain.face_strain`): C = 𝐅ᵀ𝐅 in the rest tangent plane,
   stretches s₁ ≤ s₂, compression where s₁ < 1 (tension-field theory), wave direction = the
   s₁ direction (with both < 1 the stronger compression, again s₁);
2. the compression *line* field, squared (e^{2iφ}) and averaged to the vertices with weights
   A_f·(1 − s₁)·min(1, (s₂ − s₁)/:data:`ANISOTROPY`), smoothed by the compression-weighted smoothest-field solve and oriented by
   the smoothest-orientation eigenproblem (:mod:`core.line_field`). The confidence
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
   g(2πa/λ) = (1 − ε_c)/s (:func:`core.wrinkle_amplitude.length_preserving_amplitude`), or
   ``"constant"`` — the artist's amplitude where the compression exceeds ε_c (a linear ramp
   from ε_c to 2ε_c); ε_c = ``critical_strain`` keeps round-off and discretisation noise of
   unstrained surfaces (rigid motions, isometric bending) at exactly zero amplitude;
5. z̃: the whole-mesh Knöppel solve (:class:`core.stripes.StripeSolver`) for the first
   keyframe. Later keyframes are seeded from the previous one: ω's global sign is chosen to
   agree with the previous ω (the orientation solve fixes it only up to sign), and z̃ is
   rotated by the global phase that best matches the previous z̃ where both keyframes have
   wrinkles (weights A_v·√(a_prev a)). Optionally (``seed_weight`` μ > 0) z̃ first comes
   from the warm-started solve (A + μW) z = μ W z̃_prev (A the Knöppel matrix of the new ω):
   the previous pattern projected on the new one's low-energy modes. It measured worse on
   the bending sleeve (docs/deformation.md, bench/deformation.py: max per-frame jump /
   amplitude 1.41 against 0.43 for the global alignment, 1.63 unseeded), hence μ = 0.

Everything is on the rest mesh, built once per :class:`DeformationKeyframer`; only the
per-frame strain, one smoothing solve, one orientation eigen-solve and one stripe solve
are computed per keyframe.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
import scipy.sparse as sp

from .cwf import CWF, Keyframe, validate_cwf
from .errors import Cancelled, CWFError
from .fields import omega_from_vectors
from .line_field import VertexConnection
from .mesh import TriMesh
from .strain import FaceStrain, face_strain, rest_frames, validate_positions
from .hermitian import solve_hermitian
from .stripes import StripeSolver
from .wrinkle_amplitude import AMPLITUDE_MODES, wrinkle_amplitude

__all__ = ["DeformationKeyframer", "DeformationKeyframe", "CompressionField",
           "keyframe_from_deformation", "keyframes_from_deformation", "AMPLITUDE_MODES",
           "ANISOTROPY", "CRITICAL_STRAIN", "SEED_WEIGHT", "SMOOTHING", "CONFIDENCE"]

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
    """
    direction: np.ndarray
    stretch: np.ndarray
    confidence: np.ndarray
    wave_vector: np.ndarray
    omega: np.ndarray
    strain: FaceStrain


@dataclass(frozen=True)
class DeformationKeyframe(Keyframe):
    """A generated :class:`core.cwf.Keyframe` (frame, cwf) that also keeps the
    :class:`CompressionField` it came from; ``omega``/``amp``/``z`` read its CWF."""
    field: Optional[CompressionField] = field(default=None, compare=False, repr=False)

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

    Notes
    -----
    Built once (rest frames, vertex connection, stripe solver); :meth:`keyframe` costs one
    strain evaluation, one sparse solve, one eigen-solve and one stripe solve.
    """

    def __init__(self, V0, F, *, smoothing=SMOOTHING, critical_strain=CRITICAL_STRAIN,
                 seed_weight=SEED_WEIGHT):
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
        comp = st.compression
        if comp.max() <= self.critical_strain:
            z3 = np.zeros((n, 3))
            return CompressionField(z3, np.ones(n), np.zeros(n), z3, np.zeros(mesh.n_edges), st)
        # face directions squared, in each corner's vertex frame, weighted by
        # A_f (1 − s₁)₊ · min(1, (s₂ − s₁)/δ): an isotropic compression has no direction
        aniso = np.minimum((st.stretch[:, 1] - st.stretch[:, 0]) / ANISOTROPY, 1.0)
        cf = mesh.face_areas * comp * aniso
        Fv = F.ravel()
        Dc = np.repeat(st.direction_min, 3, axis=0)
        ang = np.arctan2(np.sum(Dc * conn.frame_y[Fv], 1), np.sum(Dc * conn.frame_x[Fv], 1))
        wc = np.repeat(cf, 3)
        num = np.bincount(Fv, wc * np.cos(2 * ang), n) + 1j * np.bincount(Fv, wc * np.sin(2 * ang), n)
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
        sv = self._stretch_along(st, d)
        K = (2 * np.pi * sv / lam_v)[:, None] * d
        omega = omega_from_vectors(mesh, K)
        return CompressionField(d, sv, conf, K, omega, st)

    def _stretch_along(self, st, d):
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
        w = np.repeat(mesh.face_areas, 3)
        s2 = np.bincount(F.ravel(), w * val, n) / np.bincount(F.ravel(), w, n)
        return np.sqrt(np.maximum(s2, 0.0))

    # ----------------------------------------------------------------- keyframe
    def amplitude(self, fld, wavelength, *, wavelength_scale=None, mask=None,
                  amplitude_mode="length", amplitude=None):
        """Step 4: (n,) amplitude of a :class:`CompressionField`, scene units
        (:func:`core.wrinkle_amplitude.wrinkle_amplitude` of its stretch) × confidence ×
        ``mask``."""
        n = self.mesh.n_vertices
        lam = _positive(wavelength, "wavelength")
        scale = _per_vertex(wavelength_scale, n, "wavelength_scale", 0.0, True)
        m = _per_vertex(mask, n, "mask", 0.0, False, 1.0)
        a = wrinkle_amplitude(fld.stretch, lam if scale is None else lam * scale,
                              amplitude_mode, amplitude, self.critical_strain)
        a = a * fld.confidence
        return a if m is None else a * m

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
        previous : core.cwf.Keyframe or CWF (omega (e,), amp (n,), z (n,) unit) or None   the previous
            generated keyframe, to seed the orientation and the phase

        Returns
        -------
        DeformationKeyframe(frame, CWF(omega (e,), amp (n,), z (n,) unit), field)
        """
        mesh = self.mesh
        fld = self.fields(V, wavelength, wavelength_scale)
        amp = self.amplitude(fld, wavelength, wavelength_scale=wavelength_scale, mask=mask,
                             amplitude_mode=amplitude_mode, amplitude=amplitude)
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
        if not np.any(omega):
            if prev is not None:                   # nothing compressed: keep the pattern
                return DeformationKeyframe(int(frame), CWF(prev[0].copy(), amp, prev[2].copy()), fld)
            return DeformationKeyframe(
                int(frame), CWF(omega, amp, np.ones(mesh.n_vertices, np.complex128)), fld)
        if prev is not None:
            w = mesh.edge_areas * (0.5 * (prev[1][mesh.E].sum(1) + amp[mesh.E].sum(1)) + 1e-12)
            if np.sum(w * omega * prev[0]) < 0:
                omega = -omega
                fld = CompressionField(-fld.direction, fld.stretch, fld.confidence,
                                       -fld.wave_vector, omega, fld.strain)
        if prev is None:
            z = self.phase(omega)
        else:
            top = max(prev[1].max(), amp.max())
            overlap = np.sqrt(prev[1] * amp) / top if top > 0 else np.zeros_like(amp)
            z = self.phase(omega, prev[2], overlap + _SEAM_FLOOR)

        return DeformationKeyframe(int(frame), CWF(omega, amp, z), fld)

    def phase(self, omega, z_previous=None, weight=None):
        """Step 5: unit z̃ (n,) for ω.

        Without a previous z̃ (or an all-zero one): e^{i arg x}, x the Knöppel eigenvector.
        With one: the warm-started solve (A + μW) z = μ W z̃_prev, W = diag(A_v w_v), then
        rotated by the global phase that best matches z̃_prev under W (μ = 0: the
        eigenvector so rotated). ``weight`` (n,) >= 0 is w_v (None: 1), e.g. the amplitude
        overlap of the two keyframes, so the phase is matched where wrinkles are visible.
        """
        mesh = self.mesh
        if z_previous is None or not np.any(z_previous):
            return np.exp(1j * np.angle(self.stripes.eigenvector(omega)))
        zp = np.asarray(z_previous, dtype=np.complex128)
        wv = mesh.vertex_areas * (1.0 if weight is None else np.asarray(weight, np.float64))
        if self.seed_weight == 0:
            x = self.stripes.eigenvector(omega)
        else:
            Mw = self.seed_weight * wv
            x = solve_hermitian(self.stripes.matrix(omega) + sp.diags(Mw.astype(np.complex128)),
                                Mw * zp)
        x = np.exp(1j * np.angle(x))
        rot = np.vdot(x, wv * zp)
        return x * np.exp(1j * np.angle(rot)) if rot != 0 else x


def keyframe_from_deformation(V0, F, V, wavelength, *, previous=None, frame=0,
                              wavelength_scale=None, mask=None, amplitude_mode="length",
                              amplitude=None, **options):
    """One-off form of :meth:`DeformationKeyframer.keyframe` (``options``: smoothing,
    critical_strain, seed_weight)."""
    return DeformationKeyframer(V0, F, **options).keyframe(
        V, wavelength, frame=frame, wavelength_scale=wavelength_scale, mask=mask,
        amplitude_mode=amplitude_mode, amplitude=amplitude, previous=previous)


def keyframes_from_deformation(V0, F, frames, positions, wavelength, *, wavelength_scale=None,
                               mask=None, amplitude_mode="length", amplitude=None,
                               previous=None, progress=None, should_cancel=None, **options):
    """Keyframes at the given frames, each seeded from the one before (the API of
    ``keyframes_from_deformation`` in the add-on).

    Parameters
    ----------
    V0 : (n, 3) float, F : (m, 3) int   rest mesh
    frames : (K,) int   strictly increasing frame numbers
    positions : (K, n, 3) float or sequence of (n, 3)   deformed positions per frame
    wavelength, wavelength_scale, mask, amplitude_mode, amplitude : as
        :meth:`DeformationKeyframer.keyframe`
    previous : keyframe-like or None   seed of the first generated keyframe (e.g. the
        existing keyframe before ``frames[0]``)
    progress : callable(fraction, message) or None;  should_cancel : callable() -> bool
        (True raises :class:`core.errors.Cancelled`, nothing is returned)
    options : smoothing, critical_strain, seed_weight

    Returns
    -------
    list of DeformationKeyframe (core.cwf.Keyframe), ready for
    :func:`core.interpolation.interpolate_keyframes`.
    """
    fr = np.asarray(frames)
    if fr.ndim != 1 or fr.size == 0 or fr.dtype.kind not in "iu":
        raise CWFError(f"frames: expected a non-empty 1D array of integers, got shape "
                       f"{fr.shape} dtype {fr.dtype}")
    bad = np.flatnonzero(np.diff(fr) <= 0)
    if bad.size:
        raise CWFError(f"frames: expected strictly increasing frames, got {fr[bad[0]]} then "
                       f"{fr[bad[0] + 1]} (index {bad[0] + 1})")
    if len(positions) != fr.size:
        raise CWFError(f"positions: expected {fr.size} frames of positions, got {len(positions)}")
    maker = DeformationKeyframer(V0, F, **options)
    n = maker.mesh.n_vertices
    out = []
    for i, f in enumerate(fr):
        if should_cancel is not None and should_cancel():
            raise Cancelled("keyframes from deformation cancelled")
        V = validate_positions(positions[i], n, f"positions[{i}]")
        kf = maker.keyframe(V, wavelength, frame=int(f), wavelength_scale=wavelength_scale,
                            mask=mask, amplitude_mode=amplitude_mode, amplitude=amplitude,
                            previous=previous)
        out.append(kf)
        previous = kf
        if progress is not None:
            progress((i + 1) / fr.size, f"keyframe from deformation at frame {int(f)}")
    return out
