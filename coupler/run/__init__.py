"""Run control: pre-flight and one run (runner.py), its results folder (run_folder.py),
checkpoints (checkpoint.py), stop signals (stop_signals.py), wall-clock and DEM cost
(timing.py, dem_timing.py), independent beds as separate runs (beds.py), a run as a process of
its own and the pool of them that a study's runs and the beds share (launch.py, local.py), what a
summary starts from (summary_start.py)."""
