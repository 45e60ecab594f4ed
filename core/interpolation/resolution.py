"""Resolution- and scale-independent spatial ratios for the space-time objective.

How each term of the objective (:mod:`.objective`, A §2.6) scales, for one smooth wrinkle
pattern sampled on a mesh of mean edge length h̄ and total area A (a uniform scale s of the
mesh with the same keyframe arrays scales the pattern with it: ω per edge and a unchanged):

* kinetic  Σ_v ½ κ_v |Δz̃_v|², κ_v = (g_bd/g_ave)·w_v·A_v/dt: g_bd/g_ave is a ratio of the
  same f = a|ω|², w_v depends on d/max d only, and Σ_v A_v(·) is a quadrature of ∫(·) dA:
  independent of h̄, ∝ s² (∝ A);
* unit     Σ_v α_v (|z̃|²−1)², α_v = R_amp·A_v·dt: the same quadrature, independent of h̄, ∝ A;
* Knöppel  Σ_e ½ β_e |z̃_a e^{iω_e} − z̃_b|², β_e = R_kn·A_e·dt: the residual of a smooth
  field is h̄·|(∇ − iω)z̃|, so the sum is ≈ h̄²·∫|(∇ − iω)z̃|² dA: ∝ h̄² on refinement, ∝ A
  under a uniform scale (A_e ∝ s², the per-edge residual unchanged).

So under a uniform scale all three terms grow by s² and the minimiser is already unchanged,
but halving the edges divides the Knöppel term by ≈ 4 against the others (the bunny's
initial-guess Knöppel / unit: 924 / 262, Loop ×1 599 / 268, Loop ×2 255 / 248) and the motion
changes. Scaling R_kn by A/h̄² (dimensionless, ×≈4 per Loop level, unchanged by a uniform
scale) restores the balance; the constant :data:`REFERENCE_EDGE_DENSITY` = h̄²/A of the
authors' bunny makes the factor 1 on the reference example.

A uniform scale leaves the minimiser unchanged but multiplies the energy and its gradient by
s², which the solver's absolute tolerances (‖∇E‖ stops, the regularisation) do see: a model
built 100× smaller stopped early (E 5e−6 above the minimum, z̃ 0.02 away from it).
:func:`resolution_scale` = :data:`REFERENCE_AREA`/A multiplies every term so the solver sees
the bunny's magnitudes at any scale (1 on the bunny, ≈ constant under refinement).
"""
from __future__ import annotations

from ..errors import CWFError
from .objective import check_ratios

__all__ = ["resolution_factor", "resolution_ratios", "resolution_scale",
           "REFERENCE_EDGE_DENSITY", "REFERENCE_AREA"]

REFERENCE_EDGE_DENSITY = 0.0024765
"""h̄²/A of the authors' bunny (502 vertices, h̄ = 0.145426, A = 8.53971): 0.00247650."""

REFERENCE_AREA = 8.53971
"""Surface area of the authors' bunny (scene units²)."""


def resolution_factor(mesh):
    """REFERENCE_EDGE_DENSITY · A / h̄² (dimensionless; ≈ 1 on the reference bunny).

    mesh : TriMesh -> float"""
    h = mesh.mean_edge_length
    return REFERENCE_EDGE_DENSITY * float(mesh.face_areas.sum()) / (h * h)


def resolution_ratios(mesh, ratios):
    """(R_amp, R_kn · :func:`resolution_factor`): the ratios that keep the bunny's balance of
    the Knöppel term against the kinetic and unit terms on any resolution and scale."""
    r_amp, r_kn = check_ratios(ratios)
    return r_amp, r_kn * resolution_factor(mesh)


def resolution_scale(mesh):
    """REFERENCE_AREA / A: the energy scale of :class:`.objective.SpaceTimeObjective` that
    makes the objective's magnitude independent of the model's units (every term is ∝ A).

    mesh : TriMesh -> float > 0"""
    area = float(mesh.face_areas.sum())
    if not area > 0:
        raise CWFError(f"mesh: expected a positive surface area, got {area!r}")
    return REFERENCE_AREA / area
