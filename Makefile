# The README's two commands: `make run` and `make test`. Both set everything up from nothing:
# Python deps into .venv/ (uv, locked), npm deps (npm ci, locked), the frontend build into static/,
# and, for the browser tests, Debian's Chromium.
PY ?= python3
UV := $(PY) -m uv
PORT ?= 8000
VISER_PORT ?= 8080
TEST_PORT ?= 8765
TEST_VISER_PORT ?= 8764

.PHONY: setup frontend chromium run test lint test-python test-frontend test-browser bench bench-ui
setup:
	@$(PY) -m uv --version >/dev/null 2>&1 || $(PY) -m pip install --quiet uv
	@$(UV) sync --frozen --quiet --compile-bytecode
	@cd frontend && { [ -d node_modules ] && [ node_modules/.package-lock.json -nt package-lock.json ] || npm ci --no-audit --no-fund --loglevel=error; }

frontend: setup
	@cd frontend && npm run --silent build

chromium:
	@command -v /usr/bin/chromium >/dev/null 2>&1 || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }

run: frontend
	.venv/bin/resetlab serve --port $(PORT) --viser-port $(VISER_PORT)

test: lint test-python test-frontend test-browser

# static checks: Dockerfile, Python lint + format + types, TypeScript lint, generated API types current
lint: setup
	.venv/bin/hadolint Dockerfile
	.venv/bin/ruff check backend tests bench
	.venv/bin/ruff format --check backend tests bench
	.venv/bin/mypy
	cd frontend && npm run --silent lint && npm run --silent check:api

test-python: setup
	.venv/bin/python -m pytest

test-frontend: setup
	cd frontend && npm test --silent

# $(call with_server,CMD): run CMD in frontend/ against a live server started here and stopped afterwards
with_server = .venv/bin/resetlab serve --port $(TEST_PORT) --viser-port $(TEST_VISER_PORT) > .browser-server.log 2>&1 & echo $$! > .browser-server.pid; \
	for i in $$(seq 1 100); do curl -sf http://127.0.0.1:$(TEST_PORT)/api/health >/dev/null && break; sleep 0.2; done; \
	cd frontend && RESETLAB_URL=http://127.0.0.1:$(TEST_PORT)/ $(1); status=$$?; \
	kill $$(cat ../.browser-server.pid) 2>/dev/null; rm -f ../.browser-server.pid; exit $$status

# the browser tests drive Debian's Chromium
test-browser: frontend chromium
	@$(call with_server,npm run --silent test:browser)

bench: frontend bench-ui
	.venv/bin/python bench/bench_describing.py
	.venv/bin/python bench/bench_simulate.py
	.venv/bin/python bench/bench_closedloop.py
	.venv/bin/python bench/bench_analyze.py
	.venv/bin/python bench/bench_gc.py
	.venv/bin/python bench/load.py
	.venv/bin/python bench/bench_live.py
	.venv/bin/python bench/bench_startup.py
	.venv/bin/python bench/bench_sweep.py

# input -> redraw latency of the tuning session in Chromium (frontend/bench/ui_latency.mjs; ARGS="--param w_c_rad_s")
bench-ui: frontend chromium
	@$(call with_server,npm run --silent bench -- $(ARGS))
