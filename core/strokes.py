"""Crest-line strokes: polylines drawn on a surface as keyframe design input.

A :class:`Stroke` is a polyline bound to the base mesh's rest surface: each point is a face
index and barycentric coordinates, so it follows the mesh. Its role is

* ``'CREST'``: the wrinkles run along the stroke (ω across it) and a crest lies on it;
* ``'FLOW'``: the wrinkles cross the stroke (ω along it).

:func:`project_points` binds arbitrary 3-D points to the nearest surface points (libigl's
``point_mesh_squared_distance``) and refuses points farther than a tolerance relative to
the mesh size, naming the distance. :func:`stroke_samples` resamples a stroke densely on the
surface (spacing ≤ half the mean edge length) with unit tangents; :mod:`core.stroke_design`
turns strokes into a keyframe.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import CWFError

__all__ = ["Stroke", "ROLES", "TOLERANCE", "project_points", "stroke_from_points",
           "stroke_points", "stroke_samples", "check_stroke"]

ROLES = ("CREST", "FLOW")
TOLERANCE = 0.05
"""Default largest distance of a stroke point from the surface, as a fraction of the mesh's
bounding-box diagonal."""


@dataclass
class Stroke:
    """One stroke on a mesh.

    Attributes
    ----------
    face : (k,) int64          face of each point, k >= 2
    bary : (k, 3) float64      barycentric coordinates of each point in its face
    wavelength : float > 0     scene units
    amplitude : float > 0      scene units, the amplitude on the stroke
    width : float > 0          scene units: the amplitude falls from ``amplitude`` on the
                               stroke to exactly 0 at this surface distance from it
    role : 'CREST' | 'FLOW'
    closed : bool              the last point joins the first (a circle)
    """
    face: np.ndarray
    bary: np.ndarray
    wavelength: float
    amplitude: float
    width: float
    role: str = "CREST"
    closed: bool = False
    name: str = field(default="")


def _positive(x, name, where):
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)) \
            or not np.isfinite(x) or x <= 0:
        raise CWFError(f"{where}{name}: expected a number > 0 (scene units), got {x!r}")
    return float(x)


def check_stroke(mesh, s, where="stroke: "):
    """Validate a stroke against ``mesh``; returns (face (k,), bary (k, 3)) as arrays."""
    if not isinstance(s, Stroke):
        raise CWFError(f"{where}expected a Stroke, got {type(s).__name__}")
    f = np.asarray(s.face)
    b = np.asarray(s.bary, dtype=np.float64)
    if f.ndim != 1 or f.size < 2:
        raise CWFError(f"{where}needs at least 2 points, got {f.size if f.ndim == 1 else f.shape}")
    if f.dtype.kind not in "iu":
        raise CWFError(f"{where}face: expected face indices, got dtype {f.dtype}")
    bad = np.flatnonzero((f < 0) | (f >= mesh.n_faces))
    if bad.size:
        raise CWFError(f"{where}point {bad[0]}: face {f[bad[0]]} out of range for "
                       f"{mesh.n_faces} faces (was the mesh edited since the stroke was drawn?)")
    if b.shape != (f.size, 3) or not np.all(np.isfinite(b)) or np.any(b < -1e-6) \
            or np.any(np.abs(b.sum(1) - 1) > 1e-6):
        raise CWFError(f"{where}bary: expected ({f.size}, 3) barycentric coordinates >= 0 "
                       f"summing to 1")
    _positive(s.wavelength, "wavelength", where)
    _positive(s.amplitude, "amplitude", where)
    _positive(s.width, "width", where)
    if s.role not in ROLES:
        raise CWFError(f"{where}role: expected 'CREST' or 'FLOW', got {s.role!r}")
    return f.astype(np.int64), b


def _mesh_size(mesh):
    return float(np.linalg.norm(mesh.V.max(0) - mesh.V.min(0)))


def _bary(mesh, faces, C):
    """Barycentric coordinates (k, 3) of points C (k, 3) in triangles ``faces``, clipped to
    the triangle and renormalised."""
    A, B, D = (mesh.V[mesh.F[faces, j]] for j in range(3))
    v0, v1, v2 = B - A, D - A, C - A
    d00, d01, d11 = (v0 * v0).sum(1), (v0 * v1).sum(1), (v1 * v1).sum(1)
    d20, d21 = (v2 * v0).sum(1), (v2 * v1).sum(1)
    den = np.where(np.abs(d00 * d11 - d01 ** 2) > 0, d00 * d11 - d01 ** 2, 1.0)
    v = (d11 * d20 - d01 * d21) / den
    w = (d00 * d21 - d01 * d20) / den
    b = np.clip(np.stack([1 - v - w, v, w], 1), 0.0, None)
    s = b.sum(1, keepdims=True)
    return np.where(s > 0, b / np.where(s > 0, s, 1), 1 / 3)


def project_points(mesh, points, tolerance=TOLERANCE, *, check=True):
    """Nearest surface points of 3-D points.

    Parameters
    ----------
    points : (k, 3) float   in the mesh's coordinates
    tolerance : float > 0   largest accepted distance, a fraction of the bounding-box diagonal
    check : bool            refuse points farther than the tolerance

    Returns
    -------
    face (k,) int64, bary (k, 3) float64, distance (k,) float64 (scene units)
    """
    import igl
    P = np.asarray(points, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3 or not np.all(np.isfinite(P)):
        raise CWFError(f"points: expected a (k, 3) array of finite numbers, got shape "
                       f"{P.shape}")
    d2, face, C = igl.point_mesh_squared_distance(np.ascontiguousarray(P),
                                                  np.ascontiguousarray(mesh.V),
                                                  np.ascontiguousarray(mesh.F))
    dist = np.sqrt(np.maximum(np.asarray(d2, dtype=np.float64), 0.0))
    face = np.asarray(face, dtype=np.int64)
    if check:
        tol = float(tolerance) * _mesh_size(mesh)
        k = int(np.argmax(dist))
        if dist[k] > tol:
            raise CWFError(f"stroke: point {k} is {dist[k]:.3g} units from the surface "
                           f"(at most {tol:.3g} accepted): draw the stroke on the surface")
    return face, _bary(mesh, face, np.asarray(C, dtype=np.float64)), dist


def stroke_from_points(mesh, points, wavelength, amplitude, width, role="CREST",
                       closed=False, tolerance=TOLERANCE, name=""):
    """A :class:`Stroke` from 3-D points (k, 3), k >= 2, projected onto the surface.

    Refuses fewer than 2 points and points farther from the surface than ``tolerance`` ×
    the bounding-box diagonal (the message names the distance); a refusal builds nothing."""
    P = np.asarray(points, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3:
        raise CWFError(f"stroke: expected (k, 3) points, got shape {P.shape}")
    if len(P) < 2:
        raise CWFError(f"stroke: needs at least 2 points, got {len(P)}")
    face, bary, _ = project_points(mesh, P, tolerance)
    s = Stroke(face, bary, wavelength, amplitude, width, role, bool(closed), name)
    check_stroke(mesh, s)
    return s


def stroke_points(mesh, s):
    """(k, 3) surface positions of a stroke's points on ``mesh`` (rest or posed)."""
    f, b = np.asarray(s.face), np.asarray(s.bary, dtype=np.float64)
    return np.einsum("kj,kjd->kd", b, mesh.V[mesh.F[f]])


