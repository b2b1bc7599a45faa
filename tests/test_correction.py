"""Physics v3 verification (no table row involved): the kernel-gradient correction makes
linear velocity fields exact at every particle, surface included, a rigid rotation strain
free and a free spinning sphere keep its angular momentum; momentum stays exact, the energy
budget closes, the P wave keeps its speed; the quarter solver agrees with the full one."""
import numpy as np
import pytest

from porosph.sph import diagnostics as dg
from porosph.sph.integrator import Integrator
from porosph.material import RHO_S, SHEAR_TO_BULK, bulk_modulus
from porosph.physics import frozen_material, frozen_settings
from porosph.analysis import verification as vf
from porosph.scenes import block, collision
from collision_state import advanced_collision
from wave_front import front_speed

V2, V3 = frozen_settings(2), frozen_settings(3)
PLAIN = V3.__class__(**{**V3.__dict__, "gradient_correction": False})


@pytest.mark.parametrize("settings,exact", [(V3, True), (PLAIN, False)])
def test_linear_velocity_field_gradient_exact_everywhere(settings, exact, capsys):
    e = vf.linear_field_error(settings)
    with capsys.disabled():
        print(f"\n  linear field, gradient_correction={settings.gradient_correction}: "
              f"max rel. error of dev(eps) surface {e['dev_surface']:.2e}, inside "
              f"{e['dev_inside']:.2e}; of div v surface {e['div_surface']:.2e}")
    if exact:
        assert e["dev_max"] < 1e-9 and e["div_max"] < 1e-9
    else:  # the truncated kernel at the surface
        assert e["dev_surface"] > 0.1


def test_rigid_rotation_has_no_strain_rate_anywhere(capsys):
    c = vf.rigid_rotation_strain(V3)
    u = vf.rigid_rotation_strain(PLAIN)
    with capsys.disabled():
        print(f"\n  rigid rotation |omega| = {c['omega']:.1f}/s: strain rate median in the "
              f"shell r > 0.9 R: uncorrected {u['shell']:.2e}/s, corrected {c['shell']:.2e}/s")
    assert c["max"] < 1e-9 * c["omega"]
    assert u["shell"] > 0.01 * u["omega"]


@pytest.mark.slow
def test_free_spinning_sphere_keeps_its_angular_momentum(capsys):
    c = vf.spinning_sphere(V3, frozen_material(3))
    u = vf.spinning_sphere(PLAIN)
    with capsys.disabled():
        print(f"\n  free spinning sphere (R 5 cm, 5 mm, 1 m/s at the surface, 0.05 s): L_z "
              f"drift uncorrected {u['L_z_drift']:.2e}, corrected {c['L_z_drift']:.2e}; "
              f"kinetic energy kept {u['kinetic_kept']:.3f} / {c['kinetic_kept']:.3f}")
    assert c["L_z_drift"] < 1e-3 and c["kinetic_kept"] > 0.99
    assert u["L_z_drift"] > 10 * c["L_z_drift"]


@pytest.fixture(scope="module")
def v3_collision():
    return advanced_collision(V3, frozen_material(3))


def test_v3_linear_momentum_to_round_off(v3_collision):
    sc, it, e0, p0 = v3_collision
    p1, _ = dg.momentum(it.P)
    assert np.linalg.norm(p1 - p0) / (sc.m_p * sc.v) < 1e-12


def test_v3_energy_budget_closes(v3_collision):
    sc, it, e0, _ = v3_collision
    eb = dg.energy_budget(it.P)
    assert abs(eb["total"] - e0) / sc.e_init < 2e-3
    assert eb["plastic"] >= -1e-6 * sc.e_init and eb["artificial_viscosity"] >= 0


def test_v3_p_wave_speed():
    phi, d = 0.35, 0.01
    P = block((24, 24, 60), d, phi)
    v0 = 2e-3
    P.v[:, 2] = np.where(P.x[:, 2] < 0, 0.5 * v0, -0.5 * v0)
    it = Integrator(P, d, V3, material=frozen_material(3))
    K = bulk_modulus(phi)
    c_p = np.sqrt((K + 4 / 3 * SHEAR_TO_BULK * K) / (phi * RHO_S))
    c_meas = front_speed(it, lambda x: (np.abs(x[:, 0]) < 3 * d) & (np.abs(x[:, 1]) < 3 * d),
                         d, v0)
    assert c_meas == pytest.approx(c_p, rel=0.05)


def test_v3_quarter_matches_full_and_half_matches_full_list():
    from porosph.run.simulation import run_collision
    kw = dict(t_end=0.004, progress=False, material=frozen_material(3))
    full = run_collision(collision(0.02, 0.012, 0.35, 8.0, 0.004, anchor="centred"), V3, **kw)
    quarter = run_collision(collision(0.02, 0.012, 0.35, 8.0, 0.004, anchor="centred",
                                      geometry="quarter"), V3, **kw)
    assert quarter["m1"] == pytest.approx(full["m1"], rel=1e-12)
    assert quarter["energy"]["total"] == pytest.approx(full["energy"]["total"], rel=1e-9)
    sc = collision(0.02, 0.012, 0.35, 8.0, 0.004)
    half = Integrator(sc.particles, sc.spacing, V3)
    sc2 = collision(0.02, 0.012, 0.35, 8.0, 0.004)
    fl = Integrator(sc2.particles, sc2.spacing, V3, pairs="full")
    for _ in range(40):
        half.step()
        fl.step()
    o1, o2 = np.argsort(half.P.pid), np.argsort(fl.P.pid)
    np.testing.assert_allclose(half.P.v[o1], fl.P.v[o2], rtol=0, atol=1e-12)


def test_v3_sigma_held_below_phi1():
    from porosph.material import PHI_1, compressive_strength, strengths_nb
    s_low = strengths_nb(0.10, 1.0, 1.0, 0.125)
    s_ref = strengths_nb(0.125, 1.0, 1.0, 0.125)
    assert s_low[0] == s_ref[0] == pytest.approx(compressive_strength(0.125))
    assert s_low[0] > 0
    assert s_low[3] > 0  # shear strength in stretched material
    assert strengths_nb(0.10, 1.0, 1.0, 0.0)[0] == 0.0 and 0.10 < PHI_1
    assert strengths_nb(0.35, 1.0, 1.0, 0.125) == strengths_nb(0.35, 1.0, 1.0, 0.0)


def test_axisym_refuses_the_correction():
    sc = collision(0.02, 0.012, 0.35, 8.0, 0.004, geometry="axisym")
    from porosph.solvers.axisym import AxisymIntegrator
    with pytest.raises(ValueError, match="gradient_correction"):
        AxisymIntegrator(sc.particles, sc.spacing, V3)
