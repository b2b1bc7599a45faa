"""Quarter symmetry: a head-on collision on the axis-centred lattice simulated as one quarter.

Two bodies on the axis-centred cubic lattice (``anchor="centred"``), unrotated and not
jittered, are mirror-symmetric about the planes x = 0 and y = 0, which both contain the
collision axis, and so is everything that follows.  Only the quarter x > 0, y > 0 is
simulated; particles within list range of a plane see its mirror images (ghosts):

* across x = 0:  x, v_x, S_xy, S_xz change sign;
* across y = 0:  y, v_y, S_xy, S_yz change sign;
* across both:   x, y, v_x, v_y, S_xz, S_yz change sign (S_xy is even).

The pair loop is the 3-D one over the quarter plus ghosts: by default the half list (each
pair once, as the full 3-D solver), or ``pairs="full"`` (gather form, particle rows only);
the two differ in summation order only.  Outcome analysis, energies and snapshots see the
full body rebuilt from the four images (:meth:`MirrorIntegrator.state`), so a record is the
same record a full run would write.
The corner-anchored lattice of the paper has no such symmetry and always runs in full.
"""
from __future__ import annotations

import numba as nb
import numpy as np

from ..sph import correction, equations
from ..sph.integrator import Integrator
from ..sph.kernels import smoothing_lengths
from ..sph.neighbours import build_list, cell_order, max_displacement_axial, pairs_touching
from ..sph.particles import Particles

# sign of [x, y, z] and of S [xx, yy, zz, xy, xz, yz] under each image (0: the particle)
POS_SIGN = np.array([[1, 1, 1], [-1, 1, 1], [1, -1, 1], [-1, -1, 1]], float)
S_SIGN = np.array([[1, 1, 1, 1, 1, 1], [1, 1, 1, -1, -1, 1], [1, 1, 1, -1, 1, -1],
                   [1, 1, 1, 1, -1, -1]], float)


def has_quarter_symmetry(x: np.ndarray, tol: float = 1e-9) -> bool:
    """True if the point set is mirror-symmetric about x = 0 and y = 0 with no point on
    either plane (the condition for the quarter run)."""
    if (np.abs(x[:, 0]) < tol).any() or (np.abs(x[:, 1]) < tol).any():
        return False
    key = np.round(x / tol).astype(np.int64)
    ref = {tuple(k) for k in key}
    for s in POS_SIGN[1:]:
        if any(tuple(k) not in ref for k in np.round(x * s / tol).astype(np.int64)):
            return False
    return True


def full_from_quarter(P: Particles, p: np.ndarray | None = None):
    """The full body (four mirror images of the quarter, pid offset by image) and its
    pressures, for analysis, energies and snapshots."""
    n = P.n
    parts = []
    for k in range(4):
        parts.append(dict(x=P.x * POS_SIGN[k], v=P.v * POS_SIGN[k], s=P.s * S_SIGN[k]))
    full = Particles(
        x=np.concatenate([q["x"] for q in parts]), v=np.concatenate([q["v"] for q in parts]),
        m=np.tile(P.m, 4), rho=np.tile(P.rho, 4), rho_ref=np.tile(P.rho_ref, 4),
        k_ref=np.tile(P.k_ref, 4), s=np.concatenate([q["s"] for q in parts]),
        u_stress=np.tile(P.u_stress, 4), u_av=np.tile(P.u_av, 4), body=np.tile(P.body, 4),
        pid=np.concatenate([P.pid + k * n for k in range(4)]))
    return full, (None if p is None else np.tile(p, 4))


@nb.njit(parallel=True, cache=True)
def pack_images(D_real, src, image, pos_sign, s_sign, D):
    """Rows of the sorted particle+ghost set (see GhostIntegrator): the particle's packed
    row (equations.pack_row) mirrored by its image: positions, velocities and the odd
    stress components change sign."""
    for r in nb.prange(src.shape[0]):
        i = src[r]
        k = image[r]
        for q in range(equations.PACK_WIDTH):
            D[r, q] = D_real[i, q]
        for q in range(3):
            D[r, equations.X0 + q] *= pos_sign[k, q]
            D[r, equations.V0 + q] *= pos_sign[k, q]
        for q in range(6):
            D[r, equations.TAU0 + q] *= s_sign[k, q]


@nb.njit(parallel=True, cache=True)
def mirror_tensor_rows(T, real_row, src, image, s_sign):
    """Rows of a symmetric tensor field (xx yy zz xy xz yz) for the mirror ghosts: the
    source particle's row with the components odd under the image's mirror negated."""
    for r in nb.prange(src.shape[0]):
        k = image[r]
        if k == 0:
            continue
        i = real_row[src[r]]
        for q in range(6):
            T[r, q] = T[i, q] * s_sign[k, q]


