"""The porosity model against the paper's formulas and reference values."""
import math

import numpy as np
import pytest

from porosph import material as M


def test_reference_values_at_35_percent():
    # Sigma(0.35) = p_m exactly: (0.46/0.23 - 1) = 1
    assert M.compressive_strength(0.35) == pytest.approx(260.0, rel=1e-12)
    assert M.tensile_strength(0.35) == pytest.approx(-(10 ** (2.8 + 1.48 * 0.35)), rel=1e-12)
    assert M.tensile_strength(0.35) == pytest.approx(-2080.0, rel=1e-3)
    assert M.shear_strength(0.35) == pytest.approx(np.sqrt(260.0 * 2079.697), rel=1e-6)
    assert M.bulk_modulus(0.35) == pytest.approx(4.5e3 * (0.35 / 0.15) ** 4, rel=1e-12)
    assert M.bulk_modulus(0.35) == pytest.approx(133.4e3, rel=1e-3)


def test_reference_values_at_15_percent():
    assert M.compressive_strength(0.15) == pytest.approx(7.42, rel=2e-3)
    assert M.tensile_strength(0.15) == pytest.approx(-1052.0, rel=2e-3)
    assert M.bulk_modulus(0.15) == pytest.approx(4.5e3)


def test_vectorised_and_limits():
    phi = np.linspace(0.13, 0.57, 45)
    sig = M.compressive_strength(phi)
    expect = 260.0 * ((0.58 - 0.12) / (0.58 - phi) - 1.0) ** (0.58 * np.log(10))
    np.testing.assert_allclose(sig, expect, rtol=1e-12)
    assert np.all(np.diff(sig) > 0) and np.all(np.diff(-M.tensile_strength(phi)) > 0)
    np.testing.assert_allclose(M.shear_strength(phi),
                               np.sqrt(sig * np.abs(M.tensile_strength(phi))), rtol=1e-12)
    assert np.isinf(M.compressive_strength(0.58)) and np.isinf(M.compressive_strength(0.6))
    assert M.compressive_strength(0.11) == 0.0


def test_confined_compression_follows_sigma_then_stiffer_unloading():
    rs = M.RHO_S
    phi0 = 0.35
    rho0 = phi0 * rs
    k0 = M.bulk_modulus(phi0)
    up = np.linspace(rho0, 0.45 * rs, 400)
    down = np.linspace(0.45 * rs, 0.448 * rs, 51)[1:]  # stays inside the elastic band
    p, rr, kk, reg = M.eos_path(np.concatenate([up, down]), rho0, k0, rs)
    n = len(up)
    # loading: elastic at first, then on the compressive strength curve
    plastic = reg[:n] == M.PLASTIC_COMPRESSION
    assert plastic[-1] and not plastic[0]
    np.testing.assert_allclose(p[:n][plastic], M.compressive_strength(up[plastic] / rs),
                               rtol=1e-12)
    # elastic part is the initial line
    el = ~plastic
    np.testing.assert_allclose(p[:n][el], k0 * (up[el] / rho0 - 1.0), rtol=1e-12)
    # unloading: elastic, on a line of slope K at the yield state (stiffer than K0)
    pu = p[n:]
    assert np.all(reg[n:] == M.ELASTIC)
    k_new = kk[n - 1]
    assert k_new > 2.0 * k0
    np.testing.assert_allclose(k_new, M.bulk_modulus(rr[n - 1] / rs), rtol=1e-12)  # K(phi')
    np.testing.assert_allclose(pu, k_new * (down / rr[n - 1] - 1.0), rtol=1e-9, atol=1e-9)
    # the new line passes through the last yield point
    assert k_new * (up[-1] / rr[n - 1] - 1.0) == pytest.approx(p[n - 1], rel=1e-12)
    # the reference density only grows under compaction
    assert np.all(np.diff(rr[:n]) >= 0)


def test_tension_is_clamped_at_T_and_moves_reference_down():
    rs = M.RHO_S
    rho0 = 0.35 * rs
    path = np.linspace(rho0, 0.97 * rho0, 300)
    p, rr, kk, reg = M.eos_path(path, rho0, M.bulk_modulus(0.35), rs)
    t = M.tensile_strength(path / rs)
    assert np.all(p >= t - 1e-9)
    pl = reg == M.PLASTIC_TENSION
    assert pl.sum() > 100
    np.testing.assert_allclose(p[pl], t[pl], rtol=1e-12)
    assert rr[-1] < rho0


