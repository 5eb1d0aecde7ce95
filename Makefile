# The two commands of the README: `make run` and `make test`. Both set up .venv first.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: run test bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(VENV)/bin/obbcpg paper
	$(VENV)/bin/obbcpg build
	$(VENV)/bin/obbcpg run scenarios/hexapod_transitions.toml

# One pytest worker per core (pytest-xdist), a test file per worker at a time: each worker
# builds the session's FMUs into its own temporary folder (tests/conftest.py).
test: $(STAMP)
	$(PY) -m pytest -n auto --dist loadfile

bench: $(STAMP)
	$(PY) bench/run.py

clean:
	rm -rf build results
