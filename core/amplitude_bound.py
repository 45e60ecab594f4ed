"""Physical bounds on a wrinkle amplitude: wavelength, curvature of the base, collapse.

Three limits, each smooth (no visible clamp line):

* **wavelength**: a fold is at most ``c·λ`` high (:data:`MAX_FOLD_HEIGHT`, c = 0.2). Every
  profile of :mod:`core.profiles` has peak |P| = 1, so the displacement s·a·P(φ) stays
  ≤ c·λ < 0.25 λ at displacement scale s = 1; the length-preserving amplitude reaches
  c·λ at a stretch of about 0.7 and grows like λ/(4s) as s → 0.
* **curvature**: a normal offset h of a surface with normal curvature κ turns it inside
  out where h·κ ≥ 1 (the offset surface's Jacobian is 1 − hκ along that direction), so
  a ≤ ρ/κ_v (:data:`CURVATURE_FRACTION` ρ = 0.5) with κ_v the largest normal curvature
  at the vertex, estimated as max over its edges of |n_a − n_b| / |x_a − x_b|.
* **compression**: the compression 1 − s saturates as σ·tanh((1 − s)/σ)
  (:data:`COMPRESSION_SATURATION` σ = 0.5), so a face collapsing in a crease (s → 0)
  asks for the wrinkle of s = 1 − σ·tanh(1/σ) ≈ 0.52, not an unbounded one; the
  amplitude fades to 0 (smoothstep) as a face's deformed / rest area ratio falls from
  :data:`COLLAPSE_RAMP` to 0 or the face turns inside out (:func:`collapse_factor`), so a
  face collapsing to a point or a line has no wrinkle and its corners lose theirs
  continuously, frame by frame.

The two amplitude caps combine into cap_v = min(cλ_v, ρ/κ_v) and are applied as the soft
minimum ``a / (1 + (a/cap)^p)^(1/p)`` (p = :data:`KNEE` = 4): monotone and C∞ in a,
below ``cap`` for every a, and within 1.6 % of a up to a = cap/2 (generated keyframes).
Hand-made keyframes (an amplitude the artist chose) use :func:`knee_min` instead: the
identity up to ``cap/2`` exactly, so a sensible amplitude is kept bit for bit, then C¹
and monotone towards ``cap``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .errors import CWFError
from .fields import vectors_from_omega

__all__ = ["MAX_FOLD_HEIGHT", "CURVATURE_FRACTION", "COMPRESSION_SATURATION", "KNEE",
           "COLLAPSED_AREA", "COLLAPSE_RAMP", "BoundedAmplitude", "collapse_factor", "soft_min",
           "saturate_stretch", "knee_min", "limited_patches",
           "vertex_curvature", "collapsed_faces", "wavelength_from_omega", "bound_amplitude"]

MAX_FOLD_HEIGHT = 0.2
"""c: the default largest fold height, × the wavelength."""
CURVATURE_FRACTION = 0.5
"""ρ: a fold is at most this fraction of the local radius of curvature of the base."""
COMPRESSION_SATURATION = 0.5
"""σ: the compression 1 − s saturates smoothly at this value."""
KNEE = 4.0
"""p of the soft minimum: larger is closer to a hard clamp."""
COLLAPSED_AREA = 1e-6
"""Deformed / rest face area below which a face counts as collapsed (no direction data)."""
COLLAPSE_RAMP = 0.1
"""The amplitude fades to 0 as a face's deformed / rest area ratio falls from this to 0."""
_REDUCED = 0.01            # a vertex counts as limited where the bound took > 1 % off


@dataclass(frozen=True)
class BoundedAmplitude:
    """Result of :func:`bound_amplitude`.

    amp : (n,) float64       the bounded amplitude, scene units (≤ cap, ≤ the input)
    cap : (n,) float64       cap_v = min(c λ_v, ρ/κ_v) (inf where nothing bounds it)
    limited : (n,) bool      vertices where the bound took more than 1 % off
    """
    amp: np.ndarray
    cap: np.ndarray
    limited: np.ndarray

    @property
    def n_limited(self):
        return int(np.count_nonzero(self.limited))


def soft_min(a, cap, p=KNEE):
    """Smooth min(a, cap) = a / (1 + (a/cap)^p)^(1/p), elementwise (a >= 0, cap > 0 or inf).

    Monotone increasing in a, < cap for all a, ≈ a for a ≪ cap; cap = inf gives a."""
    a = np.asarray(a, dtype=np.float64)
    cap = np.broadcast_to(np.asarray(cap, dtype=np.float64), a.shape)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        r = np.where(cap > 0, a / np.where(cap > 0, cap, 1.0), np.inf)
        small = a / (1.0 + r ** p) ** (1.0 / p)                # r <= 1
        large = cap / (1.0 + r ** -p) ** (1.0 / p)              # r > 1: no overflow of r^p
        out = np.where(np.isinf(cap), a, np.where(r <= 1.0, small, large))
    return np.where((cap <= 0) | (a <= 0), 0.0, out)


