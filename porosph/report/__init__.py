"""What a reader sees: the book (papermill + jupyter-book), its figures (plotting), renders
of snapshots (render) and the verdict table (verdict).

May import everything below it (replication, analysis, run control, sph, the base modules);
nothing imports the report but the command line.
"""