def test_no_compaction_beyond_phi2():
    rs = M.RHO_S
    rho = np.linspace(0.57 * rs, 0.6 * rs, 100)
    p, rr, kk, reg = M.eos_path(rho, 0.57 * rs, M.bulk_modulus(0.57), rs)
    beyond = rho / rs >= M.PHI_2
    assert np.all(reg[beyond] == M.ELASTIC)
    assert np.ptp(rr[beyond]) == 0.0  # reference state frozen: no more plastic compaction


def test_von_mises_caps_j2():
    rng = np.random.default_rng(0)
    for _ in range(100):
        a = rng.normal(size=(3, 3)) * 1e3
        s = 0.5 * (a + a.T)
        s -= np.trace(s) / 3 * np.eye(3)
        s6 = np.array([s[0, 0], s[1, 1], s[2, 2], s[0, 1], s[0, 2], s[1, 2]])
        j2 = M.j2_invariant(s6)
        assert j2 == pytest.approx(0.5 * np.sum(s * s))
        y = M.shear_strength(0.35)
        f = M.von_mises_factor(j2, y)
        assert f == min(1.0, y * y / (3 * j2))
        # after scaling, 3 J2 <= Y^2 (f itself, as the paper writes it, over-corrects)
        assert 3 * M.j2_invariant(f * s6) <= y * y * (1 + 1e-12)


def _rot(t):
    return np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1.0]])


def test_jaumann_rate_rotates_stress_rigidly():
    # rigid rotation about z at rate w: L = [[0, -w, 0], [w, 0, 0], [0, 0, 0]]
    w = 3.0
    L = np.array([[0, -w, 0], [w, 0, 0], [0, 0, 0.0]])
    S0 = np.array([[100.0, 30.0, -20.0], [30.0, -40.0, 10.0], [-20.0, 10.0, -60.0]])
    s = np.array([S0[0, 0], S0[1, 1], S0[2, 2], S0[0, 1], S0[0, 2], S0[1, 2]])
    T = 0.5
    n = 20000
    dt = T / n
    for _ in range(n):  # RK2 on dS/dt = f(S)
        k1 = M.deviatoric_rate(L, s, 1e5)
        k2 = M.deviatoric_rate(L, s + 0.5 * dt * k1, 1e5)
        s = s + dt * k2
    Q = _rot(w * T)
    S = Q @ S0 @ Q.T
    expect = np.array([S[0, 0], S[1, 1], S[2, 2], S[0, 1], S[0, 2], S[1, 2]])
    np.testing.assert_allclose(s, expect, atol=1e-6 * 100)
    assert M.j2_invariant(s) == pytest.approx(M.j2_invariant(expect), rel=1e-9)


def test_hooke_pure_shear_rate():
    L = np.zeros((3, 3))
    L[0, 1] = 2.0  # simple shear dv_x/dy
    r = M.deviatoric_rate(L, np.zeros(6), 1e4)
    np.testing.assert_allclose(r, [0, 0, 0, 2 * 1e4 * 1.0, 0, 0])
    L = np.diag([1.0, 1.0, 1.0])  # isotropic expansion: no deviatoric rate
    np.testing.assert_allclose(M.deviatoric_rate(L, np.zeros(6), 1e4), 0, atol=1e-12)


def test_check_filling_factor_message():
    with pytest.raises(ValueError, match=r"phi=0\.6.*\(0\.12, 0\.58\)"):
        M.check_filling_factor(0.6)


def test_strengths_figure_draws_the_three_strengths():
    import matplotlib
    matplotlib.use("Agg")
    from porosph.report.plotting import strengths_figure
    fig = strengths_figure()
    ax = fig.axes[0]
    assert len(ax.lines) == 3 and len(ax.collections) == 2
    x, y = ax.lines[1].get_data()  # Sigma
    i = np.argmin(abs(x - 0.35))
    assert y[i] == pytest.approx(M.compressive_strength(x[i]))


