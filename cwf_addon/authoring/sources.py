"""Sources (frequency arrows) on an object: Blender side of ``cwf_addon.viewport.picking``.

A source item (``obj.cwf.sources[i]``, :class:`~cwf_addon.data.props.CWFSource`) stores the
surface point as ``triangle`` (a triangle of the wrinkle mesh,
:func:`cwf_addon.mesh.bridge.wrinkle_mesh`), ``face`` (its polygon), ``barycentric`` and the
cached object-space ``location``; a unit object-space tangent ``direction``; ``wavelength``,
``amplitude`` and ``radius`` in scene units, all > 0. The radius is the geodesic distance the
source reaches (``core.design.Source.distance``).
The arrow is drawn from the point to ``point + wavelength·direction``.

Scripts call :func:`add_source` / :func:`set_source` with an object-space location (snapped
onto the surface) and a direction (projected onto the tangent plane); the modal tool calls
:func:`hit_from_ray` and :func:`drag_from_ray` with mouse rays. View helpers
(:func:`view_ray`, :func:`project_segments`) apply the view's perspective matrix
(``cwf_addon.viewport.picking.unproject_ray`` / ``project_points``).
"""
from __future__ import annotations

import math

import numpy as np

from ... import core
from ..data import storage
from ..data.layers import check_index
from ..viewport import picking as _arrows


def _geometry(obj, mesh=None, depsgraph=None):
    """(V, F, tri_poly): rest positions (or the evaluated ones when ``depsgraph`` is given and
    the topology matches), fan triangles and their polygons."""
    from ..mesh import bridge
    if mesh is None:
            mesh = bridge.mesh_to_trimesh(obj)
    tri_poly = bridge.triangle_polygons(obj, mesh)
    V = mesh.V
    if depsgraph is not None:
        try:
            V = bridge.evaluated_positions(obj, depsgraph,
                                           bridge.wrinkle_info(obj, mesh).corner_vertex)
        except core.CWFError:
            V = mesh.V
    return np.asarray(V), np.asarray(mesh.F), tri_poly


def _place(obj, triangle, bary, direction, mesh):
    """Write-ready values of a source at (triangle, bary) with ``direction`` made tangent."""
    V, F = np.asarray(mesh.V), np.asarray(mesh.F)
    n = _arrows.face_normals_of(V, F, [triangle])[0]
    d = _arrows.tangent_direction(n, direction)
    p = _arrows.surface_point(V, F, triangle, bary)
    return p, d


def _write(src, triangle, face, bary, location, direction, wavelength=None, amplitude=None,
           radius=None):
    src.triangle, src.face = int(triangle), int(face)
    src.barycentric = tuple(float(b) for b in bary)
    src.location = tuple(float(x) for x in location)
    src.direction = tuple(float(x) for x in direction)
    if wavelength is not None:
        src.wavelength = float(wavelength)
    if amplitude is not None:
        src.amplitude = float(amplitude)
    if radius is not None:
        src.radius = float(radius)


def _check_positive(value, name, what="length"):
    """Refuse a value that is not a finite number > 0 (no silent default, no clamping)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) \
            or not math.isfinite(value) or value <= 0:
        raise core.CWFError(f"{name}: expected a {what} > 0 (scene units), got {value!r}")


def check_source_values(wavelength=None, amplitude=None, radius=None):
    """Refuse wavelength, amplitude or radius <= 0 (those given)."""
    for name, value in (("wavelength", wavelength), ("amplitude", amplitude),
                        ("radius", radius)):
        if value is not None:
            _check_positive(value, name)


SNAP_FRACTION = 0.25
"""A scripted location farther from the surface than this fraction of the object's size
(its rest bounding-box diagonal) is refused: it is most likely a world-space point."""


def snap_location(obj, mesh, location):
    """(triangle, barycentric) of the surface point nearest to the object-space
    ``location``; CWFError naming the distance when it is farther than
    :data:`SNAP_FRACTION` of the object's size from the surface."""
    tri, bary, dist = _arrows.closest_point(mesh.V, mesh.F, location)
    size = float(np.linalg.norm(np.ptp(np.asarray(mesh.V), axis=0)))
    if dist > SNAP_FRACTION * size:
        loc = ", ".join(f"{float(x):.3g}" for x in location)
        raise core.CWFError(
            f"location: ({loc}) is {dist:.3g} from the surface of '{obj.name}' (its size is "
            f"{size:.3g}; at most {SNAP_FRACTION * size:.3g} is snapped). Locations are in "
            f"object space: for a world-space point p give obj.matrix_world.inverted() @ p")
    return tri, bary


