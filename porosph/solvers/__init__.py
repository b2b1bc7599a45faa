"""The three solvers behind one contract (contract.Solver): 3-D (sph.integrator), the quarter
of a mirror-symmetric scene (symmetry), rings in the (r, z) half-plane (axisym), and the
3-D pair loop on a CUDA GPU (gpu); contract.solver_class picks one from a scene's geometry.

May import sph and the base modules; never run control, analysis, replication or the report.
"""
