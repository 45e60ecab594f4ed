"""Frequency arrows (wrinkle sources) on a triangle mesh: the geometry behind the arrow tool.

An arrow is a surface point (a triangle ``face`` and barycentric coordinates ``bary``), a unit
tangent ``direction`` and a ``wavelength`` λ (scene units). Its frequency vector is
``v = (2π/λ)·direction`` (radians per scene unit, DESIGN.md conventions), and it is drawn from
the point to the tip ``point + λ·direction`` — so the drag length *is* the wavelength.

Pipeline of the interactive tool (each step a plain function here, tested without Blender):

1. mouse ray → :func:`ray_cast` (Möller–Trumbore on all triangles) → (face, t, bary);
2. :func:`surface_point` / :func:`face_normals_of` → point and tangent plane;
3. mouse ray while dragging → :func:`ray_plane` on the tangent plane → drag point;
4. :func:`drag_to_arrow` → unit tangent direction and wavelength (= drag length);
5. :func:`frequency_vector` → v; :func:`pick_arrow` picks an existing arrow in screen space.

Viewport picking, not CWF mathematics, so it lives beside the add-on; it is array maths
only (no bpy, tested without Blender): ``cwf_addon.authoring.sources`` feeds it Blender's evaluated
mesh and mouse rays.
"""
from __future__ import annotations

import numpy as np

from ...core import CWFError

__all__ = ["ray_cast", "surface_point", "barycentric", "face_normals_of", "tangent_direction",
           "frequency_vector", "wavelength_of", "ray_plane", "drag_to_arrow", "arrow_tip",
           "pick_arrow", "nearest_vertex", "closest_point", "project_points",
           "unproject_ray"]

_EPS = 1e-12


def _vec3(x, name):
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise CWFError(f"{name}: expected 3 numbers, got {x!r}") from None
    if a.shape != (3,):
        raise CWFError(f"{name}: expected shape (3,), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise CWFError(f"{name}: non-finite value {a.tolist()}")
    return a


def _face_arg(F, face):
    m = len(F)
    if isinstance(face, bool) or not isinstance(face, (int, np.integer)):
        raise CWFError(f"face: expected an integer face index, got {face!r}")
    if not 0 <= int(face) < m:
        raise CWFError(f"face: face {face} out of range for {m} faces")
    return int(face)


def ray_cast(V, F, origin, direction):
    """Nearest intersection of a ray with a triangle mesh (both sides count).

    Parameters
    ----------
    V : (n, 3) float64   vertex positions
    F : (m, 3) int64     triangles
    origin : (3,)        ray origin (same space as V)
    direction : (3,)     ray direction (need not be unit; t is in its units)

    Returns
    -------
    face : int            hit triangle, -1 if the ray misses
    t : float             ray parameter of the hit (point = origin + t·direction), inf if none
    bary : (3,) float64   barycentric coordinates (b0, b1, b2) of the hit in triangle ``face``
    """
    o = _vec3(origin, "origin")
    d = _vec3(direction, "direction")
    if np.dot(d, d) <= _EPS:
        raise CWFError("direction: expected a non-zero ray direction, got (0, 0, 0)")
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    p0, p1, p2 = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    e1, e2 = p1 - p0, p2 - p0
    h = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > _EPS * np.maximum(1.0, np.einsum("ij,ij->i", e1, e1))
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = o - p0
    u = inv * np.einsum("ij,ij->i", s, h)
    q = np.cross(s, e1)
    v = inv * (q @ d)
    t = inv * np.einsum("ij,ij->i", e2, q)
    tol = 1e-9
    hit = ok & (u >= -tol) & (v >= -tol) & (u + v <= 1 + tol) & (t > tol)
    if not hit.any():
        return -1, float("inf"), np.full(3, np.nan)
    cand = np.flatnonzero(hit)
    f = int(cand[np.argmin(t[cand])])
    b = np.clip(np.array([1.0 - u[f] - v[f], u[f], v[f]]), 0.0, 1.0)
    return f, float(t[f]), b / b.sum()


def surface_point(V, F, face, bary):
    """(3,) point Σ_k bary_k · V[F[face, k]]; ``bary`` finite, ≥ 0, summing to 1 (±1e-6)."""
    face = _face_arg(F, face)
    b = _vec3(bary, "bary")
    if np.any(b < -1e-9) or abs(b.sum() - 1.0) > 1e-6:
        raise CWFError(f"bary: expected non-negative weights summing to 1, got {b.tolist()}")
    return b @ np.asarray(V, dtype=np.float64)[np.asarray(F)[face]]


def barycentric(V, F, face, point):
    """(3,) barycentric coordinates of ``point`` projected onto the plane of triangle ``face``
    (not clipped: a point outside the triangle gives a negative weight)."""
    face = _face_arg(F, face)
    p = _vec3(point, "point")
    P = np.asarray(V, dtype=np.float64)[np.asarray(F)[face]]
    e1, e2, r = P[1] - P[0], P[2] - P[0], p - P[0]
    G = np.array([[e1 @ e1, e1 @ e2], [e1 @ e2, e2 @ e2]])
    if abs(np.linalg.det(G)) <= _EPS * max(1.0, np.trace(G)) ** 2:
        raise CWFError(f"face: triangle {face} is degenerate (zero area)")
    u, v = np.linalg.solve(G, [r @ e1, r @ e2])
    return np.array([1.0 - u - v, u, v])


def face_normals_of(V, F, faces):
    """(k, 3) unit normals (counter-clockwise orientation) of the triangles ``faces`` (k,)."""
    V = np.asarray(V, dtype=np.float64)
    T = np.asarray(F)[np.atleast_1d(faces)]
    n = np.cross(V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]])
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    if np.any(ln <= _EPS):
        bad = np.atleast_1d(faces)[np.flatnonzero(ln[:, 0] <= _EPS)[0]]
        raise CWFError(f"face: triangle {bad} is degenerate (zero area)")
    return n / ln


