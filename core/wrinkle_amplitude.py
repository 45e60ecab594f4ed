"""The length-preserving wrinkle amplitude: the arc length of a sinusoid (complete elliptic E).

A wrinkle a·sin(2πx/λ) over one period λ has the arc length

    ℓ(a) = ∫₀^λ √(1 + (2πa/λ)² cos²(2πx/λ)) dx = λ · g(q),   q = 2πa/λ,
    g(q) = (2/π) √(1 + q²) E(m),   m = q² / (1 + q²)

(E the complete elliptic integral of the second kind, parameter m, ``scipy.special.ellipe``).
A rest length that is compressed into s of itself (stretch s < 1) keeps its length by
wrinkling when ℓ = λ/s, i.e. g(q) = 1/s. To first order g = 1 + q²/4, which is the familiar
(πa/λ)² ≈ 1/s − 1; the next term is −3q⁴/64, so the first-order amplitude is 4 % too small at
s = 0.9 and 12.5 % at s = 0.7. We solve g(q) = 1/s exactly by Newton on q, with
g'(q) = (g(q) − h(q)) / q, h(q) = (2/π) K(m) / √(1 + q²) (K of the first kind): g is convex and
increasing in q, so Newton converges from any start after at most one overshoot.

Paper §7 "scales the wrinkle amplitude to preserve surface area" of its simulated cylinder;
for a single-frequency wrinkle (crests straight across the wave direction) the area of the
wrinkled strip over one period is its width times ℓ(a), so preserving area is this same
length relation along the wave direction.
"""
from __future__ import annotations

import numpy as np
from scipy.special import ellipe, ellipk

from .errors import CWFError, SolverError
from .io import MAX_AMPLITUDE

__all__ = ["sinusoid_length_ratio", "length_preserving_amplitude", "wrinkle_amplitude",
           "AMPLITUDE_MODES"]

AMPLITUDE_MODES = ("length", "constant")

_SERIES = 1e-6
"""Below this excess length 1/s − 1 the two-term series q = 2√δ(1 + 3δ/8) is used (its error
O(δ²) is below 1e-12 relative, where g − 1 would lose digits to cancellation)."""
_MAX_ITER = 50


def sinusoid_length_ratio(q):
    """Arc length of one period of a·sin(2πx/λ) divided by λ, as a function of q = 2πa/λ.

    Parameters
    ----------
    q : array_like >= 0   dimensionless steepness 2πa/λ

    Returns
    -------
    g : ndarray, g(q) = (2/π)√(1+q²)·E(q²/(1+q²)) >= 1 (g(0) = 1)
    """
    q = np.asarray(q, dtype=np.float64)
    return (2.0 / np.pi) * np.sqrt(1.0 + q * q) * ellipe(q * q / (1.0 + q * q))


def _slope(q):
    m = q * q / (1.0 + q * q)
    g = (2.0 / np.pi) * np.sqrt(1.0 + q * q) * ellipe(m)
    h = (2.0 / np.pi) * ellipk(m) / np.sqrt(1.0 + q * q)
    small = q < 1e-3
    qs = np.where(small, 1.0, q)
    return g, np.where(small, q / 2 - 3 * q ** 3 / 16, (g - h) / qs)