def test_reference_line_through_yield_point_everywhere():
    """Physics v2: after yielding, the new elastic line solves the paper's
    p = K(phi')(phi/phi' - 1) at the yield point, with phi' between the current phi and the
    old reference: it falls in tension and rises in compression (paper, after eq.
    hydro_eos), at every phi (v1's fixed point diverged in tension below phi ~ 0.15)."""
    rs = M.RHO_S
    for phi0, phi in ((0.15, 0.09), (0.15, 0.10), (0.15, 0.11), (0.3, 0.25), (0.55, 0.5)):
        p, rr, kk, reg = M.eos_update(phi * rs, phi0 * rs, M.bulk_modulus(phi0), rs)
        assert reg == M.PLASTIC_TENSION and p == pytest.approx(M.tensile_strength(phi))
        q = rr / rs
        assert phi < q < phi0  # phi' decreases in tension
        assert kk == pytest.approx(max(M.bulk_modulus(q), M.K_MIN), rel=1e-12)
        assert kk * (phi / q - 1.0) == pytest.approx(p, rel=1e-9)
        e = M.elastic_energy_density(np.array([phi * rs]), np.array([rr]), np.array([kk]),
                                     np.zeros((1, 6)), np.array([kk / 2]))
        assert np.isfinite(e).all() and e[0] > 0
    # confined compaction from 0.13 up to just below phi2, where Sigma ~ K
    path = np.linspace(0.13, 0.5799, 4000) * rs
    p, rr, kk, reg = M.eos_path(path, path[0], M.bulk_modulus(0.13), rs)
    pl = reg == M.PLASTIC_COMPRESSION
    assert pl.sum() > 3500  # near phi2 Sigma rises faster than the elastic line
    np.testing.assert_allclose(p[pl], M.compressive_strength(path[pl] / rs), rtol=1e-12)
    np.testing.assert_allclose(kk[pl] * (path[pl] / rr[pl] - 1.0), p[pl], rtol=1e-8)
    np.testing.assert_allclose(kk, np.maximum(M.bulk_modulus(rr / rs), M.K_MIN), rtol=1e-12)
    assert np.all((rr[pl] > 0) & (rr[pl] < path[pl]))
    assert np.all(np.diff(rr) >= 0)  # phi' only rises under compaction


def test_reference_rule_is_the_paper_implicit_form():
    """The same root as scipy's brentq on p = K(phi')(phi/phi' - 1) (tension, compression)."""
    from scipy.optimize import brentq
    rs = M.RHO_S
    for phi, start in ((0.10, 0.15), (0.3, 0.35), (0.3, 0.25), (0.56, 0.50)):
        k0 = M.bulk_modulus(start)
        p, rr, kk, reg = M.eos_update(phi * rs, start * rs, k0, rs)
        assert reg != M.ELASTIC, (phi, start)
        implicit = brentq(lambda q: max(M.bulk_modulus(q), M.K_MIN) * (phi / q - 1.0) - p,
                          min(phi, start), max(phi, start), xtol=1e-15)
        assert rr / rs == pytest.approx(implicit, rel=1e-10)


def test_material_variant_for_hypothesis_tests():
    """sigma_factor = inf disables compaction (the paper's own test), a finite factor
    scales Sigma; the default is the paper's model; bad values name the parameter."""
    from porosph.material import (MaterialVariant, bulk_modulus, compressive_strength,
                                  eos_update)
    assert MaterialVariant().is_paper
    with pytest.raises(ValueError, match="sigma_factor"):
        MaterialVariant(sigma_factor=0.0)
    with pytest.raises(ValueError, match="shear_to_bulk"):
        MaterialVariant(shear_to_bulk=2.0)
    rho_s, phi = 2000.0, 0.35
    rho0 = phi * rho_s
    k = float(bulk_modulus(phi))
    rho = rho0 * 1.05  # elastic trial p = 0.05 K = 6.7 kPa >> Sigma(0.35) = 260 Pa
    p, r_ref, _, reg = eos_update(rho, rho0, k, rho_s)
    assert reg == 1 and p == pytest.approx(compressive_strength(rho / rho_s))
    p, r_ref, _, reg = eos_update(rho, rho0, k, rho_s, np.inf)
    assert reg == 0 and r_ref == rho0 and p == pytest.approx(0.05 * k)
    p, _, _, reg = eos_update(rho, rho0, k, rho_s, 10.0)
    assert reg == 1 and p == pytest.approx(10 * compressive_strength(rho / rho_s))
    from porosph.material import shear_strength, yield_strength_nb
    assert yield_strength_nb(0.35, 1.0) == pytest.approx(shear_strength(0.35))
    assert yield_strength_nb(0.10, np.inf) == np.inf  # no 0 * inf below phi1
    assert MaterialVariant(sigma_factor=np.inf, shear_factor=np.inf).is_paper is False


