"""The rate limit in time of generated amplitudes (core.temporal_filter)."""
import numpy as np
import pytest

from core.errors import CWFError
from core.temporal_filter import rate_limit_amplitude


def test_rate_limit_is_the_largest_lipschitz_envelope_below():
    rng = np.random.default_rng(1)
    fr = np.cumsum(rng.integers(1, 4, size=12))
    a = rng.uniform(0, 1, size=(12, 50)) * (rng.uniform(size=(12, 50)) > 0.3)
    r = 0.2
    out = rate_limit_amplitude(fr, a, r)
    A = a.max()
    assert np.all(out <= a + 1e-15)
    dt = np.abs(fr[:, None] - fr[None, :])
    for v in range(a.shape[1]):
        d = np.abs(out[:, v, None] - out[None, :, v])
        assert np.all(d <= r * A * dt + 1e-12)
        # the largest such function: min_j (a_j + r A |f_k − f_j|)
        env = np.min(a[None, :, v] + r * A * dt, axis=1)
        np.testing.assert_allclose(out[:, v], env, atol=1e-12)
    assert np.all(out[a > 0] > 0)
    np.testing.assert_array_equal(rate_limit_amplitude(fr, a, 0.0), a)
    with pytest.raises(CWFError, match="rate"):
        rate_limit_amplitude(fr, a, -1.0)


def test_rate_limit_bounds_the_change_of_the_full_field():
    rng = np.random.default_rng(2)
    K, n = 9, 200
    fr = np.cumsum(rng.integers(1, 3, size=K))
    a = rng.uniform(0, 1, size=(K, n))
    z = np.exp(1j * rng.uniform(-np.pi, np.pi, size=(K, n)))
    r = 0.25
    out = rate_limit_amplitude(fr, a, r, z=z, sweeps=50)
    A = a.max()
    assert np.all(out <= a + 1e-15) and np.all(out >= 0)
    step = np.abs(np.diff(out * z, axis=0))
    assert np.all(step <= r * A * np.diff(fr)[:, None] * (1 + 1e-9))
    # crests half a period apart in two frames in a row: both fade to meet the bound
    two = rate_limit_amplitude([1, 2], np.ones((2, 1)), r, z=np.array([[1.0], [-1.0]]))
    assert two.sum() == pytest.approx(r, rel=1e-9)
    # the same phase: only the amplitude is limited, nothing where it already fits
    same = rate_limit_amplitude([1, 2], np.array([[1.0], [0.9]]), r, z=np.ones((2, 1)))
    np.testing.assert_array_equal(same, [[1.0], [0.9]])


def test_fixed_rows_are_kept_and_each_stretch_between_them_is_limited_on_its_own():
    rng = np.random.default_rng(3)
    K, n, r = 21, 120, 0.3
    fr = np.arange(1, K + 1)
    fixed = np.zeros(K, bool)
    fixed[[0, 10, 20]] = True                        # keyframes at frames 1, 11, 21
    # crests drift slowly and jump by up to 2 rad in the middle of each segment (frames
    # 6→7 and 16→17): a space-time solve's mid-segment slide
    steps = rng.uniform(-0.02, 0.02, size=(K, n))
    steps[[6, 16]] = rng.uniform(-2.0, 2.0, size=(2, n))
    z = np.exp(1j * np.cumsum(steps, axis=0))
    a = rng.uniform(0.6, 1.0, size=(K, n))
    a[fixed] = 0.8
    out = rate_limit_amplitude(fr, a, r, scale=1.0, z=z, fixed=fixed, sweeps=60)
    np.testing.assert_array_equal(out[fixed], a[fixed])
    assert np.all(out <= a + 1e-15) and np.all(out >= 0)
    step = np.abs(np.diff(out * z, axis=0))
    assert np.all(step <= r * (1 + 1e-9))            # every frame step, keyframes included
    assert np.abs(np.diff(a * z, axis=0)).max() > 2 * r          # (it was not met before)
    # a stretch depends only on its own rows: a different second stretch leaves the first
    b = a.copy()
    b[11:20] *= 0.3
    other = rate_limit_amplitude(fr, b, r, scale=1.0, z=z, fixed=fixed, sweeps=60)
    np.testing.assert_array_equal(other[:11], out[:11])
    with pytest.raises(CWFError, match="fixed"):
        rate_limit_amplitude(fr, a, r, z=z, fixed=fixed[:-1])


def test_generated_keyframes_fade_in_a_sudden_patch():
    from core.deformation import keyframes_from_deformation
    from .fixtures import flat_grid
    V0, F = flat_grid(10, size=2.0, jitter=0.2, seed=1)
    frames = np.arange(1, 9)
    pos = [V0 if f < 5 else V0 * [0.85, 1.0, 1.0] for f in frames]     # contact at frame 5
    free = keyframes_from_deformation(V0, F, frames, pos, 0.25, amplitude_rate=0)
    kfs = keyframes_from_deformation(V0, F, frames, pos, 0.25)
    A = max(k.amp.max() for k in free)
    assert free[4].amp.max() == pytest.approx(A)                # a pop without the limit
    full = np.array([k.amp * k.z for k in kfs])
    assert np.abs(np.diff(full, axis=0)).max() <= 0.3 * A * (1 + 1e-9)
    assert kfs[-1].amp.max() == pytest.approx(A)                 # it reaches full amplitude
    assert all(np.array_equal(k.omega, f.omega) for k, f in zip(kfs, free))
    with pytest.raises(CWFError, match="amplitude_rate"):
        keyframes_from_deformation(V0, F, frames, pos, 0.25, amplitude_rate=-1)
