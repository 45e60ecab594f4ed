"""Wrinkle profiles: the 2π-periodic shape P(φ) of one wave (paper §7).

The wrinkled surface of B.6 is ``y = x + s · Re(z') · n = x + s · a · cos φ · n`` with
``a = |z'|`` and ``φ = arg z'`` on the fine mesh. The paper names the sinusoid as a limit
(§7: "skin wrinkles would likely require ... waves with non-sinusoidal profile"); here the
cosine becomes a profile ``P``::

    y = x + s · a · P(φ) · n

with ``P`` 2π-periodic and ``|P| ≤ 1``, so the amplitude a keeps its meaning (the largest
excursion) and the displacement is exactly 0 wherever a = 0 (singularities stay smooth:
a·P(φ) → 0 however φ winds). φ = 0 is a crest of every preset (``Re z' = a``).

Presets, with ``s² = sin²(φ/2)``, ``c² = cos²(φ/2) = 1 − s²`` (so cos φ = 1 − 2s²) and
sharpness ``k ∈ [0, 1]``, ``p = 1 − k/2``::

    SINE    g = 1 − 2 s²                = cos φ               (the plain sine, bit for bit)
    FOLD    g = 1 − 2 (s²)^p            k=1: 1 − 2|sin(φ/2)|  sharp crest, wide round valley
    RIDGE   g = 2 (1 − (s²)^p)^(1+k) − 1                      sharp narrow crest, flat valley
    CREASE  g = 1 − 2 (1 − (c²)^p)^(1+k) = −RIDGE(φ + π)      sharp narrow valley, flat crest

Each ``g`` equals cos φ at k = 0 and is continuous in k (uniformly in φ). It is smooth except
at the sharp feature, where it behaves like ``|φ|^(2p)``: C¹ with unbounded curvature for
0 < k < 1, a corner (cusp of slopes ±1) at k = 1. ``g`` spans [−1, 1] (g = 1 at the crest,
−1 at the valley). **Chosen normalisation: zero mean, peak |P| = 1**:
``P = (g − m_k) / (1 + |m_k|)`` with ``m_k`` the mean of g over a period (computed once per
(preset, k) by adaptive quadrature, |error| < 1e-12), so the wrinkles do not shift the
average surface; FOLD/RIDGE keep the crest at +1 (valleys shallower), CREASE keeps the
valley at −1.

CUSTOM: ``n ≥ 4`` samples ``y_j = P(2πj/n)``, ``j = 0..n−1`` (e.g. 64 samples of an artist's
Float Curve over one period, sample 0 at the crest position φ = 0), interpolated by the
periodic monotone cubic Hermite (Fritsch–Carlson / PCHIP slopes, uniform knots): C¹,
``P(2πj/n) = y_j`` exactly (round trip), no overshoot (P stays within [min y, max y] ⊂ [−1, 1]).
Custom samples are used as drawn (not re-centred: the artist's curve is the profile).

Resolution: a sharp profile needs several fine vertices per wavelength or its feature
aliases; :func:`vertices_per_wavelength` estimates them from the fine |ω| and
:func:`resolution_warning` words the panel's message (below ~8).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from .errors import CWFError

__all__ = ["Profile", "PRESETS", "as_profile", "vertices_per_wavelength",
           "resolution_warning", "MIN_VERTICES_PER_WAVELENGTH"]

PRESETS = ("SINE", "FOLD", "CREASE", "RIDGE", "CUSTOM")
MIN_VERTICES_PER_WAVELENGTH = 8.0
_TWO_PI = 2.0 * np.pi


def _g(preset, k, s2, c2):
    """Unnormalised shape g (see module docstring) from s² = sin²(φ/2), c² = cos²(φ/2)."""
    p = 1.0 - 0.5 * k
    if preset == "FOLD":
        return 1.0 - 2.0 * np.power(s2, p)
    if preset == "RIDGE":
        return 2.0 * np.power(1.0 - np.power(s2, p), 1.0 + k) - 1.0
    # CREASE
    return 1.0 - 2.0 * np.power(1.0 - np.power(c2, p), 1.0 + k)


@lru_cache(maxsize=256)
def _mean(preset, k):
    """Mean m_k of g over one period.

    g depends on φ only through s² = sin²(φ/2) (c² = 1 − s²), which is symmetric about
    φ = π and, in t = φ/2, about t = π/2 with s² and c² swapped; so the mean over [0, 2π)
    is (2/π) ∫_0^{π/2} ½ (g(sin² t, cos² t) + g(cos² t, sin² t)) dt — taken directly as
    (2/π) ∫_0^{π/2} over both halves (adaptive quadrature, the corner at the endpoints).
    """
    from scipy.integrate import quad

    def f(t):
        s = np.sin(t)
        c = np.cos(t)
        return 0.5 * float(_g(preset, k, s * s, c * c) + _g(preset, k, c * c, s * s))

    val, _ = quad(f, 0.0, np.pi / 2, epsabs=1e-14, epsrel=1e-13, limit=200)
    return val * 2.0 / np.pi


def _check_sharpness(sharpness):
    ok = (isinstance(sharpness, (int, float, np.integer, np.floating))
          and not isinstance(sharpness, bool))
    k = float(sharpness) if ok else None
    if not ok or not np.isfinite(k) or not 0.0 <= k <= 1.0:
        raise CWFError(f"sharpness: expected a number in [0, 1], got {sharpness!r}")
    return k


def _check_samples(samples):
    try:
        y = np.array(samples, dtype=np.float64)
    except (TypeError, ValueError):
        raise CWFError(f"samples: expected an array of numbers, got {type(samples).__name__}")
    if y.ndim != 1 or y.size < 4:
        raise CWFError(f"samples: expected a 1-D array of at least 4 values, got shape {y.shape}")
    bad = np.flatnonzero(~np.isfinite(y))
    if bad.size:
        raise CWFError(f"samples: non-finite value {y[bad[0]]} at index {bad[0]}")
    bad = np.flatnonzero(np.abs(y) > 1.0)
    if bad.size:
        raise CWFError(f"samples: expected values in [-1, 1], got {y[bad[0]]} at index {bad[0]}")
    return y


def _pchip_slopes(y):
    """Periodic Fritsch–Carlson slopes on uniform knots (unit spacing), as scipy's PCHIP.

    d_j = 0 where the neighbouring differences change sign or one is 0, else their harmonic
    mean 2 δ_{j−1} δ_j / (δ_{j−1} + δ_j): the Hermite cubic is then monotone on every
    interval whose end values are, so P never leaves the samples' range.
    """
    d1 = np.roll(y, -1) - y                      # δ_j = y_{j+1} − y_j
    d0 = np.roll(d1, 1)                          # δ_{j−1}
    prod = d0 * d1
    d = np.zeros_like(y)
    ok = prod > 0
    d[ok] = 2.0 * prod[ok] / (d0[ok] + d1[ok])
    return d


class Profile:
    """A 2π-periodic wrinkle profile P(φ) with |P| ≤ 1 (module docstring gives the shapes).

    Parameters
    ----------
    preset : {"SINE", "FOLD", "CREASE", "RIDGE", "CUSTOM"}   case-insensitive
    sharpness : float in [0, 1]   0 is the sine (any preset), 1 the full preset shape;
        ignored by SINE and CUSTOM
    samples : (n,) float, n >= 4, values in [-1, 1]   CUSTOM only: P(2πj/n), j = 0..n−1

    Attributes
    ----------
    preset : str, sharpness : float, samples : (n,) float64 read-only or None
    is_sine : bool   True for SINE and for any preset at sharpness 0: :meth:`height` is
        then ``z.real`` itself (the sine's displacement, bit for bit)
    offset, scale : float   P = (g − offset) · scale (presets; 0 and 1 for the sine)

    Examples
    --------
    >>> Profile("FOLD", 1.0)(np.array([0.0, np.pi]))    # crest 1, valley 1 − π/2
    array([ 1.        , -0.57079633])
    """

    __slots__ = ("preset", "sharpness", "samples", "is_sine", "offset", "scale", "_slopes")

    def __init__(self, preset="SINE", sharpness=1.0, samples=None):
        name = preset.upper() if isinstance(preset, str) else None
        if name not in PRESETS:
            raise CWFError(f"profile: expected one of {', '.join(PRESETS)}, got {preset!r}")
        k = _check_sharpness(sharpness)
        if name == "CUSTOM":
            if samples is None:
                raise CWFError("samples: required for the CUSTOM profile, got None")
            y = _check_samples(samples)
            y.flags.writeable = False
            slopes = _pchip_slopes(y)
            slopes.flags.writeable = False
        elif samples is not None:
            raise CWFError(f"samples: only used by the CUSTOM profile, got samples for {name}")
        else:
            y = slopes = None
        self.preset, self.sharpness, self.samples, self._slopes = name, k, y, slopes
        self.is_sine = name == "SINE" or (name != "CUSTOM" and k == 0.0)
        if self.is_sine or name == "CUSTOM":
            self.offset, self.scale = 0.0, 1.0
        else:
            m = _mean(name, k)
            self.offset, self.scale = m, 1.0 / (1.0 + abs(m))

    @classmethod
    def custom(cls, samples):
        """CUSTOM profile from (n,) samples of P over one period (n >= 4, values in [-1, 1])."""
        return cls("CUSTOM", samples=samples)

    def __repr__(self):
        if self.preset == "CUSTOM":
            return f"Profile('CUSTOM', samples=<{self.samples.size}>)"
        return f"Profile({self.preset!r}, {self.sharpness!r})"

    def __eq__(self, other):
        if not isinstance(other, Profile):
            return NotImplemented
        if self.preset == "CUSTOM" or other.preset == "CUSTOM":
            return (self.preset == other.preset
                    and np.array_equal(self.samples, other.samples))
        return (self.is_sine and other.is_sine) or (
            self.preset == other.preset and self.sharpness == other.sharpness)

    def __hash__(self):
        if self.preset == "CUSTOM":
            return hash(("CUSTOM", self.samples.tobytes()))
        return hash(("SINE",) if self.is_sine else (self.preset, self.sharpness))

    # ------------------------------------------------------------------ evaluation
    def __call__(self, phi):
        """P(φ) for any real array φ (radians, any range): same shape, float64, in [−1, 1]."""
        phi = np.asarray(phi, dtype=np.float64)
        if self.is_sine:
            return np.cos(phi)
        if self.preset == "CUSTOM":
            return self._custom(np.mod(phi, _TWO_PI))
        s = np.sin(0.5 * phi)
        c = np.cos(0.5 * phi)
        return self._normalise(_g(self.preset, self.sharpness, s * s, c * c))

    def height(self, z):
        """(n,) float64 ``a · P(φ)`` for z' = a e^{iφ} (n,) complex: the displacement / s.

        One vectorised pass over z'. SINE (and sharpness 0) returns ``z.real`` (the
        sine's ``Re z'``, bit for bit). Presets need no trigonometry: with ``a = |z'|``,
        ``2a s² = a − Re z'`` and ``2a c² = a + Re z'``, each taken in the form without
        cancellation (``Im²/(a ± Re)`` on the side where ``a ∓ Re`` would cancel), so
        ``s²`` and ``c²`` are accurate to rounding even at the sharp crest/valley.
        Where a = 0 the result is exactly 0.
        """
        z = np.asarray(z)
        if self.is_sine:
            return z.real
        a = np.abs(z)
        if self.preset == "CUSTOM":
            return a * self._custom(np.mod(np.angle(z), _TWO_PI))
        re, im2 = z.real, z.imag * z.imag
        pos = re > 0
        with np.errstate(invalid="ignore", divide="ignore"):
            am = np.where(pos, im2 / (a + re), a - re)       # a − Re z' = 2a s²
            ap = np.where(pos, a + re, im2 / (a - re))       # a + Re z' = 2a c²
            inv = np.where(a > 0, 0.5 / np.where(a > 0, a, 1.0), 0.0)
        s2 = np.minimum(am * inv, 1.0)
        c2 = np.minimum(ap * inv, 1.0)
        s2[a == 0] = 0.0                                      # 0/0 at a = 0: any finite value
        c2[a == 0] = 1.0
        return a * self._normalise(_g(self.preset, self.sharpness, s2, c2))

    def _normalise(self, g):
        g -= self.offset
        g *= self.scale
        return g

    def _custom(self, phi):
        """Periodic cubic Hermite through the samples at φ_j = 2πj/n (φ in [0, 2π])."""
        y, d = self.samples, self._slopes
        n = y.size
        t = phi * (n / _TWO_PI)
        j = np.floor(t)
        u = t - j
        j = j.astype(np.int64) % n
        j1 = (j + 1) % n
        u2 = u * u
        u3 = u2 * u
        h00 = 2 * u3 - 3 * u2 + 1
        h10 = u3 - 2 * u2 + u
        h01 = -2 * u3 + 3 * u2
        h11 = u3 - u2
        return h00 * y[j] + h10 * d[j] + h01 * y[j1] + h11 * d[j1]


def as_profile(profile):
    """A :class:`Profile` from a Profile, a preset name (sharpness 1) or None (SINE)."""
    if profile is None:
        return Profile("SINE")
    if isinstance(profile, Profile):
        return profile
    if isinstance(profile, str):
        return Profile(profile)
    raise CWFError(f"profile: expected a Profile, a preset name or None, "
                   f"got {type(profile).__name__}")


def vertices_per_wavelength(E, omega, n_vertices):
    """(n,) estimated fine vertices per wavelength: ``2π / max_{e ∋ v} |ω_e|``.

    |ω_e| is the phase advance along edge e (radians), ``|v| ℓ_e |cos θ_e|`` for a local
    frequency vector v; the edge at v most aligned with v gives the spacing along the wave,
    so 2π / max|ω| counts vertices per wavelength λ = 2π/|v| along it (exact on a regular
    grid with edges along the wave: λ / h). ``inf`` where every incident ω is 0.

    Parameters
    ----------
    E : (e, 2) int64        fine edges (``UpsampleResult.E``)
    omega : (e,) float64    fine one-form (``UpsampleResult.omega``), radians per edge
    n_vertices : int
    """
    E = np.asarray(E)
    w = np.abs(np.asarray(omega, dtype=np.float64))
    if E.ndim != 2 or E.shape[1] != 2:
        raise CWFError(f"E: expected shape (e, 2), got {E.shape}")
    if w.shape != (E.shape[0],):
        raise CWFError(f"omega: expected shape ({E.shape[0]},), got {w.shape}")
    if E.size and (E.min() < 0 or E.max() >= n_vertices):
        bad = int(np.flatnonzero((E < 0).any(1) | (E >= n_vertices).any(1))[0])
        raise CWFError(f"E: index out of range for {n_vertices} vertices (edge {bad})")
    wmax = np.zeros(n_vertices)
    np.maximum.at(wmax, E[:, 0], w)
    np.maximum.at(wmax, E[:, 1], w)
    with np.errstate(divide="ignore"):
        return _TWO_PI / wmax


def resolution_warning(profile, per_vertex, amp=None, minimum=MIN_VERTICES_PER_WAVELENGTH):
    """One-line panel message if a sharp profile is under-resolved, else None.

    Parameters
    ----------
    profile : Profile, preset name or None   SINE (and sharpness 0) never warns: the sine
        is band-limited and the upsampling reproduces it
    per_vertex : (n,) float64   :func:`vertices_per_wavelength`
    amp : (n,) float64 or None  fine |z'|; vertices with a ≤ 1e-3 · max a are ignored
        (no visible wrinkle there)
    minimum : float             threshold, default 8 fine vertices per wavelength
    """
    profile = as_profile(profile)
    if profile.is_sine:
        return None
    q = np.asarray(per_vertex, dtype=np.float64)
    if amp is not None:
        amp = np.asarray(amp, dtype=np.float64)
        if amp.shape != q.shape:
            raise CWFError(f"amp: expected shape {q.shape}, got {amp.shape}")
        q = q[amp > 1e-3 * amp.max()] if amp.size else q
    if q.size == 0:
        return None
    low = q < minimum
    if not low.any():
        return None
    return (f"{profile.preset.title()} profile under-resolved: {q.min():.1f} fine vertices per "
            f"wavelength (< {minimum:g}) at {100.0 * low.mean():.0f}% of the wrinkled vertices; "
            f"raise Levels or lengthen the wavelength")
