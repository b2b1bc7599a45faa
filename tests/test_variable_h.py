"""NumericalSettings.variable_h: each particle's smoothing length follows its volume,
h_i = h min(1, (V_i/V_0)^(1/3)), and pairs use h_ij = (h_i + h_j)/2.  (The generic checks --
linear fields on a uniform sphere, P-wave speed, momentum, energy budget, stability slice
-- run for it in test_dissipation_variants.)"""
import numpy as np
import pytest

from porosph.analysis import verification as vf
from porosph.material import RHO_S, SHEAR_TO_BULK
from porosph.physics import frozen_material, frozen_settings
from porosph.scenes import block, collision
from porosph.solvers.symmetry import MirrorIntegrator
from porosph.sph.integrator import Integrator, NumericalSettings
from porosph.sph.kernels import smoothing_lengths

ON = frozen_settings(5, variable_h=True)
OFF = frozen_settings(5)
MAT = frozen_material(5)


def test_smoothing_length_keeps_the_neighbour_number_and_never_grows():
    """Compacted by 27/8 in density: h shrinks by 2/3 (the lattice spacing's factor);
    expanded material keeps the set h, the length the neighbour list was built for."""
    m = np.full(3, 2.0)
    rho = np.array([1.0, 27.0 / 8.0, 0.5])
    out = np.empty(3)
    smoothing_lengths(m, rho, 0.006, 2.0, out)
    assert out == pytest.approx([0.006, 0.004, 0.006], rel=1e-14)


def _linear_block(settings, rho_profile=None):
    d = 0.005
    P = block((12, 12, 12), d, 0.35)
    if rho_profile is not None:
        P.rho *= rho_profile(P.x)
        P.rho_ref[:] = P.rho
    P.v[:] = P.x @ vf.LINEAR_FIELD.T
    return Integrator(P, d, settings, material=MAT)


def test_uniform_lattice_gives_the_constant_h_rates_to_round_off():
    """Where every h_i equals h, the per-pair path gives the constant path's rates (the
    compiler may order the floating-point operations differently)."""
    a, b = _linear_block(ON), _linear_block(OFF)
    assert np.all(a._hv == a.h)
    for name in ("acc", "drho", "ds", "dus", "dua", "vsig"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(x - y).max() <= 1e-12 * np.abs(y).max(), name


def test_linear_fields_stay_exact_where_h_varies():
    """Density rising threefold across the block (h from h down to 0.87 h, measured
    against the median particle volume): the corrected velocity gradient is still exact
    wherever the correction matrix is used (in the outer layer, where the density is
    inconsistent with the spacing, C_i's entries exceed the limit and C_i = I)."""
    it = _linear_block(ON, lambda x: 1.0 + 2.0 * (x[:, 0] - x[:, 0].min()) / np.ptp(x[:, 0]))
    assert it._hv.min() < 0.9 * it.h and it._hv.max() == it.h
    k_ref = it.P.k_ref
    dev = it.ds / (2 * SHEAR_TO_BULK * k_ref[:, None])
    div = -it.drho / it.P.rho
    fallback = np.all(it._C == np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]), axis=1)
    want = vf._dev6(vf.LINEAR_FIELD)
    err = np.abs(dev - want).max(axis=1) / np.abs(want).max()
    x = it.P.x
    surface = np.min(np.minimum(x - x.min(0), x.max(0) - x), axis=1) < 0.5 * 0.005
    assert not fallback[~surface].any()  # C = I only in the outer layer, if anywhere
    assert err[~fallback].max() < 1e-10
    tr = np.trace(vf.LINEAR_FIELD)
    assert (np.abs(div - tr)[~fallback] / abs(tr)).max() < 1e-10


def test_compacted_contact_keeps_its_neighbours():
    """In a 5cm-3cm-35 % collision at 10 m/s the compacted contact region has smaller h and
    about the start lattice's neighbour number, where a fixed h counts more."""
    sc = collision(0.05, 0.03, 0.35, 10.0, 0.005)
    it = Integrator(sc.particles, sc.spacing, ON, material=MAT)
    while it.t < 0.004:
        it.step()
    P = it.P
    phi = P.rho / RHO_S
    dense = np.flatnonzero(phi > 1.15 * np.median(phi))
    assert dense.size > 20
    hv = it._hv

    def count(i, fixed):
        d2 = np.sum((P.x - P.x[i]) ** 2, axis=1)
        hij = it.h if fixed else 0.5 * (hv[i] + hv)
        return np.sum(d2 < 4 * hij * hij) - 1
    n_var = np.mean([count(i, False) for i in dense])
    n_fix = np.mean([count(i, True) for i in dense])
    n_start = np.median([count(i, True) for i in range(0, P.n, 50)])
    assert hv[dense].max() < it.h
    assert abs(n_var - n_start) < abs(n_fix - n_start)


def test_refused_outside_the_half_list_cpu_solvers():
    q = collision(0.04, 0.02, 0.35, 10.0, 0.008, anchor="centred", geometry="quarter")
    with pytest.raises(ValueError, match="variable_h=True runs in the 3-D and quarter CPU"):
        MirrorIntegrator(q.particles, q.spacing, ON, pairs="full", material=MAT)
    P = block((6, 6, 6), 0.01, 0.35)
    with pytest.raises(ValueError, match="variable_h=True runs in the 3-D and quarter CPU"):
        Integrator(P, 0.01, ON, pairs="full", material=MAT)
    with pytest.raises(ValueError, match="variable_h=True cannot be combined with "
                                         "artificial_stress"):
        NumericalSettings(variable_h=True, artificial_stress=0.2)
    with pytest.raises(ValueError, match="variable_h=1 must be True or False"):
        NumericalSettings(variable_h=1)


def test_the_quarter_solver_follows_the_full_one():
    """With variable h the quarter solver gives its full-solver counterpart's state through
    contact and compaction (each mirror image takes its particle's h), so the 5.2 mm
    re-measures of the dissipation study can run in quarter symmetry."""
    from collision_state import quarter_and_full
    itf, itq, F, Q, j = quarter_and_full((0.04, 0.02, 0.35, 10.0, 0.008), ON, MAT)
    assert itq._hv.min() < 0.999 * itq.h  # compaction shrank some h
    assert np.abs(F.x[j] - Q.x).max() < 1e-12
    assert np.abs(F.v[j] - Q.v).max() < 1e-10 * 10.0
    assert np.abs(F.s[j] - Q.s).max() < 1e-9 * np.abs(F.s).max()
