# The README's two commands: `make run` and `make test`. Both set up .venv/ from nothing.
PY ?= python3
UV := $(PY) -m uv

.PHONY: setup run test bench
setup:
	@$(PY) -m uv --version >/dev/null 2>&1 || $(PY) -m pip install --quiet uv
	@$(UV) sync --frozen --quiet

run: setup
	.venv/bin/resetlab margins

test: setup
	.venv/bin/python -m pytest

bench: setup
	.venv/bin/python bench/bench_describing.py
	.venv/bin/python bench/bench_simulate.py
