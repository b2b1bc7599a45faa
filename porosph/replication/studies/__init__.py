"""Queries behind the study chapters (performance, stability, fidelity): tables built from
records, benchmark files and study records, so that the notebooks only call and plot.  One
module per study; every function returns plain rows (lists of dicts) or None where its
data are not recorded.  May import porosph's analysis and replication layers, never the
report (book, plotting).
"""
from .data import (  # noqa: F401
    read_data, benchmark_rows, step_profile, symmetry_speed, timestep_bins, large_n,
    quarter_step, quarter_budget, reference_wall)
from .early_stop import (  # noqa: F401
    early_stop_rules, TOTAL_RULES, LOOSER_RULES, ENERGY_RULES, BULK_TIERS, BULK_VERSIONS,
    looser_rule_replay, rule_in_use_replay, early_stopped_counts, tier_costs, energy_drift,
    dt_limit_summary, dt_step_tally)
from .stability import (  # noqa: F401
    stability_grid, tensile_grid_comparison)
from .hypotheses import (  # noqa: F401
    study_beside_frozen, study_bracket, thresholds_by_version, paper_resolution_runs)
from .lattices import (  # noqa: F401
    centred_lattice_shift, lattice_ladder, ladder_trend, lattice_shifts)
from .drop import (  # noqa: F401
    DROP_PHIS, DROP_SPEEDS, DROP_COLUMNS, drop_scenes, drop_scene_summary,
    FINEST_FIRST, fragment_count, fragmenting_record, render_snapshots)
