"""Replication pipeline: the paper's table rows as scenarios, resolution tiers, resumable
sweeps, thresholds by bisection, the comparison with the published tables and the CI check.

Records live under ``data/results/<tier>/p<physics version>/<stem>.json`` (one per scenario,
tier and physics version), written atomically: a sweep killed at any moment resumes with
nothing lost or corrupted, and finished records are skipped.

One module per job -- ``tiers``, ``published`` (the paper's tables), ``records`` (the only
owner of data paths), ``runs`` (runs, sweeps, bisection), ``comparison``, ``ci``,
``convergence``, ``studies`` (the study chapters' queries), ``pareto`` (run time against
error) -- and every public name re-exported here (book-page stamps: porosph.report.book).
"""
from __future__ import annotations

import os  # noqa: F401  (tests patch os.cpu_count through rp.os)

from ..physics import FROZEN as PHYSICS_VERSIONS  # noqa: F401
from ..physics import PHYSICS_VERSION, check_version  # noqa: F401
from . import ci, comparison, convergence, published, records, runs, studies, tiers  # noqa: F401
from .ci import (baseline_name, budgeted_subset, ci_check, decision_of,  # noqa: F401
                 expected_wall, make_baseline, read_baseline, validate_early_stop)
from .comparison import (compare, format_comparison, format_side_by_side,  # noqa: F401
                         geometry_agreement, outcome_agreement, power_law_fit,
                         config_series, fit_table, near_threshold_series, row_series,
                         tier_series, ladder_series, version_summary)
from .convergence import extrapolate_threshold  # noqa: F401
from .published import (PUBLISHED, Bracket, Scenario, bracket_of,  # noqa: F401
                        appendix_runs, bracketing_scenarios, distinct_scenarios,
                        published_brackets,
                        published_runs, select)
from .records import (baselines_root, data_root, lattice_bracket, lattice_records,  # noqa: F401
                      load_records, near_threshold, record_dir, record_lock, record_path,
                      record_name_problem, record_problem, record_row, results_root, snapshot_path,
                      snapshots_root, study_root, unfinished_records,
                      unfinished_root)
from .runs import (bisect_threshold, keep_unfinished, run_scenario, scene_of,  # noqa: F401
                   snapshot_run, sweep)
from .tiers import (GEOMETRIES, PAPER_SPACING_MM, TIER_ALIASES, TIERS, tier_for,  # noqa: F401
                    tier_anchor, tier_geometry, tier_name, tier_scenario,
                    tier_spacing)
