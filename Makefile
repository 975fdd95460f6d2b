# The two commands of the README. Both run ./setup.sh first (idempotent).
PY := .venv/bin/python
CASE ?= cases/three_idlers_quick

.PHONY: setup run test bench
setup:
	@./setup.sh
run: setup
	$(PY) -m coupler $(CASE)
test: setup
	$(PY) -m pytest -q tests
bench: setup
	$(PY) benchmarks/bench_transfer.py
	$(PY) benchmarks/bench_shell.py
