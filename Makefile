# aeroprim: two commands matter, `make demo` and `make test`; both set up .venv the first time.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
BENCH_VENV := .venv-bench
BENCH_STAMP := $(BENCH_VENV)/.installed
OUT ?= out

.PHONY: demo test test-all lint typecheck pytest bench clean

$(STAMP): pyproject.toml requirements/constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c requirements/constraints.txt -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/aeroprim reproduce --out $(OUT)

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy
	$(BIN)/python -m pytest -n 2 -q -m "not slow"

# everything, the slow tests too (about twice as long as `make test`)
test-all: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy
	$(BIN)/python -m pytest -n 2 -q

lint: $(STAMP)
	$(BIN)/ruff check .

typecheck: $(STAMP)
	$(BIN)/mypy

pytest: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q

$(BENCH_STAMP): pyproject.toml requirements/constraints.txt requirements/bench.txt
	test -x $(BENCH_VENV)/bin/python || $(PYTHON) -m venv $(BENCH_VENV)
	$(BENCH_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(BENCH_VENV)/bin/python -m pip install --quiet -c requirements/constraints.txt -e .
	$(BENCH_VENV)/bin/python -m pip install --quiet -c requirements/constraints.txt -r requirements/bench.txt
	touch $(BENCH_STAMP)

# `make bench` (a few minutes on a quiet machine; FULL=1: the long sizes) saves its rows to $(BENCH_JSON);
# `.venv-bench/bin/python -m benchmarks.table RUN1.json [RUN2.json]` prints the README's performance table.
BENCH_JSON ?= $(OUT)/bench.json
bench: $(BENCH_STAMP)
	$(BENCH_VENV)/bin/python -m benchmarks $(if $(FULL),--full) --save $(BENCH_JSON)

clean:
	rm -rf $(VENV) $(BENCH_VENV) $(OUT) .mypy_cache .pytest_cache .ruff_cache .hypothesis
