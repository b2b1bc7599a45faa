import numpy as np
from scipy.spatial import cKDTree

from porosph.neighbours import VerletList, max_displacement


def test_verlet_list_matches_kdtree():
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-1, 1, (3000, 3)), rng.uniform(5, 6, (500, 3))])
    nl = VerletList(0.2, 0.1)
    order = nl.rebuild(x)
    xs = x[order]
    pairs = cKDTree(xs).query_pairs(nl.r_list, output_type="set")
    got = set()
    for i in range(len(xs)):
        for j in nl.indices[nl.offsets[i]:nl.offsets[i + 1]]:
            assert j != i
            got.add((min(i, j), max(i, j)))
    assert got == pairs
    # full (symmetric) list: every pair appears twice
    assert nl.indices.size == 2 * len(pairs)


def test_rebuild_criterion_ignores_common_translation():
    rng = np.random.default_rng(4)
    x = rng.uniform(0, 1, (1000, 3))
    nl = VerletList(0.1, 0.1)
    x = x[nl.rebuild(x)]
    assert not nl.needs_rebuild(x + np.array([3.0, -2.0, 1.0]))  # rigid translation
    y = x.copy()
    y[0] += 0.006  # > skin/2 = 0.005
    assert nl.needs_rebuild(y)
    assert max_displacement(y, x) > 0.005


def test_half_list_is_the_upper_triangle_in_ascending_order():
    """The half list holds each pair once (j > i) and every particle's neighbours ascend:
    the pair loop's summation order (hence every committed record) does not depend on
    how the build visits cells.  A reused scratch buffer gives the same list."""
    rng = np.random.default_rng(5)
    x = np.concatenate([rng.uniform(-1, 1, (4000, 3)), rng.uniform(3, 3.5, (300, 3))])
    nl = VerletList(0.15, 0.1, half=True)
    xs = x[nl.rebuild(x)]
    pairs = cKDTree(xs).query_pairs(nl.r_list, output_type="ndarray")
    rows = np.repeat(np.arange(len(xs)), np.diff(nl.offsets))
    assert np.all(nl.indices > rows)
    for i in range(len(xs)):
        nb_i = nl.indices[nl.offsets[i]:nl.offsets[i + 1]]
        assert np.all(np.diff(nb_i) > 0)
    got = set(zip(rows.tolist(), nl.indices.tolist()))
    assert got == set(map(tuple, pairs.tolist()))
    off, ind = nl.offsets.copy(), nl.indices.copy()
    nl.rebuild(xs)  # same positions, scratch reused
    np.testing.assert_array_equal(nl.offsets, off)
    np.testing.assert_array_equal(nl.indices, ind)