def length_preserving_amplitude(stretch, wavelength, critical_strain=0.0):
    """Amplitude of a sinusoidal wrinkle that keeps the compressed material's length.

    Parameters
    ----------
    stretch : (k,) float > 0   stretch s along the wave direction (deformed / rest length)
    wavelength : float or (k,) float > 0   deformed wavelength λ, scene units
    critical_strain : float in [0, 1)   ε_c: the surface takes up a compression ε_c in plane
        before it buckles, and wrinkles only the rest, so the relation solved is
        g(2πa/λ) = (1 − ε_c)/s (a = 0 where s >= 1 − ε_c)

    Returns
    -------
    amp : (k,) float64, scene units, with ℓ(amp) = λ(1 − ε_c)/s to ~1e-15 relative.

    Examples
    --------
    s = 0.9, λ = 1: g(q) = 1/0.9 gives q = 0.6935, a = q/2π = 0.1104 (first order: 0.1061).
    """
    s = np.asarray(stretch, dtype=np.float64)
    if np.any(~np.isfinite(s)) or np.any(s <= 0):
        bad = int(np.flatnonzero(~np.isfinite(s) | (s <= 0))[0])
        raise CWFError(f"stretch: expected finite values > 0, got {s.ravel()[bad]} at index {bad}")
    lam = np.broadcast_to(np.asarray(wavelength, dtype=np.float64), s.shape)
    if not 0.0 <= critical_strain < 1.0:
        raise CWFError(f"critical_strain: expected a number in [0, 1), got {critical_strain}")
    target = (1.0 - critical_strain) / s
    delta = np.maximum(target - 1.0, 0.0)
    q = 2.0 * np.sqrt(delta) * (1.0 + 0.375 * delta)
    big = delta >= _SERIES
    if np.any(big):
        t = target[big]
        x = np.maximum(q[big], 0.5 * np.pi * t - 1.0)      # first order, or the g ≈ 2q/π asymptote
        for _ in range(_MAX_ITER):
            g, dg = _slope(x)
            step = (g - t) / dg
            x = np.maximum(x - step, 0.5 * x)
            # converged, or the step is at the round-off floor of g (≈ 1e-15·t / g'):
            # near s = 1 − ε_c, g' ≈ q/2 is small and 1e-12·q is below that floor
            floor = np.maximum(1e-12 * x, 1e-14 * t / dg)
            if np.all((np.abs(step) <= floor) | (np.abs(g - t) <= 4e-16 * t)):
                break
        else:
            raise SolverError(f"length_preserving_amplitude: Newton did not converge in "
                              f"{_MAX_ITER} steps (max step {np.max(np.abs(step)):.3g})")
        q[big] = x
    return q * lam / (2.0 * np.pi)


def wrinkle_amplitude(stretch, wavelength, mode="length", amplitude=None, critical_strain=0.0):
    """Wrinkle amplitude from the stretch along the wave direction.

    Parameters
    ----------
    stretch : (k,) float > 0   stretch s (values below 1e-3 are taken as 1e-3)
    wavelength : float or (k,) float > 0   deformed wavelength λ, scene units
    mode : "length" | "constant"
        "length": :func:`length_preserving_amplitude`, capped at ``amplitude`` if given;
        "constant": ``amplitude`` × clip((1 − ε_c − s)/ε_c, 0, 1) (a ramp from compression
        ε_c to 2ε_c; a hard mask s < 1 for ε_c = 0)
    amplitude : float >= 0 or None   scene units (required for "constant")
    critical_strain : float in [0, 1)   ε_c

    Returns
    -------
    amp : (k,) float64, scene units, 0 where s >= 1 − ε_c.
    """
    if mode not in AMPLITUDE_MODES:
        raise CWFError(f"amplitude_mode: expected one of {', '.join(AMPLITUDE_MODES)}, "
                       f"got {mode!r}")
    if amplitude is not None:
        if isinstance(amplitude, bool) or not np.isfinite(amplitude) or amplitude < 0:
            raise CWFError(f"amplitude: expected a number >= 0, got {amplitude!r}")
        if amplitude > MAX_AMPLITUDE:
            raise CWFError(f"amplitude: {amplitude:.3g} is more than the largest amplitude a "
                           f"keyframe can store ({MAX_AMPLITUDE:g})")
        amplitude = float(amplitude)
    s = np.asarray(stretch, dtype=np.float64)
    if mode == "length":
        a = length_preserving_amplitude(np.maximum(s, 1e-3), wavelength, critical_strain)
        return a if amplitude is None else np.minimum(a, amplitude)
    if amplitude is None:
        raise CWFError("amplitude: required for amplitude_mode 'constant', got None")
    excess = 1.0 - critical_strain - s
    if critical_strain > 0:
        return amplitude * np.clip(excess / critical_strain, 0.0, 1.0)
    return np.where(excess > 0, amplitude, 0.0)
