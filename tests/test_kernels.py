import numpy as np
import pytest
from scipy import integrate

from porosph.sph.kernels import CUBIC_SPLINE, WENDLAND_C2, grad_factor, w


@pytest.mark.parametrize("kind", [CUBIC_SPLINE, WENDLAND_C2])
def test_normalised_and_gradient_consistent(kind):
    h = 0.7
    norm, _ = integrate.quad(lambda r: 4 * np.pi * r * r * w(r, h, kind), 0, 2 * h)
    assert norm == pytest.approx(1.0, rel=1e-8)
    for r in np.linspace(0.01, 1.99, 37) * h:
        e = 1e-6 * h
        dwdr = (w(r + e, h, kind) - w(r - e, h, kind)) / (2 * e)
        assert grad_factor(r, h, kind) * r == pytest.approx(dwdr, rel=1e-5, abs=1e-8)
    assert w(2 * h, h, kind) == 0.0 and grad_factor(2.0 * h, h, kind) == 0.0
    assert np.isfinite(grad_factor(0.0, h, kind))
