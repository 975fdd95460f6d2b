"""What a run leaves: summary.json and CSV/PNG writers (results.py), the report after every
run (run_report.py: pictures by render.py in a process of its own, the scene's charts, report.html
from templates/ with the scene's tables), the combined files of independent beds (bed_report.py).
No module here knows a scene: each asks the plug-in through its Scene hooks."""
