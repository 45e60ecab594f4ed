"""Fold-over and collision limits of a wrinkle displacement (pure numpy/scipy).

The wrinkled fine surface is ``Y = X + h·N`` (X the undisplaced Loop surface, N its unit
vertex normals, h the summed heights ``Σ_l s_l·a_l·P_l(φ_l)``). Where h is large against
the surface's own curvature (a deep concave crease, the junction of two parts of one island)
neighbouring vertices cross and triangles turn inside out. :func:`limit_heights` scales h
down locally until every triangle keeps its orientation: triangle f counts as **flipped**
when ``n̂_f(Y) · n̂_f(X) ≤ threshold`` (a small positive number: a triangle turned edge-on
counts too). :func:`limit_inward` keeps the displaced points outside a collider.

Both limit by a per-vertex factor c ∈ [0, 1] (``h ← c·h``): c is lowered at the vertices of
the offending triangles and spread over a few rings by min-preserving smoothing
(``c ← min(c, min of the neighbours' c + δ)``, a ramp over ``spread`` rings), so the
displacement fades into the limit instead of stopping at a visible clamp line (neighbouring
factors differ by at most 1/(spread + 1)). Where nothing needs limiting the input heights
are returned unchanged (the same array: bit-identical).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .errors import CWFError

__all__ = ["FoldoverLimiter", "LimitInfo", "limit_heights", "limit_inward", "flipped_faces",
           "points_sdf", "FLIP_THRESHOLD"]

FLIP_THRESHOLD = 0.05
"""Default cosine below which a displaced triangle counts as flipped (≈ 87° of tilt)."""


@dataclass(frozen=True)
class LimitInfo:
    """What a limiter did.

    flipped_before : int   triangles flipped (or collider points inside) before limiting
    flipped_after : int    after limiting (0 unless ``max_iter`` ran out)
    limited_vertices : int vertices whose height was reduced
    regions : int          connected patches of limited vertices
    min_factor : float     smallest factor c applied (1.0: nothing limited)
    iterations : int
    """
    flipped_before: int = 0
    flipped_after: int = 0
    limited_vertices: int = 0
    regions: int = 0
    min_factor: float = 1.0
    iterations: int = 0


def _cross(a, b):
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def _face_cross(P, F):
    """(m, 3) ``(b − a) × (c − a)`` per triangle (np.take: faster than fancy indexing)."""
    a, b, c = (np.take(P, F[:, k], axis=0) for k in range(3))
    b -= a
    c -= a
    return _cross(b, c)


def flipped_faces(V, F, N, h, threshold=FLIP_THRESHOLD, rest_normals=None):
    """(m,) bool: triangles of ``V + h·N`` whose unit normal · the rest unit normal ≤
    ``threshold`` (degenerate rest triangles, normal 0, never count). Shapes as
    :func:`limit_heights`; ``rest_normals`` (m, 3) unit rest normals if known."""
    n0 = _unit_rest_normals(V, F) if rest_normals is None else rest_normals
    return _flips(V, F, N, h, threshold, n0.T)


def _flips(V, F, N, h, threshold, n0T):
    """:func:`flipped_faces` with the rest normals as a (3, m) array (rows contiguous)."""
    P = N * h[:, None]
    P += V
    PT = np.ascontiguousarray(P.T)                     # (3, n): rows contiguous
    a, b, c = (np.take(PT, F[:, k], axis=1) for k in range(3))
    b -= a
    c -= a
    x = b[1] * c[2] - b[2] * c[1]
    y = b[2] * c[0] - b[0] * c[2]
    z = b[0] * c[1] - b[1] * c[0]
    dot = x * n0T[0] + y * n0T[1] + z * n0T[2]
    # dot ≤ τ|c1|  ⇔  dot ≤ 0, or dot² ≤ τ²|c1|²  (no square root)
    bad = dot * dot <= (threshold * threshold) * (x * x + y * y + z * z)
    bad |= dot <= 0
    bad &= (n0T[0] != 0) | (n0T[1] != 0) | (n0T[2] != 0)
    return bad


def _unit_rest_normals(V, F):
    c0 = _face_cross(V, F)
    nrm = np.linalg.norm(c0, axis=1, keepdims=True)
    return np.where(nrm > 0, c0 / np.where(nrm > 0, nrm, 1.0), 0.0)


def _check(V, F, N, h, checked_faces=False):
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F)
    if V.ndim != 2 or V.shape[1] != 3:
        raise CWFError(f"V: expected shape (n, 3), got {V.shape}")
    n = V.shape[0]
    if not checked_faces and (F.ndim != 2 or F.shape[1] != 3
                              or (F.size and (F.min() < 0 or F.max() >= n))):
        raise CWFError(f"F: expected (m, 3) vertex indices below {n}, got shape {F.shape}")
    N = np.asarray(N, dtype=np.float64)
    if N.shape != V.shape:
        raise CWFError(f"N: expected shape {V.shape}, got {N.shape}")
    h = np.asarray(h)
    if h.shape != (n,):
        raise CWFError(f"h: expected shape ({n},), got {h.shape}")
    return V, F, N, h


class FoldoverLimiter:
    """Fold-over limiter for one fine triangulation (precomputes the vertex adjacency).

    Parameters
    ----------
    F : (m, 3) int   fine triangles;  n : int   vertex count
    threshold : float   flip cosine (:data:`FLIP_THRESHOLD`)
    spread : int >= 0   smoothing steps per round (rings the limit fades over)
    max_iter : int      rounds before the remaining flipped triangles are left undisplaced
    """

    def __init__(self, F, n, threshold=FLIP_THRESHOLD, spread=4, max_iter=30):
        self.F = np.ascontiguousarray(F, dtype=np.int64)
        self.n = int(n)
        self.threshold = float(threshold)
        self.spread = int(spread)
        self.max_iter = int(max_iter)
        if self.F.ndim != 2 or self.F.shape[1] != 3 or (
                self.F.size and (self.F.min() < 0 or self.F.max() >= self.n)):
            raise CWFError(f"F: expected (m, 3) vertex indices below {self.n}, got shape "
                           f"{self.F.shape}")
        self._rest = None

    @cached_property
    def adjacency(self):
        """(n, n) CSR 0/1 vertex adjacency of the triangulation (built on first use)."""
        F = self.F
        rows = np.concatenate([F[:, 0], F[:, 1], F[:, 2], F[:, 1], F[:, 2], F[:, 0]])
        cols = np.concatenate([F[:, 1], F[:, 2], F[:, 0], F[:, 0], F[:, 1], F[:, 2]])
        A = sp.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(self.n, self.n))
        A.data[:] = 1.0
        return A

    @cached_property
    def mean(self):
        """(n, n) CSR: the mean over a vertex's neighbours."""
        A = self.adjacency
        deg = np.asarray(A.sum(axis=1)).ravel()
        return sp.diags(np.where(deg > 0, 1.0 / np.maximum(deg, 1), 0.0)) @ A

    def smooth_min(self, c, steps=None):
        """Min-preserving spread of a factor over ``steps`` rings: ``c ← min(c, min_nbr c + δ)``
        with δ = 1/(steps + 1), ``steps + 1`` times (a ramp: neighbours differ by at most δ),
        then once ``c ← min(c, ½(c + mean_nbr c))`` (rounds the ramp's kinks). Never raises
        a value."""
        steps = self.spread if steps is None else int(steps)
        if steps <= 0:
            return c
        delta = 1.0 / (steps + 1)
        A = self.adjacency
        rows = np.diff(A.indptr) > 0
        starts = A.indptr[:-1][rows]
        for _ in range(steps + 1):
            nb = np.ones_like(c)
            nb[rows] = np.minimum.reduceat(c[A.indices], starts)
            c = np.minimum(c, nb + delta)
        return np.minimum(c, 0.5 * (c + self.mean @ c))

    def regions(self, mask):
        """Connected patches (edges of the triangulation) of the vertices in ``mask``."""
        if not mask.any():
            return 0
        from scipy.sparse.csgraph import connected_components
        idx = np.flatnonzero(mask)
        k, _ = connected_components(self.adjacency[idx][:, idx], directed=False)
        return int(k)

    def _screen(self, V, N, h):
        """(m,) bool: :func:`flipped_faces` in float32 (half the memory traffic), a screen
        that the float64 test confirms; the rest surface's arrays are kept while the same
        V and N objects come back (a bake at rest)."""
        r = self._rest
        if r is None or r[0] is not V or r[1] is not N:
            V32 = V.astype(np.float32)
            r = self._rest = (V, N, V32, N.astype(np.float32),
                              np.ascontiguousarray(_unit_rest_normals(V32, self.F).T))
        # a margin of 1e-3 on the cosine: float32 round-off never hides a flip
        return _flips(r[2], self.F, r[3], np.asarray(h, dtype=np.float32),
                      self.threshold + 1e-3, r[4])

    def limit(self, V, N, h, rest_normals=None):
        """(h_limited (n,), LimitInfo) for the displaced surface ``V + h·N`` (module doc).

        V : (n, 3) undisplaced fine positions, N : (n, 3) unit normals, h : (n,) heights.
        Returns ``h`` itself when no triangle flips."""
        V, F, N, h = _check(V, self.F, N, h, checked_faces=True)
        if V.shape[0] != self.n:
            raise CWFError(f"V: expected {self.n} vertices (the limiter's mesh), got "
                           f"{V.shape[0]}")
        if rest_normals is None and not self._screen(V, N, h).any():
            return h, LimitInfo()
        n0 = _unit_rest_normals(V, F) if rest_normals is None else rest_normals
        flip = flipped_faces(V, F, N, h, self.threshold, n0)
        before = int(flip.sum())
        if before == 0:
            return h, LimitInfo()
        hf = np.asarray(h, dtype=np.float64)
        c = np.ones(self.n)
        it = 0
        while flip.any():
            it += 1
            if it > self.max_iter:             # last resort: leave those triangles at rest
                c[F[flip].ravel()] = 0.0
            else:
                s = _face_scale(V, F, N, c * hf, n0, flip, self.threshold)
                cut = np.ones(self.n)
                np.minimum.at(cut, F[flip].ravel(), np.repeat(s, 3))
                c = self.smooth_min(c * cut)
            flip = flipped_faces(V, F, N, c * hf, self.threshold, n0)
            if it > self.max_iter + 50:
                break
        limited = c < 1.0
        out = (c * hf).astype(np.asarray(h).dtype, copy=False)
        return out, LimitInfo(before, int(flip.sum()), int(limited.sum()),
                              self.regions(limited), float(c.min()), it)


