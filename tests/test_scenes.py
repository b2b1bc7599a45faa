import numpy as np
import pytest

from porosph.sph.kernels import SUPPORT
from porosph.scenes import collision, lattice_sphere


def test_paper_particle_counts_and_masses():
    # paper Sect. 4: 238,238 and 51,477 particles; 2.93 and 0.63 kg at phi = 0.35
    assert len(lattice_sphere(0.10, 0.0026)) == 238238
    assert len(lattice_sphere(0.06, 0.0026)) == 51477
    m = 0.35 * 2000 * 0.0026 ** 3
    assert 238238 * m == pytest.approx(2.93, abs=0.005)
    assert 51477 * m == pytest.approx(0.63, abs=0.005)


def test_centred_lattice_is_mirror_symmetric():
    x = lattice_sphere(0.05, 0.006, anchor="centred")
    key = {tuple(np.round(p / 0.003).astype(int)) for p in x}
    for sx, sy in ((-1, 1), (1, -1), (-1, -1)):
        assert {(sx * a, sy * b, c) for a, b, c in key} == key
    assert np.all(np.abs(x[:, 0]) > 0) and np.all(np.abs(x[:, 1]) > 0)


@pytest.mark.parametrize("lattice", ["cubic", "hcp"])
def test_number_density_and_rotation(lattice):
    R, d = 0.05, 0.004
    x = lattice_sphere(R, d, lattice)
    assert len(x) == pytest.approx(4 / 3 * np.pi * R ** 3 / d ** 3, rel=0.05)
    xr = lattice_sphere(R, d, lattice, rotation_deg=20)
    assert len(xr) == len(x)
    # nearest neighbour distance
    from scipy.spatial import cKDTree
    dd, _ = cKDTree(x).query(x, 2)
    expect = d if lattice == "cubic" else d * 2 ** (1 / 6)
    assert np.median(dd[:, 1]) == pytest.approx(expect, rel=1e-9)


def test_collision_starts_outside_kernel_reach():
    sc = collision(0.1, 0.06, 0.35, 10.0, 0.012)
    x = sc.particles.x
    t, p = x[: sc.n_t], x[sc.n_t:]
    from scipy.spatial import cKDTree
    dmin, _ = cKDTree(t).query(p)
    h = 1.2 * 0.012
    assert dmin.min() > SUPPORT * h
    # axial gap between the lattices: support + 1 % of a spacing
    assert t[:, 2].min() - p[:, 2].max() == pytest.approx(SUPPORT * h + 0.01 * 0.012)
    assert np.all(sc.particles.v[: sc.n_t] == 0)
    assert np.all(sc.particles.v[sc.n_t:, 2] == 10.0)
    assert sc.e_init == pytest.approx(0.5 * sc.m_t * sc.m_p / (sc.m_t + sc.m_p) * 100)


@pytest.mark.parametrize("kw,match", [
    (dict(phi=0.6), "phi"), (dict(phi=0.12), "phi"), (dict(R_p=-1.0), "R_p"),
    (dict(v=0.0), "v="), (dict(spacing=0.05), "spacing"),
])
def test_invalid_input_names_parameter(kw, match):
    args = dict(R_t=0.1, R_p=0.06, phi=0.35, v=5.0, spacing=0.01)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        collision(**args)
    with pytest.raises(ValueError, match="lattice"):
        lattice_sphere(0.1, 0.01, lattice="fcc")
