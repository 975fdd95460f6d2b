"""Partitioned coupling, as separate swappable parts: relaxation (accelerators),
convergence criteria, and the iteration that drives them."""
