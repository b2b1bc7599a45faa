"""The GPU backend (porosph.solvers.gpu) against the CPU path, in numba's CUDA simulator.

The simulator runs every device thread as Python (NUMBA_ENABLE_CUDASIM=1 with
NUMBA_DISABLE_JIT=1), so it checks the backend's plumbing -- uploads, the one-thread-per-
particle launch, the neighbour list re-uploaded after rebuilds, the rates copied back into
the permuted arrays -- on a few hundred particles; its speed is measured only on a GPU.
"""
import json
import os
import subprocess
import sys
import textwrap

import pytest

from porosph.solvers.contract import check_device, solver_class

pytest.importorskip("numba.cuda")

SCRIPT = textwrap.dedent('''
    import copy, json
    import numpy as np
    from porosph import physics, scenes
    from porosph.sph import diagnostics as dg
    from porosph.solvers.gpu import GpuIntegrator
    from porosph.sph.integrator import Integrator
    from porosph.sph.kernels import SUPPORT

    sc = scenes.collision(0.02, 0.015, 0.35, 10.0, 0.005)
    P = sc.particles
    rng = np.random.default_rng(1)
    P.v += rng.normal(0.0, 2.0, P.v.shape)      # moves particles: the list is rebuilt
    P.s += rng.normal(0.0, 300.0, P.s.shape)
    P.rho *= 1.0 + rng.normal(0.0, 0.01, P.n)
    out = dict(n=int(P.n))
    for ver in (2, 3):
        st, mat = physics.frozen_settings(ver), physics.frozen_material(ver)
        a = Integrator(copy.deepcopy(P), sc.spacing, st, pairs="full", material=mat)
        b = GpuIntegrator(copy.deepcopy(P), sc.spacing, st, material=mat)
        rel = {k: float(np.max(np.abs(getattr(a, k) - getattr(b, k)))
                        / max(float(np.max(np.abs(getattr(a, k)))), 1e-300))
               for k in ("acc", "drho", "ds", "dus", "dua", "vsig")}
        steps = 3 if ver == 3 else 1
        for _ in range(steps):
            a.step(); b.step()
        link = SUPPORT * a.h
        m1 = [float(dg.fragment_masses(dg.fragments(x.P.x, link), x.P.m)[0][0]) for x in (a, b)]
        out[f"v{ver}"] = dict(rates_rel=rel, builds=int(b.nlist.builds),
                              x_diff=float(np.max(np.abs(a.P.x - b.P.x))),
                              v_diff=float(np.max(np.abs(a.P.v - b.P.v))), m1=m1,
                              max_rate=float(np.max(np.abs(a.acc))))
    print("RESULT " + json.dumps(out))
''')


def test_unknown_or_unsupported_device_is_refused():
    with pytest.raises(ValueError, match="device='tpu' is unknown"):
        check_device("tpu")
    with pytest.raises(ValueError, match="3-D scenes only"):
        solver_class("axisym", "gpu")
    with pytest.raises(ValueError, match="3-D scenes only"):
        solver_class("quarter", "gpu")


def test_gpu_pair_loop_matches_the_cpu_in_the_simulator():
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1", NUMBA_DISABLE_JIT="1")
    r = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads(r.stdout.split("RESULT ", 1)[1])
    print(f"\n  GPU (simulator) vs CPU, {res['n']} particles: " + "; ".join(
        f"v{v}: worst relative rate difference {max(res[f'v{v}']['rates_rel'].values()):.1e}, "
        f"position difference after the steps {res[f'v{v}']['x_diff']:.1e} m"
        for v in (2, 3)))
    for v in (2, 3):
        d = res[f"v{v}"]
        assert d["max_rate"] > 0  # a state with real rates, not one at rest
        assert max(d["rates_rel"].values()) <= 1e-12, d["rates_rel"]
        assert d["x_diff"] <= 1e-12 and d["v_diff"] <= 1e-9
        assert d["m1"][0] == pytest.approx(d["m1"][1], rel=1e-12)
    assert res["v3"]["builds"] >= 2  # the device list was re-uploaded after a rebuild
