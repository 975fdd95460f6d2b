"""One module per stability map (benchmarks/stability_map.py runs them)."""
