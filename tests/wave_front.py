"""Shared by the P-wave tests of the 3-D and the axisymmetric solver."""
import numpy as np


def front_speed(it, core_of, d, v0, marks=(1.5e-3, 2.5e-3, 3.5e-3, 4.5e-3)):
    """Speed of the compression front running up +z from z = 0, where two halves met with
    +-v0/2: at each time mark, the position where the mean v_z of the layers in the
    ``core_of(x)`` column (layers at (k + 1/2) d) crosses -v0/4; a line fit gives the
    speed."""
    times, fronts = [], []
    for t_mark in marks:
        while it.t < t_mark:
            it.step()
        Q = it.P
        core = core_of(Q.x) & (Q.x[:, 2] > 0)
        z = np.floor(Q.x[core, 2] / d).astype(int)
        vz = np.bincount(z, Q.v[core, 2]) / np.maximum(np.bincount(z), 1)
        zz = (np.arange(len(vz)) + 0.5) * d
        # first layer (from the centre) still moving at more than half the initial speed
        k = np.argmax(vz < -0.25 * v0)
        times.append(it.t)
        fronts.append(np.interp(-0.25 * v0, [vz[k], vz[k - 1]], [zz[k], zz[k - 1]]))
    return np.polyfit(times, fronts, 1)[0]
