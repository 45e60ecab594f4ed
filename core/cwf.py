"""The CWF value (ω per edge, a per vertex, z̃ per vertex), its conversions and energies.

Conventions (ALGORITHMS.md A §1): ω[e] is the phase increase along the oriented
edge E[e,0] → E[e,1]; a consistent z has z[E[e,1]] ≈ z[E[e,0]]·exp(iω[e]).
A frequency vector v (radians per scene unit) gives ω_e = v·(x_b − x_a).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import CWFError

__all__ = [
    "CWF", "Keyframe", "validate_cwf", "unit_phase", "rotate", "corner_vectors", "project_corner_vectors", "vertex_a_omega2",
    "consistency_split", "vector_field_to_omega", "face_vectors", "vertex_vectors",
    "compatibility_energy", "unit_energy", "edge_incompatibility",
]


def _check_array(name, x, shape, dtype):
    try:
        x = np.asarray(x, dtype=dtype)
    except (TypeError, ValueError):
        raise CWFError(f"{name}: expected a numeric array of shape {shape}") from None
    if x.shape != shape:
        raise CWFError(f"{name}: expected shape {shape}, got {x.shape}")
    if not np.all(np.isfinite(x)):
        bad = np.flatnonzero(~np.isfinite(x.reshape(len(x), -1)).all(axis=1))[0]
        raise CWFError(f"{name}: non-finite value at index {bad}")
    return x


def validate_cwf(mesh, omega=None, amp=None, z=None):
    """Convert and check CWF arrays against ``mesh``; None entries are passed through.

    Returns (omega (e,) float64, amp (n,) float64, z (n,) complex128)."""
    if omega is not None:
        omega = _check_array("omega", omega, (mesh.n_edges,), np.float64)
    if amp is not None:
        amp = _check_array("amp", amp, (mesh.n_vertices,), np.float64)
        if np.any(amp < 0):
            raise CWFError(f"amp: negative amplitude at vertex {np.flatnonzero(amp < 0)[0]}")
    if z is not None:
        z = _check_array("z", z, (mesh.n_vertices,), np.complex128)
    return omega, amp, z


def unit_phase(z):
    """z/|z| per entry, 0 where z = 0 (the unit phase z̃ of a full value z = a·z̃, A §1.3).

    z : (...) complex128  ->  (...) complex128 with |z̃| = 1 where z ≠ 0
    """
    z = np.asarray(z, dtype=np.complex128)
    a = np.abs(z)
    return np.where(a > 0, z / np.where(a > 0, a, 1.0), 0.0)


def rotate(u, axis, angle, *, axial=None):
    """Rodrigues rotation of vectors u about unit axes by angles (radians, counter-clockwise).

    u, axis : (..., 3) float64; angle : (...) float64  ->  (..., 3) float64
    axial : (...) float64 or None   axis·u when the caller has it (else computed by einsum;
        einsum and ``np.sum(axis * u, -1)`` round differently in the last bit)
    """
    if axial is None:
        axial = np.einsum("...k,...k->...", axis, u)
    c, s = np.cos(angle)[..., None], np.sin(angle)[..., None]
    return u * c + np.cross(axis, u) * s + axis * axial[..., None] * (1.0 - c)


@dataclass(frozen=True)
class CWF:
    """One complex wrinkle field keyframe.

    omega : (e,) float64     frequency one-form, radians per edge (TriMesh.E order)
    amp   : (n,) float64     amplitude per vertex, scene units
    z     : (n,) complex128  unit-ish phase z̃ per vertex (amplitude NOT included)
    """
    omega: np.ndarray
    amp: np.ndarray
    z: np.ndarray

    @classmethod
    def from_full_z(cls, mesh, omega, zfull):
        """From the reference's full z = a·z̃ (A §1.3): a = |z|, z̃ = z/|z| (0 where z = 0)."""
        omega, _, zfull = validate_cwf(mesh, omega, None, zfull)
        return cls(omega, np.abs(zfull), unit_phase(zfull))

    def full_z(self):
        """(n,) complex128: a·z̃."""
        return self.amp * self.z

    def validated(self, mesh):
        """This CWF with its arrays converted and checked against ``mesh`` (validate_cwf)."""
        return CWF(*validate_cwf(mesh, self.omega, self.amp, self.z))


