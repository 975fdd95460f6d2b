"""Studies: one base case swept over case keys, each run a normal case folder.

``coupler study STUDY_DIR`` reads ``STUDY_DIR/study.toml`` (spec), writes and validates
every run's case (runs), runs the runs that are not done with an executor (the local pool
of coupler/run/local.py, which the independent beds of a run use too, or a Slurm job array), and ``coupler study collect`` gathers their summaries (collect,
charts, page). The runs themselves are ordinary ``python -m coupler RUN_DIR`` processes,
so a study adds no second way of running a case.
"""
