"""Quarter symmetry: the reduced run is the full run of the same (axis-centred) lattice."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from porosph.physics import frozen_material, frozen_settings
from porosph.sph import diagnostics as dg
from porosph.scenes import collision
from porosph.run.simulation import run_collision
from porosph.solvers.symmetry import MirrorIntegrator, full_from_quarter, has_quarter_symmetry
from collision_state import quarter_and_full

ARGS = (0.05, 0.03, 0.35, 10.0, 0.008)


def test_only_the_centred_lattice_has_the_two_mirror_planes():
    assert has_quarter_symmetry(collision(*ARGS, anchor="centred").particles.x)
    assert not has_quarter_symmetry(collision(*ARGS).particles.x)  # the paper's lattice
    with pytest.raises(ValueError, match="quarter"):
        collision(*ARGS, geometry="quarter")  # corner anchor: no symmetry
    q = collision(*ARGS, anchor="centred", geometry="quarter")
    f = collision(*ARGS, anchor="centred")
    assert 4 * (q.n_t + q.n_p) == f.n_t + f.n_p
    assert (q.m_t, q.m_p) == pytest.approx((f.m_t, f.m_p), rel=1e-12)
    full, _ = full_from_quarter(q.particles)
    assert cKDTree(full.x).query(f.particles.x)[0].max() < 1e-12


def test_quarter_run_equals_full_run_to_round_off():
    """Same time steps, through contact and compaction: every quarter particle follows its
    counterpart of the full run to round-off."""
    itf, itq, F, Q, j = quarter_and_full(ARGS)
    assert np.abs(F.x[j] - Q.x).max() < 1e-12
    assert np.abs(F.v[j] - Q.v).max() < 1e-10 * ARGS[3]
    assert np.abs(F.s[j] - Q.s).max() < 1e-9 * np.abs(F.s).max()
    assert (itq.regime == 1).any()  # compaction happened
    ef = dg.energy_budget(F)
    eq = dg.energy_budget(itq.state()[0])
    assert eq["total"] == pytest.approx(ef["total"], rel=1e-10)


@pytest.mark.parametrize("variant", [None, "heun"])
def test_particles_crossing_a_plane_follow_the_full_run(variant):
    """Particles driven across the plane x = 0 are put back as their own mirror images with
    their rates (the leapfrog's predictor reads them); Heun mirrors nothing inside a step.
    The quarter run follows the full one to round-off."""
    from collision_state import mirrored
    from porosph.replication.dissipation import VARIANTS
    st = frozen_settings(5, **(VARIANTS[variant] if variant else {}))
    itf, itq, F, Q, j = quarter_and_full((0.04, 0.02, 0.35, 10.0, 0.008), st,
                                         frozen_material(5), inflow=100.0, steps=45)
    assert itq.reflections > 0
    x, v, s = mirrored(F, j)
    assert np.abs(x - Q.x).max() < 1e-14
    assert np.abs(v - Q.v).max() < 1e-12 * 100.0
    assert np.abs(s - Q.s).max() < 1e-12 * np.abs(F.s).max()
    # a checkpoint keeps the count (records report it); one written without it: unknown
    d = itq.checkpoint_state()
    q = collision(0.04, 0.02, 0.35, 10.0, 0.008, anchor="centred", geometry="quarter")
    again = MirrorIntegrator(q.particles, q.spacing, st, material=frozen_material(5))
    again.restore_state(d)
    assert again.reflections == itq.reflections
    again.restore_state(dict(d, clock=d["clock"][:4]))
    again.step()
    assert again.reflections is None


def test_quarter_record_equals_full_record():
    kw = dict(t_end=0.05, progress=False, stop_on_fragmentation=False)
    rf = run_collision(collision(0.04, 0.02, 0.35, 20.0, 0.008, anchor="centred"), **kw)
    rq = run_collision(collision(0.04, 0.02, 0.35, 20.0, 0.008, anchor="centred",
                                 geometry="quarter"), **kw)
    for k in ("m1", "m2", "n_fragments", "E_bulk", "phi_largest"):
        assert rq[k] == pytest.approx(rf[k], rel=1e-6, abs=1e-12), k
    assert rq["growth"] == rf["growth"] and rq["n_particles"] * 4 == rf["n_particles"]


@pytest.mark.parametrize("version", [2, 3])
def test_quarter_half_list_equals_its_gather_form(version):
    """The half list (default) and the gather form of the quarter solver differ in
    summation order only, with and without the kernel-gradient correction."""
    from porosph.physics import frozen_material, frozen_settings
    st, mat = frozen_settings(version), frozen_material(version)
    its = []
    for pairs in ("half", "full"):
        q = collision(*ARGS, anchor="centred", geometry="quarter")
        its.append(MirrorIntegrator(q.particles, q.spacing, st, pairs=pairs, material=mat))
    assert its[0].pairs == "half" and its[0].nlist.half and not its[1].nlist.half
    assert its[0].nlist.indices.size < 0.6 * its[1].nlist.indices.size
    while its[0].t < 0.006:
        dt = its[0].timestep()
        for it in its:
            it.step(dt)
    A, B = (it.P.in_original_order() for it in its)
    assert np.abs(A.x - B.x).max() < 1e-12
    assert np.abs(A.v - B.v).max() < 1e-10 * ARGS[3]
    assert np.abs(A.s - B.s).max() < 1e-9 * np.abs(B.s).max()
    assert (its[0].regime == 1).any()


def test_quarter_refuses_an_unknown_pair_form():
    q = collision(*ARGS, anchor="centred", geometry="quarter")
    with pytest.raises(ValueError, match="pairs='both'.*valid \\['half', 'full'\\]"):
        MirrorIntegrator(q.particles, q.spacing, pairs="both")


def test_quarter_half_list_follows_a_change_of_thread_count():
    """Steps before and after numba's thread count changes agree with the gather form."""
    import numba
    its = []
    for pairs in ("half", "full"):
        q = collision(*ARGS, anchor="centred", geometry="quarter")
        its.append(MirrorIntegrator(q.particles, q.spacing, pairs=pairs))
    top = numba.get_num_threads()
    try:
        for k in range(6):
            numba.set_num_threads(1 if k % 2 else top)
            dt = its[0].timestep()
            for it in its:
                it.step(dt)
    finally:
        numba.set_num_threads(top)
    A, B = (it.P.in_original_order() for it in its)
    assert np.abs(A.v - B.v).max() < 1e-10 * ARGS[3]
