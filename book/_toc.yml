format: jb-book
root: intro
chapters:
  - file: chapters/verdict
  - file: methods
  - file: chapters/material_model
  - file: chapters/projectile_size
  - file: chapters/target_size
  - file: chapters/constant_ratio
  - file: chapters/porosity
  - file: chapters/fragment_porosity
  - file: chapters/numerical_tests
  - file: chapters/fidelity
  - file: chapters/fidelity_studies
  - file: chapters/timestep
  - file: chapters/performance
  - file: chapters/performance_details
  - file: chapters/fast_mode
  - file: chapters/pareto
  - file: chapters/summary
  - file: what_we_tried
