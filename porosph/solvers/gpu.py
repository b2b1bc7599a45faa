"""GPU backend (numba-cuda): the 3-D pair loop on an NVIDIA GPU.

:class:`GpuIntegrator` is the 3-D :class:`~porosph.sph.integrator.Integrator` with its pair loop
-- the kernel-gradient correction and every rate (equations.rates_row, correction.
correction_row: the same functions the CPU compiles, compiled here for the device, one
thread per particle, gather form, no atomics, float64) -- on the GPU.  The neighbour list
is built on the CPU and uploaded when it is rebuilt; the EOS, yield and the kick-drift-kick
stay on the host, so each evaluation moves the packed rows (15 doubles per particle) to the
device and the rates back.  Without a GPU, ``NUMBA_ENABLE_CUDASIM=1`` runs the kernels in
numba's CUDA simulator (with ``NUMBA_DISABLE_JIT=1`` so that the simulated threads can call
the shared functions as Python): that is how the tests check it against the CPU path.
"""
from __future__ import annotations

import functools

from ..sph import correction, equations
from ..sph.integrator import Integrator

try:
    from numba import cuda
except ImportError:  # pragma: no cover - numba-cuda is in environment.txt
    cuda = None

#: threads per block of the pair-loop kernels
THREADS_PER_BLOCK = 128


def cuda_module():
    """numba's CUDA module, or a RuntimeError saying what is missing."""
    if cuda is None:
        raise RuntimeError("device='gpu' needs numba-cuda (pip install numba-cuda)")
    import os
    if not cuda.is_available():
        raise RuntimeError("device='gpu': no CUDA GPU is available here (set "
                           "NUMBA_ENABLE_CUDASIM=1 NUMBA_DISABLE_JIT=1 to run the kernels "
                           "in numba's simulator)")
    env = os.environ
    if env.get("NUMBA_ENABLE_CUDASIM") == "1" and env.get("NUMBA_DISABLE_JIT") != "1":
        raise RuntimeError("device='gpu' in numba's CUDA simulator also needs "
                           "NUMBA_DISABLE_JIT=1 (the simulated threads call the shared "
                           "pair functions as Python)")
    return cuda


def _rates_kernel(D, s, mu, csig, C, corrected, offsets, nbrs, h, kind, alpha, beta, lav,
                  acc, drho, ds, du_stress, du_av, vsig):
    i = cuda.grid(1)
    if i < D.shape[0]:
        equations.rates_row(D, s, mu, csig, C, corrected, offsets, nbrs, h, kind, alpha,
                            beta, lav, acc, drho, ds, du_stress, du_av, vsig, i)


def _correction_kernel(D, offsets, nbrs, h, kind, C, balsara):
    i = cuda.grid(1)
    if i < D.shape[0]:
        correction.correction_row(D, offsets, nbrs, h, kind, C, i, balsara)


@functools.lru_cache(maxsize=None)
def kernels():
    """The device kernels (rates, correction), compiled once per process."""
    cuda_module()
    return cuda, cuda.jit(_rates_kernel), cuda.jit(_correction_kernel)


class GpuIntegrator(Integrator):
    """The 3-D solver with its pair loop on the GPU (same scheme, material model, time step
    and checkpoints as :class:`~porosph.sph.integrator.Integrator`)."""

    device = "gpu"

    def __init__(self, particles, spacing, settings=None, **kw):
        if settings is not None and settings.artificial_stress > 0:
            raise ValueError(f"artificial_stress={settings.artificial_stress} is not available "
                             "on the GPU: valid there is 0")
        if kw.get("pairs", "full") != "full":
            raise ValueError("pairs must be 'full' on the GPU (gather form)")
        kw["pairs"] = "full"
        self._cuda, self._rates_kernel, self._correction_kernel = kernels()
        self._dev_builds = -1
        super().__init__(particles, spacing, settings, **kw)

    def _upload_list(self):
        """The neighbour list on the device, uploaded after every rebuild."""
        nl = self.nlist
        if self._dev_builds != nl.builds:
            to = self._cuda.to_device
            self._d_offsets, self._d_nbrs = to(nl.offsets), to(nl.indices)
            self._dev_builds = nl.builds

    def _evaluate(self, v, rho, s):
        st, cuda = self.settings, self._cuda
        self.project_state(v, rho, s)
        self._upload_list()
        n = self.P.n
        blocks = (n + THREADS_PER_BLOCK - 1) // THREADS_PER_BLOCK
        to = cuda.to_device
        d_D, d_s, d_mu, d_c = to(self._D), to(self._s_y), to(self._mu), to(self.csig)
        d_C = to(self._C)
        corrected = st.gradient_correction
        if corrected:
            self._correction_kernel[blocks, THREADS_PER_BLOCK](
                d_D, self._d_offsets, self._d_nbrs, self.h, self.kind, d_C, st.balsara)
        out = [cuda.device_array_like(a) for a in (self.acc, self.drho, self.ds, self.dus,
                                                   self.dua, self.vsig)]
        self._rates_kernel[blocks, THREADS_PER_BLOCK](
            d_D, d_s, d_mu, d_c, d_C, corrected, self._d_offsets, self._d_nbrs, self.h,
            self.kind, st.alpha, st.beta, st.av_length, *out)
        for host, dev in zip((self.acc, self.drho, self.ds, self.dus, self.dua, self.vsig),
                             out):
            dev.copy_to_host(host)
        if corrected:
            d_C.copy_to_host(self._C)
