"""A slice of the stability stress grid inside the paper's parameter range (the full grid,
which also reports where the scheme fails, e.g. phi = 0.13 at 30 m/s, Mach ~ 10:
benchmarks/stability_grid.py and the performance chapter)."""
import pytest

from porosph.analysis.stability import TOLERANCES, stress_run


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("phi,v", [(0.15, 17.5), (0.57, 30.0), (0.35, 0.1)])
def test_extreme_scenes_stay_finite_and_bounded(phi, v, version):
    from porosph.physics import frozen_material, frozen_settings
    r = stress_run(phi, v, R_p=0.03, R_t=0.05, spacing=0.012, t_end=0.02,
                   settings=frozen_settings(version), material=frozen_material(version))
    assert r["finite"]
    for k in ("energy_error", "speed_ratio"):
        assert r[k] <= TOLERANCES[k], (k, r)
    assert r["dt_ratio"] >= TOLERANCES["dt_ratio"], r
    assert r["stable"]
    assert 0.0 <= r["paired_fraction"] <= 1.0  # reported, not yet a pass criterion (see module)


def test_artificial_stress_tensor_acts_only_along_tension():
    """R = -eps sum_k max(lambda_k, 0) e_k e_k^T (Gray, Monaghan & Swift 2001): a rotated
    state with one tensile principal stress gives R along that direction only."""
    import numpy as np
    from porosph.sph import artificial_stress as ast
    from porosph.sph import equations as eq
    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    lam = np.array([2.0, -1.0, -3.0])  # tau = sigma / rho^2: one axis in tension
    tau = q @ np.diag(lam) @ q.T
    D = np.zeros((2, eq.PACK_WIDTH))
    for k, (a, b) in enumerate(((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))):
        D[0, eq.TAU0 + k] = tau[a, b]
        D[1, eq.TAU0 + k] = -abs(tau[a, b]) if a == b else 0.0  # pure compression
    R = np.zeros((2, 6))
    ast.artificial_stress_tensors(D, 0.3, R)
    want = -0.3 * 2.0 * np.outer(q[:, 0], q[:, 0])
    got = np.array([[R[0, 0], R[0, 3], R[0, 4]], [R[0, 3], R[0, 1], R[0, 5]],
                    [R[0, 4], R[0, 5], R[0, 2]]])
    assert np.allclose(got, want, atol=1e-12)
    assert np.all(R[1] == 0.0)


def test_artificial_stress_conserves_momentum_and_vanishes_without_tension():
    import numpy as np
    from porosph.sph.integrator import Integrator, NumericalSettings
    from porosph.scenes import block

    def body(rho_factor=1.0, rate=0.0):
        P = block((8, 8, 8), 0.01, 0.35)
        P.x += 1e-4 * np.random.default_rng(0).standard_normal(P.x.shape)
        P.rho *= rho_factor
        P.v[:] = rate * (P.x - P.x.mean(0))
        return P

    # compressed at rest (p > 0, S = 0 everywhere): no principal tension, same rates
    a, b = (Integrator(body(1.001), 0.01, NumericalSettings(artificial_stress=e))
            for e in (0.0, 0.3))
    assert a.p.min() > 0
    assert np.array_equal(a.acc, b.acc)
    # expanding (tension, p < 0): the artificial stress acts, and conserves momentum
    runs = {}
    for eps in (0.0, 0.3):
        it = Integrator(body(rate=2.0), 0.01, NumericalSettings(artificial_stress=eps))
        p0 = (it.P.m[:, None] * it.P.v).sum(0)
        for _ in range(40):
            it.step()
        Q = it.P
        assert np.abs((Q.m[:, None] * Q.v).sum(0) - p0).max() < 1e-12 * Q.m.sum()
        runs[eps] = Q.x.copy(), it.p.min()
    assert runs[0.0][1] < 0
    assert np.abs(runs[0.0][0] - runs[0.3][0]).max() > 0
