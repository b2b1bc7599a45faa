"""Bounds on what individual time steps could gain (porosph.analysis.timestep_bins)."""
import numpy as np
import pytest

from porosph.analysis import timestep_bins as tb
from porosph.sph.neighbours import VerletList


def test_bins_and_work_fraction_of_known_limits():
    dt_i = np.array([1.0, 1.9, 2.0, 4.1, 100.0])
    k = tb.bins(dt_i, 1.0, kmax=3)
    assert k.tolist() == [0, 0, 1, 2, 3]
    assert tb.work_fraction(k) == pytest.approx((1 + 1 + 0.5 + 0.25 + 0.125) / 5)
    with pytest.raises(ValueError, match="dt=0"):
        tb.bins(dt_i, 0)


def test_particle_limits_follow_the_global_rule():
    vsig = np.array([10.0, 20.0])
    acc = np.array([[0.0, 0.0, 0.0], [1e6, 0.0, 0.0]])
    dt_i = tb.particle_limits(vsig, acc, h=0.01, cfl=0.3)
    assert dt_i[0] == pytest.approx(0.3 * 0.01 / 10.0)
    assert dt_i[1] == pytest.approx(min(0.3 * 0.01 / 20.0, 0.25 * np.sqrt(0.01 / 1e6)))


def test_neighbour_limiter_leaves_no_jump_above_one():
    """One stiff particle in a line of soft ones: its neighbours are pulled to bin 1, theirs to
    2, ...; the limited work fraction is never below the free one."""
    x = np.stack([np.arange(40.0), np.zeros(40), np.zeros(40)], axis=1)
    nl = VerletList(1.5, 0.0, half=True)
    x = x[nl.rebuild(x)]
    k = np.full(40, 6, np.int64)
    k[np.argmin(np.abs(x[:, 0] - 20.0))] = 0
    free = tb.work_fraction(k)
    tb.limit_neighbour_bins(k, nl.offsets, nl.indices)
    rows = np.repeat(np.arange(40), np.diff(nl.offsets))
    assert np.abs(k[rows] - k[nl.indices]).max() <= 1
    assert sorted(k)[:3] == [0, 1, 1] and tb.work_fraction(k) > free
