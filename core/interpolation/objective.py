"""The space-time objective of CWF interpolation (paper Eq. 12–16, ALGORITHMS.md A §2.6).

Variables are the unit fields z̃_{i,v} of the free (non-key) frames. With frames
i = 0..K−1 spanning the keyframes, segment s between keyframes f_s < f_{s+1} having
the time step dt_s = 1/(f_{s+1} − f_s):

E(z̃) = Σ_{intervals i→i+1} Σ_v ½ κ_{i,v} |z̃_{i+1,v} − z̃_{i,v}|²
      + Σ_{free i} Σ_v α_{i,v} (|z̃_{i,v}|² − 1)²
      + Σ_{free i} Σ_e ½ β_{i,e} |z̃_{i,a} exp(iω_com,e(t_i)) − z̃_{i,b}|²

κ_{i,v} = (g_bd,s,v / g_ave,s) · w_v · A_v / dt_s, α = R_amp A_v dt_s, β = R_kn A_e dt_s.

Generalisation to more than two keyframes (documented choice): every quantity that
the reference defines from "the two keyframes" is defined per segment from the
segment's two end keyframes — g_bd,s = ((f^s)² + (f^{s+1})²)/2, and g_ave,s averages
over the segment's K_s = f_{s+1} − f_s + 1 frames (keyframes included) on the active
set. The objective is then the sum of the per-segment reference objectives, so with
two keyframes it equals the reference exactly, and each segment's weights do not
depend on how many other keyframes there are.

Reference quirks reproduced (A §2.6): without a selection the g_ave area is doubled;
f = a|ω|² is that of the consistency-adjusted keyframes blended linearly in time.

The Hessian's real time-major layout is :class:`core.interpolation.hessian.HessianStructure`'s.
"""
from __future__ import annotations

import numpy as np

from ..cwf import vertex_a_omega2
from ..errors import CWFError
from .hessian import HessianStructure

__all__ = ["SpaceTimeObjective", "MAX_RATIO", "check_ratios"]

MAX_RATIO = 1e12
"""Largest accepted R_amp, R_kn. The ratios weigh the space terms against the kinetic one
(reference default 1000). Above 1e12 the kinetic term (weights of order 1) is below 1e−12
of the space terms, a few orders above float64 round-off: time coherence is lost and
Newton only crawls (a knoppel_ratio of 1e308 iterated for minutes with E ≈ 9e118), so such
ratios are refused instead."""


def check_ratios(ratios):
    """(R_amp, R_kn) as floats in (0, MAX_RATIO]; CWFError naming the ratio otherwise."""
    try:
        r = [float(x) for x in ratios]
    except (TypeError, ValueError):
        raise CWFError(f"ratios: expected two numbers (amp_ratio, knoppel_ratio), got "
                       f"{ratios!r}") from None
    if len(r) != 2:
        raise CWFError(f"ratios: expected two numbers (amp_ratio, knoppel_ratio), got {len(r)}")
    for i, name in enumerate(("amp_ratio", "knoppel_ratio")):
        if not 0 < r[i] <= MAX_RATIO:
            raise CWFError(f"ratios[{i}] ({name}): expected a number in (0, {MAX_RATIO:g}], "
                           f"got {r[i]!r}")
    return r[0], r[1]


