# The two commands a fresh machine needs: `make demo` and `make test`.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
export MPLBACKEND := Agg

.PHONY: demo test venv clean samples bench

$(BIN)/python:
	$(PY) -m venv $(VENV) || python3 -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# Editable installs; the stamp files make a second `make` instant.
$(VENV)/.installed: $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e .
	touch $@

$(VENV)/.installed-test: $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e '.[test]'
	touch $@ $(VENV)/.installed

venv: $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/seedsim --version
	PATH="$(CURDIR)/$(BIN):$$PATH" bash samples/demo.sh

# pytest's exit code is kept in .venv/.pytest-rc so that .ci/run can exit with it (make itself
# would turn any failure into 2). TEST_WORKERS pytest-xdist processes (both cores of the CI
# machine): most of the suite's time is Numba compiling from an empty cache, one kernel at a time
# per process; `make test TEST_WORKERS=0` runs it in this process alone.
TEST_WORKERS ?= 2
test: $(VENV)/.installed-test
	@rm -f $(VENV)/.pytest-rc
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS); rc=$$?; echo $$rc > $(VENV)/.pytest-rc; exit $$rc

samples: venv
	$(BIN)/python -m samples.generate

bench: venv
	$(BIN)/seedsim bench speed

clean:
	rm -rf $(VENV) demo runs *.egg-info
