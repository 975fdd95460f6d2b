"""Checks before a run, each limit with its source: the soft particles' overlap (overlap.py),
particle size against element size (transfer_resolution.py), the size budget (budget.py) and
the wall-swap margin (swap_limits.py)."""
