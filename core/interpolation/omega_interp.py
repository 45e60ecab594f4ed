"""Frequency and amplitude interpolation between CWF keyframes (paper §4, ALGORITHMS.md A §2.1–2.4).

``omega_interp`` is the explicit per-corner interpolant Ωinterp ("Eq. 34" of the
supplement, as the reference codes it); ``KeyframeTrack`` evaluates the piecewise
ω(t), a(t), δω(t) and the Knöppel frequency ω_com(t) of a list of keyframes at every
integer frame between the first and the last keyframe.
"""
from __future__ import annotations

import numpy as np

from ..cwf import consistency_split, corner_vectors, project_corner_vectors, rotate
from ..errors import CWFError

__all__ = ["omega_interp", "omega_interp_frames", "KeyframeTrack"]

_EPS = 1e-10


class _InterpPair:
    """Corner data of one keyframe pair, precomputed for evaluating Ωinterp at many t."""

    def __init__(self, mesh, omega_a, omega_b, amp_a, amp_b):
        self.mesh = mesh
        self.uA = corner_vectors(mesh, omega_a)
        self.uB = corner_vectors(mesh, omega_b)
        _, _, r0, r1, _, _ = mesh.corner_frames()
        nA = np.linalg.norm(self.uA, axis=2)
        nB = np.linalg.norm(self.uB, axis=2)
        area = np.linalg.norm(np.cross(r0, r1), axis=2)
        self.lin = (area < _EPS) | (nA < _EPS) | (nB < _EPS)     # step 2: plain blend
        F = mesh.F
        self.aA = np.asarray(amp_a, dtype=np.float64)[F]          # (m, 3) amplitude at the corner
        self.aB = np.asarray(amp_b, dtype=np.float64)[F]
        self.sqA, self.sqB = nA ** 2, nB ** 2
        self.zero_amp = (self.aA < _EPS) | (self.aB < _EPS)
        n = np.broadcast_to(mesh.face_normals[:, None, :], self.uA.shape)
        self.n = n
        # Signed angle from uA to uB about n̂. The reference takes arccos of the clamped cosine
        # and the sign of (uA×uB)·n̂; both vectors lie in the face plane, so atan2 of the same
        # two numbers is the same angle without arccos's round-off near 0 and π (A §2.1 note).
        sin_n = np.einsum("fck,fck->fc", np.cross(self.uA, self.uB), n)
        cos_n = np.einsum("fck,fck->fc", self.uA, self.uB)
        self.phi = np.arctan2(sin_n, cos_n)

    def corner_vectors_at(self, t):
        t = float(t)
        w = (1.0 - t) * self.aA + t * self.aB
        m2 = np.where(self.zero_amp, (1.0 - t) * self.sqA + t * self.sqB,
                      ((1.0 - t) * self.aA * self.sqA + t * self.aB * self.sqB)
                      / np.where(self.zero_amp, 1.0, w))
        U = rotate(self.uA, self.n, t * self.phi)
        nU = np.linalg.norm(U, axis=2)
        U = U * (np.sqrt(m2) / np.where(nU > 0, nU, 1.0))[..., None]
        return np.where(self.lin[..., None], (1.0 - t) * self.uA + t * self.uB, U)

    def __call__(self, t):
        return project_corner_vectors(self.mesh, self.corner_vectors_at(t))


def omega_interp(mesh, omega_a, omega_b, amp_a, amp_b, t):
    """Ωinterp(ωA, ωB, aA, aB, t): the explicit frequency interpolant (ALGORITHMS.md A §2.1).

    Per corner (f, c): rotate the corner vector uA about the face normal by t·φ
    (φ the signed angle from uA to uB, linear in t, as the reference codes it) and
    give it the amplitude-weighted squared magnitude
    m² = [(1−t)aA|uA|² + t·aB|uB|²] / [(1−t)aA + t·aB]; degenerate corners
    (|uA| or |uB| or the corner area < 1e−10) blend linearly. The corner vectors are
    projected back to edges (A §1.5).

    Parameters
    ----------
    mesh : TriMesh
    omega_a, omega_b : (e,) float64   keyframe one-forms
    amp_a, amp_b : (n,) float64        keyframe amplitudes
    t : float or (k,) array            interpolation parameter(s) in [0, 1]

    Returns
    -------
    omega : (e,) float64, or (k, e) if t is an array
    """
    pair = _InterpPair(mesh, omega_a, omega_b, amp_a, amp_b)
    if np.ndim(t) == 0:
        return pair(t)
    return np.stack([pair(ti) for ti in np.asarray(t, dtype=np.float64)])


def omega_interp_frames(mesh, omega_a, omega_b, amp_a, amp_b, ts):
    """(k, e): Ωinterp at every t in ``ts`` (one precomputation, vectorised per frame)."""
    pair = _InterpPair(mesh, omega_a, omega_b, amp_a, amp_b)
    return np.stack([pair(t) for t in np.asarray(ts, dtype=np.float64)]) if len(ts) else \
        np.zeros((0, mesh.n_edges))