def add_source(obj, location, direction, wavelength=None, amplitude=None, radius=None,
               mesh=None, layer=None):
    """Append a source at the surface point nearest to ``location`` (object space).

    Parameters
    ----------
    location : (3,)    object-space point; snapped onto the rest surface
    direction : (3,)   object-space direction; projected onto the tangent plane there
    wavelength, amplitude, radius : float or None   scene units (None: object defaults;
                       radius defaults to 4 wavelengths)
    layer : CWFLayer or None   the layer that gets the source (None: the active one)

    Returns the new source's index."""
    from ..mesh import bridge
    s = storage.layer_of(obj, layer)   # the active layer (the first one is made on first use)
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    wavelength = s.wavelength if wavelength is None else float(wavelength)
    amplitude = s.amplitude if amplitude is None else float(amplitude)
    radius = 4.0 * wavelength if radius is None else float(radius)
    check_source_values(wavelength, amplitude, radius)
    tri, bary = snap_location(obj, mesh, location)
    p, d = _place(obj, tri, bary, direction, mesh)
    tri_poly = bridge.triangle_polygons(obj, mesh)
    src = s.sources.add()
    _write(src, tri, tri_poly[tri], bary, p, d, wavelength, amplitude, radius)
    src.name = f"Source {len(s.sources)}"
    s.active_source = len(s.sources) - 1
    return s.active_source


def set_source(obj, index, location=None, direction=None, wavelength=None, amplitude=None,
               radius=None, mesh=None, layer=None):
    """Change source ``index`` of ``layer`` (default the active one): any argument left None
    keeps its value."""
    from ..mesh import bridge
    s = storage.layer_of(obj, layer)
    check_index(s.sources, index, "source")
    src = s.sources[index]
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    check_source_values(wavelength, amplitude, radius)
    if location is None:
        tri, bary = src.triangle, np.array(src.barycentric)
        if not 0 <= tri < mesh.n_faces:
            tri, bary, _ = _arrows.closest_point(mesh.V, mesh.F, tuple(src.location))
    else:
        tri, bary = snap_location(obj, mesh, location)
    p, d = _place(obj, tri, bary, src.direction if direction is None else direction, mesh)
    _write(src, tri, bridge.triangle_polygons(obj, mesh)[tri], bary, p, d, wavelength,
           amplitude, radius)


def remove_source(obj, index, follow=True, mesh=None, layer=None):
    """Remove source ``index``; with ``follow`` the active keyframe, if a designed one, is
    re-designed from the remaining sources. All or nothing: the new design is computed and
    stored before the source goes, so an error leaves sources and keyframe as they were.

    Returns the re-designed keyframe's frame, or None (nothing re-designed: no active
    designed keyframe, or no source left, in which case the keyframe keeps its design)."""
    from ..mesh import bridge
    s = storage.layer_of(obj, layer)
    check_index(s.sources, index, "source")
    item = None
    if follow and len(s.sources) > 1 and 0 <= s.active_keyframe < len(s.keyframes) \
            and s.keyframes[s.active_keyframe].kind == 'DESIGNED':
        item = s.keyframes[s.active_keyframe]
        mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
        rest = [d for j, d in enumerate(core_sources(obj, mesh, s)) if j != index]
        cwf = design_from_sources(core.design, mesh, rest)
        storage.set_keyframe_arrays(obj, item, cwf, mesh=mesh)
    s.sources.remove(index)
    s.active_source = min(s.active_source, max(len(s.sources) - 1, 0))
    return None if item is None else item.frame


