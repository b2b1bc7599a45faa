"""Elementwise state updates of the time integrators (one pass over the particles each):
the leapfrog's kick, drift and prediction, and Heun's average of two rate evaluations."""
from __future__ import annotations

import numba as nb


@nb.njit(parallel=True, cache=True)
def kick(v, acc, rho, drho, s, ds, us, dus, ua, dua, dt):
    for i in nb.prange(v.shape[0]):
        for q in range(3):
            v[i, q] += dt * acc[i, q]
        rho[i] += dt * drho[i]
        for q in range(6):
            s[i, q] += dt * ds[i, q]
        us[i] += dt * dus[i]
        ua[i] += dt * dua[i]


@nb.njit(parallel=True, cache=True)
def drift(x, v, dt):
    for i in nb.prange(x.shape[0]):
        for q in range(3):
            x[i, q] += dt * v[i, q]


@nb.njit(parallel=True, cache=True)
def predict(v, acc, rho, drho, s, ds, dt, v_p, rho_p, s_p):
    for i in nb.prange(v.shape[0]):
        for q in range(3):
            v_p[i, q] = v[i, q] + dt * acc[i, q]
        rho_p[i] = rho[i] + dt * drho[i]
        for q in range(6):
            s_p[i, q] = s[i, q] + dt * ds[i, q]


@nb.njit(parallel=True, cache=True)
def heun_combine(x0, v0, rho0, s0, us0, ua0, a0, drho0, ds0, dus0, dua0,
                 v1, a1, drho1, ds1, dus1, dua1, dt, x, v, rho, s, us, ua):
    """y = y0 + dt/2 (f0 + f*): positions with the mean of v0 and the predicted v."""
    half = 0.5 * dt
    for i in nb.prange(x.shape[0]):
        for q in range(3):
            x[i, q] = x0[i, q] + half * (v0[i, q] + v1[i, q])
            v[i, q] = v0[i, q] + half * (a0[i, q] + a1[i, q])
        rho[i] = rho0[i] + half * (drho0[i] + drho1[i])
        for q in range(6):
            s[i, q] = s0[i, q] + half * (ds0[i, q] + ds1[i, q])
        us[i] = us0[i] + half * (dus0[i] + dus1[i])
        ua[i] = ua0[i] + half * (dua0[i] + dua1[i])