@dataclass(frozen=True)
class Keyframe:
    """A CWF at an integer frame number: the input of :func:`core.interpolation.interpolate_keyframes`.

    frame : int; cwf : CWF
    """
    frame: int
    cwf: CWF

    def __post_init__(self):
        if isinstance(self.frame, bool) or not isinstance(self.frame, (int, np.integer)):
            raise CWFError(f"frame: expected an integer, got {self.frame!r}")
        if not isinstance(self.cwf, CWF):
            raise CWFError(f"cwf: expected a core.cwf.CWF, got {type(self.cwf).__name__}")
        object.__setattr__(self, "frame", int(self.frame))


# --------------------------------------------------------------- corner vectors
def corner_vectors(mesh, omega, faces=None):
    """Per-corner frequency vectors of ALGORITHMS.md A §1.5.

    Parameters
    ----------
    mesh : TriMesh
    omega : (e,) float64
    faces : (k,) int64 or None   only these faces (same operations, same rounding)

    Returns
    -------
    U : (m, 3, 3) float64, or (k, 3, 3)   U[f, c] is the tangent vector u in span(r0, r1)
        with u·r0 = s0·ω[e0] and u·r1 = s1·ω[e1] (the two edges at corner c).
    """
    omega = np.asarray(omega, dtype=np.float64)
    e0, e1, r0, r1, s0, s1 = mesh.corner_frames()
    if faces is not None:
        e0, e1, r0, r1, s0, s1 = (x[faces] for x in (e0, e1, r0, r1, s0, s1))
    g00 = np.einsum("fck,fck->fc", r0, r0)
    g01 = np.einsum("fck,fck->fc", r0, r1)
    g11 = np.einsum("fck,fck->fc", r1, r1)
    b0 = s0 * omega[e0]
    b1 = s1 * omega[e1]
    det = g00 * g11 - g01 * g01
    x0 = (g11 * b0 - g01 * b1) / det
    x1 = (g00 * b1 - g01 * b0) / det
    return x0[..., None] * r0 + x1[..., None] * r1


def project_corner_vectors(mesh, U):
    """Project per-corner vectors back to edges (A §1.5): each corner adds
    s·(U·r)/(2 d_e), d_e = 2 interior, 1 boundary. Exact inverse of :func:`corner_vectors`.

    U : (m, 3, 3) float64  ->  omega : (e,) float64
    """
    e0, e1, r0, r1, s0, s1 = mesh.corner_frames()
    d = np.where(mesh.boundary_edges, 1.0, 2.0)
    c0 = s0 * np.einsum("fck,fck->fc", U, r0) / (2.0 * d[e0])
    c1 = s1 * np.einsum("fck,fck->fc", U, r1) / (2.0 * d[e1])
    return (np.bincount(e0.ravel(), c0.ravel(), minlength=mesh.n_edges)
            + np.bincount(e1.ravel(), c1.ravel(), minlength=mesh.n_edges))


def vertex_a_omega2(mesh, amp, omega):
    """f_v = a_v · mean over the corners at v of ‖u_corner‖² (A §1.5, "a|ω|²"). (n,)"""
    U = corner_vectors(mesh, omega)
    sq = np.einsum("fck,fck->fc", U, U).ravel()
    F = mesh.F.ravel()
    s = np.bincount(F, sq, minlength=mesh.n_vertices)
    cnt = np.bincount(F, minlength=mesh.n_vertices)
    return np.asarray(amp, dtype=np.float64) * s / cnt


