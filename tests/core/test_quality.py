"""Quality figures of a bake (core.quality): amplitude/wavelength, per-frame jump and its
frame, flips fixed and left, limited regions; the report is frozen and prints one line."""
import dataclasses

import numpy as np
import pytest

from core.foldover import LimitInfo
from core.mesh import TriMesh
from core.quality import QualityMeter, QualityReport, amplitude_wavelength_ratio
from tests.core.fixtures import flat_grid


def test_amplitude_wavelength_of_a_plane_wave_along_edges():
    V, F = flat_grid(20)
    mesh = TriMesh(V, F)
    lam, a = 0.2, 0.01
    omega = mesh.d0 @ (V[:, 0] * 2 * np.pi / lam)
    r = amplitude_wavelength_ratio(mesh.E, mesh.edge_lengths, omega, np.full(V.shape[0], a))
    assert r == pytest.approx(a / lam, rel=1e-12)        # the edges along x see the wave
    assert amplitude_wavelength_ratio(mesh.E, mesh.edge_lengths, omega,
                                      np.full(V.shape[0], a), scale=2.0) == \
        pytest.approx(2 * a / lam, rel=1e-12)
    assert amplitude_wavelength_ratio(mesh.E, mesh.edge_lengths, omega * 0, V[:, 0]) == 0.0


def test_meter_finds_the_largest_jump_and_its_frame():
    n = 50
    N = np.tile([0.0, 0.0, 1.0], (n, 1))
    m = QualityMeter()
    heights = [np.full(n, 0.01 * i) for i in range(6)]
    heights[4] = heights[4].copy()
    heights[4][7] = 0.5                                  # a one-frame spike at frame 14
    for i, h in enumerate(heights):
        m.add(10 + i, h[:, None] * N, ratio=0.01 * i,
              info=LimitInfo(3, 1, 20, 2, 0.5, 2) if i == 2 else None)
    r = m.report()
    assert r.frames == 6 and r.jump_frame == 14
    assert r.max_displacement == pytest.approx(0.5)
    assert r.jump == pytest.approx((0.5 - 0.03) / 0.5, rel=1e-6)
    assert r.amplitude_wavelength == pytest.approx(0.05)
    assert (r.flipped, r.fixed, r.limited_regions, r.limited_vertices) == (1, 2, 2, 20)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.jump = 0
    line = r.line()
    assert "\n" not in line and "frame 14" in line and "flipped triangles 1" in line


def test_a_still_bake_has_no_jump():
    m = QualityMeter()
    D = np.random.default_rng(1).normal(size=(30, 3))
    for f in range(4):
        m.add(f, D)
    r = m.report()
    assert r.jump == 0.0 and r.jump_frame is None
    assert QualityReport().line().startswith("amplitude/wavelength 0.000")


def test_heights_are_measured_along_the_normal_so_a_turning_base_is_no_jump():
    rng = np.random.default_rng(2)
    n = 40
    h = rng.uniform(0.01, 0.02, size=n)
    turning, along = QualityMeter(), QualityMeter()
    for f in range(5):
        t = 0.3 * f                                      # the base turns 0.3 rad per frame
        N = np.tile([np.sin(t), 0.0, np.cos(t)], (n, 1))
        turning.add(f, h[:, None] * N)
        along.add(f, h)
    assert turning.report().jump > 0.25                  # the vectors h·N change
    assert along.report().jump == 0.0                    # the heights do not
    assert along.report().max_displacement == pytest.approx(h.max(), rel=1e-6)
