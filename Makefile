# One virtual environment per dependency list, kept outside the clone so repeated CI runs reuse it.
PYTHON ?= python3
DEPS_HASH := $(shell cat pyproject.toml | sha1sum | cut -c1-12)
VENV ?= $(HOME)/.cache/chauffeurnet/venv-$(DEPS_HASH)
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install test test-fast lint demo demo-train bench clean-venv

$(STAMP): pyproject.toml Makefile
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# CPU build of torch from this disk; on a GPU machine install your CUDA torch first.
	$(PY) -c "import torch" 2>/dev/null || $(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e ".[dev,sweep,carracing]"
	touch $(STAMP)

install: $(STAMP)
	@# the clone may have moved since the venv was made: point the editable install here
	@$(PY) -m pip install -q --no-deps --no-build-isolation -e . >/dev/null

test: install
	$(PY) -m pytest -q

test-fast: install
	$(PY) -m pytest -q -m "not slow"

lint: install
	$(PY) -m ruff check .

demo: install
	$(PY) -m chauffeurnet.demo

demo-train: install
	$(PY) -m chauffeurnet.demo --train-steps 1500 --out outputs/demo_train

bench: install
	for f in experiments/benchmarks/*.py; do $(PY) $$f || exit 1; done

clean-venv:
	rm -rf $(VENV)