def _face_scale(V, F, N, H, n0, flip, threshold):
    """(k,) factor in [0.05, 0.9] per flipped face: the largest t with the face's normal
    component ``q(t) = n̂₀·((e₁+t d₁)×(e₂+t d₂))`` at ``2·threshold·|e₁×e₂|`` (a quadratic
    in t; the heights of its three corners scaled by t), shrunk a little more."""
    Fk = F[flip]
    P = V[Fk]                                        # (k, 3, 3)
    D = (H[Fk][..., None] * N[Fk])                   # displacements of the corners
    e1, e2 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
    d1, d2 = D[:, 1] - D[:, 0], D[:, 2] - D[:, 0]
    nk = n0[flip]
    c0 = _cross(e1, e2)
    A = np.einsum("ij,ij->i", c0, nk)
    B = np.einsum("ij,ij->i", _cross(e1, d2) + _cross(d1, e2), nk)
    C = np.einsum("ij,ij->i", _cross(d1, d2), nk)
    target = 2.0 * threshold * A                   # q(t) ≥ 2τ·|c0| ⇔ A + Bt + Ct² − target ≥ 0
    a0 = A - target
    # smallest positive root of C t² + B t + a0 (a0 > 0: q(0) above the target)
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = B * B - 4.0 * C * a0
        sq = np.sqrt(np.maximum(disc, 0.0))
        r1 = np.where(C != 0, (-B - sq) / (2.0 * C), -a0 / B)
        r2 = np.where(C != 0, (-B + sq) / (2.0 * C), np.inf)
    r1 = np.where(np.isfinite(r1) & (r1 > 0), r1, np.inf)
    r2 = np.where(np.isfinite(r2) & (r2 > 0) & (disc >= 0), r2, np.inf)
    t = np.minimum(r1, r2)
    return np.clip(0.9 * np.where(np.isfinite(t), t, 0.5), 0.05, 0.9)