def knee_min(a, cap, knee=0.5):
    """min(a, cap) kept exact below ``knee·cap`` (elementwise; a >= 0, cap > 0 or inf).

    ``a`` where a ≤ k·cap, else ``k·cap + (1 − k)·cap·tanh((a − k·cap)/((1 − k)·cap))``:
    C¹ at the knee (slope 1), monotone, < cap for every a; cap = inf gives a."""
    a = np.asarray(a, dtype=np.float64)
    cap = np.broadcast_to(np.asarray(cap, dtype=np.float64), a.shape)
    k = float(knee)
    finite = np.isfinite(cap) & (cap > 0)
    c = np.where(finite, cap, 1.0)
    w = (1.0 - k) * c
    with np.errstate(over="ignore", invalid="ignore"):
        above = k * c + w * np.tanh((a - k * c) / w)
    out = np.where(finite & (a > k * c), above, a)
    return np.where((cap <= 0) | (a <= 0), 0.0, out)


def limited_patches(E, limited):
    """Number of connected patches of the ``limited`` vertices ((n,) bool) along the edges
    E (e, 2) int: the regions a bound took effect in (0 when nothing is limited)."""
    lim = np.asarray(limited, dtype=bool)
    idx = np.flatnonzero(lim)
    if idx.size == 0:
        return 0
    E = np.asarray(E)
    keep = lim[E[:, 0]] & lim[E[:, 1]]
    pos = np.full(lim.size, -1)
    pos[idx] = np.arange(idx.size)
    a, b = pos[E[keep, 0]], pos[E[keep, 1]]
    G = coo_matrix((np.ones(a.size), (a, b)), shape=(idx.size, idx.size))
    return int(connected_components(G, directed=False)[0])


def saturate_stretch(stretch, saturation=COMPRESSION_SATURATION):
    """Stretch with its compression saturated: 1 − σ·tanh((1 − s)/σ) where s < 1, s elsewhere.

    stretch : (k,) float >= 0  ->  (k,) float64 in (1 − σ, ∞); the map is C¹ at s = 1."""
    s = np.asarray(stretch, dtype=np.float64)
    if saturation is None or saturation <= 0:
        return s
    c = np.maximum(1.0 - s, 0.0)
    return np.where(s < 1.0, 1.0 - saturation * np.tanh(c / saturation), s)


def _normals(V, F):
    cr = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n = V.shape[0]
    N = np.stack([np.bincount(F.ravel(), np.repeat(cr[:, k], 3), n) for k in range(3)], 1)
    ln = np.linalg.norm(N, axis=1)
    return N / np.where(ln > 0, ln, 1.0)[:, None], cr


def vertex_curvature(V, F, E):
    """(n,) float64 estimate of the largest normal curvature at each vertex, 1/scene units:
    max over the vertex's edges (a, b) of |n_a − n_b| / |x_a − x_b| (area-weighted vertex
    normals of positions V (n, 3), triangles F (m, 3), edges E (e, 2)). 0 on a plane."""
    V = np.asarray(V, dtype=np.float64)
    N, _ = _normals(V, F)
    d = np.linalg.norm(V[E[:, 1]] - V[E[:, 0]], axis=1)
    dn = np.linalg.norm(N[E[:, 1]] - N[E[:, 0]], axis=1)
    k = np.where(d > 0, dn / np.where(d > 0, d, 1.0), 0.0)
    out = np.zeros(V.shape[0])
    np.maximum.at(out, E[:, 0], k)
    np.maximum.at(out, E[:, 1], k)
    return out


def collapsed_faces(V0, V, F, threshold=COLLAPSED_AREA):
    """(m,) bool: deformed face area < ``threshold`` × rest area, or not finite (a face
    collapsed to a point or a line; its normal is undefined)."""
    a0 = np.linalg.norm(np.cross(V0[F[:, 1]] - V0[F[:, 0]], V0[F[:, 2]] - V0[F[:, 0]]), axis=1)
    with np.errstate(invalid="ignore", over="ignore"):
        a = np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
        return ~np.isfinite(a) | (a < threshold * a0)


