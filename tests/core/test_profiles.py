"""Wrinkle profiles (core/profiles.py) and the profiled displacement (issue 14 §1)."""
import numpy as np
import pytest

from core.errors import CWFError
from core.io import read_omega, read_zvals
from core.mesh import TriMesh
from core.profiles import (Profile, as_profile, resolution_warning,
                           vertices_per_wavelength)
from core.subdivision import Upsampler
from tests.core.fixtures import BUNNY, bunny, flat_grid

SHARP = ("FOLD", "CREASE", "RIDGE")
PHI = (np.arange(100_000) + 0.5) * (2 * np.pi / 100_000)      # midpoints of one period


def _all_profiles():
    rng = np.random.default_rng(3)
    yield Profile("SINE")
    for name in SHARP:
        for k in (0.25, 0.6, 1.0):
            yield Profile(name, k)
    yield Profile.custom(rng.uniform(-1, 1, 64))


PROFILES = list(_all_profiles())
IDS = [repr(p) for p in PROFILES]


@pytest.fixture(scope="module")
def plane_wave():
    V, F = flat_grid(12, size=1.0, jitter=0.3, seed=1)
    m = TriMesh(V, F)
    k = np.array([9.0, -5.0, 0.0])
    om = (V[m.E[:, 1]] - V[m.E[:, 0]]) @ k
    up = Upsampler(m, 2)
    return up, up(om, None, 0.6 * np.exp(1j * (V @ k))), k


@pytest.mark.parametrize("profile", PROFILES, ids=IDS)
def test_plane_wave_height_is_s_a_P_of_phase(plane_wave, profile):
    up, res, k = plane_wave
    s = 1.7
    Y = res.wrinkled(s, profile)
    h = np.einsum("ij,ij->i", Y - res.V, res.N)        # height along the unit normal
    want = s * 0.6 * profile(res.V @ k)
    assert np.abs(h - want).max() < 1e-9
    assert np.abs(Y - res.V - h[:, None] * res.N).max() < 1e-15   # purely normal


def test_sine_is_todays_output_bit_for_bit(plane_wave):
    _, res, _ = plane_wave
    today = res.V + (2.5 * res.z.real)[:, None] * res.N
    for p in (None, "SINE", "sine", Profile("SINE", 0.3), Profile("FOLD", 0.0),
              Profile("RIDGE", 0), Profile("CREASE", 0.0)):
        np.testing.assert_array_equal(res.wrinkled(2.5, p), today)
    np.testing.assert_array_equal(res.wrinkled(2.5), today)
    assert not np.array_equal(res.wrinkled(2.5, "FOLD"), today)


def test_sine_bit_for_bit_on_bunny():
    m = TriMesh(*bunny())
    omega = read_omega(BUNNY / "omega.txt")
    z = read_zvals(BUNNY / "zvals.txt")
    r = Upsampler(m, 1)(omega, None, z)
    np.testing.assert_array_equal(r.wrinkled(1.0, "SINE"), r.V + r.z.real[:, None] * r.N)
    np.testing.assert_array_equal(Profile("FOLD", 0.0).height(r.z), r.z.real)


@pytest.mark.parametrize("profile", PROFILES, ids=IDS)
def test_height_is_a_times_P_and_zero_at_a_zero(profile):
    rng = np.random.default_rng(0)
    a = rng.uniform(0, 2, 5000)
    phi = rng.uniform(-20, 20, 5000)
    a[:7] = 0.0
    z = a * np.exp(1j * phi)
    z[:7] = 0.0
    h = profile.height(z)
    assert np.abs(h - a * profile(phi)).max() < 1e-12
    assert np.all(h[:7] == 0.0) and np.all(np.isfinite(h))
    # crest / valley exactly on the real axis (no cancellation in the half-angle forms)
    assert np.abs(profile.height(np.array([2.0 + 0j, -2.0 + 0j]))
                  - 2.0 * profile(np.array([0.0, np.pi]))).max() < 1e-15


@pytest.mark.parametrize("profile", PROFILES, ids=IDS)
def test_periodic_and_bounded(profile):
    P = profile(PHI)
    for shift in (2 * np.pi, -6 * np.pi, 40 * np.pi):
        assert np.abs(profile(PHI + shift) - P).max() < 1e-11
    assert np.all(np.abs(profile(np.linspace(-7, 7, 20001))) <= 1.0)


