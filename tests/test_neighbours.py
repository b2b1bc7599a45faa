import numpy as np
import pytest
from scipy.spatial import cKDTree

from porosph.sph.neighbours import (CURVES, VerletList, build_list, cell_index, cell_key,
                                 cell_order, max_displacement)


@pytest.mark.parametrize("curve", list(CURVES))
def test_verlet_list_matches_kdtree(curve):
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-1, 1, (3000, 3)), rng.uniform(5, 6, (500, 3))])
    nl = VerletList(0.2, 0.1, curve=curve)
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


@pytest.mark.parametrize("curve", list(CURVES))
def test_half_list_is_the_upper_triangle_in_ascending_order(curve):
    """The half list holds each pair once (j > i) and every particle's neighbours ascend:
    the pair loop's summation order (hence every committed record) does not depend on
    how the build visits cells.  A reused scratch buffer gives the same list."""
    rng = np.random.default_rng(5)
    x = np.concatenate([rng.uniform(-1, 1, (4000, 3)), rng.uniform(3, 3.5, (300, 3))])
    nl = VerletList(0.15, 0.1, half=True, curve=curve)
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


def test_cell_keys_invert_and_morton_keeps_neighbours_close():
    """Both cell keys invert; on a 60^3 lattice Morton order puts a particle's list
    neighbours nearer in memory than row-major order does (median |i - j|), with the same
    pairs."""
    dims = np.array([1000, 700, 2 ** 21 - 1], np.int64)
    rng = np.random.default_rng(7)
    for curve, cid in CURVES.items():
        for ix, iy, iz in rng.integers(0, 700, (200, 3)):
            assert cell_index(cell_key(ix, iy, iz, dims, cid), dims, cid) == (ix, iy, iz)
    g = np.arange(60) * 1.0
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    x += rng.uniform(-0.01, 0.01, x.shape)
    spread, pairs = {}, {}
    for curve in CURVES:
        nl = VerletList(2.0, 0.1, half=True, curve=curve)
        order = nl.rebuild(x)
        rows = np.repeat(np.arange(len(x)), np.diff(nl.offsets))
        spread[curve] = np.median(np.abs(nl.indices - rows))
        pairs[curve] = {(min(a, b), max(a, b)) for a, b in zip(order[rows], order[nl.indices])}
    assert pairs["morton"] == pairs["rows"]
    print("median |i - j|:", spread)
    assert spread["morton"] < 0.5 * spread["rows"]


def test_unknown_curve_is_refused():
    with pytest.raises(ValueError, match="curve='hilbert' is unknown"):
        VerletList(1.0, curve="hilbert")


def test_chunk_reach_covers_every_row_a_chunk_writes():
    """A chunk of the half-list pair loop writes its own rows and their neighbours: all of
    them lie in [bounds[t], reach[t]), and reach is the smallest such end."""
    from porosph.sph.equations import chunk_bounds, chunk_reach
    rng = np.random.default_rng(11)
    x = rng.uniform(0, 1, (3000, 3))
    nl = VerletList(0.12, 0.1, half=True)
    nl.rebuild(x)
    for nchunk in (1, 2, 3, 7):
        bounds = chunk_bounds(nl.offsets, nchunk)
        reach = chunk_reach(nl.offsets, nl.indices, bounds)
        for t in range(nchunk):
            rows = np.arange(bounds[t], bounds[t + 1])
            nbrs = nl.indices[nl.offsets[bounds[t]]:nl.offsets[bounds[t + 1]]]
            written = np.concatenate([rows, nbrs])
            assert written.min() >= bounds[t]
            assert reach[t] == max(written.max() + 1, bounds[t + 1])


def test_pairs_touching_drops_only_pairs_of_unmarked_particles():
    from porosph.sph.neighbours import pairs_touching
    rng = np.random.default_rng(3)
    x = rng.random((400, 3))
    order, keys, dims = cell_order(x, 0.15)
    xs = np.ascontiguousarray(x[order])
    offs, idx = build_list(xs, keys, dims, 0.15, True)
    keep = rng.random(400) < 0.5
    o2, i2 = pairs_touching(offs, idx, keep)
    want = {(i, j) for i in range(400) for j in idx[offs[i]:offs[i + 1]] if keep[i] or keep[j]}
    got = {(i, j) for i in range(400) for j in i2[o2[i]:o2[i + 1]]}
    assert got == want and 0 < len(got) < idx.size
    assert all((np.diff(i2[o2[i]:o2[i + 1]]) > 0).all() for i in range(400))  # still ascending