@nb.njit(parallel=True, cache=True)
def reflect_across(x, v, s, acc, ds, axis):
    """Particles that drifted across the mirror plane x[axis] = 0 (axis 0 or 1) are their
    own mirror images: put them back.  The components odd under that mirror change sign:
    x, v and the acceleration along the axis, and the stress and its rate in xy and xz
    (axis 0) or xy and yz (axis 1) -- the rates too, since the step's predictor still
    reads them.  Returns how many were moved."""
    odd = 4 if axis == 0 else 5
    n = 0
    for i in nb.prange(x.shape[0]):
        if x[i, axis] < 0.0:
            x[i, axis] = -x[i, axis]
            v[i, axis] = -v[i, axis]
            acc[i, axis] = -acc[i, axis]
            s[i, 3] = -s[i, 3]
            s[i, odd] = -s[i, odd]
            ds[i, 3] = -ds[i, 3]
            ds[i, odd] = -ds[i, odd]
            n += 1
    return n


class GhostIntegrator(Integrator):
    """Base of the solvers that simulate part of a mirror-symmetric scene: the neighbour
    list covers the simulated particles and their mirror ghosts (rebuilt when a particle
    moved more than skin/2 or was reflected back across a plane).  Subclasses name their
    ``mirror_axes`` and the list forms their pair loops have (``pair_forms``, the default
    first), and set up their buffers in ``_on_rebuild``; after a rebuild, ``_src`` and
    ``_image`` give the source particle and the image (0: the particle itself, k:
    ``POS_SIGN[k]``) of every row of the sorted list."""

    pair_forms: tuple = ("full",)
    checkpointable = False  # subclasses whose state is all in checkpoint_state set True

    def __init__(self, particles, spacing, settings=None, pairs=None, **kw):
        pairs = self.pair_forms[0] if pairs is None else pairs
        if pairs not in self.pair_forms:
            raise ValueError(f"pairs={pairs!r} is not available in {type(self).__name__}: "
                             f"valid {list(self.pair_forms)}")
        kw["pairs"] = pairs
        if settings is not None and settings.artificial_stress > 0:
            raise ValueError(f"artificial_stress={settings.artificial_stress} is not available in "
                             f"{type(self).__name__}: valid there is 0 (3-D Integrator only)")
        self._built = None
        self.ghost_count = 0
        super().__init__(particles, spacing, settings, **kw)

    def _on_rebuild(self, m: int) -> None:
        raise NotImplementedError

    def _maybe_rebuild(self, reflect: bool = True):
        P = self.P
        flipped = 0
        # reflect=False (inside a Heun step, whose start-of-step copies are not mirrored):
        # a particle left across a plane is still mirrored right, its ghost built from it
        for axis in (self.mirror_axes if reflect else ()):
            flipped += reflect_across(P.x, P.v, P.s, self.acc, self.ds, axis)
        if self.reflections is not None:  # None: resumed from a checkpoint without the count
            self.reflections += flipped
        if (self._built is not None and not flipped
                and max_displacement_axial(P.x, self._built) <= 0.5 * self.nlist.skin):
            return
        self._build_list(P.x)
        self.nlist.builds += 1

    def _build_list(self, x):
        """The list of the particles at positions ``x`` and their ghosts (``x`` is kept as
        the build's anchor); the same ``x`` always gives the same list."""
        nl = self.nlist
        near = [x[:, a] < nl.r_list for a in self.mirror_axes]
        src = [np.arange(len(x))] + [np.flatnonzero(c) for c in near]
        if len(near) == 2:
            src.append(np.flatnonzero(near[0] & near[1]))
        image = np.concatenate([np.full(len(a), k, np.int64) for k, a in enumerate(src)])
        src = np.concatenate(src)
        X = x[src] * POS_SIGN[image]
        order, keys, dims = cell_order(X, nl.r_list, nl.curve)
        self._src = np.ascontiguousarray(src[order])
        self._image = np.ascontiguousarray(image[order])
        nl.offsets, nl.indices, nl.scratch = build_list(
            np.ascontiguousarray(X[order]), keys, dims, nl.r_list, nl.half, nl.scratch,
            nl.curve)
        if nl.half:  # a pair of two ghosts adds only to ghost rows, which are dropped
            nl.offsets, nl.indices = pairs_touching(nl.offsets, nl.indices,
                                                    self._image == 0)
        self._built = x.copy()
        nl.x_built = self._built  # the anchor a checkpoint keeps
        self.ghost_count = len(src) - len(x)
        self._on_rebuild(len(src))

    def restore_state(self, d) -> None:
        """Continue from :meth:`checkpoint_state` bit for bit: the particles keep their
        order (only the list rows are sorted), and the list is rebuilt from the anchor of
        the last build."""
        self._restore_arrays(d)
        self._build_list(np.ascontiguousarray(d["x_built"]))
        self._restore_clock(d)