def sources_signature(obj):
    """Hashable summary of the object's sources (detects source edits made in the panel)."""
    return tuple((tuple(round(x, 7) for x in src.location), tuple(round(x, 7) for x in
                  src.direction), round(src.wavelength, 9), round(src.amplitude, 9),
                  round(src.radius, 9)) for src in obj.cwf.layer.sources)


def frequency_vector(src):
    """(3,) object-space frequency vector (2π/λ)·direction of a source item."""
    return _arrows.frequency_vector(tuple(src.direction), src.wavelength)


# ---------------------------------------------------------------- mouse rays (tool)
def hit_from_ray(obj, origin, direction, mesh=None, depsgraph=None):
    """Surface hit of an object-space ray: (triangle, bary (3,), point (3,), normal (3,)) or
    None when the ray misses. Casts onto the evaluated mesh when ``depsgraph`` is given."""
    V, F, _ = _geometry(obj, mesh, depsgraph)
    tri, _t, bary = _arrows.ray_cast(V, F, origin, direction)
    if tri < 0:
        return None
    return (tri, bary, _arrows.surface_point(V, F, tri, bary),
            _arrows.face_normals_of(V, F, [tri])[0])


def drag_from_ray(point, normal, origin, direction):
    """(direction (3,), wavelength) of the arrow from ``point`` to where the object-space
    mouse ray meets the tangent plane (``normal``)."""
    q = _arrows.ray_plane(origin, direction, point, normal)
    return _arrows.drag_to_arrow(point, normal, q)


def place_from_hit(obj, hit, drag_direction, wavelength, index=None, mesh=None):
    """Create (index None) or update a source from a tool hit and drag; returns the index."""
    from ..mesh import bridge
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    tri, bary, _p, _n = hit
    s = storage.layer_of(obj)        # the active layer (the first one is made on first use)
    if index is None:
        src = s.sources.add()
        src.name = f"Source {len(s.sources)}"
        src.amplitude, src.radius = s.amplitude, 4.0 * float(wavelength)
        index = len(s.sources) - 1
    src = s.sources[index]
    p, d = _place(obj, tri, bary, drag_direction, mesh)
    _write(src, tri, bridge.triangle_polygons(obj, mesh)[tri], bary, p, d, wavelength)
    s.active_source = index
    return index


class ArrowDrag:
    """State of the source tool between mouse press and release (no Blender events here).

    ``press(ray, picked)`` starts a drag: on the picked arrow (index ≥ 0; its point and
    surface stay) or at a new surface hit of the object-space ``ray = (origin, direction)``;
    ``move(ray)`` sets direction and wavelength from where the ray meets the tangent plane,
    creating the source on the first move; ``release()`` ends the drag. Returns of ``press``:
    False when the ray misses the surface (nothing happens)."""

    def __init__(self, obj, mesh=None, depsgraph=None):
        from ..mesh import bridge
        self.obj = obj
        self.mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
        self.depsgraph = depsgraph
        self.hit = self.index = None

    @property
    def active(self):
        return self.hit is not None

    def press(self, ray, picked=-1):
        if picked >= 0:
            src = self.obj.cwf.layer.sources[picked]
            tri, bary = src.triangle, np.array(src.barycentric)
            V, F = np.asarray(self.mesh.V), np.asarray(self.mesh.F)
            self.hit = (tri, bary, _arrows.surface_point(V, F, tri, bary),
                        _arrows.face_normals_of(V, F, [tri])[0])
            self.index = picked
            return True
        self.hit = hit_from_ray(self.obj, *ray, mesh=self.mesh, depsgraph=self.depsgraph)
        self.index = None
        return self.hit is not None

    def move(self, ray):
        """Update (or create) the dragged source; returns its index."""
        if self.hit is None:
            return None
        d, lam = drag_from_ray(self.hit[2], self.hit[3], *ray)
        self.index = place_from_hit(self.obj, self.hit, d, lam, self.index, mesh=self.mesh)
        return self.index

    def release(self):
        index, self.hit, self.index = self.index, None, None
        return index


