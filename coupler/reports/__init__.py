"""What a run leaves: summary.json and CSV/PNG writers (results.py), the report after every
run (run_report.py: pictures by render.py in a process of its own, charts, report.html from
templates/), the combined files of independent beds (bed_report.py), the conveyor's main
resistance as rows and lines (main_resistance.py)."""
