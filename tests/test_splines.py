"""The rail schedules' B-splines (prrr.core.splines) against SciPy's BSpline and against their own claims.

- the sample matrices (values, rates, accelerations) against ``scipy.interpolate.BSpline`` and its
  derivatives, cubic and quintic, free ends and at rest, on non-uniform sample times;
- at rest: ρ̇ = ρ̈ = 0 at both ends; the hulls bound ρ̇ and ρ̈ on a fine grid between the samples;
- the fit reproduces a schedule that lies in the spline space, and keeps the box.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import BSpline

from prrr.core.splines import bspline_basis, fit_coefficients, spline_basis


def _times(rng, n=40, duration=0.25):
    return np.sort(np.concatenate([[0.0, duration], rng.uniform(0.0, duration, n - 2)]))


@pytest.mark.parametrize("degree", [3, 5])
@pytest.mark.parametrize("rest", [False, True])
def test_basis_is_scipys_bspline(degree, rest, rng):
    times = _times(rng)
    basis = spline_basis(times, 11, degree, rest)
    z = rng.normal(0.0, 1.0, (basis.size, 2))
    ref = BSpline(basis.knots, basis.tie @ z, degree)
    for mat, der in ((basis.value, 0), (basis.rate, 1), (basis.accel, 2)):
        want = ref(times, der)
        np.testing.assert_allclose(mat @ z, want, rtol=0, atol=1e-12 * np.max(np.abs(want)))
    # Partition of unity on the whole interval, the right end included.
    np.testing.assert_allclose(bspline_basis(basis.knots, degree, times).sum(axis=1), 1.0, rtol=0, atol=1e-14)


def test_at_rest_ends_and_hulls_bound_the_rates_everywhere(rng):
    times = _times(rng)
    basis = spline_basis(times, 12, 3, rest=True)
    z = rng.uniform(0.05, 0.10, (basis.size, 3))
    assert np.all(basis.rate[[0, -1]] @ z == 0.0) and np.all(np.abs(basis.accel[[0, -1]] @ z) < 1e-9)
    fine = np.linspace(times[0], times[-1], 5001)
    spline = BSpline(basis.knots, basis.tie @ z, 3)
    for der, hull in ((1, basis.rate_hull), (2, basis.accel_hull)):
        h = hull @ z
        got = spline(fine, der)
        assert np.all(got <= h.max(axis=0) + 1e-9) and np.all(got >= h.min(axis=0) - 1e-9)
        # and the hull is not loose by orders of magnitude
        assert np.max(np.abs(h)) < 3.0 * np.max(np.abs(got))
    values = spline(fine)
    assert np.all(values >= z.min() - 1e-12) and np.all(values <= z.max() + 1e-12)


def test_fit_reproduces_a_spline_and_keeps_the_box(rng):
    times = _times(rng, 60)
    basis = spline_basis(times, 9, 3, rest=True)
    z = rng.uniform(0.06, 0.09, (basis.size, 2))
    np.testing.assert_allclose(fit_coefficients(basis, basis.value @ z, 0.05, 0.10), z, rtol=0, atol=1e-12)
    jumpy = rng.choice([0.0, 0.2], size=(times.size, 2))  # far outside [0.05, 0.10]
    fitted = fit_coefficients(basis, jumpy, np.array([0.05, 0.05]), np.array([0.10, 0.10]))
    assert np.all((fitted >= 0.05) & (fitted <= 0.10))


def test_bad_arguments_are_programming_errors():
    with pytest.raises(ValueError, match="increasing"):
        spline_basis(np.array([0.0, 0.1, 0.1]), 8)
    with pytest.raises(ValueError, match="degree"):
        spline_basis(np.linspace(0, 1, 5), 8, degree=2)
    with pytest.raises(ValueError, match="coefficients"):
        spline_basis(np.linspace(0, 1, 5), 5, rest=True)