def limit_heights(V, F, N, h, threshold=FLIP_THRESHOLD, spread=4, max_iter=30):
    """One-off :meth:`FoldoverLimiter.limit`: ``(h_limited (n,), LimitInfo)``.

    Parameters
    ----------
    V : (n, 3) float   undisplaced fine positions (the Loop surface, rest or deformed)
    F : (m, 3) int     fine triangles
    N : (n, 3) float   unit vertex normals of V (the displacement direction)
    h : (n,) float     heights (scene units): the displaced surface is V + h·N
    threshold : float  a triangle is flipped when n̂(V + hN)·n̂(V) ≤ threshold
    spread : int       smoothing steps per round; max_iter : int   rounds

    Returns h itself (bit-identical) when no triangle flips.
    """
    V = np.asarray(V)
    return FoldoverLimiter(F, V.shape[0], threshold, spread, max_iter).limit(V, N, h)


def limit_inward(X, N, h, collider=None, *, normals=None, sdf=None, margin=0.0, spread=4,
                 limiter=None):
    """Keep ``X + h·N`` outside a collider: ``(h_limited (n,), LimitInfo)``.

    Parameters
    ----------
    X : (n, 3) float, N : (n, 3) unit normals, h : (n,) heights (scene units)
    collider : (p, 3) float or None   points sampling the collider's surface, with
    normals : (p, 3) float            their outward unit normals; the signed distance of a
        point y is ``n_q·(y − q)`` for its nearest sample q (negative inside)
    sdf : callable((k, 3) array) -> (k,) signed distances (negative inside), instead of
        points and normals
    margin : float >= 0   distance to keep from the collider's surface
    spread : int          smoothing steps of the factor (0: per vertex only)
    limiter : FoldoverLimiter or None   gives the adjacency for ``spread``

    Only displacements that would end inside (closer than ``margin``) are shortened, to the
    largest fraction t ∈ [0, 1] of h that stays outside (bisection on the signed distance);
    a vertex already inside at rest gets no inward displacement. ``h`` itself is returned
    when no displaced point is inside.
    """
    X = np.asarray(X, dtype=np.float64)
    N = np.asarray(N, dtype=np.float64)
    h = np.asarray(h)
    if X.shape != N.shape or X.ndim != 2 or X.shape[1] != 3 or h.shape != (X.shape[0],):
        raise CWFError(f"X, N, h: expected (n, 3), (n, 3), (n,), got {X.shape}, {N.shape}, "
                       f"{h.shape}")
    if sdf is None:
        if collider is None or normals is None:
            raise CWFError("collider: expected points and normals, or an sdf callback")
        sdf = points_sdf(collider, normals)
    hf = np.asarray(h, dtype=np.float64)
    d = np.asarray(sdf(X + hf[:, None] * N), dtype=np.float64)
    bad = d < margin
    if not bad.any():
        return h, LimitInfo()
    idx = np.flatnonzero(bad)
    lo, hi = np.zeros(idx.size), np.ones(idx.size)
    d0 = np.asarray(sdf(X[idx]), dtype=np.float64)
    inside0 = d0 < margin
    for _ in range(12):                               # bisection on t: outside at lo
        mid = 0.5 * (lo + hi)
        dm = np.asarray(sdf(X[idx] + (mid * hf[idx])[:, None] * N[idx]), dtype=np.float64)
        ok = dm >= margin
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    t = np.where(inside0, 0.0, lo)
    c = np.ones(X.shape[0])
    c[idx] = t
    if spread and limiter is not None:
        c = limiter.smooth_min(c, spread)
    limited = c < 1.0
    regions = limiter.regions(limited) if limiter is not None else 0
    return ((c * hf).astype(h.dtype, copy=False),
            LimitInfo(int(bad.sum()), 0, int(limited.sum()), regions, float(c.min()), 12))


def points_sdf(points, normals):
    """Signed distance to a sampled surface: ``n_q·(y − q)`` for the nearest sample q."""
    from scipy.spatial import cKDTree
    P = np.asarray(points, dtype=np.float64)
    Nq = np.asarray(normals, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3 or Nq.shape != P.shape or P.shape[0] == 0:
        raise CWFError(f"collider: expected (p, 3) points and normals, got {P.shape}, "
                       f"{Nq.shape}")
    tree = cKDTree(P)

    def sdf(Y):
        _, j = tree.query(Y)
        return np.einsum("ij,ij->i", Y - P[j], Nq[j])
    return sdf
