"""Islands without a source are untouched, and a thin n-gon shape keeps the amplitude it
asks for: a multi-island mesh of one letter-like n-gon, a quad grid and a cube."""
import numpy as np
import pytest

from core.design import Designer, Source
from core.mesh import TriMesh
from core.polygons import polygons_from_lists, triangulate
from core.profiles import PRESETS, Profile
from core.subdivision import Upsampler


def _islands():
    """A C-shaped band as ONE 48-gon (ear-clipped: long thin triangles, no inner vertex,
    like a text letter converted to mesh), a 6 × 6 quad grid and a cube, not connected."""
    V, polys = island_polygons()
    F, _ = triangulate(V, *polygons_from_lists(polys))
    return TriMesh(V, F)


def island_polygons():
    """(V (n, 3), list of polygons) of :func:`_islands` before triangulation."""
    k = 24
    t = np.linspace(0.3 * np.pi, 1.7 * np.pi, k)
    outer = np.c_[0.5 * np.cos(t), 0.5 * np.sin(t), 0 * t]
    inner = np.c_[0.38 * np.cos(t[::-1]), 0.38 * np.sin(t[::-1]), 0 * t]
    V = list(outer) + list(inner)
    polys = [list(range(2 * k))]
    n, base = 6, len(V)
    for y in np.linspace(0, 0.6, n + 1):
        for x in np.linspace(0, 0.6, n + 1):
            V.append([1.0 + x, y, 0.0])
    for j in range(n):
        for i in range(n):
            a = base + j * (n + 1) + i
            polys.append([a, a + 1, a + n + 2, a + n + 1])
    base = len(V)
    cube = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1],
                     [1, 1, 1], [0, 1, 1]]) * 0.3 + [0, -1.2, 0]
    V += list(cube)
    for q in [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6],
              [3, 0, 4, 7]]:
        polys.append([base + i for i in q])
    return np.array(V, dtype=np.float64), polys


@pytest.fixture(scope="module")
def islands():
    mesh = _islands()
    return mesh, Designer(mesh)


def _source(wavelength, direction=(0.0, 1.0, 0.0), radius=0.6):
    return Source(wavelength=wavelength, amplitude=0.012, distance=radius, vertex=5,
                  direction=direction)


def test_islands_without_a_source_get_exactly_zero(islands):
    mesh, d = islands
    assert mesh.n_components == 3
    # the source's radius reaches past the other islands in scene units
    cwf = d.design([_source(0.1, radius=3.0)])
    off = mesh.components != mesh.components[5]
    assert np.all(cwf.amp[off] == 0.0) and np.all(cwf.z[off] == 0.0)
    assert np.all(cwf.omega[off[mesh.E].all(1)] == 0.0)
    assert cwf.amp[~off].min() > 0.0
    for levels in (1, 2):
        up = Upsampler(mesh, levels)
        r = up(cwf.omega, None, cwf.amp * cwf.z)
        fine_off = np.ones(r.z.size, dtype=bool)
        fine_off[np.asarray(up.F)[np.any(np.abs(r.z)[np.asarray(up.F)] > 0, 1)].ravel()] = False
        on = np.abs(r.z) > 0
        assert on.any()
        for preset in PRESETS:
            prof = Profile.custom(np.cos(np.linspace(0, 6.283, 16, endpoint=False)) * 0.5
                                  + 0.5) if preset == "CUSTOM" else Profile(preset, 1.0)
            h = prof.height(r.z)
            assert np.all(h[~on] == 0.0), (levels, preset)     # no P(0) offset anywhere


@pytest.mark.parametrize("wavelength,direction", [(0.1, (0, 1, 0)), (0.05, (1, 0, 0)),
                                                  (0.03, (1, 0, 0))])
def test_a_thin_ngon_keeps_half_the_amplitude_inside_0_8_radius(islands, wavelength,
                                                                direction):
    mesh, d = islands
    R = 0.6
    cwf = d.design([_source(wavelength, direction, R)])
    dist = d._distance_solver().compute_distance(5)
    inner = (mesh.components == mesh.components[5]) & (dist <= 0.8 * R)
    assert inner.sum() > 20
    # docs/authoring.md: at least half the requested amplitude inside 0.8 R
    assert cwf.amp[inner].min() >= 0.5 * 0.012
    assert np.median(cwf.amp[inner]) >= 0.6 * 0.012