def arrow_segments(obj):
    """World-space (base (k, 3), tip (k, 3)) of the active layer's arrows."""
    s = obj.cwf.layer
    k = len(s.sources)
    P = np.empty((k, 3))
    D = np.empty((k, 3))
    lam = np.empty(k)
    if k:
        s.sources.foreach_get("location", P.ravel())
        s.sources.foreach_get("direction", D.ravel())
        s.sources.foreach_get("wavelength", lam)
    T = P + lam[:, None] * D
    M = np.array(obj.matrix_world)
    return P @ M[:3, :3].T + M[:3, 3], T @ M[:3, :3].T + M[:3, 3]


def view_ray(region, rv3d, coord, obj):
    """Object-space (origin, direction) of the view ray through pixel ``coord``
    (from the view's perspective matrix: perspective and orthographic views alike)."""
    o, d = _arrows.unproject_ray(np.array(rv3d.perspective_matrix), region.width,
                                 region.height, coord)
    inv = np.linalg.inv(np.array(obj.matrix_world))
    return inv[:3, :3] @ o + inv[:3, 3], inv[:3, :3] @ d


def project_segments(region, rv3d, base, tip):
    """(k, 2) pixel coordinates of world points ``base`` and ``tip`` (NaN behind the view)."""
    P = np.array(rv3d.perspective_matrix)
    return (_arrows.project_points(P, region.width, region.height, base),
            _arrows.project_points(P, region.width, region.height, tip))


def pick(obj, region, rv3d, coord, radius=12.0):
    """Index of the arrow under the mouse (tip or shaft within ``radius`` px), or -1."""
    base, tip = arrow_segments(obj)
    b2, t2 = project_segments(region, rv3d, base, tip)
    return _arrows.pick_arrow(b2, t2, coord, radius)


# ---------------------------------------------------------------- design input
def core_sources(obj, mesh, layer=None):
    """The sources of ``layer`` (default the active one) as plain dicts for the design:
    triangle, bary, vertex (nearest corner), point (3,), vector (3,) frequency vector,
    amplitude, radius (scene units)."""
    out = []
    for i, src in enumerate(storage.layer_of(obj, layer).sources):
        tri, bary = src.triangle, np.array(src.barycentric)
        if not 0 <= tri < mesh.n_faces:
            tri, bary, _ = _arrows.closest_point(mesh.V, mesh.F, tuple(src.location))
        try:
            check_source_values(src.wavelength, src.amplitude, src.radius)
            v = frequency_vector(src)
        except core.CWFError as err:
            raise core.CWFError(f"source '{src.name}' ({i}): {err}") from None
        out.append(dict(triangle=int(tri), bary=bary,
                        vertex=_arrows.nearest_vertex(mesh.F, tri, bary),
                        point=_arrows.surface_point(mesh.V, mesh.F, tri, bary),
                        vector=v, amplitude=float(src.amplitude), radius=float(src.radius)))
    return out


def design_from_sources(design, mesh, sources):
    """``core.cwf.CWF`` from ``core.design`` for the dicts of :func:`core_sources`.

    A source's radius is its geodesic ``distance`` (scene units): inside 0.8 × radius the
    amplitude is at least half the requested one, in the core of the region within a few
    per cent of it (``core.design.Source``).

    The ``core.design.Designer`` (vector heat + stripe solvers) is cached per mesh."""
    from ..bake import cache
    src = [design.Source(wavelength=_arrows.wavelength_of(d["vector"]),
                         amplitude=d["amplitude"], distance=float(d["radius"]),
                         face=d["triangle"], bary=tuple(float(b) for b in d["bary"]),
                         direction=tuple(float(x) for x in d["vector"]))
           for d in sources]
    key = (mesh.fingerprint, 0, ("designer", cache.positions_digest(mesh.V)))
    return cache.get(key, lambda: design.Designer(mesh)).design(src)
