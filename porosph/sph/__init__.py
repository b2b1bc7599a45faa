"""The SPH core: kernels, particle arrays and named columns, neighbour lists, the fused
pair loop (equations) with the kernel-gradient correction and artificial stress, the
particle-level diagnostics (fragments, energy budget) and the time integrator.

May import the base modules (material, settings, physics, checks, io); never solvers, run
control, analysis, replication or the report.
"""