@pytest.mark.parametrize("name", SHARP)
@pytest.mark.parametrize("k", [0.1, 0.5, 1.0])
def test_presets_zero_mean_unit_peak_and_features(name, k):
    p = Profile(name, k)
    P = p(PHI)
    assert abs(P.mean()) < 1e-9                        # midpoint rule on 1e5 points
    crest, valley = p(np.array([0.0, np.pi]))
    assert crest > 0 > valley
    # peak |P| = 1: at the crest (FOLD, RIDGE) or at the valley (CREASE)
    if name == "CREASE":
        assert valley == pytest.approx(-1.0, abs=1e-15) and P.max() < 1.0
    else:
        assert crest == pytest.approx(1.0, abs=1e-15) and P.min() > -1.0
    # FOLD: more than half the period below zero (wide valleys); CREASE the mirror
    frac_up = (P > 0).mean()
    assert (frac_up < 0.5) if name != "CREASE" else (frac_up > 0.5)
    # CREASE is RIDGE mirrored: P_crease(φ) = −P_ridge(φ + π)
    if name == "CREASE":
        np.testing.assert_allclose(P, -Profile("RIDGE", k)(PHI + np.pi), atol=1e-12)


def test_sharp_feature_is_a_corner_at_sharpness_one_and_smooth_elsewhere():
    h = 1e-6
    for name, at in (("FOLD", 0.0), ("RIDGE", 0.0), ("CREASE", np.pi)):
        p1, p5 = Profile(name, 1.0), Profile(name, 0.5)
        left = (p1(at) - p1(at - h)) / h
        right = (p1(at + h) - p1(at)) / h
        assert abs(left - right) > 0.5                        # slope jumps: a corner
        l5 = (p5(at) - p5(at - h)) / h
        r5 = (p5(at + h) - p5(at)) / h
        assert abs(l5 - r5) < 0.05                            # C¹ for k < 1
        # away from the feature: central second differences stay bounded
        x = np.linspace(at + 0.3, at + 2 * np.pi - 0.3, 2001)
        d2 = np.diff(p1(x), 2) / (x[1] - x[0]) ** 2
        assert np.abs(d2).max() < 50


@pytest.mark.parametrize("name", SHARP)
def test_continuous_in_sharpness_and_zero_is_sine(name):
    np.testing.assert_array_equal(Profile(name, 0.0)(PHI), np.cos(PHI))
    for k in (1e-4, 1e-6):
        assert np.abs(Profile(name, k)(PHI) - np.cos(PHI)).max() < 10 * k
    ks = np.linspace(0, 1, 41)
    Ps = np.array([Profile(name, k)(PHI[::50]) for k in ks])
    jumps = np.abs(np.diff(Ps, axis=0)).max(axis=1)
    assert jumps.max() < 0.05                                  # 1/40 steps move P < 0.05
    for k in (0.3, 0.7):                                       # Lipschitz-like at a point
        d = np.abs(Profile(name, k + 1e-5)(PHI) - Profile(name, k)(PHI)).max()
        assert d < 1e-4


def test_custom_round_trip_and_no_overshoot():
    rng = np.random.default_rng(7)
    y = rng.uniform(-0.8, 0.9, 64)
    p = Profile.custom(y)
    n = y.size
    phij = 2 * np.pi * np.arange(n) / n
    np.testing.assert_allclose(p(phij), y, atol=1e-14, rtol=0)
    np.testing.assert_allclose(p(phij + 2 * np.pi), y, atol=1e-13, rtol=0)
    P = p(PHI)
    assert P.min() >= y.min() - 1e-15 and P.max() <= y.max() + 1e-15
    # C¹: one-sided slopes agree at the knots
    h = 1e-7
    sl = (p(phij) - p(phij - h)) / h
    sr = (p(phij + h) - p(phij)) / h
    assert np.abs(sl - sr).max() < 1e-4 * n
    # samples of the cosine give the cosine to the cubic Hermite accuracy
    c = Profile.custom(np.cos(phij))
    assert np.abs(c(PHI) - np.cos(PHI)).max() < 2e-3
    # a stored copy: editing the input does not change the profile
    y[0] = 0.0
    assert p.samples[0] != 0.0 and not p.samples.flags.writeable


def test_as_profile_and_equality():
    assert as_profile(None) == Profile("SINE")
    assert as_profile("fold") == Profile("FOLD", 1.0)
    assert Profile("FOLD", 0) == Profile("SINE")
    assert Profile("FOLD", 0.5) != Profile("RIDGE", 0.5)
    assert len({Profile("RIDGE", 0.5), Profile("RIDGE", 0.5), Profile("SINE")}) == 2
    p = Profile("CREASE", 0.4)
    assert as_profile(p) is p


