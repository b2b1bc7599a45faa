"""A slice of the stability stress grid inside the paper's parameter range (the full grid,
which also reports where the scheme fails, e.g. phi = 0.13 at 30 m/s, Mach ~ 10:
benchmarks/stability_grid.py and the performance chapter)."""
import pytest

from porosph.stability import TOLERANCES, stress_run


@pytest.mark.parametrize("phi,v", [(0.15, 17.5), (0.57, 30.0), (0.35, 0.1)])
def test_extreme_scenes_stay_finite_and_bounded(phi, v):
    r = stress_run(phi, v, R_p=0.03, R_t=0.05, spacing=0.012, t_end=0.02)
    assert r["finite"]
    for k in ("energy_error", "speed_ratio"):
        assert r[k] <= TOLERANCES[k], (k, r)
    assert r["dt_ratio"] >= TOLERANCES["dt_ratio"], r
    assert r["stable"]
    assert 0.0 <= r["paired_fraction"] <= 1.0  # reported, not yet a pass criterion (see module)
