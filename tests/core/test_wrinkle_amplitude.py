"""core.wrinkle_amplitude: arc length of a sinusoid and the length-preserving amplitude."""
import numpy as np
import pytest

from core.errors import CWFError
from core.wrinkle_amplitude import (length_preserving_amplitude, sinusoid_length_ratio,
                                    wrinkle_amplitude)


def _arc_ratio(a, lam, n=8192):
    """Arc length / λ of one period of a·sin(2πx/λ): the periodic trapezoid rule, which
    converges geometrically for this analytic integrand (independent of the elliptic path)."""
    x = np.arange(n) * lam / n
    return float(np.mean(np.sqrt(1 + (2 * np.pi * a / lam) ** 2
                                 * np.cos(2 * np.pi * x / lam) ** 2)))


def test_length_ratio_matches_quadrature_and_series():
    assert sinusoid_length_ratio(0.0) == 1.0
    for q in (1e-3, 0.3, 1.0, 4.0, 20.0):
        assert sinusoid_length_ratio(q) == pytest.approx(_arc_ratio(q / (2 * np.pi), 1.0),
                                                         rel=1e-12)
    q = 1e-2
    assert sinusoid_length_ratio(q) - 1 == pytest.approx(q * q / 4 - 3 * q ** 4 / 64, rel=1e-6)


@pytest.mark.parametrize("s", [1 - 1e-8, 1 - 1e-6, 0.99, 0.9, 0.7, 0.3, 0.05])
def test_amplitude_preserves_length(s):
    lam = 0.37
    a = length_preserving_amplitude(np.array([s]), lam)[0]
    assert _arc_ratio(a, lam) * s == pytest.approx(1.0, abs=1e-12)


def test_first_order_limit_and_scaling():
    s = np.array([0.999, 0.9])
    a = length_preserving_amplitude(s, 1.0)
    first = np.sqrt(1 / s - 1) / np.pi                         # (πa/λ)² ≈ 1/s − 1
    assert abs(a[0] / first[0] - 1) < 1e-3                      # O(1 − s) relative
    assert 0.03 < a[1] / first[1] - 1 < 0.05                    # 4 % at 10 % compression
    np.testing.assert_allclose(length_preserving_amplitude(s, 2.5), 2.5 * a, rtol=1e-15)


def test_critical_strain_and_no_compression():
    s = np.array([1.2, 1.0, 0.9995, 0.8])
    a = length_preserving_amplitude(s, 1.0, critical_strain=1e-3)
    assert a[0] == a[1] == a[2] == 0.0
    assert _arc_ratio(a[3], 1.0) == pytest.approx((1 - 1e-3) / 0.8, rel=1e-12)


def test_errors():
    with pytest.raises(CWFError, match=r"stretch: expected finite values > 0, got 0.0 at index 1"):
        length_preserving_amplitude([0.5, 0.0], 1.0)
    with pytest.raises(CWFError, match=r"critical_strain: expected a number in \[0, 1\), got 1.0"):
        length_preserving_amplitude([0.5], 1.0, critical_strain=1.0)


def test_wrinkle_amplitude_modes():
    s = np.array([1.1, 0.9995, 0.9985, 0.95, 0.5])
    np.testing.assert_allclose(wrinkle_amplitude(s, 0.3, "constant", 0.02, 1e-3),
                               [0, 0, 0.01, 0.02, 0.02], atol=1e-15)
    np.testing.assert_array_equal(wrinkle_amplitude(s, 0.3, "constant", 0.02), [0, .02, .02, .02, .02])
    a = wrinkle_amplitude(s, 0.3, "length")
    np.testing.assert_array_equal(a, length_preserving_amplitude(s, 0.3))
    np.testing.assert_array_equal(wrinkle_amplitude(s, 0.3, "length", 0.05), np.minimum(a, 0.05))
    with pytest.raises(CWFError, match="amplitude_mode: expected one of length, constant, got 'x'"):
        wrinkle_amplitude(s, 0.3, "x")
    with pytest.raises(CWFError, match="amplitude: expected a number >= 0, got -1"):
        wrinkle_amplitude(s, 0.3, "constant", -1)


def test_newton_converges_just_past_the_critical_strain():
    """Just past s = 1 − ε_c, g' ≈ q/2 is small and the Newton step stalls at the round-off
    floor of g (s = 0.998862201036907 with ε_c = 1e-3 once raised SolverError)."""
    s = np.r_[0.998862201036907, np.random.default_rng(3).uniform(0.99, 0.999, 20000)]
    a = length_preserving_amplitude(s, 0.2, 1e-3)
    q = 2 * np.pi * a / 0.2
    target = (1 - 1e-3) / s
    np.testing.assert_allclose(sinusoid_length_ratio(q), target, rtol=1e-14)