def test_reference_rule_variants_for_the_eos_hypotheses():
    """tension_update=False: plastic tension clamps p to T without moving the reference, so
    a point stretched and brought back is stress-free again (the paper's rule leaves it
    set at a lower phi', hence compressed on return).  line_modulus='yield': the new line
    has K at the yield density and passes through the yield point."""
    from porosph.material import MaterialVariant
    rs = M.RHO_S
    with pytest.raises(ValueError, match="line_modulus"):
        MaterialVariant(line_modulus="current")
    assert MaterialVariant(line_modulus="yield").yield_modulus
    phi0 = 0.35
    path = np.concatenate([np.linspace(phi0, 0.34, 200), np.linspace(0.34, phi0, 200)]) * rs
    k0 = M.bulk_modulus(phi0)
    p_pap, rr_pap, _, reg_pap = M.eos_path(path, phi0 * rs, k0, rs)
    p_fix, rr_fix, _, reg_fix = M.eos_path(path, phi0 * rs, k0, rs, False)
    assert (reg_fix == M.PLASTIC_TENSION).sum() > 100
    np.testing.assert_array_equal(rr_fix, phi0 * rs)  # the line never moves
    t = reg_fix == M.PLASTIC_TENSION
    np.testing.assert_allclose(p_fix[t], M.tensile_strength(path[t] / rs), rtol=1e-12)
    assert p_fix[-1] == pytest.approx(0.0, abs=1e-9 * k0)
    assert rr_pap[-1] < phi0 * rs and p_pap[-1] > 0  # the paper's rule: set, then compressed
    # yield-density modulus, in compression and in tension
    for phi, start in ((0.36, 0.35), (0.30, 0.31)):
        p, rr, kk, reg = M.eos_update(phi * rs, start * rs, M.bulk_modulus(start), rs,
                                      1.0, True, True)
        assert reg != M.ELASTIC
        assert kk == pytest.approx(M.bulk_modulus(phi), rel=1e-12)
        assert kk * (phi * rs / rr - 1.0) == pytest.approx(p, rel=1e-12)
        _, rr_paper, _, _ = M.eos_update(phi * rs, start * rs, M.bulk_modulus(start), rs)
        # |p|/K is 0.3 % (compression) and 2.4 % (tension) here; K differs between phi and
        # phi' by gamma |p|/K, so phi' moves by ~ gamma (p/K)^2: < 1 %
        assert rr == pytest.approx(rr_paper, rel=1e-2) and rr != rr_paper


@pytest.mark.parametrize("sigma_factor,shear_factor", [(1.0, 1.0), (2.0, 3.0),
                                                       (math.inf, math.inf), (0.5, 1.0)])
def test_strengths_in_one_pass_equal_the_laws_one_by_one(sigma_factor, shear_factor):
    """The hot loops' one-pass strengths are the paper's laws bit for bit (phi below phi1,
    through the band, at and beyond phi2), so using them cannot move a record."""
    from porosph.material import (compaction_strength_nb, compressive_strength_nb,
                                  compressive_strength_slope_from,
                                  compressive_strength_slope_nb, strengths_nb,
                                  tensile_strength_nb, yield_strength_nb)
    for phi in np.concatenate([np.linspace(0.05, 0.62, 401), [0.12, 0.58]]):
        sig, sig_eos, t, y = strengths_nb(phi, sigma_factor, shear_factor)
        assert sig == compressive_strength_nb(phi)
        assert sig_eos == compaction_strength_nb(phi, sigma_factor)
        assert t == tensile_strength_nb(phi)
        assert y == yield_strength_nb(phi, shear_factor)
        assert compressive_strength_slope_from(phi, sig) == compressive_strength_slope_nb(phi)