class MirrorIntegrator(GhostIntegrator):
    """:class:`~porosph.sph.integrator.Integrator` for the quarter x > 0, y > 0 of a collision
    with two mirror planes (see the module docstring); same scheme and material model."""

    geometry = "quarter"
    mirror_axes = (0, 1)
    pair_forms = ("half", "full")
    checkpointable = True

    def state(self):
        """(full body, its pressures) rebuilt from the four images."""
        return full_from_quarter(self.P, self.p)

    def _on_rebuild(self, m):
        self._real_row = np.empty(self.P.n, np.int64)
        real = self._image == 0
        self._real_row[self._src[real]] = np.flatnonzero(real)
        self._Dc = np.zeros((m, equations.PACK_WIDTH), self._D.dtype)
        self._sc = np.zeros((m, 6))
        self._muc = np.zeros(m)
        self._csc = np.zeros(m)
        self._Cc = np.zeros((m if self.settings.gradient_correction else 1, 6))
        # per-row smoothing lengths (NumericalSettings.variable_h): each image its particle's
        self._hvc = np.zeros(m) if self.settings.variable_h else None
        self._out = dict(acc=np.zeros((m, 3)), drho=np.zeros(m), ds=np.zeros((m, 6)),
                         dus=np.zeros(m), dua=np.zeros(m), vsig=np.zeros(m))
        if self.pairs == "half":
            self._chunk(m)

    def _chunk(self, m):
        """Per-thread buffers over all m rows (zeroed by the kernels) and their row ranges."""
        nchunk = max(1, nb.get_num_threads())
        self._buf = np.empty((nchunk, m, equations.BUF_WIDTH))
        self._bounds = equations.chunk_bounds(self.nlist.offsets, nchunk)
        self._reach = equations.chunk_reach(self.nlist.offsets, self.nlist.indices,
                                            self._bounds)

    def _evaluate(self, v, rho, s):
        st = self.settings
        half = self.pairs == "half"
        if half and self._buf.shape[0] != max(1, nb.get_num_threads()):
            self._chunk(self._Dc.shape[0])  # the thread count changed: new chunks
        self.project_state(v, rho, s)
        if st.variable_h:  # a scalar of the particle: its images take it unchanged
            smoothing_lengths(self.P.m, rho, self.h, self._v0, self._hv)
            np.take(self._hv, self._src, out=self._hvc)
        pack_images(self._D, self._src, self._image, POS_SIGN, S_SIGN, self._Dc)
        # the pair loop reads S, mu and c of the rows it evaluates, the particles themselves
        np.take(self._s_y, self._src, axis=0, out=self._sc)
        np.take(self._mu, self._src, out=self._muc)
        np.take(self.csig, self._src, out=self._csc)
        offs, nbrs = self.nlist.offsets, self.nlist.indices
        real = self._image == 0
        corrected = st.gradient_correction
        # the particles' correction matrices, then their images' (C is a tensor); in the
        # half list the ghost rows' own sums are incomplete and are overwritten so too
        if corrected and half:
            correction.correction_half(self._Dc, offs, nbrs, self._bounds, self._reach,
                                      self.h, self.kind, self._buf, self._Cc, st.balsara,
                                      self._hvc)
        elif corrected:
            correction.correction_full(self._Dc, offs, nbrs, self.h, self.kind, real,
                                      self._Cc, st.balsara)
        if corrected:
            mirror_tensor_rows(self._Cc, self._real_row, self._src, self._image, S_SIGN)
        if st.balsara:  # a scalar: each image takes its particle's factor
            self._Dc[:, equations.BAL] = self._Dc[self._real_row[self._src], equations.BAL]
        o = self._out
        if half:  # ghost rows accumulate too (their pairs with particles); they are dropped
            equations.rates_half(self._Dc, self._sc, self._muc, self._csc, self._Cc,
                                 corrected, offs, nbrs, self._bounds, self._reach, self.h,
                                 self.kind, st.alpha, st.beta, st.av_length, self._buf,
                                 o["acc"],
                                 o["drho"], o["ds"], o["dus"], o["dua"], o["vsig"], self._hvc,
                                 None)
        else:
            equations.rates(self._Dc, self._sc, self._muc, self._csc, self._Cc, corrected,
                            offs, nbrs, self.h, self.kind, st.alpha, st.beta, st.av_length,
                            o["acc"],
                            o["drho"], o["ds"], o["dus"], o["dua"], o["vsig"], real)
        rr = self._real_row
        self.acc[:] = o["acc"][rr]
        self.drho[:] = o["drho"][rr]
        self.ds[:] = o["ds"][rr]
        self.dus[:] = o["dus"][rr]
        self.dua[:] = o["dua"][rr]
        self.vsig[:] = o["vsig"][rr]
