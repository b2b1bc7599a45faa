"""Verification problems (verification), numerical stress tests (stability) and what
individual time steps could gain (timestep_bins).

May import run control, solvers, sph, scenes and the base modules; never replication or the
report.
"""