# --------------------------------------------------------------- consistency
def consistency_split(mesh, omega, z):
    """Split ω = ω_com + δω with ω_com exactly compatible with z (paper §4.1, A §2.3).

    Δθ_e = arg z_b − arg z_a (std::arg in (−π, π], arg 0 = 0, not re-wrapped),
    k = floor((ω − Δθ)/2π + ½), ω_com = Δθ + 2πk, δω = ω − ω_com ∈ [−π, π).

    Returns (omega_com (e,), delta_omega (e,)).
    """
    omega, _, z = validate_cwf(mesh, omega, None, z)
    th = np.angle(z)
    dth = th[mesh.E[:, 1]] - th[mesh.E[:, 0]]
    k = np.floor((omega - dth) / (2 * np.pi) + 0.5)
    com = dth + 2 * np.pi * k
    return com, omega - com


# --------------------------------------------------------------- vector fields
def vector_field_to_omega(mesh, X, where="vertex"):
    """Integrate a tangent frequency field along the edges.

    Parameters
    ----------
    X : (n, 3) per vertex, or (m, 3) per face, radians per scene unit
    where : "vertex" (ω_e = ½(X_a + X_b)·(x_b − x_a), midpoint rule) or
            "face" (ω_e = mean over the edge's faces of X_f·(x_b − x_a))

    Returns omega : (e,) float64. A constant field v gives exactly ω_e = v·(x_b − x_a).
    """
    E, V = mesh.E, mesh.V
    dx = V[E[:, 1]] - V[E[:, 0]]
    if where == "vertex":
        X = _check_array("X", X, (mesh.n_vertices, 3), np.float64)
        return 0.5 * np.einsum("ek,ek->e", X[E[:, 0]] + X[E[:, 1]], dx)
    if where == "face":
        X = _check_array("X", X, (mesh.n_faces, 3), np.float64)
        EF = mesh.edge_faces
        has = EF >= 0
        Xe = np.where(has[..., None], X[np.maximum(EF, 0)], 0.0).sum(axis=1)
        Xe /= has.sum(axis=1, keepdims=True)
        return np.einsum("ek,ek->e", Xe, dx)
    raise CWFError(f"where: expected 'vertex' or 'face', got {where!r}")


def face_vectors(mesh, omega):
    """(m, 3): per-face frequency vector, the mean of the face's three corner vectors."""
    return corner_vectors(mesh, omega).mean(axis=1)


def vertex_vectors(mesh, omega):
    """(n, 3): per-vertex frequency vector, area-weighted mean of its corner vectors.

    Display/conversion helper; for a plane wave ω = d(v·x) on a flat mesh it returns v."""
    U = corner_vectors(mesh, omega)
    w = np.repeat(mesh.face_areas, 3)
    acc = np.zeros((mesh.n_vertices, 3))
    np.add.at(acc, mesh.F.ravel(), U.reshape(-1, 3) * w[:, None])
    return acc / np.bincount(mesh.F.ravel(), w, minlength=mesh.n_vertices)[:, None]


# --------------------------------------------------------------- energies
def edge_incompatibility(mesh, omega, z):
    """(e,) complex residual r_e = z_a·exp(iω_e) − z_b of Eq. (17)."""
    E = mesh.E
    return z[E[:, 0]] * np.exp(1j * omega) - z[E[:, 1]]


def compatibility_energy(mesh, omega, z):
    """Ê_compat = Σ_e A_e |z̃_a exp(iω_e) − z̃_b|² (paper Eq. 5; A_e = half adjacent area sum)."""
    omega, _, z = validate_cwf(mesh, omega, None, z)
    return float(np.sum(mesh.edge_areas * np.abs(edge_incompatibility(mesh, omega, z)) ** 2))


def unit_energy(mesh, z):
    """Ê_unit = Σ_v A_v (|z̃_v|² − 1)² (paper Eq. 6)."""
    _, _, z = validate_cwf(mesh, None, None, z)
    return float(np.sum(mesh.vertex_areas * (np.abs(z) ** 2 - 1.0) ** 2))