def tangent_direction(normal, vector):
    """Unit projection of ``vector`` onto the plane with (unit or not) ``normal``.

    Raises CWFError when ``vector`` is (nearly) parallel to the normal."""
    n = _vec3(normal, "normal")
    n = n / max(np.linalg.norm(n), _EPS)
    w = _vec3(vector, "direction")
    t = w - (w @ n) * n
    lt = np.linalg.norm(t)
    if lt <= 1e-9 * max(1.0, np.linalg.norm(w)):
        raise CWFError(f"direction: {w.tolist()} has no component in the tangent plane "
                       f"(normal {n.tolist()})")
    return t / lt


def frequency_vector(direction, wavelength):
    """(3,) frequency vector v = (2π/λ)·d̂, radians per scene unit (λ > 0 in scene units)."""
    d = _vec3(direction, "direction")
    ld = np.linalg.norm(d)
    if ld <= _EPS:
        raise CWFError("direction: expected a non-zero vector, got (0, 0, 0)")
    lam = float(wavelength)
    if not np.isfinite(lam) or lam <= 0:
        raise CWFError(f"wavelength: expected a positive length, got {wavelength!r}")
    return (2.0 * np.pi / lam) * d / ld


def wavelength_of(v):
    """λ = 2π/|v| of a frequency vector ``v`` (3,); CWFError for v = 0."""
    v = _vec3(v, "v")
    lv = np.linalg.norm(v)
    if lv <= _EPS:
        raise CWFError("v: zero frequency vector has no wavelength")
    return float(2.0 * np.pi / lv)


def ray_plane(origin, direction, point, normal):
    """(3,) intersection of the ray origin + t·direction (any t) with the plane through
    ``point`` with ``normal``; CWFError if the ray is parallel to the plane."""
    o, d = _vec3(origin, "origin"), _vec3(direction, "direction")
    p, n = _vec3(point, "point"), _vec3(normal, "normal")
    den = d @ n
    if abs(den) <= 1e-9 * max(np.linalg.norm(d) * np.linalg.norm(n), _EPS):
        raise CWFError("direction: the view ray is parallel to the tangent plane")
    return o + ((p - o) @ n / den) * d


def drag_to_arrow(point, normal, drag_point, min_wavelength=1e-6):
    """Direction and wavelength of an arrow dragged from ``point`` to ``drag_point``.

    The drag offset is projected onto the tangent plane (``normal``); its direction is the
    arrow's unit tangent direction and its length the wavelength.

    Returns
    -------
    direction : (3,) float64  unit, orthogonal to ``normal``
    wavelength : float        |tangential offset|, scene units
    """
    p, q = _vec3(point, "point"), _vec3(drag_point, "drag_point")
    n = _vec3(normal, "normal")
    n = n / max(np.linalg.norm(n), _EPS)
    off = (q - p) - ((q - p) @ n) * n
    lam = float(np.linalg.norm(off))
    if lam < min_wavelength:
        raise CWFError(f"drag: length {lam:.3g} is below the minimum wavelength "
                       f"{min_wavelength:.3g}")
    return off / lam, lam


def arrow_tip(point, direction, wavelength):
    """(3,) tip of the drawn arrow: point + λ·d̂."""
    d = _vec3(direction, "direction")
    return _vec3(point, "point") + float(wavelength) * d / max(np.linalg.norm(d), _EPS)