# ------------------------------------------------------------------ resolution
def test_vertices_per_wavelength_regular_grid_exact():
    n = 16
    V, F = flat_grid(n, size=1.0)
    m = TriMesh(V, F)
    h = 1.0 / n
    for lam_h in (8.0, 5.0, 3.0):
        v = np.array([2 * np.pi / (lam_h * h), 0.0, 0.0])   # wave along x, λ = lam_h · h
        om = (V[m.E[:, 1]] - V[m.E[:, 0]]) @ v
        q = vertices_per_wavelength(m.E, om, m.n_vertices)
        np.testing.assert_allclose(q, lam_h, rtol=1e-12)
    q = vertices_per_wavelength(m.E, np.zeros(m.E.shape[0]), m.n_vertices)
    assert np.all(np.isinf(q))


def test_vertices_per_wavelength_on_fine_mesh_and_warning(plane_wave):
    up, res, k = plane_wave
    q = vertices_per_wavelength(res.E, res.omega, res.V.shape[0])
    lam = 2 * np.pi / np.linalg.norm(k)
    # the estimate is between λ/ℓ_max and λ/ℓ_min of the incident edges (edge most aligned)
    L = np.linalg.norm(res.V[res.E[:, 1]] - res.V[res.E[:, 0]], axis=1)
    lmax = np.zeros(res.V.shape[0])
    np.maximum.at(lmax, res.E.ravel(), np.repeat(L, 2))
    assert np.all(q >= lam / lmax * (1 - 1e-9))
    assert resolution_warning("SINE", q) is None
    msg = resolution_warning(Profile("FOLD", 0.8), q, minimum=1e3)
    assert msg.startswith("Fold profile under-resolved:") and "< 1000" in msg
    assert resolution_warning("FOLD", q, minimum=0.5) is None
    amp = np.zeros_like(q)
    assert resolution_warning("FOLD", q, amp=amp, minimum=1e3) is None   # nothing wrinkled


# ------------------------------------------------------------------ errors
def test_error_messages(plane_wave):
    _, res, _ = plane_wave
    with pytest.raises(CWFError, match=r"^profile: expected one of SINE, FOLD, CREASE, RIDGE, "
                                       r"CUSTOM, got 'WAVY'$"):
        Profile("WAVY")
    with pytest.raises(CWFError, match=r"^profile: expected one of .*, got 3$"):
        Profile(3)
    for bad in (1.5, -0.1, float("nan"), True, "1"):
        with pytest.raises(CWFError, match=r"^sharpness: expected a number in \[0, 1\], got "):
            Profile("FOLD", bad)
    with pytest.raises(CWFError, match=r"^samples: required for the CUSTOM profile, got None$"):
        Profile("CUSTOM")
    with pytest.raises(CWFError, match=r"^samples: only used by the CUSTOM profile, "
                                       r"got samples for FOLD$"):
        Profile("FOLD", samples=[0, 1, 0, -1])
    with pytest.raises(CWFError, match=r"^samples: expected a 1-D array of at least 4 values, "
                                       r"got shape \(3,\)$"):
        Profile.custom([0, 1, 0])
    with pytest.raises(CWFError, match=r"got shape \(2, 4\)$"):
        Profile.custom(np.zeros((2, 4)))
    with pytest.raises(CWFError, match=r"^samples: expected values in \[-1, 1\], got 1.5 at "
                                       r"index 2$"):
        Profile.custom([0, 0.5, 1.5, 2.0, 0])
    with pytest.raises(CWFError, match=r"^samples: non-finite value nan at index 1$"):
        Profile.custom([0, np.nan, 0, 0])
    with pytest.raises(CWFError, match=r"^samples: expected an array of numbers, got list$"):
        Profile.custom(["a", "b", "c", "d"])
    with pytest.raises(CWFError, match=r"^profile: expected a Profile, a preset name or None, "
                                       r"got float$"):
        res.wrinkled(1.0, 0.5)
    with pytest.raises(CWFError, match=r"^omega: expected shape \(4,\), got \(3,\)$"):
        vertices_per_wavelength(np.array([[0, 1], [1, 2], [0, 2], [2, 3]]), np.zeros(3), 4)
    with pytest.raises(CWFError, match=r"^E: index out of range for 3 vertices \(edge 1\)$"):
        vertices_per_wavelength(np.array([[0, 1], [1, 3]]), np.zeros(2), 3)
    with pytest.raises(CWFError, match=r"^amp: expected shape \(5,\), got \(4,\)$"):
        resolution_warning("FOLD", np.ones(5), amp=np.ones(4))