class SpaceTimeObjective:
    """Energy, gradient and Hessian of the interpolation objective (module docstring).

    Parameters
    ----------
    mesh : TriMesh
    track : KeyframeTrack         keyframes, ω_com(t), a(t), frame layout
    labels : RegionLabels or None  edit selection: defines the g_ave active set
    vertex_weight : (n,) float or None   kinetic weight w_v (A §2.7); None = 1
    ratios : (R_amp, R_kn)
    knoppel_omega : (K, e) float or None   ω_com(t) (computed from ``track`` if None)
    energy_scale : float > 0   multiplies every term (κ, α, β): the same minimiser in other
        units (:func:`.resolution.resolution_scale` makes the solver's absolute tolerances
        see the same numbers at any model scale); 1 = the reference

    Attributes
    ----------
    kappa : (K−1, n)   kinetic coefficient per interval
    alpha : (K, n)     unit coefficient (0 on keyframes)
    beta : (K, e)      Knöppel coefficient (0 on keyframes)
    free : (K,) bool   free frames; z_fixed (K, n) complex holds the keyframe rows
    """

    def __init__(self, mesh, track, *, labels=None, vertex_weight=None, ratios=(1000.0, 1000.0),
                 knoppel_omega=None, energy_scale=1.0):
        self.mesh = mesh
        c = float(energy_scale)
        if not 0 < c < np.inf:
            raise CWFError(f"energy_scale: expected a positive finite number, got "
                           f"{energy_scale!r}")
        self.track = track
        K, n, e = track.n_frames, mesh.n_vertices, mesh.n_edges
        r_amp, r_kn = check_ratios(ratios)
        w = np.ones(n) if vertex_weight is None else np.asarray(vertex_weight, dtype=np.float64)
        if w.shape != (n,):
            raise CWFError(f"vertex_weight: expected shape ({n},), got {w.shape}")
        om = track.knoppel_omega() if knoppel_omega is None else np.asarray(knoppel_omega)
        if om.shape != (K, e):
            raise CWFError(f"knoppel_omega: expected shape ({K}, {e}), got {om.shape}")
        self.knoppel_omega = om
        self.phase = np.exp(1j * om)                               # (K, e)
        Av, Ae = mesh.vertex_areas, mesh.edge_areas
        kf = track.key_frames
        dt_seg = 1.0 / np.diff(kf).astype(np.float64)              # (S,)
        seg = track.segment                                        # (K,)
        self.free = ~track.is_key
        # a|ω|² of the adjusted keyframes, blended linearly (A §2.6)
        fk = np.stack([vertex_a_omega2(mesh, track.amp[s], track.omega_com[s])
                       for s in range(kf.size)])
        t = track.local_t[:, None]
        f = (1 - t) * fk[seg] + t * fk[seg + 1]                    # (K, n)
        if labels is not None and labels.has_selection:
            act = np.asarray(labels.free_vertices)
            area = Av[act].sum()
        else:
            act = np.ones(n, dtype=bool)
            area = 2.0 * Av.sum()                                  # reference quirk
        self.active = act
        S = kf.size - 1
        g_ave = np.empty(S)
        g_bd = np.empty((S, n))
        for s in range(S):
            rows = slice(kf[s] - kf[0], kf[s + 1] - kf[0] + 1)
            fs = f[rows]
            with np.errstate(over="ignore", invalid="ignore"):
                g_ave[s] = np.sum(fs[:, act] ** 2 * Av[act]) / (fs.shape[0] * area)
                g_bd[s] = 0.5 * (fk[s] ** 2 + fk[s + 1] ** 2)
        if np.any(g_ave <= 0):
            s = int(np.flatnonzero(g_ave <= 0)[0])
            raise CWFError(f"keyframes at frames {kf[s]} and {kf[s + 1]}: no wave on the "
                           f"edited region in either (a|ω|² = 0 there: amplitude or "
                           f"frequency 0), nothing to interpolate; give one of them "
                           f"wrinkles or a wavelength")
        self.g_ave, self.g_bd = g_ave, g_bd
        iseg = seg[:-1]                                            # interval i→i+1 in segment
        with np.errstate(over="ignore", invalid="ignore"):
            self.kappa = g_bd[iseg] / g_ave[iseg, None] * w * (c * Av) / dt_seg[iseg, None]
        if not np.all(np.isfinite(self.kappa)):
            v = int(np.flatnonzero(~np.isfinite(self.kappa).all(axis=0))[0])
            raise CWFError(f"keyframes: kinetic weight not finite at vertex {v} (a|ω|² "
                           f"overflows: amplitudes or frequencies too large)")
        dtf = np.where(self.free, dt_seg[seg], 0.0)[:, None]
        self.alpha = r_amp * (c * Av) * dtf
        self.beta = r_kn * (c * Ae) * dtf
        self.z_fixed = np.where(track.is_key[:, None], track.linear_z(), 0.0)
        self.free_frames = np.flatnonzero(self.free)

    @property
    def shape(self):
        return self.z_fixed.shape

    def full(self, Zfree):
        """(K, n) complex: the free rows from ``Zfree`` (P, n), keyframe rows fixed."""
        Z = self.z_fixed.copy()
        Z[self.free_frames] = Zfree
        return Z

    # ------------------------------------------------------------------ value
    def terms(self, Z):
        """dict kinetic / unit / knoppel / total for a full (K, n) complex array."""
        D = Z[1:] - Z[:-1]
        kin = 0.5 * np.sum(self.kappa * (D.real ** 2 + D.imag ** 2))
        r2 = Z.real ** 2 + Z.imag ** 2
        unit = np.sum(self.alpha * (r2 - 1.0) ** 2)
        E = self.mesh.E
        R = Z[:, E[:, 0]] * self.phase - Z[:, E[:, 1]]
        kn = 0.5 * np.sum(self.beta * (R.real ** 2 + R.imag ** 2))
        return {"kinetic": float(kin), "unit": float(unit), "knoppel": float(kn),
                "total": float(kin + unit + kn)}

    def energy(self, Z):
        """Objective value of a full (K, n) complex array."""
        D = Z[1:] - Z[:-1]
        r2 = Z.real ** 2 + Z.imag ** 2
        E = self.mesh.E
        R = Z[:, E[:, 0]] * self.phase - Z[:, E[:, 1]]
        return float(0.5 * np.sum(self.kappa * (D.real ** 2 + D.imag ** 2))
                     + np.sum(self.alpha * (r2 - 1.0) ** 2)
                     + 0.5 * np.sum(self.beta * (R.real ** 2 + R.imag ** 2)))

    def gradient(self, Z):
        """(K, n) complex g = ∂E/∂Re + i ∂E/∂Im (keyframe rows set to 0)."""
        n = self.mesh.n_vertices
        D = self.kappa * (Z[1:] - Z[:-1])
        G = np.zeros_like(Z)
        G[1:] += D
        G[:-1] -= D
        r2 = Z.real ** 2 + Z.imag ** 2
        G += 4.0 * self.alpha * (r2 - 1.0) * Z
        E = self.mesh.E
        R = self.beta * (Z[:, E[:, 0]] * self.phase - Z[:, E[:, 1]])
        K = Z.shape[0]
        off = (np.arange(K) * n)[:, None]
        G += (np.bincount((off + E[:, 0]).ravel(), (R * self.phase.conj()).real.ravel(), K * n)
              + 1j * np.bincount((off + E[:, 0]).ravel(), (R * self.phase.conj()).imag.ravel(),
                                 K * n)).reshape(K, n)
        G -= (np.bincount((off + E[:, 1]).ravel(), R.real.ravel(), K * n)
              + 1j * np.bincount((off + E[:, 1]).ravel(), R.imag.ravel(), K * n)).reshape(K, n)
        G[~self.free] = 0.0
        return G

    # ---------------------------------------------------------------- Hessian
    def hessian_structure(self, var_vertices=None):
        """Precompute the constant (kinetic + Knöppel) part for a variable vertex set.

        Returns a :class:`HessianStructure` whose ``matrix(Z, project)`` assembles the
        Hessian restricted to (free frames) × ``var_vertices`` in the time-major layout."""
        return HessianStructure(self, var_vertices)
