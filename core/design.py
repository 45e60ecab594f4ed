"""Keyframe design from scratch (paper §6.1, ALGORITHMS.md B.9).

From a list of :class:`Source` (surface point, frequency direction and wavelength, amplitude,
radius of influence):

1. region of each source: the faces incident to its vertex, then ``radius − 1`` rounds of face
   dilation across edges (**[paper≠ref]** the paper says vertex n-rings); or, with
   ``distance``, the vertices within that geodesic distance and the faces touching them (the
   paper's footnote 3); influenced faces/vertices/edges are the unions;
2. vector heat extension of the source vectors (:class:`core.fields.VectorHeat`; zero on
   islands without a source);
3. ω_e = ½(v_a + v_b)·(x_b − x_a) on influenced edges, 0 elsewhere;
4. amplitude: one linear solve over the influenced vertices (0 elsewhere) of
   E(a) = −½·s_coef·aᵀLa + Σ_f ¼·(a_l²+a_m²+a_n²)/3·curl_f² + Σ_s Σ_{j∈in_s} ½μ_sA_j(a_j − c_s)²
   (**[paper≠ref]**: smoothness weight s_coef and curl weight ½ relative to the data term;
   **[ours≠ref]**: μ_s = s_coef/(0.1 R_s)², so the amplitude reaches c_s within 0.1 × the
   source's radius R_s of its rim, see :func:`amplitude_from_sources`; the reference's μ = 1
   with ``area_scaled=False``);
5. z̃: the fixed-region stripe solve with c = 0 outside the influenced vertices, plain A,
   solved per influenced patch (:func:`core.stripes.smallest_per_component`); z̃ = e^{i arg u}
   there and 0 elsewhere (islands without a source: a = 0, ω = 0, z̃ = 0).

Also :func:`design_from_field`: a whole-mesh pattern of one wavelength along a direction
field (the globally smoothest field by default).

A surface point given as face + barycentric coordinates is snapped to the face's corner with
the largest coordinate (the vector heat solver takes vertex sources, as the reference's
``vert_id``); the snap moves the source by at most one edge length.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from .cwf import CWF, unit_phase
from .errors import CWFError
from .fields import (VectorHeat, omega_from_vectors, principal_direction_field,
                     project_to_tangent, smoothest_vector_field)
from .regions import grow_faces
from .source_amplitude import (CURL_CAP, FALLOFF, amplitude_from_sources,  # noqa: F401
                               region_radius as _region_radius)
from .stripes import StripeSolver

__all__ = ["Source", "source_vertex", "source_regions", "design_keyframe", "design_from_field",
           "amplitude_from_sources", "Designer"]


@dataclass
class Source:
    """One design source (B.9).

    Attributes
    ----------
    wavelength : float > 0      scene units; |v| = 2π / wavelength
    amplitude : float > 0       target amplitude c_s in the region, scene units
    radius : int >= 1           rings of influence (faces at the vertex + radius−1 dilations,
                                the reference's ``effective_domain_radius``), or
    distance : float > 0        radius of influence in scene units: the vertices within this
                                heat-method geodesic distance (the paper's footnote 3
                                alternative); inside 0.8 × distance the amplitude is at
                                least ½ c_s (≈ 0.88 c_s measured), in the core (½ distance)
                                c_s within 2 %, 0 beyond; exactly one of radius / distance.
                                Use this for a radius in scene units: rings reach only
                                0.5–0.9 edge lengths each
    vertex : int or None        source vertex, or
    face, bary : int, (3,)      a surface point (snapped to its dominant corner)
    direction : (3,) or None    wrinkle frequency direction in scene coordinates (projected
                                onto the tangent plane and normalised), or
    angle : float or None       direction angle (radians) in the vertex tangent frame of
                                :class:`~core.fields.VectorHeat` (design.json's
                                ``vector_radiusAngle``)
    """
    wavelength: float
    amplitude: float
    radius: Optional[int] = None
    vertex: Optional[int] = None
    face: Optional[int] = None
    bary: Optional[Sequence[float]] = None
    direction: Optional[Sequence[float]] = None
    angle: Optional[float] = None
    distance: Optional[float] = None


def _num(x, name, where):
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)) \
            or not np.isfinite(x):
        raise CWFError(f"{where}{name}: expected a finite number, got {x!r}")
    return float(x)


def source_vertex(mesh, s, where=""):
    """Vertex index of a source (validates vertex / face + barycentric)."""
    n, m = mesh.n_vertices, mesh.n_faces
    if (s.vertex is None) == (s.face is None):
        raise CWFError(f"{where}expected exactly one of vertex or face")
    if s.vertex is not None:
        if isinstance(s.vertex, bool) or not isinstance(s.vertex, (int, np.integer)):
            raise CWFError(f"{where}vertex: expected an integer, got {s.vertex!r}")
        if not 0 <= s.vertex < n:
            raise CWFError(f"{where}vertex: vertex {s.vertex} out of range for {n} vertices")
        return int(s.vertex)
    if isinstance(s.face, bool) or not isinstance(s.face, (int, np.integer)):
        raise CWFError(f"{where}face: expected an integer, got {s.face!r}")
    if not 0 <= s.face < m:
        raise CWFError(f"{where}face: face {s.face} out of range for {m} faces")
    b = np.asarray([1 / 3] * 3 if s.bary is None else s.bary, dtype=np.float64)
    if b.shape != (3,) or not np.all(np.isfinite(b)) or np.any(b < -1e-9) \
            or abs(b.sum() - 1) > 1e-6:
        raise CWFError(f"{where}bary: expected 3 barycentric coordinates >= 0 summing to 1, "
                       f"got {np.asarray(s.bary).tolist()}")
    return int(mesh.F[s.face, int(np.argmax(b))])


def _check_source(mesh, s, i):
    where = f"sources[{i}]: "
    v = source_vertex(mesh, s, where)
    lam = _num(s.wavelength, "wavelength", where)
    if lam <= 0:
        raise CWFError(f"{where}wavelength: expected > 0 (scene units), got {lam}")
    amp = _num(s.amplitude, "amplitude", where)
    if amp <= 0:
        raise CWFError(f"{where}amplitude: expected > 0 (scene units), got {amp}")
    if (s.radius is None) == (s.distance is None):
        raise CWFError(f"{where}expected exactly one of radius (rings) or distance")
    if s.radius is not None:
        r = s.radius
        if isinstance(r, bool) or not isinstance(r, (int, np.integer)) or r < 1:
            raise CWFError(f"{where}radius: expected an integer >= 1, got {r!r}")
        r = int(r)
    else:
        r = -_num(s.distance, "distance", where)
        if r >= 0:
            raise CWFError(f"{where}distance: expected > 0 (scene units), got {s.distance}")
    if (s.direction is None) == (s.angle is None):
        raise CWFError(f"{where}expected exactly one of direction or angle")
    if s.angle is not None:
        _num(s.angle, "angle", where)
    else:
        d = np.asarray(s.direction, dtype=np.float64)
        if d.shape != (3,) or not np.all(np.isfinite(d)):
            raise CWFError(f"{where}direction: expected 3 finite numbers, got "
                           f"{np.asarray(s.direction).tolist()}")
    return v, lam, amp, r


def source_regions(mesh, vertices, radii, distance_solver=None, return_vertices=False):
    """Influenced faces (and vertices) of each source.

    Parameters
    ----------
    vertices : (k,) int
    radii : (k,)   an int r >= 1: faces at the vertex grown ``r − 1`` rings (B.9 step 1);
                   a negative float −d: the vertices within geodesic distance d (paper §6.1,
                   footnote 3's geodesic disc) and the faces with one of them as a corner
    distance_solver : potpourri3d.MeshHeatMethodDistanceSolver, needed for distances
    return_vertices : bool   also return the vertex sets in_s

    Returns
    -------
    faces : list of (m,) bool masks, and with ``return_vertices`` a list of (n,) bool masks
        (rings: the vertices of the faces, the reference's; distance: d ≤ radius, so the
        amplitude, which is 0 outside in_s, reaches exactly the radius).
    """
    faces, verts = [], []
    VF = mesh.vertex_faces.tocsr()
    n = mesh.n_vertices
    for v, r in zip(vertices, radii):
        if r > 0:
            f = grow_faces(mesh, VF.indices[VF.indptr[v]:VF.indptr[v + 1]], r - 1)
            vs = np.zeros(n, dtype=bool)
            vs[mesh.F[f].ravel()] = True
        else:
            # the heat-method distance on another island is an arbitrary constant: a
            # source reaches only its own connected component
            vs = ((distance_solver.compute_distance(int(v)) <= -r)
                  & (mesh.components == mesh.components[v]))
            vs[v] = True
            f = np.any(vs[mesh.F], axis=1)
        faces.append(f)
        verts.append(vs)
    return (faces, verts) if return_vertices else faces


class Designer:
    """Keyframe design on one mesh: vector heat and stripe solvers built once.

    Parameters
    ----------
    mesh : TriMesh
    t_coef : float   vector heat time coefficient (``vector_heat_timeStep``)
    s_coef : float   amplitude smoothness (``amplitude_extend_coeff``)
    """

    def __init__(self, mesh, t_coef=1.0, s_coef=1.0, area_scaled=True):
        if not np.isfinite(s_coef) or s_coef <= 0:
            raise CWFError(f"s_coef: expected a number > 0, got {s_coef}")
        self.mesh = mesh
        self.s_coef = float(s_coef)
        self.area_scaled = bool(area_scaled)
        self.heat = VectorHeat(mesh, t_coef)
        self.stripes = StripeSolver(mesh)
        self._dist = None

    def _distance_solver(self):
        if self._dist is None:
            import potpourri3d as pp3d
            self._dist = pp3d.MeshHeatMethodDistanceSolver(
                np.ascontiguousarray(self.mesh.V), np.ascontiguousarray(self.mesh.F),
                use_robust=False)
        return self._dist

    def fields(self, sources):
        """Steps 1–4: (omega (e,), amp (n,), influenced vertices (n,) bool)."""
        mesh = self.mesh
        sources = list(sources)
        if not sources:
            raise CWFError("sources: expected at least one source, got none")
        checked = []
        for i, s in enumerate(sources):
            if not isinstance(s, Source):
                raise CWFError(f"sources[{i}]: expected a Source, got {type(s).__name__}")
            checked.append(_check_source(mesh, s, i))
        verts = np.array([c[0] for c in checked])
        vecs = np.empty((len(sources), 3))
        for i, (s, (v, lam, _, _)) in enumerate(zip(sources, checked)):
            k = 2 * np.pi / lam
            if s.angle is not None:
                t = float(s.angle)
                d = np.cos(t) * self.heat.frame_x[v] + np.sin(t) * self.heat.frame_y[v]
            else:
                d = np.asarray(s.direction, dtype=np.float64)
                fx, fy = self.heat.frame_x[v], self.heat.frame_y[v]
                t2 = np.array([d @ fx, d @ fy])
                nd = np.linalg.norm(t2)
                if nd <= 1e-9 * max(np.linalg.norm(d), 1e-300):
                    raise CWFError(f"sources[{i}]: direction: has no component tangent to "
                                   f"the surface at vertex {v}: tilt it along the surface")
                d = (t2[0] * fx + t2[1] * fy)
                d = d / nd
            vecs[i] = k * d
        X = self.heat.extend(verts, vecs)
        radii = [c[3] for c in checked]
        regions, vsets = source_regions(mesh, verts, radii,
                                        self._distance_solver() if min(radii) < 0 else None,
                                        return_vertices=True)
        lengths = [-r if r < 0 else _region_radius(mesh, vs) for r, vs in zip(radii, vsets)]
        infl_f = np.zeros(mesh.n_faces, dtype=bool)
        for r in regions:
            infl_f |= r
        infl_e = np.zeros(mesh.n_edges, dtype=bool)
        infl_e[mesh.face_edges[infl_f].ravel()] = True
        infl_v = np.zeros(mesh.n_vertices, dtype=bool)
        infl_v[mesh.F[infl_f].ravel()] = True
        omega = np.where(infl_e, omega_from_vectors(mesh, X), 0.0)
        amp = amplitude_from_sources(mesh, omega, regions, [c[2] for c in checked],
                                     self.s_coef, self.area_scaled, vsets, lengths)
        return omega, amp, infl_v

    def design(self, sources):
        """Keyframe from sources (steps 1–5).

        Returns
        -------
        CWF(omega (e,), amp (n,), z (n,) unit phase, 0 outside the influenced vertices)
        """
        omega, amp, infl = self.fields(sources)
        n = self.mesh.n_vertices
        if infl.all():
            x = self.stripes.eigenvector(omega)
            z = unit_phase(x)
        else:
            u = self.stripes.solve_fixed(omega, ~infl, np.zeros(n), None, raw=True)
            z = np.where(infl, unit_phase(u), 0.0)
        return CWF(omega, amp, z)


def design_keyframe(mesh, sources, t_coef=1.0, s_coef=1.0, area_scaled=True):
    """One-off form of :meth:`Designer.design`."""
    return Designer(mesh, t_coef, s_coef, area_scaled).design(sources)


def design_from_field(mesh, wavelength, amplitude, field=None, solver=None):
    """Whole-mesh pattern of one wavelength along a direction field.

    Parameters
    ----------
    wavelength : float > 0   scene units
    amplitude : float >= 0 or (n,) array
    field : (n, 3) array, "smoothest", "min_curvature", "max_curvature" or None
        per-vertex directions (projected and normalised here; zero vectors stay zero), or a
        named field: the globally smoothest one (default, also for None) or the oriented
        principal curvature directions (:func:`core.fields.principal_direction_field`)
    solver : StripeSolver or None

    Returns
    -------
    CWF(omega, amp, z unit): ω = ½(v_a + v_b)·(x_b − x_a) with |v| = 2π/wavelength,
    z̃ from the whole-mesh stripe solve.
    """
    lam = _num(wavelength, "wavelength", "")
    if lam <= 0:
        raise CWFError(f"wavelength: expected > 0, got {lam}")
    n = mesh.n_vertices
    amp = np.broadcast_to(np.asarray(amplitude, dtype=np.float64), (n,)).copy()
    if not np.all(np.isfinite(amp)) or np.any(amp < 0):
        raise CWFError("amplitude: expected finite values >= 0")
    if field is None or (isinstance(field, str) and field == "smoothest"):
        X = smoothest_vector_field(mesh)
    elif isinstance(field, str):
        if field not in ("min_curvature", "max_curvature"):
            raise CWFError(f"field: expected an (n, 3) array, 'smoothest', 'min_curvature' or "
                           f"'max_curvature', got {field!r}")
        X = principal_direction_field(mesh, field[:3])
    else:
        X = np.asarray(field, dtype=np.float64)
        if X.shape != (n, 3) or not np.all(np.isfinite(X)):
            raise CWFError(f"field: expected a finite ({n}, 3) array, got shape {X.shape}")
        X = project_to_tangent(mesh, np.arange(n), X)
        nx = np.linalg.norm(X, axis=1, keepdims=True)
        X = np.where(nx > 0, X / np.where(nx > 0, nx, 1), 0)
    omega = omega_from_vectors(mesh, X * (2 * np.pi / lam))
    solver = solver or StripeSolver(mesh)
    x = solver.eigenvector(omega)
    return CWF(omega, amp, np.exp(1j * np.angle(x)))
