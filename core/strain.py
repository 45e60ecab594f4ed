"""Surface strain of a deformed mesh against its rest shape: per-face Cauchy–Green tensors.

For face f with rest corners X₀, X₁, X₂ and deformed corners x₀, x₁, x₂ the deformation is the
affine map of the rest triangle onto the deformed one. In an orthonormal frame (t₁, t₂) of the
rest triangle's plane (t₁ along X₁ − X₀, t₂ = n̂ × t₁) the rest edge matrix is the 2×2
``D₀ = [Tᵀ(X₁−X₀), Tᵀ(X₂−X₀)]`` and the deformed one the 3×2 ``D = [x₁−x₀, x₂−x₀]``; the
deformation gradient is ``𝐅 = D D₀⁻¹`` (3×2) and the right Cauchy–Green tensor

    C = 𝐅ᵀ𝐅 = D₀⁻ᵀ (DᵀD) D₀⁻¹            (2×2, symmetric positive definite)

Its eigenvalues are the squared principal stretches s₁² ≤ s₂²; its eigenvectors are the rest
directions whose material lines stretch by s₁ and s₂. ``C = I`` exactly for a rigid motion.

Compression (tension-field theory): a face wrinkles where s₁ < 1, across the direction of s₁
(the wave vector is along the s₁ direction, the crests along s₂). If both stretches are < 1
(slack) the stronger compression s₁ is the one taken, which is again the s₁ direction.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import CWFError, MeshError
from .mesh import validate_mesh

__all__ = ["FaceStrain", "face_strain", "rest_frames", "validate_positions"]


def validate_positions(V, n, name="V"):
    """(n, 3) float64 copy of ``V`` or CWFError naming ``name`` and the first bad vertex."""
    try:
        V = np.asarray(V, dtype=np.float64)
    except (TypeError, ValueError):
        raise CWFError(f"{name}: expected a numeric array of shape ({n}, 3)") from None
    if V.shape != (n, 3):
        raise CWFError(f"{name}: expected shape ({n}, 3), got {V.shape}")
    bad = np.flatnonzero(~np.isfinite(V).all(axis=1))
    if bad.size:
        raise CWFError(f"{name}: non-finite position at vertex {bad[0]}")
    return V


def rest_frames(V0, F):
    """Orthonormal tangent frames of the rest triangles.

    Parameters
    ----------
    V0 : (n, 3) float64   rest positions
    F : (m, 3) int64

    Returns
    -------
    T : (m, 3, 2) float64   columns t₁ = (X₁−X₀)/‖X₁−X₀‖ and t₂ = n̂ × t₁ (n̂ the unit normal
        of (X₁−X₀)×(X₂−X₀)), so (t₁, t₂, n̂) is right-handed
    D0 : (m, 2, 2) float64  rest edge matrix Tᵀ[X₁−X₀, X₂−X₀] (upper triangular)

    Raises
    ------
    MeshError if a rest triangle is degenerate (zero area), naming the first one.
    """
    e1 = V0[F[:, 1]] - V0[F[:, 0]]
    e2 = V0[F[:, 2]] - V0[F[:, 0]]
    cr = np.cross(e1, e2)
    area2 = np.linalg.norm(cr, axis=1)
    l1 = np.linalg.norm(e1, axis=1)
    scale = np.maximum(l1 * np.linalg.norm(e2, axis=1), 1e-300)
    bad = np.flatnonzero(area2 <= 1e-14 * scale)
    if bad.size:
        raise MeshError(f"V0: rest triangle {bad[0]} is degenerate (zero area)")
    t1 = e1 / l1[:, None]
    nrm = cr / area2[:, None]
    t2 = np.cross(nrm, t1)
    T = np.stack([t1, t2], axis=2)
    D0 = np.zeros((F.shape[0], 2, 2))
    D0[:, 0, 0] = l1
    D0[:, 0, 1] = np.einsum("mk,mk->m", e2, t1)
    D0[:, 1, 1] = np.einsum("mk,mk->m", e2, t2)
    return T, D0


@dataclass(frozen=True)
class FaceStrain:
    """Per-face strain of one deformed state (all arrays read-only).

    Attributes
    ----------
    C : (m, 2, 2) float64        right Cauchy–Green tensor in the rest frames ``T``
    stretch : (m, 2) float64     principal stretches (s₁, s₂), s₁ ≤ s₂, dimensionless
    direction_min : (m, 3) float64   unit rest direction of s₁ (in the rest face plane),
                                     defined up to sign: the compression / wave direction
    direction_max : (m, 3) float64   unit rest direction of s₂ (the wrinkle crests)
    T : (m, 3, 2) float64        the rest frames (:func:`rest_frames`)
    """
    C: np.ndarray
    stretch: np.ndarray
    direction_min: np.ndarray
    direction_max: np.ndarray
    T: np.ndarray

    @property
    def compression(self):
        """(m,) float64: 1 − s₁ where s₁ < 1, else 0 (the stronger compression if both < 1)."""
        return np.maximum(1.0 - self.stretch[:, 0], 0.0)

    def tensor3(self):
        """(m, 3, 3) float64: C as a tangent tensor of the rest face plane, T C Tᵀ.

        Its restriction to the plane is C; it maps the normal to 0. Averaging these over the
        faces at a vertex gives a vertex tensor in ambient coordinates."""
        return np.einsum("mai,mij,mbj->mab", self.T, self.C, self.T)


def _readonly(a):
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


def _cauchy_green(T, D0, V, F):
    D = np.stack([V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]], axis=2)   # (m, 3, 2)
    G = np.einsum("mki,mkj->mij", D, D)                                         # DᵀD
    # D0 upper triangular: D0⁻¹ = [[1/a, −b/(ac)], [0, 1/c]]
    a, b, c = D0[:, 0, 0], D0[:, 0, 1], D0[:, 1, 1]
    inv = np.zeros_like(D0)
    inv[:, 0, 0] = 1.0 / a
    inv[:, 0, 1] = -b / (a * c)
    inv[:, 1, 1] = 1.0 / c
    C = np.einsum("mki,mkl,mlj->mij", inv, G, inv)
    return 0.5 * (C + np.swapaxes(C, 1, 2))


def _sym2_eig(C):
    """Eigen-decomposition of (m, 2, 2) symmetric matrices in closed form.

    Returns (lam (m, 2) ascending, theta_max (m,)): the eigenvector of the larger eigenvalue
    is (cos θ, sin θ) with θ = ½ atan2(2c₀₁, c₀₀ − c₁₁); the smaller one is at θ + π/2."""
    p, q, r = C[:, 0, 0], C[:, 0, 1], C[:, 1, 1]
    mean = 0.5 * (p + r)
    rad = np.hypot(0.5 * (p - r), q)
    lam = np.stack([mean - rad, mean + rad], axis=1)
    return lam, 0.5 * np.arctan2(2.0 * q, p - r)


def face_strain(V0, F, V, *, frames=None):
    """Principal stretches and directions of every face (vectorised over faces).

    Parameters
    ----------
    V0 : (n, 3) float   rest positions, scene units
    F : (m, 3) int      triangles
    V : (n, 3) float    deformed positions (same topology)
    frames : (T, D0) from :func:`rest_frames` or None (computed here; pass them to reuse
        the rest geometry over many deformed states)

    Returns
    -------
    FaceStrain with C = 𝐅ᵀ𝐅 (2×2 in the rest frames), s₁ ≤ s₂ = √eig(C), and the rest
    directions of s₁ and s₂ as 3D unit vectors on the rest mesh.

    Raises
    ------
    CWFError on a bad shape or non-finite position, MeshError on a degenerate rest face.

    Examples
    --------
    A rest triangle scaled by 0.9 along x has s₁ = 0.9 along ±x and s₂ = 1 along ±y.
    """
    if frames is None:
        V0, F = validate_mesh(V0, F)
        T, D0 = rest_frames(V0, F)
    else:
        F = np.asarray(F, dtype=np.int64)
        T, D0 = frames
    V = validate_positions(V, np.asarray(V0).shape[0], "V")
    C = _cauchy_green(T, D0, V, F)
    lam, th = _sym2_eig(C)
    stretch = np.sqrt(np.maximum(lam, 0.0))
    cmax = np.stack([np.cos(th), np.sin(th)], axis=1)
    cmin = np.stack([-np.sin(th), np.cos(th)], axis=1)
    dmin = np.einsum("mki,mi->mk", T, cmin)
    dmax = np.einsum("mki,mi->mk", T, cmax)
    return FaceStrain(*(_readonly(x) for x in (C, stretch, dmin, dmax, T)))