def stroke_samples(mesh, s, spacing=None):
    """Dense samples of a stroke on the surface.

    The polyline through the stroke's surface points is resampled at ``spacing`` (default
    half the mean edge length) and each sample is projected back onto the surface (chords
    of a curved surface cut through it).

    Returns
    -------
    P (q, 3), face (q,), bary (q, 3), T (q, 3) unit tangents in the faces' planes
    """
    check_stroke(mesh, s)
    X = stroke_points(mesh, s)
    if s.closed:
        X = np.vstack([X, X[:1]])
    seg = np.linalg.norm(np.diff(X, axis=0), axis=1)
    keep = np.r_[True, seg > 1e-12 * max(_mesh_size(mesh), 1e-300)]
    X = X[keep]
    if len(X) < 2:
        raise CWFError("stroke: its points coincide: draw a line, not a dot")
    cum = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    h = float(spacing) if spacing else 0.5 * mesh.mean_edge_length
    q = max(int(np.ceil(cum[-1] / h)), 1)
    t = np.linspace(0.0, cum[-1], q + 1)
    if s.closed:
        t = t[:-1]
    P = np.stack([np.interp(t, cum, X[:, d]) for d in range(3)], 1)
    face, bary, _ = project_points(mesh, P, check=False)
    P = np.einsum("kj,kjd->kd", bary, mesh.V[mesh.F[face]])
    if s.closed:
        T = np.roll(P, -1, 0) - np.roll(P, 1, 0)
    else:
        T = np.gradient(P, axis=0)
    N = mesh.face_normals[face]
    T = T - N * np.sum(T * N, 1, keepdims=True)
    nt = np.linalg.norm(T, axis=1, keepdims=True)
    good = nt[:, 0] > 0
    if not good.any():
        raise CWFError("stroke: has no direction along the surface")
    T = np.where(good[:, None], T / np.where(good, nt[:, 0], 1)[:, None], 0.0)
    return P[good], face[good], bary[good], T[good]
