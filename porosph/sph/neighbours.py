"""Cell-sorted Verlet neighbour lists (CSR), built in numba.

Particles are sorted by cell key (the caller permutes its arrays with the returned order),
so that every particle's neighbours lie close in memory.  The key orders the cells
row-major (``curve='rows'``, the default) or along the Morton (Z-order) curve, which keeps
the 27 cells around a cell closer in memory (no faster at 290k particles: the performance
chapter).  Cells are found by binary search in the sorted key array, not a dense grid:
fragments may fly metres apart.  The list holds all pairs closer than ``r_list`` = kernel
support + skin; it stays valid until some particle has moved by more than skin/2 since the
build (``needs_rebuild``).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np


#: cell orderings: Morton (Z-order) interleaves the bits of the three cell indices
CURVES = {"morton": 0, "rows": 1}
MORTON_BITS = 21  # per axis: 3 x 21 bits fit an int64 key


def curve_id(curve: str) -> int:
    if curve not in CURVES:
        raise ValueError(f"curve={curve!r} is unknown; valid: {list(CURVES)}")
    return CURVES[curve]


@nb.njit(cache=True)
def _spread(v):
    # the 21 low bits of v to every third bit
    v &= 0x1FFFFF
    v = (v | (v << 32)) & 0x1F00000000FFFF
    v = (v | (v << 16)) & 0x1F0000FF0000FF
    v = (v | (v << 8)) & 0x100F00F00F00F00F
    v = (v | (v << 4)) & 0x10C30C30C30C30C3
    v = (v | (v << 2)) & 0x1249249249249249
    return v


@nb.njit(cache=True)
def _compress(v):
    # inverse of _spread: every third bit back to the 21 low bits
    v &= 0x1249249249249249
    v = (v | (v >> 2)) & 0x10C30C30C30C30C3
    v = (v | (v >> 4)) & 0x100F00F00F00F00F
    v = (v | (v >> 8)) & 0x1F0000FF0000FF
    v = (v | (v >> 16)) & 0x1F00000000FFFF
    v = (v | (v >> 32)) & 0x1FFFFF
    return v


@nb.njit(cache=True)
def cell_key(ix, iy, iz, dims, curve):
    """Key of cell (ix, iy, iz) of a grid of ``dims`` cells along ``curve`` (CURVES)."""
    if curve == 0:
        return (_spread(ix) << 2) | (_spread(iy) << 1) | _spread(iz)
    return (ix * dims[1] + iy) * dims[2] + iz


@nb.njit(cache=True)
def cell_index(k, dims, curve):
    """(ix, iy, iz) of a cell key: the inverse of :func:`cell_key`."""
    if curve == 0:
        return _compress(k >> 2), _compress(k >> 1), _compress(k)
    return k // (dims[1] * dims[2]), (k // dims[2]) % dims[1], k % dims[2]


@nb.njit(cache=True)
def _keys(c, dims, curve):
    key = np.empty(c.shape[0], np.int64)
    for i in range(c.shape[0]):
        key[i] = cell_key(c[i, 0], c[i, 1], c[i, 2], dims, curve)
    return key


def cell_order(x: np.ndarray, cell: float, curve: str = "rows"):
    """Return (order, sorted keys, cell dims) sorting particles by their cell along the
    space-filling ``curve`` ('morton' or 'rows')."""
    cid = curve_id(curve)
    lo = x.min(axis=0)
    c = np.floor((x - lo) / cell).astype(np.int64)
    dims = c.max(axis=0) + 1
    if cid == CURVES["morton"] and dims.max() >= 2 ** MORTON_BITS:
        raise ValueError(f"the particles span {int(dims.max())} cells along an axis; the "
                         f"Morton key holds at most {2 ** MORTON_BITS - 1} (use curve='rows')")
    key = _keys(c, dims, cid)
    order = np.argsort(key, kind="stable")
    return order, key[order], dims


@nb.njit(cache=True)
def _cell_ranges(keys):
    # unique keys and [start, end) of each in the sorted key array
    n = keys.shape[0]
    nc = 1
    for i in range(1, n):
        if keys[i] != keys[i - 1]:
            nc += 1
    ukeys = np.empty(nc, np.int64)
    start = np.empty(nc + 1, np.int64)
    ukeys[0] = keys[0]
    start[0] = 0
    k = 0
    for i in range(1, n):
        if keys[i] != keys[i - 1]:
            k += 1
            ukeys[k] = keys[i]
            start[k] = i
    start[nc] = n
    return ukeys, start


@nb.njit(cache=True)
def _find(ukeys, key):
    i = np.searchsorted(ukeys, key)
    if i < ukeys.shape[0] and ukeys[i] == key:
        return i
    return -1


@nb.njit(parallel=True, cache=True)
def _neighbour_cells(ukeys, dims, curve):
    # the occupied cells among the 27 around every occupied cell, in ascending cell order,
    # found once per cell by binary search
    nc = ukeys.shape[0]
    ncell = np.full((nc, 27), -1, np.int64)
    d1 = dims[1]
    d2 = dims[2]
    for c in nb.prange(nc):
        cx, cy, cz = cell_index(ukeys[c], dims, curve)
        m = 0
        for ox in range(-1, 2):
            ix = cx + ox
            if ix < 0 or ix >= dims[0]:
                continue
            for oy in range(-1, 2):
                iy = cy + oy
                if iy < 0 or iy >= d1:
                    continue
                for oz in range(-1, 2):
                    iz = cz + oz
                    if iz < 0 or iz >= d2:
                        continue
                    f = _find(ukeys, cell_key(ix, iy, iz, dims, curve))
                    if f >= 0:
                        ncell[c, m] = f
                        m += 1
        # ascending (row-major keys already are; Morton keys are not): every particle's
        # neighbours then ascend in index
        for a in range(1, m):
            f = ncell[c, a]
            b = a - 1
            while b >= 0 and ncell[c, b] > f:
                ncell[c, b + 1] = ncell[c, b]
                b -= 1
            ncell[c, b + 1] = f
    return ncell


@nb.njit(cache=True)
def _cells_to_visit(ncell, half):
    # a half list looks only at the cells f >= c (particles are sorted by cell, so every
    # j > i lies there); ascending order kept, rows padded with -1
    if not half:
        return ncell
    vc = np.full(ncell.shape, -1, np.int64)
    for c in range(ncell.shape[0]):
        k = 0
        for m in range(ncell.shape[1]):
            f = ncell[c, m]
            if f < 0:
                break
            if f >= c:
                vc[c, k] = f
                k += 1
    return vc


@nb.njit(cache=True)
def _candidate_slots(start, vc):
    # slot of every particle in the scratch buffer: room for all its candidates (the
    # particles of the cells it visits), so one distance pass can fill it
    n = start[start.shape[0] - 1]
    slot = np.empty(n + 1, np.int64)
    slot[0] = 0
    for c in range(start.shape[0] - 1):
        room = 0
        for m in range(vc.shape[1]):
            if vc[c, m] < 0:
                break
            room += start[vc[c, m] + 1] - start[vc[c, m]]
        for i in range(start[c], start[c + 1]):
            slot[i + 1] = slot[i] + room
    return slot


@nb.njit(parallel=True, cache=True)
def _scan(x, start, vc, r2, half, slot, scratch, count):
    """One distance pass over the cells each cell visits (``vc``): the neighbours of i go
    to scratch[slot[i]:], ascending in j; a half list starts its own cell after i."""
    for c in nb.prange(start.shape[0] - 1):
        for i in range(start[c], start[c + 1]):
            xi = x[i, 0]
            yi = x[i, 1]
            zi = x[i, 2]
            p = slot[i]
            for m in range(vc.shape[1]):
                f = vc[c, m]
                if f < 0:
                    break
                j0 = i + 1 if (half and f == c) else start[f]
                for j in range(j0, start[f + 1]):
                    dx = xi - x[j, 0]
                    dy = yi - x[j, 1]
                    dz = zi - x[j, 2]
                    if dx * dx + dy * dy + dz * dz < r2 and j != i:
                        scratch[p] = j
                        p += 1
            count[i] = p - slot[i]


@nb.njit(parallel=True, cache=True)
def _compact(slot, scratch, count, offs, idx):
    for i in nb.prange(count.shape[0]):
        a = offs[i]
        b = slot[i]
        for k in range(count[i]):
            idx[a + k] = scratch[b + k]


def build_list(x_sorted: np.ndarray, keys_sorted: np.ndarray, dims, r_list: float,
               half: bool = False, scratch: np.ndarray | None = None, curve: str = "rows"):
    """CSR list (offsets[N+1], indices) of all pairs with |x_i - x_j| < r_list; with
    ``half`` only j > i (each pair once).  Each particle's neighbours ascend in index.

    ``x_sorted`` must already be in the order returned by :func:`cell_order` with cell size
    r_list and the same ``curve``.  ``scratch``: an int32 work array to reuse between
    builds (grown when short); the one used is returned as a third value when given."""
    ukeys, start = _cell_ranges(keys_sorted)
    vc = _cells_to_visit(_neighbour_cells(ukeys, np.asarray(dims, np.int64),
                                          curve_id(curve)), half)
    slot = _candidate_slots(start, vc)
    need = int(slot[-1])
    keep = scratch is not None
    if scratch is None or scratch.size < need:
        scratch = np.empty(int(need * 1.25) + 1 if keep else need, np.int32)
    n = x_sorted.shape[0]
    count = np.empty(n, np.int64)
    _scan(x_sorted, start, vc, float(r_list) ** 2, half, slot, scratch, count)
    offs = np.zeros(n + 1, np.int64)
    np.cumsum(count, out=offs[1:])
    idx = np.empty(offs[n], np.int32)
    _compact(slot, scratch, count, offs, idx)
    return (offs, idx, scratch) if keep else (offs, idx)


@nb.njit(cache=True)
def pairs_touching(offsets, nbrs, keep):
    """The CSR list without the pairs in which neither particle is ``keep``-marked (e.g.
    pairs of two mirror ghosts, whose sums nobody reads); rows keep their order."""
    n = offsets.shape[0] - 1
    offs = np.zeros(n + 1, np.int64)
    idx = np.empty(offsets[n], np.int32)
    k = 0
    for i in range(n):
        for e in range(offsets[i], offsets[i + 1]):
            j = nbrs[e]
            if keep[i] or keep[j]:
                idx[k] = j
                k += 1
        offs[i + 1] = k
    return offs, idx[:k].copy()


@nb.njit(cache=True)
def max_displacement(x, x0):
    """Largest displacement since the build, after removing the best common translation.

    A uniform translation changes no pair distance, so the list stays valid while
    2 max_i |d_i - c| < skin for any common c; c is the mid-range of the displacements
    (bodies flying at 25 m/s would otherwise force a rebuild every step)."""
    n = x.shape[0]
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for i in range(n):
        for q in range(3):
            d = x[i, q] - x0[i, q]
            if d < lo[q]:
                lo[q] = d
            if d > hi[q]:
                hi[q] = d
    c = 0.5 * (lo + hi)
    m = 0.0
    for i in range(n):
        d0 = x[i, 0] - x0[i, 0] - c[0]
        d1 = x[i, 1] - x0[i, 1] - c[1]
        d2 = x[i, 2] - x0[i, 2] - c[2]
        r = d0 * d0 + d1 * d1 + d2 * d2
        if r > m:
            m = r
    return np.sqrt(m)


class VerletList:
    """Neighbour list with a skin, rebuilt when any particle moved more than skin/2; cells
    ordered along ``curve`` (CURVES)."""

    def __init__(self, support: float, skin_fraction: float = 0.1, half: bool = False,
                 curve: str = "rows"):
        if skin_fraction < 0:
            raise ValueError(f"skin_fraction={skin_fraction} must be >= 0")
        curve_id(curve)
        self.curve = curve
        self.support = float(support)
        self.skin = skin_fraction * self.support
        self.r_list = self.support + self.skin
        self.half = bool(half)
        self.offsets = None
        self.indices = None
        self.x_built = None
        self.builds = 0
        self.scratch = np.empty(0, np.int32)  # candidate slots, kept between builds

    def needs_rebuild(self, x: np.ndarray) -> bool:
        if self.offsets is None or self.x_built.shape != x.shape:
            return True
        return max_displacement(x, self.x_built) > 0.5 * self.skin

    def rebuild(self, x: np.ndarray):
        """Sort by cell and build.  Returns the permutation the caller must apply to every
        per-particle array (x included) before using the list."""
        order, keys, dims = cell_order(x, self.r_list, self.curve)
        xs = np.ascontiguousarray(x[order])
        self.offsets, self.indices, self.scratch = build_list(
            xs, keys, dims, self.r_list, self.half, self.scratch, self.curve)
        self.x_built = xs.copy()
        self.builds += 1
        return order


@nb.njit(cache=True)
def max_displacement_axial(x, x0):
    """Largest displacement since the build after removing a common *axial* shift only.

    Unlike the 3-D check (any common translation), a radial shift is not a symmetry here:
    ghosts move the other way."""
    lo = np.inf
    hi = -np.inf
    for i in range(x.shape[0]):
        d = x[i, 2] - x0[i, 2]
        lo = min(lo, d)
        hi = max(hi, d)
    c = 0.5 * (lo + hi)
    m = 0.0
    for i in range(x.shape[0]):
        d0 = x[i, 0] - x0[i, 0]
        d2 = x[i, 2] - x0[i, 2] - c
        m = max(m, d0 * d0 + d2 * d2)
    return math.sqrt(m)