def collapse_factor(V0, V, F, ramp=COLLAPSE_RAMP):
    """(n,) float64 in [0, 1]: per vertex the smallest smoothstep(r_f / ``ramp``) of its
    faces, r_f the signed deformed / rest area ratio of face f (sign: its deformed normal
    against the deformed vertex normals of its corners, so a face turned inside out in a
    pinch counts as fully collapsed). 1 wherever no face shrinks below ``ramp`` of its
    area; 0 at the corners of collapsed or inverted faces, continuously in between."""
    V0 = np.asarray(V0, np.float64)
    V = np.asarray(V, np.float64)
    n = V.shape[0]
    a0 = np.linalg.norm(np.cross(V0[F[:, 1]] - V0[F[:, 0]], V0[F[:, 2]] - V0[F[:, 0]]), axis=1)
    with np.errstate(invalid="ignore", over="ignore"):
        N, cr = _normals(V, F)
        ref = N[F].sum(axis=1)
        r = np.einsum("mk,mk->m", cr, ref) / np.maximum(np.linalg.norm(ref, axis=1), 1e-300)
        r = np.where(np.isfinite(r), r / a0, 0.0)
    t = np.clip(r / ramp, 0.0, 1.0)
    f = t * t * (3.0 - 2.0 * t)
    out = np.ones(n)
    np.minimum.at(out, F.ravel(), np.repeat(f, 3))
    return out


def wavelength_from_omega(mesh, omega):
    """(n,) float64 local wavelength 2π/|K_v| of a one-form on ``mesh`` (scene units of the
    mesh's positions; inf where ω vanishes), K_v its vertex vector
    (:func:`core.fields.vectors_from_omega`: exact for a plane wave on a flat mesh)."""
    kv = np.linalg.norm(vectors_from_omega(mesh, np.asarray(omega, dtype=np.float64)), axis=1)
    with np.errstate(divide="ignore"):
        return np.where(kv > 0, 2.0 * np.pi / kv, np.inf)


def _check_fraction(x, name):
    if x is None:
        return None
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)) \
            or not np.isfinite(x) or x < 0:
        raise CWFError(f"{name}: expected a finite number >= 0 (0: no bound), got {x!r}")
    return float(x) if x > 0 else None


def bound_amplitude(mesh, amp, omega=None, *, wavelength=None, positions=None,
                    max_fold_height=MAX_FOLD_HEIGHT, curvature_fraction=CURVATURE_FRACTION,
                    exact_below=False):
    """Bound an amplitude by the wavelength and the curvature of the base, smoothly.

    Parameters
    ----------
    mesh : core.mesh.TriMesh   the mesh the amplitude lives on (rest mesh)
    amp : (n,) float >= 0      amplitude, scene units
    omega : (e,) float or None   the keyframe's one-form; gives λ_v = 2π/|ω_v| when
        ``wavelength`` is None (hand-made keyframes)
    wavelength : float or (n,) float > 0 or None   λ_v on the surface, scene units
    positions : (n, 3) float or None   the base as displaced (deformed) — its curvature
        bounds the fold; None: the mesh's own positions
    max_fold_height : float >= 0   c of a ≤ c·λ (0 or None: no wavelength bound)
    curvature_fraction : float >= 0   ρ of a ≤ ρ/κ (0 or None: no curvature bound)
    exact_below : bool   :func:`knee_min` (amplitudes below cap/2 kept exactly: hand-made
        keyframes) instead of :func:`soft_min`

    Returns
    -------
    BoundedAmplitude(amp, cap, limited)
    """
    n = mesh.n_vertices
    a = np.asarray(amp, dtype=np.float64)
    if a.shape != (n,) or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise CWFError(f"amp: expected ({n},) finite values >= 0")
    c = _check_fraction(max_fold_height, "max_fold_height")
    rho = _check_fraction(curvature_fraction, "curvature_fraction")
    cap = np.full(n, np.inf)
    if c is not None:
        if wavelength is None:
            if omega is None:
                raise CWFError("bound_amplitude: needs omega or wavelength for the wavelength "
                               "bound")
            lam = wavelength_from_omega(mesh, omega)
        else:
            lam = np.broadcast_to(np.asarray(wavelength, dtype=np.float64), (n,))
        cap = np.minimum(cap, c * lam)
    if rho is not None:
        V = mesh.V if positions is None else np.asarray(positions, dtype=np.float64)
        kv = vertex_curvature(V, mesh.F, mesh.E)
        with np.errstate(divide="ignore"):
            cap = np.minimum(cap, np.where(kv > 0, rho / kv, np.inf))
    out = knee_min(a, cap) if exact_below else soft_min(a, cap)
    limited = out < (1.0 - _REDUCED) * a
    return BoundedAmplitude(out, cap, limited)
