# The two commands a newcomer needs (see README): `make demo` and `make test`.
PY := .venv/bin/python
DEMO_DIR ?= runs/demo

.PHONY: setup demo test lint bench

setup:
	@bash scripts/setup.sh

demo: setup
	$(PY) -m pacact_sb3.cli demo --out $(DEMO_DIR)

test: setup
	$(PY) -m ruff check .
	$(PY) -m pytest -q

bench: setup
	$(PY) benchmarks/bench_env.py