class KeyframeTrack:
    """Piecewise ω(t), a(t), δω(t) through keyframes at integer frame numbers (A §2.2–2.4).

    Between consecutive keyframes s and s+1 (frames f_s < f_{s+1}) the local time
    is t = (frame − f_s)/(f_{s+1} − f_s) and every quantity follows the two-keyframe
    rules of the reference: a linear, ω_com = Ωinterp of the consistency-adjusted
    keyframes (the Knöppel frequency), δω linear, optOmega = ω_com + δω,
    refOmega = Ωinterp of the unadjusted keyframes. Keyframe frames hold the
    keyframe values exactly.

    Parameters
    ----------
    mesh : TriMesh
    frames : (k,) int       strictly increasing keyframe frame numbers, k >= 2
    omega : (k, e) float64  keyframe one-forms
    amp : (k, n) float64    keyframe amplitudes
    z : (k, n) complex128   keyframe unit fields z̃ (only their arguments are used here)

    Attributes
    ----------
    all_frames : (K,) int64       f_0 .. f_{k-1}, every integer frame
    segment : (K,) int64          segment index of each frame (keyframes: the segment they start,
                                  the last keyframe: k-2)
    local_t : (K,) float64        t within that segment
    omega_com, delta_omega : (k, e) the split of each keyframe (A §2.3)
    """

    def __init__(self, mesh, frames, omega, amp, z):
        frames = np.asarray(frames, dtype=np.int64).reshape(-1)
        if frames.size < 2:
            raise CWFError(f"keyframes: expected at least 2, got {frames.size}")
        bad = np.flatnonzero(np.diff(frames) <= 0)
        if bad.size:
            raise CWFError(f"keyframes: frame numbers must increase strictly; keyframe {bad[0] + 1} "
                           f"(frame {frames[bad[0] + 1]}) follows frame {frames[bad[0]]}")
        self.mesh = mesh
        self.key_frames = frames
        self.omega = np.asarray(omega, dtype=np.float64)
        self.amp = np.asarray(amp, dtype=np.float64)
        self.z = np.asarray(z, dtype=np.complex128)
        k = frames.size
        split = [consistency_split(mesh, self.omega[s], self.z[s]) for s in range(k)]
        self.omega_com = np.stack([c for c, _ in split])
        self.delta_omega = np.stack([d for _, d in split])
        self.all_frames = np.arange(frames[0], frames[-1] + 1, dtype=np.int64)
        seg = np.searchsorted(frames, self.all_frames, side="right") - 1
        self.segment = np.minimum(seg, k - 2)
        lo, hi = frames[self.segment], frames[self.segment + 1]
        self.local_t = (self.all_frames - lo) / (hi - lo)
        self.is_key = np.isin(self.all_frames, frames)

    @property
    def n_frames(self):
        return self.all_frames.size

    def _per_segment(self, fn):
        """Evaluate fn(s, local_t (j,)) -> (j, x) for inner frames of each segment, keys exact."""
        out = []
        for s in range(self.key_frames.size - 1):
            sel = np.flatnonzero((self.segment == s) & ~self.is_key)
            out.append((sel, fn(s, self.local_t[sel])))
        return out

    def amplitudes(self):
        """(K, n): a(t) linear per segment (A §2.2)."""
        t = self.local_t[:, None]
        s = self.segment
        return (1.0 - t) * self.amp[s] + t * self.amp[s + 1]

    def _fill(self, key_values, pieces):
        out = np.empty((self.n_frames, key_values.shape[1]))
        out[self.key_frames - self.key_frames[0]] = key_values
        for sel, vals in pieces:
            out[sel] = vals
        return out

    def knoppel_omega(self):
        """(K, e): ω_com(t) = Ωinterp(ω_com^s, ω_com^{s+1}, a^s, a^{s+1}, t) (A §2.4).

        Keyframe rows are the adjusted keyframe values ω_com^s."""
        return self._fill(self.omega_com, self._per_segment(
            lambda s, ts: omega_interp_frames(self.mesh, self.omega_com[s], self.omega_com[s + 1],
                                              self.amp[s], self.amp[s + 1], ts)))

    def delta_omegas(self):
        """(K, e): δω(t), linear per segment."""
        t = self.local_t[:, None]
        s = self.segment
        return (1.0 - t) * self.delta_omega[s] + t * self.delta_omega[s + 1]

    def opt_omega(self, knoppel_omega=None):
        """(K, e): ω_com(t) + δω(t) — the optOmega files (keyframes: their own ω exactly)."""
        w = self.knoppel_omega() if knoppel_omega is None else knoppel_omega
        out = w + self.delta_omegas()
        out[self.key_frames - self.key_frames[0]] = self.omega
        return out

    def ref_omega(self):
        """(K, e): Ωinterp of the unadjusted keyframes — the refOmega files (A §2.4)."""
        return self._fill(self.omega, self._per_segment(
            lambda s, ts: omega_interp_frames(self.mesh, self.omega[s], self.omega[s + 1],
                                              self.amp[s], self.amp[s + 1], ts)))

    def linear_z(self):
        """(K, n) complex: the linear blend of the unit keyframes, not renormalised (A §2.5)."""
        t = self.local_t[:, None]
        s = self.segment
        return (1.0 - t) * self.z[s] + t * self.z[s + 1]
