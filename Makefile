# Two entry points for a newcomer on a fresh machine (both install what they need):
#   make demo   generate and check a robot, write its derivation, run a controller demo
#   make test   run the test suite
# Everything is installed into .venv/ next to this file; system packages (pdflatex for the
# LaTeX documents) are installed with apt-get when missing and we are root.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
ROBOT  ?= panda

.PHONY: demo test setup system-packages bench clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,mujoco,xacro]'
	touch $@

setup: $(VENV)/.installed system-packages

system-packages:
	@bash .ci/system-packages

demo: setup
	$(PY) cli.py generate $(ROBOT)
	$(PY) cli.py check $(ROBOT)
	$(PY) cli.py latex planar2 --symbolic
	$(PY) cli.py demo planar2 --control task --out out/demo

test: setup
	$(PY) -m pytest -q

bench: setup
	$(PY) -m pip install --quiet -e '.[test,bench]'
	$(PY) bench/run.py
	$(PY) bench/generation.py

clean:
	rm -rf generated/*/ generated/.tmp-* generated/.lock-* out/
