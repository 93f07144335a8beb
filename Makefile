# Quick start:  make demo   (set up .venv, install rrarm, solve the exercise into out/)
#               make test   (set up .venv with the test extras, run the test suite: minutes)
#               make test-all (the same, with the slow end-to-end and cross-check tests too: what CI runs)
#               make bench  (every benchmark under benchmarks/; prints the README's figures)
#               make format (src/ as the formatter writes it; tests/test_format.py checks it)
#               make docs   (the manual into docs/_build/html, every warning an error; then its browser check)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin

.PHONY: demo test test-all bench docs format clean

$(BIN)/python:
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "rrarm needs Python 3.11 or newer; run: make PYTHON=python3.11 ...")'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# rrarm is installed editable, once per change of pyproject.toml (the stamp files): the checkout's sources are
# live, so a second `make test` reinstalls nothing and the compiled kernels' Numba cache beside them survives.
# --no-compile: pip leaves the dependencies' bytecode to their first import, which compiles only what is used
# (installing the test extras: 38 s against 70 s with every .pyc written up front, on this 2-core machine).
$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet --no-compile -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet --no-compile -e ".[test]"
	touch $@ $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/rrarm demo

# One worker per core (pytest-xdist); each test module stays on one worker, so a module's shared run is made once.
# make test leaves out the tests marked slow (installs, the demo, the conformance matrix, notebooks, Dask, ...);
# make test-all runs every test, and CI runs both.
test: $(VENV)/.installed-test
	$(BIN)/python -m pytest -n auto --dist loadscope -m "not slow"

test-all: $(VENV)/.installed-test
	$(BIN)/python -m pytest -n auto --dist loadscope

bench: $(VENV)/.installed-test
	$(BIN)/python benchmarks/bench_demo.py
	$(BIN)/python benchmarks/bench_accuracy.py
	$(BIN)/python benchmarks/bench_sim.py
	$(BIN)/python benchmarks/bench_compile.py
	$(BIN)/python benchmarks/bench_single_run.py
	$(BIN)/python benchmarks/bench_startup.py
	$(BIN)/python benchmarks/bench_kinds.py
	$(BIN)/python benchmarks/bench_grade_class.py

# -W: a warning (a broken reference, an undocumented public name, an example that raises) fails the build.
docs: $(BIN)/python
	$(BIN)/python -m pip install --quiet --no-compile -e ".[docs]"
	touch $(VENV)/.installed
	$(BIN)/python -m sphinx -W --keep-going -q -b html docs docs/_build/html
	$(BIN)/python -m pytest -q -p no:cacheprovider docs/tests

format: $(VENV)/.installed-test
	$(BIN)/ruff format src

clean:
	rm -rf $(VENV) out build dist docs/_build docs/auto_examples docs/reference/_generated docs/sg_execution_times.rst
