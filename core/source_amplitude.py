"""The amplitude of a designed keyframe (ALGORITHMS.md B.9 step 4): one sparse solve that
spreads each source's requested amplitude over its region, falling to 0 at the rim and
lowered where the frequency ω is not closed (its curl), that lowering capped where a source
asks for amplitude (:data:`CURL_CAP`)."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .errors import SolverError
from .linalg import factorize

__all__ = ["FALLOFF", "CURL_CAP", "amplitude_from_sources", "region_radius"]


FALLOFF = 0.1
"""Amplitude fall-off length at the rim of a source's region, as a fraction of its radius
(scaled data term of :func:`amplitude_from_sources`)."""


CURL_CAP = 0.5
"""Largest curl weight of the amplitude solve, as a fraction of the sources' data weight at
a vertex (:func:`amplitude_from_sources`)."""


def amplitude_from_sources(mesh, omega, regions, values, s_coef=1.0, area_scaled=True,
                           vertex_sets=None, radii=None):
    """Amplitude of B.9 step 4 (one sparse solve over the influenced vertices).

    Parameters
    ----------
    omega : (e,) float64
    regions : list of (m,) bool   influenced faces per source
    values : (k,) float           target amplitude c_s per source, scene units
    s_coef : float > 0            smoothness weight (``amplitude_extend_coeff``)
    area_scaled : bool
        True (default): the data term of source s weighs A_j · μ_s with
        μ_s = s_coef / (FALLOFF · R_s)², so that the amplitude rises from 0 outside the
        region to c_s within a fall-off length ℓ = FALLOFF · R_s of the rim
        (ℓ = √(s_coef/μ) for −½s_coef·aᵀLa + ½μΣA_j(a_j − c)², Dirichlet vs data): the
        result depends neither on the scene scale nor on the mesh resolution, and inside
        0.8 R_s it is ≥ (1 − e⁻²) c_s up to the curl term (capped: :data:`CURL_CAP`).
        False: the literal B.9 weights A_j;
        the cot Dirichlet term is scale-free in 2D while A_j scales with h², so on fine or
        small meshes the amplitude stays far below c_s (**[ours≠ref]**, unverified
        reference behaviour).
    vertex_sets : list of (n,) bool or None
        the vertices in_s carrying source s's data term (and the unknowns); default the
        vertices of its faces. Vertices outside every in_s have a = 0.
    radii : (k,) float or None
        R_s, scene units (needed with ``area_scaled``): geodesic radius of the region.

    Returns
    -------
    amp : (n,) float64, 0 outside the influenced vertices, clamped at 0 from below.
    """
    n = mesh.n_vertices
    Av = mesh.vertex_areas
    k = len(regions)
    if vertex_sets is None:
        vertex_sets = []
        for faces in regions:
            vs = np.zeros(n, dtype=bool)
            vs[mesh.F[faces].ravel()] = True
            vertex_sets.append(vs)
    if area_scaled:
        if radii is None:
            radii = [region_radius(mesh, vs) for vs in vertex_sets]
        mu = [s_coef / (FALLOFF * float(r)) ** 2 for r in radii]
    else:
        mu = [1.0] * k
    data_w = np.zeros(n)
    data_b = np.zeros(n)
    infl = np.zeros(n, dtype=bool)
    for vs, c, m in zip(vertex_sets, values, mu):
        data_w += np.where(vs, m * Av, 0.0)
        data_b += np.where(vs, m * Av * c, 0.0)
        infl |= vs
    curl = mesh.d1 @ omega
    diag = np.bincount(mesh.F.ravel(), np.repeat(curl ** 2 / 6.0, 3), minlength=n)
    # The curl term lowers a where ω is not closed (B.9); where a source asks for an
    # amplitude it is capped at CURL_CAP × the data weight, so that a non-closed ω (long
    # thin faces against the wavelength, an n-gon letter) keeps ≥ c/(1 + CURL_CAP) of it
    # away from the rim instead of being eaten; z̃'s own fall-off marks the singularities.
    diag = np.where(data_w > 0, np.minimum(diag, CURL_CAP * data_w), diag)
    H = (-s_coef * mesh.cotan_laplacian + sp.diags(diag + data_w)).tocsc()
    fi = np.flatnonzero(infl)
    amp = np.zeros(n)
    try:
        amp[fi] = factorize(H[fi][:, fi], spd=True).solve(data_b[fi])
    except SolverError as err:
        raise SolverError("the sources' amplitude could not be spread over their regions: check "
                          "the mesh near the sources for overlapping or very thin faces") from err
    return np.maximum(amp, 0.0)


def region_radius(mesh, vs):
    """A radius (scene units) of a vertex set: √(area / π), the radius of a disc of its area."""
    return max(float(np.sqrt(mesh.vertex_areas[vs].sum() / np.pi)), 1e-300)