def pick_arrow(base, tip, cursor, radius):
    """Index of the arrow nearest to ``cursor`` in screen space, or -1.

    Parameters
    ----------
    base, tip : (k, 2) float   projected arrow start and end points (pixels); rows with NaN
                               (arrows behind the view) are ignored
    cursor : (2,) float        mouse position (pixels)
    radius : float             pick distance (pixels)

    Returns
    -------
    int   the arrow whose segment is closest to the cursor within ``radius``; ties → lowest index
    """
    A = np.asarray(base, dtype=np.float64).reshape(-1, 2)
    B = np.asarray(tip, dtype=np.float64).reshape(-1, 2)
    if A.shape != B.shape:
        raise CWFError(f"tip: expected shape {A.shape} like base, got {B.shape}")
    if len(A) == 0:
        return -1
    c = np.asarray(cursor, dtype=np.float64).reshape(2)
    d = B - A
    dd = np.einsum("ij,ij->i", d, d)
    s = np.clip(np.einsum("ij,ij->i", c - A, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    dist = np.linalg.norm(A + s[:, None] * d - c, axis=1)
    dist = np.where(np.isfinite(dist), dist, np.inf)
    i = int(np.argmin(dist))
    return i if dist[i] <= radius else -1


def nearest_vertex(F, face, bary):
    """Vertex of triangle ``face`` with the largest barycentric weight (the reference's
    design sources sit on vertices, ALGORITHMS.md B.9)."""
    face = _face_arg(F, face)
    return int(np.asarray(F)[face][int(np.argmax(_vec3(bary, "bary")))])


def closest_point(V, F, point):
    """Closest surface point of a triangle mesh to ``point`` (snaps scripted source locations).

    Returns
    -------
    face : int            triangle containing the closest point (lowest index on ties)
    bary : (3,) float64   its barycentric coordinates (≥ 0, sum 1)
    distance : float      |closest − point|
    """
    p = _vec3(point, "point")
    V = np.asarray(V, dtype=np.float64)
    T = V[np.asarray(F, dtype=np.int64)]                       # (m, 3, 3)
    # candidate 1: projection onto the plane, kept where it falls inside the triangle
    e1, e2, r = T[:, 1] - T[:, 0], T[:, 2] - T[:, 0], p - T[:, 0]
    g11, g12, g22 = (np.einsum("ij,ij->i", a, b) for a, b in ((e1, e1), (e1, e2), (e2, e2)))
    r1, r2 = np.einsum("ij,ij->i", r, e1), np.einsum("ij,ij->i", r, e2)
    det = g11 * g22 - g12 ** 2
    ok = det > _EPS * np.maximum(g11 * g22, _EPS)
    dsafe = np.where(ok, det, 1.0)
    u, v = (g22 * r1 - g12 * r2) / dsafe, (g11 * r2 - g12 * r1) / dsafe
    inside = ok & (u >= 0) & (v >= 0) & (u + v <= 1)
    B = [np.stack([1 - u - v, u, v], axis=1)]
    # candidates 2-4: the three edges (k, k+1), parameter clamped to [0, 1]
    for k in range(3):
        a, b = T[:, k], T[:, (k + 1) % 3]
        d = b - a
        dd = np.einsum("ij,ij->i", d, d)
        s = np.clip(np.einsum("ij,ij->i", p - a, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
        bk = np.zeros((len(T), 3))
        bk[:, k], bk[:, (k + 1) % 3] = 1 - s, s
        B.append(bk)
    B = np.stack(B, axis=1)                                    # (m, 4, 3)
    P = np.einsum("mck,mkj->mcj", B, T)
    dist = np.linalg.norm(P - p, axis=2)
    dist[:, 0] = np.where(inside, dist[:, 0], np.inf)
    c = np.argmin(dist, axis=1)
    dm = dist[np.arange(len(T)), c]
    f = int(np.argmin(dm))
    return f, B[f, c[f]].copy(), float(dm[f])


def _persp(P):
    P = np.asarray(P, dtype=np.float64)
    if P.shape != (4, 4) or not np.all(np.isfinite(P)):
        raise CWFError(f"perspective_matrix: expected a finite (4, 4) matrix, got shape {P.shape}")
    return P


def project_points(P, width, height, X):
    """Pixel coordinates of world points under a view's perspective matrix.

    Parameters
    ----------
    P : (4, 4)          the view's perspective (projection · view) matrix
    width, height : int   region size in pixels
    X : (k, 3)          world points

    Returns
    -------
    (k, 2) float64   (x, y) pixels from the region's lower-left corner; NaN for points at or
                     behind the eye (w ≤ 0), as ``location_3d_to_region_2d`` returns None
    """
    P = _persp(P)
    X = np.asarray(X, dtype=np.float64).reshape(-1, 3)
    H = np.c_[X, np.ones(len(X))] @ P.T
    w = H[:, 3:4]
    ok = w > 1e-12
    ndc = H[:, :2] / np.where(ok, w, 1.0)
    px = np.c_[0.5 * width * (1 + ndc[:, 0]), 0.5 * height * (1 + ndc[:, 1])]
    return np.where(ok, px, np.nan)


def unproject_ray(P, width, height, coord):
    """World-space ray through pixel ``coord``: (origin on the near plane, direction to the
    far plane), the inverse of :func:`project_points` for perspective and orthographic views.
    """
    P = _persp(P)
    c = np.asarray(coord, dtype=np.float64).reshape(2)
    x, y = 2.0 * c[0] / width - 1.0, 2.0 * c[1] / height - 1.0
    try:
        Pi = np.linalg.inv(P)
    except np.linalg.LinAlgError:
        raise CWFError("perspective_matrix: singular") from None
    near, far = Pi @ [x, y, -1.0, 1.0], Pi @ [x, y, 1.0, 1.0]
    near, far = near[:3] / near[3], far[:3] / far[3]
    return near, far - near
