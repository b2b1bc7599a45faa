format: jb-book
root: intro
chapters:
  - file: chapters/material_model
  - file: chapters/projectile_size
  - file: chapters/fidelity
