"""Run control: one collision from set-up to its stop (simulation.run_collision), the named
stop rules and growth decision (stop_rules), checkpoint files (checkpoint) and record names
(naming).

May import solvers, sph, scenes and the base modules; never analysis, replication or the
report.
"""
