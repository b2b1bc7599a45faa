"""NumericalSettings.pack_float32: the packed rows the pair passes gather stored in float32
(a speed candidate), against the frozen float64 storage."""
import numpy as np
import pytest

from porosph.analysis import verification as vf
from porosph.physics import frozen_material, frozen_settings
from porosph.scenes import block, collision
from porosph.solvers.axisym import AxisymIntegrator
from porosph.sph import diagnostics as dg
from porosph.sph.integrator import Integrator, NumericalSettings
from collision_state import advanced_collision, quarter_and_full

F32 = frozen_settings(5, pack_float32=True)
MAT = frozen_material(5)


def _rates(settings):
    P = block((10, 10, 10), 0.005, 0.35)
    P.v[:] = P.x @ vf.LINEAR_FIELD.T
    it = Integrator(P, 0.005, settings, material=MAT)
    it._evaluate(it.P.v, it.P.rho, it.P.s)
    return it


def test_rates_agree_with_float64_storage_to_float32_round_off():
    """On a linear velocity field the rates from float32 rows differ from the frozen ones
    by float32 round-off (far below any physics), and the corrected velocity gradient stays
    exact to that precision everywhere, the free surface included."""
    a, b = _rates(F32), _rates(frozen_settings(5))
    assert a._D.dtype == np.float32 and b._D.dtype == np.float64
    for name in ("acc", "drho", "ds", "dus"):
        x, y = getattr(a, name), getattr(b, name)
        scale = np.abs(y).max() or 1.0
        assert np.abs(x - y).max() <= 1e-5 * scale, name
    assert not np.array_equal(a.acc, b.acc)  # the float32 form did run
    err = vf.linear_field_error(F32)
    assert err["dev_max"] < 1e-5 and err["div_max"] < 1e-5, err


def test_collision_conserves_momentum_and_closes_the_energy_budget():
    """5cm-3cm-35 % at 10 m/s for 4 ms: every pair term is still added to both sides with
    opposite signs in float64, so momentum holds to round-off; the energy budget closes as
    with the frozen setting."""
    sc, it, e0, p0 = advanced_collision(F32, MAT)
    p1, _ = dg.momentum(it.P)
    assert np.linalg.norm(p1 - p0) / (sc.m_p * sc.v) < 1e-12
    assert abs(dg.energy_budget(it.P)["total"] - e0) / sc.e_init < 3e-3


def test_the_quarter_solver_follows_the_full_one():
    """The quarter solver with float32 rows gives its full-solver counterpart's state (the
    mirrored ghost rows are packed in float32 too)."""
    _, _, F, Q, j = quarter_and_full((0.04, 0.02, 0.35, 10.0, 0.008), F32, MAT)
    assert np.abs(Q.x - F.x[j]).max() < 1e-9
    assert np.abs(Q.v - F.v[j]).max() < 1e-5


def test_refused_in_the_axisymmetric_solver_and_for_a_non_bool():
    with pytest.raises(ValueError, match="pack_float32=True runs in the 3-D and quarter"):
        sc = collision(0.04, 0.02, 0.35, 8.0, 0.004, geometry="axisym")
        AxisymIntegrator(sc.particles, sc.spacing, frozen_settings(2, pack_float32=True))
    with pytest.raises(ValueError, match="pack_float32=1 must be True or False"):
        NumericalSettings(pack_float32=1)
