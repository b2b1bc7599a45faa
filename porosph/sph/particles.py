"""Particle arrays: the whole state of a simulation as plain numpy arrays."""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

TARGET = 0
PROJECTILE = 1


@dataclass
class Particles:
    """State of N SPH particles (SI units).

    x, v: positions and velocities (N, 3); m: masses; rho: density; rho_ref, k_ref: the
    reference (zero-pressure) density and bulk modulus of each particle's current elastic
    line (moving reference state); s: deviatoric stress [xx, yy, zz, xy, xz, yz] (N, 6);
    u_stress, u_av: specific work done by the stress and by artificial viscosity (energy
    bookkeeping); body: 0 target, 1 projectile; pid: original index (arrays get re-sorted).
    """

    x: np.ndarray
    v: np.ndarray
    m: np.ndarray
    rho: np.ndarray
    rho_ref: np.ndarray
    k_ref: np.ndarray
    s: np.ndarray
    u_stress: np.ndarray
    u_av: np.ndarray
    body: np.ndarray
    pid: np.ndarray

    @classmethod
    def create(cls, x, v, m, rho, k_ref, body):
        n = len(x)
        x = np.ascontiguousarray(x, float)
        return cls(x=x, v=np.ascontiguousarray(v, float), m=np.asarray(m, float).copy(),
                   rho=np.asarray(rho, float).copy(), rho_ref=np.asarray(rho, float).copy(),
                   k_ref=np.asarray(k_ref, float).copy(), s=np.zeros((n, 6)),
                   u_stress=np.zeros(n), u_av=np.zeros(n),
                   body=np.asarray(body, np.int8).copy(), pid=np.arange(n, dtype=np.int64))

    @property
    def n(self) -> int:
        return self.x.shape[0]

    def permute(self, order: np.ndarray) -> None:
        for f in fields(self):
            setattr(self, f.name, np.ascontiguousarray(getattr(self, f.name)[order]))

    def copy(self) -> "Particles":
        return Particles(**{f.name: getattr(self, f.name).copy() for f in fields(self)})

    def in_original_order(self) -> "Particles":
        c = self.copy()
        c.permute(np.argsort(self.pid))
        return c
